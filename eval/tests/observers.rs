//! Observer gains of 0 in a `slung eval` line: the estimate is off, its bound is neither
//! required nor checked, and the answer is that of the line without observers (with d̂ = 0).

use serde_json::{json, Map, Value};

fn answer(line: &Value) -> Map<String, Value> {
    slung_eval::answer(&line.to_string(), false)
}

fn line(system: &str, observers: Value) -> Value {
    let mut params = json!({"g":9.81,"m":0.75,"m_l":0.15,"L":1.0,"k":1.0,"k_r":2.0,"w_r":15.0,
        "k_w":3.0,"w_w":1.0});
    let mut state = json!({"p_l":[0.3,-0.2,1.8],"v_l":[0.2,0.1,-0.1],"r_l":[0,0,1],
        "omega_l":[0.2,0.3,0]});
    if system == "load_quadrotor" {
        for (k, v) in [("k_b", 10.0), ("w_b", 3.0)] {
            params[k] = json!(v);
        }
        state["R"] = json!([1, 0, 0, 0, 1, 0, 0, 0, 1]);
    }
    for (k, v) in observers.as_object().unwrap() {
        params[k] = v.clone();
    }
    json!({"system":system,"law":"bounded","shaping":"smooth","params":params,"state":state,
        "reference":[[0,0,2],[0.1,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]})
}

#[test]
fn zero_gains_need_no_bounds_and_give_the_thesis_chain() {
    for system in ["load", "load_quadrotor"] {
        let plain = answer(&line(system, json!({})))["outputs"].clone();
        let zero = json!({"k_d":0.0,"d_max":0.0,"k_a":0.0,"a_max":0.0});
        for observers in [
            zero,
            json!({"k_d":0.0,"k_a":0.0}),
            json!({"k_d":0,"d_max":-3}),
        ] {
            let mut l = line(system, observers.clone());
            // Observer states that would move the estimates if the gains were on.
            l["estimates"] = json!({"z_d":[0.3,-0.1,0.2],"z_a":[0.0,0.4,-0.1]});
            let a = answer(&l);
            let out = a
                .get("outputs")
                .unwrap_or_else(|| panic!("{system} {observers}: {a:?}"));
            for (k, v) in plain.as_object().unwrap() {
                assert_eq!(&out[k], v, "{system} {observers}: {k}");
            }
            for k in ["d_hat", "a_hat", "dz_d", "dz_a"] {
                assert_eq!(out[k], json!([0.0, 0.0, 0.0]), "{system} {observers}: {k}");
            }
        }
        // A gain on: its bound is required and checked, and the estimate moves the command.
        let e = answer(&line(system, json!({"k_d":2.0})));
        assert_eq!(
            e["error"],
            "missing field `params.d_max` (the estimate's bound, needed with `k_d` ≠ 0)"
        );
        let e = answer(&line(system, json!({"k_a":2.0,"a_max":0.0})));
        assert_eq!(
            e["error"],
            "invalid parameter `a_max` = 0: must be finite and > 0"
        );
        let mut on = line(system, json!({"k_d":2.0,"d_max":2.5,"k_a":0}));
        on["estimates"] = json!({"z_d":[0.3,-0.1,0.2]});
        assert_ne!(answer(&on)["outputs"]["U_l"], plain["U_l"], "{system}");
    }
}
