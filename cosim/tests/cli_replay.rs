//! `cosim record`, `cosim replay` and `cosim eval` with faults, through the binary.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

#[test]
fn record_replay_csv_and_eval_with_faults() {
    let dir = std::env::temp_dir().join(format!("cosim-cli-replay-{}", std::process::id()));
    let exe = env!("CARGO_BIN_EXE_cosim");
    let rec = dir.join("thesis");
    let st = Command::new(exe).args(["record", "--drive", "sim:thesis:5", "--out"]).arg(&rec).status().unwrap();
    assert!(st.success());
    let csv = dir.join("out.csv");
    let out = Command::new(exe)
        .args(["replay", "--estimator", "ukf", "--corrupt", "imu:garbage:0.01", "--fault-seed", "3", "--drive"])
        .arg(&rec)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("estimator Ukf") && stdout.contains("decoded 1981 output epochs (0 with a bad CRC)"), "{stdout}");
    // the faults table's garbage count equals navd's unknown-id count in the frames table
    let row = |prefix: &str| -> Vec<String> {
        stdout.lines().find(|l| l.starts_with(prefix)).unwrap().split('|').map(|c| c.trim().to_string()).collect()
    };
    let frames = row("| 65349 |");
    let faults = row("| frames |");
    assert_eq!(frames[2], faults[5], "unknown ids = garbage frames: {stdout}");
    assert!(faults[5].parse::<u64>().unwrap() > 200);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 1981);
    assert!(text.lines().next().unwrap().starts_with("t_s,crc_ok,NAV_POS_LAT.CRC,NAV_POS_LAT.COUNTER,NAV_POS_LAT.LATITUDE"));
    // eval: a GNSS outage from 60 s to the end makes the whole-drive position error grow
    let json = |extra: &[&str]| -> serde_json::Value {
        let j = dir.join("e.json");
        let mut c = Command::new(exe);
        c.args(["eval", "--estimator", "ekf", "--drive"]).arg(&rec).arg("--json").arg(&j).args(extra);
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap()
    };
    let clean = json(&[])["no_outage"]["pos_rmse_m"].as_f64().unwrap();
    let faulty = json(&["--gnss-outage", "60:"])["no_outage"]["pos_rmse_m"].as_f64().unwrap();
    assert!(clean < 5.0 && faulty > 3.0 * clean, "{clean} {faulty}");
    let bad = Command::new(exe).args(["replay", "--drive"]).arg(&rec).args(["--drop", "radar:1:2"]).output().unwrap();
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("unknown stream"));
    std::fs::remove_dir_all(&dir).ok();
}
