//! Vehicle events through `cosim replay`'s path (issue #16): a simulated drive with scripted events
//! (engine start and stop, door slams, occupants, impacts, potholes: `cosim::sim::events_model`) is
//! encoded into sensor frames, replayed through navd's pipeline over navd's in-memory buses
//! (`cosim::replay::run_virtual`, the shipped path), and the NAV_EVENT and NAV_EVENT_DETAIL frames that
//! come back are decoded by the frames layer's decoder, CRC and counters checked. The records must equal
//! those of the in-process detector fed by the same filter (`cosim eval --events`'s path,
//! `cosim::events_eval::run_detector` on the drive's samples): kind, phase, start within the frame's 1 ms
//! (plus what the CAN encoding of the sensor samples moves), duration within its 10 ms. The same frames
//! decoded by cantools (`ecu/navd/scripts/nav_event_frames.py`, CRC recomputed with crccheck) give the
//! same records as the frames layer's decoder.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::process::{Command, Stdio};

use cosim::drive::navd_path::recorded_samples;
use cosim::drive::recorded::Recorded;
use cosim::replay::navcfg::Mounting;
use cosim::events_eval::sim::simulate;
use cosim::events_eval::{drive_samples, run_detector};
use cosim::replay::{ReplayOptions, prepare_owned, run_virtual};
use ecu::events::{Event, EventKind, EventsConfig};

/// For `seed`: the records decoded from the replay's event frames, the in-process detector's on the
/// samples navd's mapper made of the same frames (the pipeline's own input), the in-process detector's on
/// the simulated drive's samples (`cosim eval --events`'s path: no CAN encoding), and the replay.
fn runs(seed: u64) -> (Vec<Event>, Vec<Event>, Vec<Event>, cosim::replay::ReplayResult) {
    let (d, _) = simulate(seed);
    let eval_path = run_detector(&drive_samples(&d), EventsConfig::default()).unwrap().events;
    let rec = Recorded::from_drive(&d).unwrap();
    let opts = ReplayOptions { estimator: "fusion-ekf".into(), ..ReplayOptions::default() };
    let p = prepare_owned(rec.clone(), &opts).unwrap();
    let mapped = recorded_samples(&rec, &p.log.frames, Mounting::Drive).unwrap().samples;
    let same_input = run_detector(&mapped, EventsConfig::default()).unwrap().events;
    let r = run_virtual(&p).unwrap();
    let replayed: Vec<Event> = r.events.records.iter().map(|(_, e)| *e).collect();
    (replayed, same_input, eval_path, r)
}

fn line(e: &Event) -> String {
    let phase = if e.end_ns.is_none() { "started" } else { "ended" };
    format!("{} ({phase}) at {:.3} s for {:.3} s", e.kind.name(), ecu::time::ns_to_s(e.start_ns), e.duration_s())
}

/// `got` (decoded from frames) equals `want` within the frames' resolution: START_TIME whole ms
/// (truncated), DURATION 10 ms, SPEED_AT_START 0.05 m/s and PEAK 0.005 m/s^2 steps (truncated).
fn equal_within_resolution(seed: u64, got: &[Event], want: &[Event]) {
    assert_eq!(got.len(), want.len(), "seed {seed}: record counts");
    for (g, e) in got.iter().zip(want) {
        assert_eq!((g.kind, g.end_ns.is_none()), (e.kind, e.end_ns.is_none()), "seed {seed}: {} vs {}", line(g), line(e));
        let ds = ecu::time::ns_to_s(g.start_ns - e.start_ns);
        assert!((-0.001..=0.0).contains(&ds), "seed {seed}: start {} vs {}", line(g), line(e));
        assert!((g.duration_s() - e.duration_s()).abs() <= 0.011, "seed {seed}: duration {} vs {}", line(g), line(e));
        assert!((g.speed_at_start_mps - e.speed_at_start_mps).abs() <= 0.0501, "seed {seed}: speed {g:?} vs {e:?}");
        assert_eq!(g.peak_mps2.is_some(), e.peak_mps2.is_some());
        if let (Some(a), Some(b)) = (g.peak_mps2, e.peak_mps2) {
            assert!((a - b).abs() <= 0.0051, "seed {seed}: peak {g:?} vs {e:?}");
        }
    }
}

#[test]
fn replayed_event_frames_equal_the_in_process_detector() {
    let mut total = 0;
    for seed in [1, 2] {
        let (replayed, same_input, eval_path, r) = runs(seed);
        eprintln!(
            "seed {seed}: {} records decoded from the replay's frames | {} in process on navd's samples | {} in process on the simulated samples (cosim eval --events)",
            replayed.len(),
            same_input.len(),
            eval_path.len()
        );
        for (k, e) in replayed.iter().enumerate() {
            let other = |v: &[Event]| v.get(k).map_or("-".into(), line);
            eprintln!("  {:<52} | {:<52} | {}", line(e), other(&same_input), other(&eval_path));
        }
        let c = r.events.counters;
        assert_eq!((c.bad_crc, c.unpaired, c.counter_jumps, c.lost, c.unknown_type), (0, 0, 0, 0, 0), "{c:?}");
        assert_eq!(c.records as usize, replayed.len());
        // the drive has what the evaluation scores: a door closed, an engine on, an impact at least
        for k in [EventKind::DoorClosed, EventKind::EngineOn, EventKind::Impact] {
            assert!(replayed.iter().any(|e| e.kind == k), "seed {seed}: no {} replayed", k.name());
        }
        // the frames carry the detector's records: equal within the frames' resolution
        equal_within_resolution(seed, &replayed, &same_input);
        // against cosim eval --events' samples (no CAN encoding: the sensor DBC's quantisation moves the
        // filter's still detector), the same records of the same kinds in the same order
        let kinds = |v: &[Event]| v.iter().map(|e| (e.kind, e.end_ns.is_none())).collect::<Vec<_>>();
        assert_eq!(kinds(&replayed), kinds(&eval_path), "seed {seed}: kinds and phases against cosim eval --events");
        cantools_agrees(&r.events.frames, &replayed);
        total += replayed.len();
        let table = r.events.list().table(r.event_stats.as_ref());
        assert!(table.contains("| door closed |"), "{table}");
        nav_calib_comes_with_the_epochs(seed, &r);
    }
    eprintln!("{total} records compared");
}

/// The event frames decoded by cantools equal the decoder's records (SKIPPED loudly without python3,
/// cantools and crccheck).
fn cantools_agrees(frames: &[(i64, dbc::Frame)], records: &[Event]) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let ok = Command::new("python3").args(["-c", "import cantools, crccheck"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    if !ok {
        eprintln!("SKIPPED: cantools cross-check: python3 cannot import cantools, crccheck");
        return;
    }
    let mut child = Command::new("python3")
        .arg(root.join("ecu/navd/scripts/nav_event_frames.py"))
        .arg(root.join("dbc/data/navecu_output.dbc"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut text = String::new();
    for (_, f) in frames {
        let hex: String = f.data().iter().map(|b| format!("{b:02X}")).collect();
        text.push_str(&format!("{:03X}#{hex}\n", f.id));
    }
    child.stdin.take().unwrap().write_all(text.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "nav_event_frames.py failed");
    let got: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(got.len(), records.len(), "cantools decodes as many records");
    for (j, e) in got.iter().zip(records) {
        assert_eq!(j["crc_ok"], true);
        assert_eq!(j["event_type"].as_u64(), Some(u64::from(e.kind.code())));
        assert_eq!(j["phase"].as_u64(), Some(u64::from(e.end_ns.is_none())));
        let start = j["start_time_s"].as_f64().unwrap();
        assert!((start - ecu::time::ns_to_s(e.start_ns)).abs() < 1e-6, "{j} vs {e:?}");
        assert!((j["duration_s"].as_f64().unwrap() - e.duration_s()).abs() < 1e-6, "{j} vs {e:?}");
        match (j["peak_mps2"].as_f64(), e.peak_mps2) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-9, "{j} vs {e:?}"),
            (a, b) => assert!(a.is_none() && b.is_none(), "{j} vs {e:?}"),
        }
    }
    eprintln!("cantools decodes the same {} records", got.len());
}

/// The replay's NAV_CALIB frames (docs/output-frames.md), split from the six navigation messages by
/// `cosim replay`: one per second of the replay's epochs (a cold start: nothing changes), each at the
/// time of an epoch, its own COUNTER stepping by one, SOURCE 1 (no state file in a replay), RELEARNS 0,
/// CRC good.
fn nav_calib_comes_with_the_epochs(seed: u64, r: &cosim::replay::ReplayResult) {
    let db = dbc::load::load_str(frames::dbc_text::OUTPUT_DBC, "navecu_output.dbc").unwrap();
    let (calib, status) = (db.message_index("NAV_CALIB").unwrap(), db.message_index("NAV_STATUS").unwrap());
    let mut buf = dbc::codec::DecodeBuf::with_capacity(db.max_signals());
    let mut sig = |f: &dbc::Frame, m: usize, name: &str| -> f64 {
        assert_eq!(db.decode(f, &mut buf).unwrap().unwrap(), m);
        buf.value(db.messages[m].signal_index(name).unwrap()).unwrap()
    };
    let statuses: Vec<(i64, f64)> = r.outputs.iter().filter(|(_, f)| f.id == db.messages[status].id).map(|(t, f)| (*t, sig(f, status, "COUNTER"))).collect();
    assert_eq!(statuses.len() as u64, r.counters.estimates);
    assert_eq!(r.calib.len(), statuses.len().div_ceil(10), "seed {seed}: NAV_CALIB at 1 Hz over {} epochs", statuses.len());
    for (k, (t, f)) in r.calib.iter().enumerate() {
        assert!(frames::output::check_crc(f), "seed {seed}: NAV_CALIB CRC");
        assert!(statuses.iter().any(|(ts, _)| ts == t), "seed {seed}: NAV_CALIB at {t} ns without its epoch");
        assert_eq!(sig(f, calib, "COUNTER"), (k % 16) as f64, "seed {seed}: its own COUNTER, one step per NAV_CALIB");
        assert_eq!((sig(f, calib, "SOURCE"), sig(f, calib, "RELEARNS")), (1.0, 0.0), "seed {seed}");
    }
    let gaps: Vec<i64> = r.calib.windows(2).map(|w| w[1].0 - w[0].0).collect();
    assert!(gaps.iter().all(|g| *g == 1_000_000_000), "seed {seed}: 1 s apart: {gaps:?}");
}
