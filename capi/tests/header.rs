//! `include/slung.h` is what cbindgen makes of `src/lib.rs` today ("sourcegen": the header is
//! committed, and this test fails when it is stale). `SLUNG_BLESS=1` rewrites it.

use slung_generated::{
    load, load_quadrotor, load_team_n2, load_team_n3, load_team_n4, quad2d, quad3d, Law, Shaping,
};
use std::path::PathBuf;

#[test]
fn the_header_is_fresh() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut fresh = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut fresh);
    let path = dir.join("include/slung.h");
    if std::env::var_os("SLUNG_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/slung.h is stale: run `SLUNG_BLESS=1 cargo test -p slung-c --test capi header::`"
    );
    let text = String::from_utf8(fresh).unwrap();
    for name in [
        "slung_last_error",
        "SLUNG_STATUS_OK",
        "slung_load_control",
        "SlungLoadControlParams",
        "slung_load_quadrotor_control",
        "slung_load_quadrotor_command",
        "slung_quad2d_control",
        "slung_quad3d_control",
        "slung_quad2d_eval_command_f32",
        "slung_load_quadrotor_eval_torque_command_f32",
        "SlungQuad3dOutputsF64",
        "SlungLoadQuadrotorRatesCommandF32",
        "SLUNG_STATUS_REJECTED",
        "SlungRopeEstimator;",
        "slung_rope_estimator_init",
        "slung_rope_estimator_update_hook",
        // The covariance's layout, which no function takes (`[export] include`).
        "SLUNG_ROPE_ESTIMATOR_INDEX_ROPE = 6,",
        "SLUNG_ROPE_ESTIMATOR_INDEX_DIM = 20,",
        "double covariance[20][20];",
        // The team (the `team` feature), one struct per N.
        "slung_load_team_n2_command",
        "slung_load_team_n4_command",
        "SlungLoadTeamControlParams3",
        "SlungLoadTeamCommand4",
        "SLUNG_LOAD_TEAM_INTERFACE_TORQUE",
        "slung_load_team_n3_eval_rates_command_f32",
        "SlungLoadTeamN3RatesCommandF32",
    ] {
        assert!(text.contains(name), "{name} missing from the header");
    }
    // The generator's instances, laws and shaping sets are the header's, by construction.
    let upper = |s: &str| s.to_uppercase();
    let mut enumerators: Vec<String> = Vec::new();
    enumerators.extend(
        Law::ALL
            .iter()
            .map(|l| format!("SLUNG_LAW_{}", upper(l.name()))),
    );
    enumerators.extend(
        Shaping::ALL
            .iter()
            .map(|s| format!("SLUNG_SHAPING_{}", upper(s.name()))),
    );
    let instances = |system: &str, names: &mut dyn Iterator<Item = &'static str>| {
        names
            .map(|n| format!("SLUNG_{}_INSTANCE_{}", upper(system), upper(n)))
            .collect::<Vec<_>>()
    };
    enumerators.extend(instances(
        "load",
        &mut load::Instance::ALL.iter().map(|i| i.name()),
    ));
    enumerators.extend(instances(
        "load_quadrotor",
        &mut load_quadrotor::Instance::ALL.iter().map(|i| i.name()),
    ));
    enumerators.extend(instances(
        "quad2d",
        &mut quad2d::Instance::ALL.iter().map(|i| i.name()),
    ));
    enumerators.extend(instances(
        "quad3d",
        &mut quad3d::Instance::ALL.iter().map(|i| i.name()),
    ));
    for (system, names) in [
        (
            "load_team_n2",
            load_team_n2::Instance::ALL.map(|i| i.name()).to_vec(),
        ),
        (
            "load_team_n3",
            load_team_n3::Instance::ALL.map(|i| i.name()).to_vec(),
        ),
        (
            "load_team_n4",
            load_team_n4::Instance::ALL.map(|i| i.name()).to_vec(),
        ),
    ] {
        enumerators.extend(instances(system, &mut names.into_iter()));
    }
    for e in &enumerators {
        assert!(
            text.contains(&format!("  {e},")),
            "{e} missing from the header"
        );
    }
    // No test-only system, no constant of the generated crate.
    for absent in ["DOUBLE_INTEGRATOR", "SHAPING_FUNCTIONS"] {
        assert!(!text.contains(absent), "{absent} in the header");
    }
    assert_eq!(text.matches("#define").count(), 1, "only the include guard");
    // Every team declaration is inside `#if defined(SLUNG_TEAM)`, and nothing else is: a C
    // program without it sees the header as it was before the team.
    let mut open: Vec<bool> = Vec::new();
    for line in text.lines() {
        if line.starts_with("#if") {
            let team = line == "#if defined(SLUNG_TEAM)";
            assert!(
                team || !line.starts_with("#if defined"),
                "a condition other than the team's: {line}"
            );
            open.push(team);
        } else if line.starts_with("#endif") {
            open.pop();
        }
        let depth_team = open.contains(&true);
        let team =
            line.contains("load_team") || line.contains("LoadTeam") || line.contains("LOAD_TEAM");
        let comment = line.trim_start().starts_with('*') || line.trim_start().starts_with("/*");
        if team && !comment {
            assert!(depth_team, "a team declaration outside SLUNG_TEAM: {line}");
        }
    }
}
