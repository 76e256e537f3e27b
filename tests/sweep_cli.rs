//! `slung sweep`: on `configs/sweep_tiny.toml` it exits 0 and writes the per-setting CSV, the
//! per-run CSV, the Markdown summary and a PNG and an SVG of the error against each varied
//! factor; with `laws = ["thesis", "adaptive"]` and a `wind_step` the tables gain the law, the
//! estimates and the settling times; a bad configuration is refused with a message that names
//! the problem and exit 2; three shards run as separate processes and merged give the files
//! of the unsharded study byte for byte, and merge refuses missing or mismatched shards.
//! The sensors factor on the load_quadrotor plant writes the levels' names and the rope
//! estimator's figures to the tables; bad levels are refused with exit 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sweep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slung"))
        .arg("sweep")
        .args(args)
        .output()
        .unwrap()
}

/// `slung sweep` started, not waited for (shards run side by side).
fn spawn_sweep(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_slung"))
        .arg("sweep")
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn tiny_sweep_writes_tables_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let config = workspace().join("configs/sweep_tiny.toml");
    let o = sweep(&[
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    // Not a terminal: no progress bar on stderr.
    assert!(stderr.trim().is_empty(), "{stderr}");
    assert!(
        stdout.contains("## Margins") && stdout.contains("runs in"),
        "{stdout}"
    );

    // 1 baseline + 4 factors at one level each, on 2 plants; 2 samples each.
    let (header, settings) = csv_rows(&out.join("settings.csv"));
    assert_eq!(settings.len(), 10);
    for key in [
        "plant",
        "mismatch_m_l",
        "delay",
        "success_rate",
        "mean_error_m",
        "failures",
    ] {
        assert!(header.iter().any(|h| h == key), "{key} missing: {header:?}");
    }
    let rate = header.iter().position(|h| h == "success_rate").unwrap();
    // The baseline succeeds on both plants.
    assert_eq!(settings[0][rate], "1");
    assert_eq!(settings[1][rate], "1");
    let (header, runs) = csv_rows(&out.join("runs.csv"));
    assert_eq!(runs.len(), 20);
    let success = header.iter().position(|h| h == "success").unwrap();
    let reason = header.iter().position(|h| h == "reason").unwrap();
    for r in &runs {
        assert_eq!(r[success] == "true", r[reason].is_empty(), "{r:?}");
    }

    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.starts_with("# Robustness sweep"));
    assert!(
        md.contains("| mismatch_m_l |") && md.contains("| # | plant |"),
        "{md}"
    );
    // The margins (a header and 4 factors) and the settings (a header and 10 rows).
    assert_eq!(md.matches("\n| ").count(), (1 + 4) + (1 + 10), "{md}");

    for f in ["mismatch_m_l", "noise_position", "delay", "wind"] {
        let png = std::fs::read(out.join(format!("error_vs_{f}.png"))).unwrap();
        assert!(
            png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 5000,
            "{f}"
        );
        let svg = std::fs::read_to_string(out.join(format!("error_vs_{f}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("quadrotor"), "{f}");
    }
}

#[test]
fn two_laws_and_a_wind_step() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let path = dir.path().join("laws.toml");
    std::fs::write(
        &path,
        "seed = 3\nsamples = 1\nduration = 10.0\nplants = [\"rope\"]\n\
         laws = [\"thesis\", \"adaptive\"]\nwind_step = 3.0\n\
         [adaptive]\nk_d = 2.0\nd_max = 2.5\nk_a = 2.0\na_max = 3.0\n\
         [criteria]\ntolerance = 0.02\n[baseline]\noffset = 0.3\nrate = 250\n\
         [factors]\nwind = [0.3]\n",
    )
    .unwrap();
    let o = sweep(&[
        "--config",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    // 2 settings (calm, 0.3 N) × 2 laws.
    let (header, settings) = csv_rows(&out.join("settings.csv"));
    assert_eq!(settings.len(), 4);
    let col = |h: &str| header.iter().position(|x| x == h).unwrap();
    let (law, rate, wind) = (col("law"), col("success_rate"), col("wind"));
    let laws: Vec<&str> = settings.iter().map(|r| r[law].as_str()).collect();
    assert_eq!(laws, ["thesis", "adaptive", "thesis", "adaptive"]);
    // Under 0.3 N the adaptive law converges within 2 cm, the thesis's does not.
    assert_eq!(settings[2][wind], "0.3");
    assert_eq!(
        (settings[2][rate].as_str(), settings[3][rate].as_str()),
        ("0", "1")
    );
    let d_hat: f64 = settings[3][col("max_d_hat_m_s2")].parse().unwrap();
    assert!(d_hat > 0.5 && d_hat <= 2.5, "{d_hat}");
    let (header, runs) = csv_rows(&out.join("runs.csv"));
    let settle = header
        .iter()
        .position(|h| h == "settle_after_step_s")
        .unwrap();
    assert_eq!(runs[2][settle], "NaN", "the thesis's law never settles");
    let t: f64 = runs[3][settle].parse().unwrap();
    assert!(t > 0.5 && t < 5.0, "{t}");
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for needle in [
        "## Laws",
        "## Wind step",
        "within the bounds",
        "adaptive: success",
        "| rope | adaptive |",
    ] {
        assert!(md.contains(needle), "{needle}: {md}");
    }
}

#[test]
fn bad_configurations_exit_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("[factors]\ndelya = [1]\n", "delya"),
        ("[factors]\ndelay = [1.5]\n", "factors.delay"),
        ("samples = 0\n", "samples"),
        ("plants = [\"helicopter\"]\n", "helicopter"),
        ("[criteria]\ntolerance = -1.0\n", "criteria.tolerance"),
        ("design = \"list\"\n", "[[settings]]"),
        ("seed = \n", "bad.toml"),
        ("[adaptive]\nk_b = 1.0\n", "k_b"),
        ("laws = [\"pid\"]\n", "pid"),
        ("laws = []\n", "laws"),
        ("wind_step = -1.0\n", "wind_step"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, text).unwrap();
        let out = dir.path().join(format!("out{i}"));
        let o = sweep(&[
            "--config",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}: {stderr}");
        assert!(stderr.contains(needle), "{text}: {stderr}");
        assert!(stderr.starts_with("slung sweep: "), "{stderr}");
        assert!(!out.exists(), "{text}: nothing is written");
    }
    // A missing file.
    let o = sweep(&["--config", "/nonexistent/sweep.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read /nonexistent/sweep.toml"));
    // --threads 0 and --samples 0 are refused the same way.
    let tiny = workspace().join("configs/sweep_tiny.toml");
    let o = sweep(&["--config", tiny.to_str().unwrap(), "--samples", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("samples"));
}

/// The files of a folder by name (plain files only) with their bytes.
fn files(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect()
}

/// The tiny study as shard `i`/3 (or with other options) into `out`, in a process of its own.
fn spawn_shard(out: &Path, shard: &str, extra: &[&str]) -> std::process::Child {
    let config = workspace().join("configs/sweep_tiny.toml");
    let mut args = vec![
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
        "--shard",
        shard,
    ];
    args.extend(extra);
    spawn_sweep(&args)
}

fn merge(args: &[&Path]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_slung"));
    c.args(["sweep", "merge"]).args(args);
    c.output().unwrap()
}

#[test]
fn three_shards_merge_into_the_unsharded_files_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    let config = workspace().join("configs/sweep_tiny.toml");
    let o = sweep(&[
        "--config",
        config.to_str().unwrap(),
        "--out",
        full.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );

    let shard_dir = |i: usize| dir.path().join(format!("shard-{i}"));
    let children: Vec<_> = (1..=3)
        .map(|i| spawn_shard(&shard_dir(i), &format!("{i}/3"), &[]))
        .collect();
    for (i, c) in children.into_iter().enumerate() {
        let o = c.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "shard {}: {stdout}", i + 1);
        assert!(stdout.contains(&format!("shard {}/3", i + 1)), "{stdout}");
    }
    // 20 runs: run k in shard k mod 3 + 1, so 7, 7 and 6 runs.
    for (i, n) in [(1, 7), (2, 7), (3, 6)] {
        let (_, rows) = csv_rows(&shard_dir(i).join("shard-runs.csv"));
        assert_eq!(rows.len(), n, "shard {i}");
        assert!(shard_dir(i).join("shard.toml").is_file());
    }

    let merged = dir.path().join("merged");
    let (s1, s2, s3) = (shard_dir(1), shard_dir(2), shard_dir(3));
    // In any order.
    let o = merge(&[&s3, &s1, &s2, Path::new("--out"), &merged]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("20 runs merged from 3 shards"), "{stdout}");
    let (want, got) = (files(&full), files(&merged));
    assert_eq!(
        want.keys().collect::<Vec<_>>(),
        got.keys().collect::<Vec<_>>()
    );
    assert!(want.len() >= 3 + 2 * 4, "{:?}", want.keys());
    for (name, bytes) in &want {
        assert!(&got[name] == bytes, "{name} differs");
    }

    // Refusals, exit 2 naming the problem: a shard missing, given twice, of another study
    // (another seed), not a shard at all.
    let other = dir.path().join("other-2");
    let o = spawn_shard(&other, "2/3", &["--seed", "12"])
        .wait_with_output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let cases: [(&[&Path], &str); 4] = [
        (&[&s1, &s3], "shard 2/3 missing"),
        (&[&s1, &s2, &s2, &s3], "shard 2/3 is given twice"),
        (&[&s1, &other, &s3], "different studies"),
        (&[&s1, &full], "not a shard's folder"),
    ];
    for (i, (dirs, needle)) in cases.into_iter().enumerate() {
        let out = dir.path().join(format!("refused-{i}"));
        let mut args = dirs.to_vec();
        args.extend([Path::new("--out"), &out]);
        let o = merge(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{needle}: {stderr}");
        assert!(stderr.contains(needle), "{needle}: {stderr}");
        assert!(!out.exists(), "{needle}: nothing is written");
    }
}

#[test]
fn malformed_shards_exit_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let config = workspace().join("configs/sweep_tiny.toml");
    for bad in ["0/3", "4/3", "1/0", "2", "a/b", "1/3/5", ""] {
        let out = dir.path().join("out");
        let o = sweep(&[
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--shard",
            bad,
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {stderr}");
        assert!(stderr.contains("--shard"), "{bad}: {stderr}");
        assert!(!out.exists(), "{bad}: nothing is written");
    }
    // merge needs folders.
    let o = merge(&[]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn sensors_factor_reaches_the_tables_with_names_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sensors.toml");
    std::fs::write(
        &path,
        "seed = 3\nsamples = 1\nduration = 3.0\nplants = [\"load_quadrotor\"]\n\
         [criteria]\nwindow = 0.3\ntolerance = 0.1\n[trajectory]\nkind = \"circle\"\n\
         [baseline]\noffset = 0.1\nrate = 250\n[factors]\nsensors = [0, 1]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = sweep(&[
        "--config",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let (header, rows) = csv_rows(&out.join("settings.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][col("plant")], "load_quadrotor");
    assert_eq!(rows[0][col("sensors")], "truth");
    assert_eq!(rows[1][col("sensors")], "mocap");
    assert_eq!(rows[0][col("nees_mean")], "NaN");
    let angle: f64 = rows[1][col("rope_angle_rms_deg")].parse().unwrap();
    let nees: f64 = rows[1][col("nees_mean")].parse().unwrap();
    assert!(angle > 0.0 && angle < 2.0 && nees > 0.0, "{angle} {nees}");
    let (header, rows) = csv_rows(&out.join("runs.csv"));
    assert!(header.iter().any(|h| h == "load_position_rms_m"));
    assert_eq!(
        rows[1][header.iter().position(|h| h == "sensors").unwrap()],
        "mocap"
    );
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("| mocap |") && md.contains("rope angle RMS (°)"),
        "{md}"
    );

    // Levels other than 0, 1, 2 and sensors without their plant are refused with the key.
    for (text, needle) in [
        ("[factors]\nsensors = [0, 4]\n", "factors.sensors"),
        (
            "plants = [\"rope\"]\n[factors]\nsensors = [1]\n",
            "load_quadrotor",
        ),
        (
            "plants = [\"load_quadrotor\"]\ndesign = \"grid\"\n[baseline]\nrate = 250\n\
             [factors]\nsensors = [2]\nnoise_position = [0.01]\n",
            "noise_position",
        ),
    ] {
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, text).unwrap();
        let o = sweep(&["--config", bad.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}: {stderr}");
        assert!(
            stderr.contains(needle) && stderr.contains("bad.toml"),
            "{text}: {stderr}"
        );
    }
}
