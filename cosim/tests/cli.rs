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
        .args(["eval", "--estimator", "dr-hold-velocity,ekf", "--drive"])
        .arg(&drive)
        .arg("--json")
        .arg(&json)
        .arg("--md")
        .arg(&md)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("| dr-hold-velocity | 30 | 1 |") && stdout.contains("| ekf | 60 | 1 |"), "{stdout}");
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let arr = j.as_array().unwrap();
    assert_eq!(arr.len(), 2);
    for r in arr {
        assert_eq!(r["drive"], "sim-thesis-seed2");
        assert!(r["no_outage"]["pos_rmse_m"].as_f64().unwrap() < 5.0);
        assert_eq!(r["outages"]["60"]["windows"], 1);
        assert!(r["outages"]["60"]["end_error_m"]["median"].is_number());
    }
    assert_eq!(std::fs::read_to_string(&md).unwrap().trim(), stdout.trim());
    let bad = Command::new(exe).args(["eval", "--estimator", "nope"]).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown estimator `nope`"));
    std::fs::remove_dir_all(&dir).ok();
}
