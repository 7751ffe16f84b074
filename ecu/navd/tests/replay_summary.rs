#![allow(clippy::unwrap_used, clippy::expect_used)]
//! `navd replay` says what a person must know about a drive (issue #15, item 2): time per mode, and the
//! estimator's own warning when the mounting is wrong. The demo drive's IMU is mounted aligned; replayed with
//! a `to_vehicle` that turns it upside down (a 180 deg roll, what an IMU really mounted upside down looks
//! like with the identity matrix), the summary must say so and give back the identity as the correction.

use std::path::Path;
use std::process::Command;

fn here() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The demo drive with its still start (the first 2.9 s, before it moves) played three times, then the
/// rest: the fusion filter's still detector needs about 3.4 s to settle (its variances start at 1 and
/// decay with a 0.5 s time constant below the 0.06 rad/s gyro threshold), longer than the demo's still part.
fn long_still_log(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(here().join("../../dbc/data/demo_drive.log")).unwrap();
    let rec: Vec<(f64, &str)> = text
        .lines()
        .filter_map(|l| {
            let (t, rest) = l.strip_prefix('(')?.split_once(')')?;
            Some((t.parse().ok()?, rest))
        })
        .collect();
    let t0 = rec[0].0;
    let still = 2.9;
    let mut out = String::new();
    for k in 0..3 {
        for (t, rest) in rec.iter().filter(|(t, _)| *t - t0 < still) {
            out.push_str(&format!("({:.6}){rest}\n", t + k as f64 * still));
        }
    }
    for (t, rest) in rec.iter().filter(|(t, _)| *t - t0 >= still) {
        out.push_str(&format!("({:.6}){rest}\n", t + 2.0 * still));
    }
    let p = dir.join("long_still.log");
    std::fs::write(&p, out).unwrap();
    p
}

fn replay(to_vehicle: &str, tag: &str) -> String {
    let dir = std::env::temp_dir().join(format!("navd-replay-summary-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
    let sensors = here().join("../../dbc/data/navecu_sensors.dbc");
    let cfg = demo
        .replace("\"../../../dbc/data/navecu_sensors.dbc\"", &format!("{sensors:?}"))
        .replace("to_vehicle = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]", &format!("to_vehicle = {to_vehicle}"));
    assert!(cfg.contains(to_vehicle), "the demo config's to_vehicle line moved");
    std::fs::write(dir.join("navd.toml"), cfg).unwrap();
    let csv = dir.join("est.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_navd"))
        .args(["replay", "--config"])
        .arg(dir.join("navd.toml"))
        .arg("--drive")
        .arg(long_still_log(&dir))
        .arg("--estimates-csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows = std::fs::read_to_string(&csv).unwrap();
    // no row before the first IMU sample, and the mode in words
    let first = rows.lines().nth(1).unwrap();
    assert!(!first.starts_with("0.000000,"), "{first}");
    assert!(!rows.contains("DeadReckoning") && !rows.contains("GnssAided"), "Rust names in the CSV");
    std::fs::remove_dir_all(&dir).ok();
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn an_upside_down_mounting_is_named_with_its_correction() {
    let flipped = "[[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]";
    let s = replay(flipped, "flip");
    assert!(s.contains("| mode | time | share | epochs |"), "{s}");
    assert!(s.contains("warning: at rest the IMU read"), "{s}");
    assert!(s.contains("is it upside down?"), "{s}");
    assert!(s.contains("Expected to_vehicle = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]"), "{s}");
    assert!(!s.contains("DeadReckoning {"), "Rust Debug in the summary: {s}");
}

#[test]
fn a_correct_mounting_gives_no_warning_and_time_per_mode() {
    let s = replay("[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]", "ok");
    assert!(!s.contains("warning:"), "{s}");
    let line = s.lines().find(|l| l.starts_with("| GNSS-aided |")).expect("a GNSS-aided row");
    let secs: f64 = line.split('|').nth(2).unwrap().trim().trim_end_matches(" s").parse().unwrap();
    // the demo drive is 10 s: still, then moving with GNSS
    assert!(secs > 3.0, "{line}");
}

/// `navd replay | head`: a reader that closes the pipe before the summary is written is not an error
/// (exit 0, no panic on stderr), as with `dbc decode` and can-utils; the pipe is closed before navd
/// writes its first byte, so the write fails every time, not only when the summary outgrows the pipe.
#[test]
fn a_closed_stdout_pipe_ends_replay_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_navd"))
        .arg("replay")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {stderr}", out.status.code());
    assert!(!stderr.contains("panicked"), "{stderr}");
}
