//! Families, `#[system(n(2, 3))]`: one system per N (`<name>_n<N>`) with `[T; N]` parameters,
//! states and outputs, `each(|i| …)`, `sum(|i| …)`, constant indices (`q[(i + 1) % N]`);
//! values against a hand computation, `dt` and `grad` through arrays, the emitted types, and
//! index misuse refused with file:line:col.

use slung_codegen::error::SourceFile;
use slung_codegen::lang::{instantiate_all, InputKind, Instance, Program};
use slung_codegen::regen::generate;

use crate::common::{assert_error, error_of};

/// A hub p and N masses q_i on springs to it, each also pulled towards p* − q_{i+1}.
const SRC: &str = r#"
#[system(n(2, 3))]
fn team() {
    let k = param();
    let m: [f64; N] = param();
    let p: Vec3 = state();
    let q: [Vec3; N] = state();
    let u: [Vec3; N] = state();
    let p_star: Vec3 = reference(1);
    let pull = each(|i| k * (q[i] - p) / m[i]);
    let total = sum(|i| m[i] * pull[i]);
    dynamics(p, total);
    dynamics(q, u);
    dynamics(u, each(|i| -pull[i] + (p_star - q[(i + 1) % N])));
    let energy = 0.5 * sum(|i| m[i] * norm_squared(u[i])) + N * dot(p, p);
    let energy_dot = dt(energy);
    let grad_u = grad(energy, u);
    output(pull);
    output(total);
    output(energy);
    output(energy_dot);
    output(grad_u);
}
"#;

fn instances(src: &str) -> Vec<Instance> {
    let files = vec![SourceFile::new("t/s.rs".into(), src.into())];
    instantiate_all(&Program::parse(files).unwrap()).unwrap()
}

/// A state of member count n: p, q, u, k, m and p* from a seed.
struct Point {
    k: f64,
    m: Vec<f64>,
    p: [f64; 3],
    q: Vec<[f64; 3]>,
    u: Vec<[f64; 3]>,
    p_star: [f64; 3],
}

impl Point {
    fn new(n: usize) -> Point {
        let f = |i: usize| ((i as f64) * 0.7311).sin() * 1.3;
        Point {
            k: 1.7,
            m: (0..n).map(|i| 0.5 + 0.3 * i as f64).collect(),
            p: [f(1), f(2), f(3)],
            q: (0..n)
                .map(|i| [f(4 + 3 * i), f(5 + 3 * i), f(6 + 3 * i)])
                .collect(),
            u: (0..n)
                .map(|i| [f(40 + 3 * i), f(41 + 3 * i), f(42 + 3 * i)])
                .collect(),
            p_star: [0.2, -0.4, 1.1],
        }
    }

    fn input(&self, inst: &Instance, kind: InputKind) -> f64 {
        match kind {
            InputKind::Param(i, c) => match inst.params[i].name.as_str() {
                "k" => self.k,
                _ => self.m[c],
            },
            InputKind::State(s, c) => match inst.states[s].name.as_str() {
                "p" => self.p[c],
                "q" => self.q[c / 3][c % 3],
                _ => self.u[c / 3][c % 3],
            },
            InputKind::Reference { order: 0, comp, .. } => self.p_star[comp],
            InputKind::Reference { .. } => f64::NAN,
        }
    }

    fn out(&self, inst: &Instance, name: &str) -> Vec<f64> {
        let o = inst.outputs.iter().find(|o| o.name == name).unwrap();
        let leaf = |node| match node {
            slung_codegen::graph::Node::Input(slot) => self.input(inst, inst.inputs[slot as usize]),
            _ => f64::NAN,
        };
        inst.graph.eval(&o.value.c, &leaf)
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[test]
fn each_member_is_unrolled_and_equals_the_hand_computation() {
    let all = instances(SRC);
    let names: Vec<&str> = all.iter().map(|i| i.system.as_str()).collect();
    assert_eq!(names, ["team_n2", "team_n3"]);
    for (inst, n) in all.iter().zip([2usize, 3]) {
        let x = Point::new(n);
        let pull: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let d = sub(x.q[i], x.p);
                [0, 1, 2].map(|c| x.k * d[c] / x.m[i])
            })
            .collect();
        let total = [0, 1, 2].map(|c| (0..n).map(|i| x.m[i] * pull[i][c]).sum::<f64>());
        let u_dot: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let next = x.q[(i + 1) % n];
                [0, 1, 2].map(|c| -pull[i][c] + x.p_star[c] - next[c])
            })
            .collect();
        // d/dt of ½Σ mᵢ‖uᵢ‖² + N‖p‖² along the dynamics, and its gradient by u.
        let energy_dot = (0..n).map(|i| x.m[i] * dot(x.u[i], u_dot[i])).sum::<f64>()
            + 2.0 * n as f64 * dot(x.p, total);
        let grad_u: Vec<f64> = (0..n).flat_map(|i| x.u[i].map(|v| x.m[i] * v)).collect();
        let close = |got: &[f64], want: &[f64], what: &str| {
            assert_eq!(got.len(), want.len(), "{what}: length");
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g - w).abs() <= 1e-13 * (1.0 + w.abs()),
                    "{what}: {g} vs {w}"
                );
            }
        };
        close(&x.out(inst, "pull"), &pull.concat(), "pull");
        close(&x.out(inst, "total"), &total, "total");
        close(&x.out(inst, "energy_dot"), &[energy_dot], "energy_dot");
        close(&x.out(inst, "grad_u"), &grad_u, "grad_u");
        assert_eq!(inst.states[1].shape.len(), 3 * n);
        assert_eq!(inst.params[1].shape.len(), n);
    }
}

#[test]
fn arrays_are_emitted_nested_and_each_member_is_its_own_system() {
    let files = vec![SourceFile::new("derivations/team.rs".into(), SRC.into())];
    let gen = generate(files).unwrap();
    let two = &gen.files["team_n2.rs"];
    let three = &gen.files["team_n3.rs"];
    for (text, n) in [(two, 2), (three, 3)] {
        for field in [
            format!("pub q: [[F; 3]; {n}]"),
            format!("pub u: [[F; 3]; {n}]"),
            format!("pub pull: [[F; 3]; {n}]"),
            format!("pub m: [F; {n}]"),
            "pub p: [F; 3]".to_string(),
            "pub energy_dot: F".to_string(),
        ] {
            assert!(text.contains(&field), "team_n{n}.rs lacks `{field}`");
        }
        assert!(
            text.contains("state.q[1][2]"),
            "a member's component is read nested"
        );
        assert!(text.contains(&format!("(N = {n})")), "the header names N");
    }
    assert!(three.contains("state.q[2][0]") && !two.contains("state.q[2]"));
    assert!(gen.files["lib.rs"].contains("pub mod team_n2;"));
}

/// A family system whose body is `body` (line 3 on).
fn family(body: &str) -> String {
    format!("#[system(n(2, 3))]\nfn s() {{\n{body}\n}}\n")
}

#[test]
fn index_misuse_is_refused_where_it_is_written() {
    // A literal index past the smallest member (N = 2): refused for that member.
    let src = family("    let q: [Vec3; N] = state();\n    let a = q[2];\n    output(a);");
    assert_error(
        &src,
        "4:15",
        "index 2 is out of range for a [Vec3; 2] (0 to 1)",
    );
    // (i + 1) without % N runs past the last member.
    let src =
        family("    let q: [Vec3; N] = state();\n    let a = each(|i| q[i + 1]);\n    output(a);");
    assert_error(&src, "4:24", "index 2 is out of range");
    // A number that is not known when generating.
    let src = family(
        "    let q: [Vec3; N] = state();\n    let k = param();\n    let a = q[k];\n    output(a);",
    );
    assert_error(
        &src,
        "5:15",
        "an index is an integer known when the code is generated",
    );
    // An array where a vector is expected, and an array of arrays.
    let src = family("    let q: [Vec3; N] = state();\n    let a = cross(q, q);\n    output(a);");
    assert_error(&src, "4:13", "[Vec3; 2]");
    let src = family(
        "    let q: [Vec3; N] = state();\n    let a = each(|i| each(|j| q[j]));\n    output(a);",
    );
    assert_error(&src, "4:22", "array of arrays");
    // Members of different shapes.
    let src = family("    let q: [Vec3; N] = state();\n    let a = each(|i| if i == 0 { q[i] } else { q[i].x });\n    output(a);");
    assert!(
        error_of(&src).starts_with("derivations/bad.rs:4:"),
        "{}",
        error_of(&src)
    );
    // The length of an array is N, not a literal.
    let src = family("    let q: [Vec3; 3] = state();\n    output(q);");
    assert_error(&src, "3:19", "its length is `N`");
    // A reference is the system's.
    let src = family("    let r: [Vec3; N] = reference(2);\n    output(r);");
    assert_error(&src, "3:12", "a reference is the system's");
    // A parameter array of vectors.
    let src = family("    let c: [Vec3; N] = param();\n    output(c);");
    assert_error(&src, "3:9", "one scalar per member");
}

#[test]
fn families_are_declared_once_with_sizes_in_range() {
    // `each`, `sum`, `N` and arrays without a family.
    let plain = |body: &str| format!("#[system]\nfn s() {{\n{body}\n}}\n");
    let src = plain("    let x: f64 = state();\n    let a = sum(|i| x);\n    output(a);");
    assert_error(&src, "4:13", "`sum` needs a family: this system has no N");
    let src = plain("    let x: f64 = state();\n    let a = x * N;\n    output(a);");
    assert_error(&src, "4:17", "`N` needs a family");
    let src = plain("    let q: [Vec3; N] = state();\n    output(q);");
    assert_error(&src, "3:12", "an array type needs a family");
    // `each` takes a closure of one index.
    let src = family("    let x: f64 = state();\n    let a = each(x);\n    output(a);");
    assert_error(&src, "4:13", "takes one closure over the member's index");
    let src = family("    let x: f64 = state();\n    let a = each(|i, j| x);\n    output(a);");
    assert_error(&src, "4:18", "one plain name");
    // Sizes: 1 to 16, each once.
    let sized = |n: &str| {
        format!("#[system(n({n}))]\nfn s() {{\n    let x: f64 = state();\n    output(x);\n}}\n")
    };
    assert_error(&sized("2, 0"), "1:15", "a family has 1 to 16 members");
    assert_error(&sized("3, 3"), "1:15", "N = 3 is named twice");
    assert_error(&sized("17"), "1:12", "1 to 16");
}

/// What a large family needs to stay lean: `#[feature(name)]` puts the systems behind a
/// feature of the generated crate, `#[f32(group)]` gives only that group an `f32` twin, and
/// `#[specialize(name(group), …)]` only that group a specialized twin; a group they name must
/// exist.
#[test]
fn features_and_per_group_twins() {
    let src = "#[feature(team)]\n#[f32(rates)]\n#[specialize(off(rates), k = 0)]\n#[system(n(2))]\nfn s() {\n    let k = param();\n    let x: [f64; N] = state();\n    dynamics(x, -k * x);\n    let u = -k * x;\n    let w = sum(|i| x[i]);\n    #[command(rates)]\n    output(u);\n    #[command(torque)]\n    output(w);\n}\n";
    let files = vec![SourceFile::new("derivations/s.rs".into(), src.into())];
    let gen = generate(files).unwrap();
    let lib = &gen.files["lib.rs"];
    assert!(
        lib.contains("#[cfg(feature = \"team\")]\n#[rustfmt::skip]\npub mod s_n2;"),
        "{lib}"
    );
    let text = &gen.files["s_n2.rs"];
    for (f, present) in [
        ("pub fn eval_rates_command(", true),
        ("pub fn eval_rates_command_f32(", true),
        ("pub fn eval_rates_command_off(", true),
        ("pub fn eval_rates_command_off_f32(", true),
        ("pub fn eval_torque_command(", true),
        ("pub fn eval_torque_command_f32(", false),
        ("pub fn eval_torque_command_off(", false),
    ] {
        assert_eq!(text.contains(f), present, "{f}");
    }
    let bad = src.replace("#[f32(rates)]", "#[f32(rate)]");
    assert_error(&bad, "2:7", "`rate` is not a command group of `s_n2`");
    let bad = src.replace("off(rates)", "off(force)");
    assert_error(&bad, "3:1", "`force` is not a command group of `s_n2`");
    let bad = src.replace("#[feature(team)]", "#[feature(team)]\n#[test_system]");
    assert_error(&bad, "1:1", "a system is behind one feature");

    // `n(…)`: the twins of some members only.
    let some = src
        .replace("#[f32(rates)]", "#[f32(rates, n(3))]")
        .replace("n(2))]", "n(2, 3))]");
    let gen = generate(vec![SourceFile::new(
        "derivations/s.rs".into(),
        some.clone(),
    )])
    .unwrap();
    assert!(gen.files["s_n3.rs"].contains("pub fn eval_rates_command_f32("));
    assert!(gen.files["s_n3.rs"].contains("pub fn eval_rates_command_off_f32("));
    assert!(!gen.files["s_n2.rs"].contains("_f32("));
    assert!(gen.files["s_n2.rs"].contains("pub fn eval_rates_command_off("));
    assert_error(
        &some.replace("n(3))]", "n(4))]"),
        "2:16",
        "the family has no member N = 4",
    );
    let plain = src
        .replace("#[system(n(2))]", "#[system]")
        .replace("#[f32(rates)]", "#[f32(rates, n(2))]");
    assert_error(&plain, "2:16", "`n(…)` of #[f32] names members of a family");
}

/// `#[flight(commands)]`: the flight part is the command groups; every output is the
/// verification part's `eval`, and a system with nothing to verify or fly is refused.
#[test]
fn a_commands_only_flight_part_has_no_eval() {
    let src = "#[flight(commands)]\n#[system(n(2))]\nfn s() {\n    let k = param();\n    let x: [f64; N] = state();\n    dynamics(x, -k * x);\n    let u = -k * x;\n    let w = sum(|i| x[i]);\n    #[command(rates)]\n    output(u);\n    #[verification]\n    output(w);\n}\n";
    let gen = generate(vec![SourceFile::new("derivations/s.rs".into(), src.into())]).unwrap();
    let (flight, full) = (&gen.files["s_n2.rs"], &gen.files["s_n2_verification.rs"]);
    assert!(!flight.contains("pub fn eval("), "{flight}");
    assert!(!flight.contains("pub const OPERATIONS:"));
    assert!(!flight.contains("fn operations("));
    assert!(flight.contains("pub fn eval_rates_command("));
    assert!(flight.contains("the same values as `verification::eval`"));
    assert!(full.contains("pub fn eval("));
    let nothing_to_verify = src.replace("    #[verification]\n", "");
    assert_error(
        &nothing_to_verify,
        "1:1",
        "#[flight(commands)] leaves `s_n2` no `eval`",
    );
    assert_error(
        &src.replace("flight(commands)", "flight(all)"),
        "1:1",
        "malformed #[flight(…)]",
    );
}

/// A system behind `#[feature(f)]` has its verification part behind `f-verification`, so a
/// build that flies the family and verifies other systems leaves the family's identities out;
/// a system behind no feature has it behind `verification`.
#[test]
fn a_featured_systems_verification_part_has_its_own_gate() {
    let src = "#[feature(team)]\n#[system(n(2))]\nfn s() {\n    let k = param();\n    let x: [f64; N] = state();\n    dynamics(x, -k * x);\n    let u = -k * x;\n    let w = sum(|i| x[i]);\n    #[command]\n    output(u);\n    #[verification]\n    output(w);\n}\n";
    let gate = |src: &str, file: &str| {
        let gen = generate(vec![SourceFile::new("derivations/s.rs".into(), src.into())]).unwrap();
        let text = gen.files[file].clone();
        assert!(gen
            .files
            .contains_key(&file.replace(".rs", "_verification.rs")));
        let at = text
            .find("pub mod verification;")
            .expect("the part's declaration");
        text[..at].lines().rev().nth(1).unwrap().to_string()
    };
    assert_eq!(
        gate(src, "s_n2.rs"),
        "#[cfg(feature = \"team-verification\")]"
    );
    assert_eq!(
        gate(&src.replace("#[feature(team)]\n", ""), "s_n2.rs"),
        "#[cfg(feature = \"verification\")]"
    );
    // The generated crate defines the gate the committed team files name.
    let manifest = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../generated/Cargo.toml"
    ))
    .unwrap();
    assert!(manifest.contains("team-verification = [\"team\", \"verification\"]"));
}
