#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Vehicle events through navd's pipeline (issue #16, item 2): the demo drive, with its still start
//! stretched so that the still detector settles, replayed through [`Pipeline`]; the NAV_EVENT and
//! NAV_EVENT_DETAIL frames are decoded with the project's dbc crate and with cantools (Python), their CRC
//! and counter checked, and their values compared with the detector's records.

mod common;

use std::io::Write;

use common::{demo_frames, here};
use dbc::Frame;
use dbc::codec::DecodeBuf;
use ecu::events::{Event, EventKind};
use navd::Error;
use navd::config::Config;
use navd::output::{OUTPUT_DBC, check_crc};
use navd::pipeline::Pipeline;

fn config(extra: &str) -> Result<Config, Error> {
    let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
    Config::from_toml(&format!("{demo}\n{extra}"), &here().join("config"))
}

/// The demo drive with its first `still_s` seconds (the vehicle at rest) played `times` times.
fn stretched(still_s: f64, times: i64) -> Vec<(i64, Frame)> {
    let f = demo_frames();
    let t0 = f[0].0;
    let still_ns = (still_s * 1e9) as i64;
    let mut out: Vec<(i64, Frame)> = Vec::new();
    for k in 0..times {
        out.extend(f.iter().filter(|(t, _)| t - t0 < still_ns).map(|(t, fr)| (t + k * still_ns, *fr)));
    }
    out.extend(f.iter().filter(|(t, _)| t - t0 >= still_ns).map(|(t, fr)| (t + (times - 1) * still_ns, *fr)));
    out
}

/// Replays the drive: the detector's records and every event frame with its output time.
fn replay(cfg: &Config) -> (Vec<Event>, Vec<(i64, Frame)>) {
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
    let (mut events, mut frames) = (Vec::new(), Vec::new());
    for (t, fr) in stretched(2.9, 4) {
        pipe.on_frame(0, t, &fr, &mut |ep: &navd::pipeline::Epoch| {
            for (ev, f) in ep.events.iter() {
                events.push(*ev);
                frames.extend(f.iter().map(|x| (ep.t_ns, *x)));
            }
        });
    }
    (events, frames)
}

#[test]
fn event_frames_decode_to_the_records_with_crc_and_counter() {
    let (events, frames) = replay(&config("[events.trip]\nstart_min_s = 1.0\n").unwrap());
    eprintln!("{} records:", events.len());
    for e in &events {
        eprintln!("  {}", navd::events::describe(e));
    }
    let st: Vec<&Event> = events.iter().filter(|e| e.kind == EventKind::Standstill).collect();
    assert!(st.len() >= 2 && st[0].end_ns.is_none() && st[1].end_ns.is_some(), "a standstill at the start, announced and closed: {events:?}");
    assert!(events.iter().any(|e| e.kind == EventKind::Trip && e.end_ns.is_none()), "the trip starts: {events:?}");
    assert_eq!(frames.len(), 2 * events.len());
    check_frames(&events, &frames);
    cantools_agrees(&frames, &events);
    // records with a peak and a direction (the 10 s demo drive has no harsh manoeuvre), through the
    // encoder the pipeline uses, decoded the same two ways
    let t = 1_700_000_123_456_789_000;
    let made = [
        Event { kind: EventKind::HarshBraking, start_ns: t, end_ns: Some(t + 1_230_000_000), peak_mps2: Some(4.1), direction_rad: Some(std::f64::consts::PI), speed_at_start_mps: 15.0 },
        Event { kind: EventKind::Impact, start_ns: t + 5, end_ns: Some(t + 60_000_000), peak_mps2: Some(31.6), direction_rad: Some(-2.82), speed_at_start_mps: 13.0 },
        Event { kind: EventKind::HarshCornering, start_ns: t + 7, end_ns: Some(t + 2_000_000_000), peak_mps2: Some(4.5), direction_rad: Some(-std::f64::consts::FRAC_PI_2), speed_at_start_mps: 14.0 },
        Event { kind: EventKind::EngineOff, start_ns: t + 9, end_ns: Some(t + 9), peak_mps2: Some(0.012), direction_rad: None, speed_at_start_mps: 0.0 },
    ];
    let mut enc = navd::events::EventEncoder::new().unwrap();
    let frames: Vec<(i64, Frame)> = made.iter().flat_map(|e| enc.encode(e).unwrap().map(|f| (e.start_ns, f))).collect();
    check_frames(&made, &frames);
    cantools_agrees(&frames, &made);
}

/// Every record's two frames: ids, CRC, one counter per record, and the values within their resolution.
fn check_frames(events: &[Event], frames: &[(i64, Frame)]) {
    let db = dbc::load::load_str(OUTPUT_DBC, "output").unwrap();
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let mut val = |fr: &Frame, name: &str| {
        let m = db.decode(fr, &mut buf).unwrap().unwrap();
        buf.value(db.messages[m].signal_index(name).unwrap()).unwrap()
    };
    for (k, (e, pair)) in events.iter().zip(frames.chunks(2)).enumerate() {
        let (a, d) = (&pair[0].1, &pair[1].1);
        assert_eq!((a.id, d.id), (0x406, 0x407));
        assert!(check_crc(a) && check_crc(d));
        let c = val(a, "COUNTER");
        assert_eq!(c, (k % 16) as f64, "the counter steps once per record");
        assert_eq!(val(d, "COUNTER"), c, "the pair carries one counter value");
        assert_eq!(val(a, "EVENT_TYPE"), f64::from(e.kind.code()));
        let start_ms = (e.start_ns / 1_000_000) % (1 << 32);
        assert!((val(a, "START_TIME") - start_ms as f64 * 1e-3).abs() < 1e-6);
        assert_eq!(val(a, "PHASE"), if e.end_ns.is_none() { 1.0 } else { 0.0 });
        assert!((val(a, "SPEED_AT_START") - e.speed_at_start_mps).abs() <= 0.025 + 1e-9);
        assert!((val(d, "DURATION") - e.duration_s()).abs() <= 0.005 + 1e-9);
        match e.peak_mps2 {
            Some(p) => assert!((val(d, "PEAK") - p).abs() <= 0.0025 + 1e-9),
            None => assert_eq!(val(d, "PEAK"), 327.675),
        }
        match e.direction_rad {
            Some(r) => {
                let diff = ecu::estimate::wrap_pi((val(d, "DIRECTION") - r.to_degrees()).to_radians()).to_degrees();
                assert!(diff.abs() <= 0.75 + 1e-9, "{diff}");
            }
            None => assert_eq!(val(d, "DIRECTION"), 202.5),
        }
    }
    // a flipped bit is caught
    let mut bad = frames[1].1.data().to_vec();
    bad[4] ^= 0x01;
    assert!(!check_crc(&Frame::new(0x407, false, &bad, false).unwrap()));
}

/// The same frames decoded by cantools, and the CRC recomputed in Python (SAE J1850 as documented).
fn cantools_agrees(frames: &[(i64, Frame)], events: &[Event]) {
    let have = std::process::Command::new("python3").args(["-c", "import cantools"]).output();
    if !have.is_ok_and(|o| o.status.success()) {
        eprintln!("SKIPPED: python3 with cantools is not available; the cantools cross-check did not run");
        return;
    }
    let dir = std::env::temp_dir().join(format!("navd-events-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("events.log");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&log).unwrap());
    for (t, f) in frames {
        dbc::candump::write_record(&mut w, *t, "can2", f).unwrap();
    }
    w.flush().unwrap();
    drop(w);
    let script = r#"
import sys, cantools
db = cantools.database.load_file(sys.argv[1])
def crc8(bs):
    c = 0xFF
    for b in bs:
        c ^= b
        for _ in range(8):
            c = ((c << 1) ^ 0x1D) & 0xFF if c & 0x80 else (c << 1) & 0xFF
    return c ^ 0xFF
for line in open(sys.argv[2]):
    _, _, fr = line.split()
    i, d = fr.split('#')
    i, d = int(i, 16), bytes.fromhex(d)
    ok = crc8([i & 0xFF, i >> 8] + list(d[1:])) == d[0]
    m = db.decode_message(i, d, decode_choices=False)
    print(i, int(ok), ' '.join('%s=%r' % (k, float(v)) for k, v in sorted(m.items())))
"#;
    let out = std::process::Command::new("python3").arg("-c").arg(script).arg(here().join("../../dbc/data/navecu_output.dbc")).arg(&log).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), frames.len());
    for (k, e) in events.iter().enumerate() {
        let a = lines[2 * k];
        let d = lines[2 * k + 1];
        assert!(a.starts_with("1030 1 ") && d.starts_with("1031 1 "), "CRC per cantools' bytes: {a} / {d}");
        assert!(a.contains(&format!("EVENT_TYPE={:?}", f64::from(e.kind.code()))), "{a}");
        assert!(a.contains(&format!("COUNTER={:?}", (k % 16) as f64)) && d.contains(&format!("COUNTER={:?}", (k % 16) as f64)), "{a} / {d}");
        let num = |line: &str, key: &str| -> f64 { line.split(&format!("{key}=")).nth(1).unwrap().split(' ').next().unwrap().parse().unwrap() };
        assert!((num(d, "DURATION") - e.duration_s()).abs() <= 0.005 + 1e-9, "{d}");
        assert!((num(d, "PEAK") - e.peak_mps2.unwrap_or(327.675)).abs() <= 0.0025 + 1e-9, "{d}");
        match e.direction_rad {
            Some(r) => assert!(ecu::estimate::wrap_pi((num(d, "DIRECTION") - r.to_degrees()).to_radians()).to_degrees().abs() <= 0.75 + 1e-9, "{d}"),
            None => assert_eq!(num(d, "DIRECTION"), 202.5, "{d}"),
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    eprintln!("cantools decoded {} event frames, CRC and values agree", frames.len());
}

#[test]
fn events_off_sends_no_event_frames_and_bad_keys_are_named() {
    let (events, frames) = replay(&config("[events]\nenabled = false\n").unwrap());
    assert!(events.is_empty() && frames.is_empty());
    match config("[events.harsh]\nbraking_mps2 = -1.0\n") {
        Err(Error::Config { key, reason }) => assert!(key == "events.harsh.braking_mps2" && reason.contains("m/s^2"), "{key}: {reason}"),
        other => panic!("{other:?}"),
    }
    assert!(config("[events.harsh]\nbraking_g = 0.3\n").is_err(), "unknown keys are refused");
}
