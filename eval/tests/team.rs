//! `"system": "load_team"` (the `team` feature): N from the ropes of `state.r`, per-vehicle
//! parameters as one number or N, each interface's answer equal to the typed controller's, and
//! what is refused.

use nalgebra::{Matrix3, Vector3};
use serde_json::{json, Map, Value};
use slung_runtime::load_team::{n3, Interface};
use slung_runtime::{Observer, PositionLaw, Shaping};

fn answer(line: &Value) -> Map<String, Value> {
    slung_eval::answer(&line.to_string(), false)
}

/// Three vehicles 120° apart around the load, ropes 30° from vertical.
fn line(interface: &str) -> Value {
    let r: Vec<Value> = (0..3)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * f64::from(i) / 3.0;
            json!([0.5 * a.cos(), 0.5 * a.sin(), 0.75f64.sqrt()])
        })
        .collect();
    json!({"system":"load_team","law":"bounded","shaping":"c5","interface":interface,
        "params":{"g":9.81,"m":0.75,"m_l":1.0,"L":[1.0,1.0,1.2],"k":1.0,"spread":1.9,
            "k_r":2.0,"w_r":15.0,"k_w":3.0,"w_w":1.0,"k_b":10.0,"w_b":3.0,
            "k_Omega":20.0,"w_Omega":1.0,"J":[0.0053,0.0049,0.0098]},
        "state":{"p_l":[0.3,-0.2,1.8],"v_l":[0.2,0.1,-0.1],"r":r,
            "omega":[[0.0,0.0,0.0],[0.0,0.17320508075688773,-0.08660254037844387],[0.0,0.0,0.0]],
            "R":[[1,0,0,0,1,0,0,0,1],[1,0,0,0,1,0,0,0,1],[1,0,0,0,1,0,0,0,1]],
            "Omega":[[0,0,0],[0.1,0,0],[0,0,0.2]]},
        "reference":[[0,0,2],[0.1,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]})
}

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

#[test]
fn each_interface_answers_what_the_typed_controller_commands() {
    let params = n3::Params {
        g: 9.81,
        m: [0.75; 3],
        m_l: 1.0,
        rope_length: [1.0, 1.0, 1.2],
        share: [1.0; 3],
        spread: 1.9,
        spread_yaw: 0.0,
        k_r: 2.0,
        w_r: 15.0,
        k_w: 3.0,
        w_w: 1.0,
        k_b: 10.0,
        w_b: 3.0,
        k_yaw: 0.0,
        yaw: 0.0,
        k_omega: 20.0,
        w_omega: 1.0,
        inertia: [0.0053, 0.0049, 0.0098],
        law: PositionLaw::Bounded {
            k: 1.0,
            shaping: Shaping::C5,
        },
        observer: Observer::OFF,
    };
    let c = n3::Controller::new(params).unwrap();
    let l = line("rates");
    let s = &l["state"];
    let state = n3::State {
        p_l: vec3(&s["p_l"]),
        v_l: vec3(&s["v_l"]),
        r: core::array::from_fn(|i| vec3(&s["r"][i])),
        omega: core::array::from_fn(|i| vec3(&s["omega"][i])),
        rot: [Matrix3::identity(); 3],
        omega_body: core::array::from_fn(|i| vec3(&s["Omega"][i])),
    };
    let mut reference = n3::Reference::setpoint(Vector3::new(0.0, 0.0, 2.0));
    reference.jet[1] = Vector3::new(0.1, 0.0, 0.0);
    for interface in Interface::ALL {
        let a = answer(&line(interface.name()));
        let o = a.get("outputs").unwrap_or_else(|| panic!("{a:?}"));
        let cmd = c
            .command(interface, &state, &n3::Estimates::ZERO, &reference)
            .unwrap();
        let same = |v: &Value, w: &Vector3<f64>| assert_eq!(vec3(v), *w, "{interface}");
        match cmd.flight {
            n3::FlightCommand::Force { force } => (0..3).for_each(|i| same(&o["U"][i], &force[i])),
            n3::FlightCommand::Rates { thrust, body_rates } => {
                for i in 0..3 {
                    assert_eq!(o["thrust"][i].as_f64(), Some(thrust[i]));
                    same(&o["body_rates"][i], &body_rates[i]);
                }
            }
            n3::FlightCommand::Torque { thrust, torque } => {
                for i in 0..3 {
                    assert_eq!(o["thrust"][i].as_f64(), Some(thrust[i]));
                    same(&o["torque"][i], &torque[i]);
                }
            }
        }
        for i in 0..3 {
            assert_eq!(o["T"][i].as_f64(), Some(cmd.tension[i]));
            same(&o["mu"][i], &cmd.cable_force[i]);
            assert_eq!(o["slack"][i], Value::Bool(false));
        }
        assert!(o.get("d_hat").is_none(), "no observers, no estimates");
    }
    // A per-vehicle number for every vehicle is the array of it.
    let mut one = line("force");
    one["params"]["L"] = json!(1.0);
    let mut three = line("force");
    three["params"]["L"] = json!([1.0, 1.0, 1.0]);
    assert_eq!(answer(&one)["outputs"], answer(&three)["outputs"]);
    // With observers, their estimates and next states.
    let mut observed = line("rates");
    observed["params"]["k_d"] = json!(2.0);
    observed["params"]["d_max"] = json!(2.0);
    observed["period"] = json!(0.004);
    let o = answer(&observed)["outputs"].clone();
    assert_eq!(o["a_hat"].as_array().map(Vec::len), Some(3));
    assert!(o["z_a_next"].is_array() && o["z_d_next"].is_array(), "{o}");
}

#[test]
fn what_is_refused_is_named() {
    let error = |l: &Value| -> String {
        let a = answer(l);
        a.get("error")
            .and_then(Value::as_str)
            .unwrap_or_else(|| panic!("expected an error: {a:?}"))
            .to_string()
    };
    let mut five = line("force");
    five["state"]["r"] = json!([[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, 1]]);
    assert!(error(&five).contains("5 ropes: load_team is generated for N = 2, 3, 4"));
    let mut short = line("force");
    short["params"]["m"] = json!([0.75, 0.75]);
    assert!(error(&short).contains("`params.m` has 2 entries, expected 3"));
    let mut typo = line("force");
    typo["params"]["spred"] = json!(1.0);
    assert!(error(&typo).contains("unknown key `params.spred`"));
    let mut rots = line("rates");
    rots["state"]["R"] = json!([[1, 0, 0, 0, 1, 0, 0, 0, 1]]);
    assert!(error(&rots).contains("`state.R` has 1 entries, expected 3"));
    let mut nan = line("torque").to_string();
    nan = nan.replacen("0.2]]", "NaN]]", 1);
    let a = slung_eval::answer(&nan, false);
    let e = a["error"].as_str().unwrap();
    assert!(e.contains("NaN"), "{e}");
    let mut slack = line("torque");
    slack["state"]["r"][1] = json!([0.0, 0.0, -1.0]);
    slack["state"]["omega"][1] = json!([0.1, 0.0, 0.0]);
    let o = answer(&slack)["outputs"].clone();
    assert_eq!(o["slack"][1], Value::Bool(true), "{o}");
}
