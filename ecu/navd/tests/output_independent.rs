//! navd's output frames checked by tools nobody here wrote: `navd replay --frames-out` on the project's
//! demo drive, then `scripts/check_output_frames.py` decodes every frame with cantools (the output DBC,
//! strict) and recomputes every CRC byte with crccheck's `Crc8SaeJ1850` (docs/output-frames.md's integrity
//! profile): no CRC may differ, the rolling counter steps by one per message, the periodic frames of one
//! epoch share it, each event record's NAV_EVENT and NAV_EVENT_DETAIL share theirs, NAV_CALIB comes once
//! per second at the time of an epoch, its own counter stepping by one, and cantools' decoded values equal navd's own
//! decoder (the dbc crate) on the first and last frame of each message. Needs python3 with cantools and crccheck (`.ci/run` installs them): says SKIPPED loudly
//! without them, and fails under NAVECU_REQUIRE_SHARED=1 (CI), where they must be there.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::process::{Command, Stdio};

mod common;

use common::{here, read_log};

fn python_tools() -> bool {
    let ok = Command::new("python3").args(["-c", "import cantools, crccheck"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    assert!(ok || !shared_data::required(), "python3 cannot import cantools and crccheck (pip install cantools==45.1.0 crccheck==1.3.1)");
    if !ok {
        eprintln!("SKIPPED: output_independent: python3 lacks cantools or crccheck (pip install cantools==45.1.0 crccheck==1.3.1)");
    }
    ok
}

#[test]
fn output_frames_pass_cantools_and_crccheck() {
    if !python_tools() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("navd-output-independent-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("frames.log");
    let run = Command::new(env!("CARGO_BIN_EXE_navd")).arg("replay").arg("--frames-out").arg(&log).current_dir(here()).output().unwrap();
    assert!(run.status.success(), "navd replay: {}", String::from_utf8_lossy(&run.stderr));
    let dbc_path = here().join("../../dbc/data/navecu_output.dbc");
    let out = Command::new("python3").arg(here().join("scripts/check_output_frames.py")).arg(&dbc_path).arg(&log).output().unwrap();
    assert!(out.status.success(), "check_output_frames.py: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();

    let frames = read_log(&log, None);
    assert_eq!(v["frames"].as_u64(), Some(frames.len() as u64));
    assert!(frames.len() >= 6 * 90, "only {} output frames from the 10 s demo drive (6 messages at 10 Hz)", frames.len());
    assert_eq!(v["crc_bad"], 0, "frames whose CRC crccheck computes otherwise: {v}");
    assert_eq!(v["counter_jumps"], 0, "{v}");
    assert_eq!(v["epoch_counter_mismatch"], 0, "{v}");
    assert_eq!(v["record_counter_mismatch"], 0, "{v}");
    // NAV_CALIB (docs/output-frames.md): with the first epoch and once per second of output time after it,
    // each at the time of an epoch, its COUNTER stepping by one (counter_jumps above); the demo starts cold.
    let calib = &v["messages"]["NAV_CALIB"];
    let epochs = v["messages"]["NAV_STATUS"]["frames"].as_u64().unwrap();
    assert_eq!(v["sparse_without_epoch"], 0, "{v}");
    assert_eq!(calib["frames"].as_u64(), Some(epochs.div_ceil(10)), "one NAV_CALIB per 10 epochs at 10 Hz: {calib}");
    assert!((calib["max_gap_s"].as_f64().unwrap() - 1.0).abs() < 1e-3, "{calib}");
    assert_eq!(calib["sources"], serde_json::json!([1]), "cold start, no state file: {calib}");
    assert!(calib["relearns"].as_array().unwrap().iter().all(|r| r == 0), "{calib}");
    assert_eq!(calib["last"]["SOURCE"], 1, "{calib}");
    assert!(calib["last"]["ODO_SCALE_STD"].as_f64().unwrap() < 0.0255, "the filter learns the odometer scale: {calib}");

    // cantools' values equal the dbc crate's, signal by signal, on the first and last frame of each message.
    let db = dbc::load::load_file(&dbc_path).unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let mut seen: HashMap<u32, usize> = HashMap::new();
    for (_, f) in &frames {
        *seen.entry(f.id).or_default() += 1;
    }
    assert!(seen.contains_key(&navd::calib::MESSAGE_ID), "no NAV_CALIB among navd's output frames");
    for m in &db.messages {
        let Some(&n) = seen.get(&m.id) else { continue };
        let py = &v["messages"][&m.name];
        assert_eq!(py["frames"].as_u64(), Some(n as u64), "{}", m.name);
        for (which, f) in [("first", frames.iter().find(|(_, f)| f.id == m.id)), ("last", frames.iter().rev().find(|(_, f)| f.id == m.id))] {
            let f = &f.unwrap().1;
            m.decode_into(f.data(), &mut buf).unwrap();
            for (k, s) in m.signals.iter().enumerate() {
                let ours = buf.value(k).unwrap();
                let theirs = py[which][&s.name].as_f64().unwrap_or_else(|| panic!("cantools has no {} in {} {which}", s.name, m.name));
                assert!((ours - theirs).abs() <= 1e-9 * ours.abs().max(1.0), "{} {} ({which}): dbc crate {ours}, cantools {theirs}", m.name, s.name);
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
