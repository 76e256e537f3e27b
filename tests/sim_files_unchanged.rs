//! `slung sim`'s files stay the same, byte for byte, across changes of how a run is composed:
//! every example configuration of `configs/` and the system × plant × interface × law pairs
//! they leave out, each run for one simulated second, against the SHA-256 of each file recorded
//! in `tests/data/sim_files.json` (summary.json without its wall times and output folder).
//!
//! A change that alters the files on purpose re-records them with `SLUNG_BLESS=1 cargo test
//! -p slung --test slung sim_files_unchanged` and names the change in its commit.

use serde_json::Value;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// (name, flags) of every run; the durations are cut to one second.
const VARIANTS: &[(&str, &str)] = &[
    ("default", "--config configs/sim_default.toml"),
    ("fig6_1_nominal", "--config configs/sim_fig6_1_nominal.toml"),
    ("fig6_2_offsets", "--config configs/sim_fig6_2_offsets.toml"),
    ("linear_quad3d", "--config configs/sim_linear_quad3d.toml"),
    ("load_quadrotor", "--config configs/sim_load_quadrotor.toml"),
    ("wind", "--config configs/sim_wind.toml"),
    ("waypoints", "--config configs/sim_waypoints.toml"),
    (
        "load_quadrotor_torque_setpoint",
        "--config configs/sim_load_quadrotor.toml --interface torque --scenario setpoint",
    ),
    (
        "load_on_rotors",
        "--config configs/sim_load_quadrotor.toml --system load --plant rotors",
    ),
    ("quad2d_figure8", "--system quad2d --scenario figure8"),
    (
        "load_quadrotor_ekf_rtk",
        "--config configs/sim_load_quadrotor.toml --estimator ekf --sensors rtk",
    ),
    ("quad3d_nominal_linear", "--system quad3d --law linear"),
    (
        "adaptive_setpoint",
        "--adaptive --scenario setpoint --wind-load 0.5,0,0",
    ),
    (
        "load_quadrotor_adaptive",
        "--config configs/sim_load_quadrotor.toml --adaptive --wind-vehicle 0.3,0,0",
    ),
    (
        "load_quadrotor_sized",
        "--config configs/sim_load_quadrotor.toml --size-gain --gust-load 0.1",
    ),
    (
        "load_nominal_continuous",
        "--plant nominal --mode continuous",
    ),
    (
        "load_quadrotor_plant_dopri5",
        "--system load --plant quadrotor --scenario figure8 --integrator dopri5",
    ),
];

/// What may differ between two runs of the same configuration: wall times.
const WALL_KEYS: [&str; 3] = [
    "wall_time_s",
    "wall_time_breakdown_s",
    "simulation_wall_time_s",
];

fn mask(v: &mut Value) {
    match v {
        Value::Object(m) => {
            for (k, x) in m.iter_mut() {
                if WALL_KEYS.contains(&k.as_str()) {
                    *x = Value::Null;
                } else {
                    mask(x);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(mask),
        _ => {}
    }
}

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The hash of every file of one run.
fn hashes(out: &Path) -> BTreeMap<String, String> {
    let mut files = BTreeMap::new();
    for e in std::fs::read_dir(out).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let mut bytes = std::fs::read(&p).unwrap();
        if name == "summary.json" {
            let mut doc: Value = serde_json::from_slice(&bytes).unwrap();
            mask(&mut doc);
            doc["config"]["out"] = Value::from("out");
            bytes = serde_json::to_vec_pretty(&doc).unwrap();
        }
        files.insert(name, sha256(&bytes));
    }
    files
}

#[test]
fn every_file_is_as_recorded() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let golden = root.join("tests/data/sim_files.json");
    let tmp = tempfile::tempdir().unwrap();
    let mut now = BTreeMap::new();
    for (name, flags) in VARIANTS {
        let out = tmp.path().join(name);
        let o = Command::new(env!("CARGO_BIN_EXE_slung"))
            .current_dir(root)
            .arg("sim")
            .args(flags.split_whitespace())
            .args(["--duration", "1", "--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        now.insert(name.to_string(), hashes(&out));
    }
    if std::env::var_os("SLUNG_BLESS").is_some() {
        let text = serde_json::to_string_pretty(&now).unwrap();
        std::fs::write(&golden, text + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&golden).expect("tests/data/sim_files.json");
    let recorded: BTreeMap<String, BTreeMap<String, String>> = serde_json::from_str(&text).unwrap();
    let mut differ = Vec::new();
    for (name, files) in &recorded {
        let got = now.get(name).cloned().unwrap_or_default();
        for (file, hash) in files {
            if got.get(file) != Some(hash) {
                differ.push(format!("{name}/{file}"));
            }
        }
        for file in got.keys().filter(|f| !files.contains_key(*f)) {
            differ.push(format!("{name}/{file} (new)"));
        }
    }
    assert_eq!(recorded.len(), VARIANTS.len(), "variants recorded");
    assert!(differ.is_empty(), "files that changed: {differ:?}");
}
