//! The `cosim` binary end to end: simulate a drive into a folder, evaluate it, JSON with the note's keys.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

#[test]
fn simulate_then_eval() {
    let dir = std::env::temp_dir().join(format!("cosim-cli-{}", std::process::id()));
    let drive = dir.join("thesis");
    let exe = env!("CARGO_BIN_EXE_cosim");
    let st = Command::new(exe)
        .args(["simulate", "--profile", "thesis", "--seed", "2", "--out"])
        .arg(&drive)
        .status()
        .unwrap();
    assert!(st.success());
    let json = dir.join("r.json");
    let md = dir.join("r.md");
    let out = Command::new(exe)
        .args(["eval", "--estimator", "dr-hold,ekf", "--drive"])
        .arg(&drive)
        .arg("--json")
        .arg(&json)
        .arg("--md")
        .arg(&md)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // stdout is a pipe here: it gets the compact table, as a terminal does; the full one is --md's
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("sim-thesis-seed2: medians over the outage windows") && !stdout.contains("|---|"), "{stdout}");
    assert!(stdout.lines().any(|l| l.starts_with("dr-hold ")) && stdout.lines().any(|l| l.starts_with("ekf ")), "{stdout}");
    assert!(stdout.lines().all(|l| l.chars().count() <= 115), "{stdout}");
    let full = std::fs::read_to_string(&md).unwrap();
    assert!(full.contains("| dr-hold | 30 | 1 |") && full.contains("| ekf | 60 | 1 |"), "{full}");
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let arr = j.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    for r in arr {
        assert_eq!(r["drive"], "sim-thesis-seed2");
        assert!(r["no_outage"]["pos_rmse_m"].as_f64().unwrap() < 5.0);
        assert_eq!(r["outages"]["60"]["windows"], 1);
        assert!(r["outages"]["60"]["end_error_m"]["median"].is_number());
    }
    // `--md -` puts the full table on stdout instead of the compact one
    let o = run(&["eval", "--estimator", "dr-hold,ekf", "--drive", drive.to_str().unwrap(), "--md", "-"], &dir);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(text(&o.stdout).trim(), full.trim());
    let bad = Command::new(exe).args(["eval", "--estimator", "nope"]).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown estimator `nope`"));
    std::fs::remove_dir_all(&dir).ok();
}

fn tmp(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("cosim-cli-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str], cwd: &std::path::Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cosim")).args(args).current_dir(cwd).env("RUST_BACKTRACE", "0").output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `cosim check`: exit 0 passed, 1 failed, 3 unreadable; findings on stdout; the OS error once.
#[test]
fn check_command_and_its_exit_codes() {
    let dir = tmp("check");
    let d = dir.join("d");
    let o = run(&["simulate", "--profile", "thesis", "--seed", "3", "--out", d.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&["check", d.to_str().unwrap()], &dir);
    assert_eq!(o.status.code(), Some(0), "{}{}", text(&o.stdout), text(&o.stderr));
    assert!(text(&o.stdout).contains("passed (0 errors, 0 warnings, 0 notes)"), "{}", text(&o.stdout));
    let o = run(&["check", "--verbose", d.to_str().unwrap()], &dir);
    let out = text(&o.stdout);
    assert!(o.status.success() && out.contains("ok: imu.csv: median sample interval 0.010000 s (100.000 Hz)"), "{out}");
    assert!(out.contains("ok: wheels.csv: vehicle speed speed_mps / GNSS speed = 0.9"), "{out}");
    let toml_path = d.join("drive.toml");
    let t = std::fs::read_to_string(&toml_path).unwrap();
    let mut m: cosim::drive::DriveToml = toml::from_str(&t).unwrap();
    m.imu.to_vehicle[0][0] = 2.0;
    std::fs::write(&toml_path, toml::to_string(&m).unwrap()).unwrap();
    let o = run(&["check", d.to_str().unwrap()], &dir);
    assert_eq!(o.status.code(), Some(1));
    let out = text(&o.stdout);
    assert!(out.contains("error: drive.toml: column `imu.to_vehicle`: is not a rotation") && out.contains("FAILED"), "{out}");
    // eval stops before any replay, saying why
    let o = run(&["eval", "--estimator", "dr-hold", "--drive", d.to_str().unwrap()], &dir);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(err.contains("is not a rotation") && err.contains("fails the drive check") && !err.contains("done in"), "{err}");
    std::fs::write(&toml_path, t).unwrap();
    std::fs::remove_file(d.join("gnss.csv")).unwrap();
    let o = run(&["check", d.to_str().unwrap()], &dir);
    assert_eq!(o.status.code(), Some(3));
    let err = text(&o.stderr);
    assert!(err.contains("gnss.csv: No such file") && !err.contains("gnss.csv:0:"), "{err}");
    std::fs::remove_file(&toml_path).unwrap();
    let o = run(&["eval", "--drive", d.to_str().unwrap()], &dir);
    let err = text(&o.stderr);
    assert!(!o.status.success() && err.contains("drive.toml: No such file"), "{err}");
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `--json -` writes the JSON on stdout (no file named `-`), the table then on stderr; one progress line
/// per drive x estimator.
#[test]
fn eval_json_to_stdout_and_progress_lines() {
    let dir = tmp("stdout");
    let o = run(&["eval", "--drive", "sim:thesis:2", "--estimator", "dr-hold,odo-gyro-dr", "--json", "-"], &dir);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j.as_array().unwrap().len(), 2);
    assert!(!dir.join("-").exists());
    let err = text(&o.stderr);
    assert!(err.contains("medians over the outage windows") && err.lines().any(|l| l.starts_with("dr-hold ")), "{err}");
    assert!(err.contains("[1/2] sim:thesis:2 x ") && err.contains("[2/2] sim:thesis:2 x "), "{err}");
    assert!(err.contains("sim:thesis:2: reading and checking"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Bad output paths and plot estimators that do not run fail before the run.
#[test]
fn eval_checks_its_arguments_first() {
    let dir = tmp("args");
    let o = run(&["eval", "--drive", "sim:thesis:2", "--estimator", "dr-hold", "--json", "/nonexistent-dir/r.json"], &dir);
    let err = text(&o.stderr);
    assert!(!o.status.success() && err.contains("--json /nonexistent-dir/r.json: cannot create the file"), "{err}");
    assert!(!err.contains("reading and checking"), "{err}");
    let plots = dir.join("plots");
    let o = run(
        &["eval", "--drive", "sim:thesis:2", "--estimator", "ekf", "--plots", plots.to_str().unwrap(), "--plot-estimator", "ukf"],
        &dir,
    );
    let err = text(&o.stderr);
    assert!(!o.status.success() && err.contains("--plot-estimator ukf: not among the estimators that run (ekf)"), "{err}");
    assert!(!err.contains("reading and checking"), "{err}");
    let o = run(&["eval", "--plot-estimator", "ekf"], &dir);
    assert_eq!(o.status.code(), Some(2), "--plot-estimator without --plots is a usage error");
    std::fs::remove_dir_all(&dir).ok();
}

/// `cosim eval --help` names every estimator the benchmark knows.
#[test]
fn eval_help_lists_every_estimator() {
    let dir = tmp("help");
    let o = run(&["eval", "--help"], &dir);
    assert!(o.status.success());
    let help = text(&o.stdout);
    let mut names: Vec<String> = cosim::bench::estimators::all().iter().map(|f| f.name().to_string()).collect();
    names.extend(cosim::bench::thesis::variants().unwrap().iter().map(|f| f.name().to_string()));
    assert!(names.len() >= 16);
    for n in &names {
        assert!(help.contains(&format!("{n},")) || help.contains(&format!("{n} ")), "{n} missing from --help:\n{help}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// #18: a `to_vehicle` written with 5 decimals (orthonormality error 8.9e-6, which navd alone refuses
/// above 1e-6) is replaced by the nearest rotation with a note, and navd's replay then accepts it.
#[test]
fn replay_accepts_a_to_vehicle_with_few_decimals() {
    let dir = tmp("dec5");
    let d = dir.join("d");
    let o = run(&["simulate", "--profile", "thesis", "--seed", "2", "--out", d.to_str().unwrap()], &dir);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let p = d.join("drive.toml");
    let mut m: cosim::drive::DriveToml = toml::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    m.imu.to_vehicle = m.imu.to_vehicle.map(|r| r.map(|x| (x * 1e5).round() / 1e5));
    let e = cosim::check::orthonormality_error(&m.to_vehicle());
    assert!(e > 1e-6 && e < 1e-4, "{e}");
    std::fs::write(&p, toml::to_string(&m).unwrap()).unwrap();
    let o = run(&["replay", "--estimator", "ekf", "--drive", d.to_str().unwrap()], &dir);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("note: drive.toml: column `imu.to_vehicle`: orthonormality error") && err.contains("replaced by the nearest rotation"), "{err}");
    let all = text(&o.stdout) + &err;
    assert!(all.contains("decoded 1981 output epochs"), "{all}");
    std::fs::remove_dir_all(&dir).ok();
}
