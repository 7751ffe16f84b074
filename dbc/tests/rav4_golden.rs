//! The RAV4 drive decoded with toyota_2017.dbc equals cantools 45.1 (golden file from
//! `dbc/scripts/make_golden_rav4.py`), and the wheel speeds equal the drive's own can_wheel_speed.csv.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read};

use dbc::candump::Reader;
use dbc::{Database, DecodeBuf};

fn golden() -> serde_json::Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/rav4_toyota_2017.json.gz");
    let mut s = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap()).read_to_string(&mut s).unwrap();
    serde_json::from_str(&s).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// (line number, message index, decode result) for every frame of the log the DBC defines.
fn decode_log(db: &Database, log: &std::path::Path, mut each: impl FnMut(u64, i64, usize, &DecodeBuf)) -> (usize, usize) {
    let mut reader = Reader::new(BufReader::new(std::fs::File::open(log).unwrap()), log);
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let (mut ok, mut err) = (0, 0);
    loop {
        let (t_ns, frame) = match reader.next_record() {
            None => break,
            Some(r) => {
                let r = r.unwrap();
                (r.t_ns, r.frame)
            }
        };
        match db.decode(&frame, &mut buf) {
            None => {}
            Some(Ok(i)) => {
                ok += 1;
                each(reader.line_number(), t_ns, i, &buf);
            }
            Some(Err(e)) => {
                err += 1;
                eprintln!("line {}: {e}", reader.line_number());
            }
        }
    }
    (ok, err)
}

#[test]
fn every_defined_frame_matches_cantools() {
    let Some(shared) = common::shared("rav4 golden") else { return };
    let db = dbc::load_file(shared.join("dbc/opendbc/toyota_2017.dbc")).unwrap();
    let g = golden();
    let names: HashMap<&str, Vec<&str>> = g["messages"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_array().unwrap().iter().map(|s| s.as_str().unwrap()).collect()))
        .collect();
    let frames: HashMap<u64, &serde_json::Value> =
        g["frames"].as_array().unwrap().iter().map(|f| (f[0].as_u64().unwrap(), f)).collect();
    let (mut compared, mut values, mut cantools_failed) = (0usize, 0usize, 0usize);
    let (ok, err) = decode_log(&db, &shared.join("drives/comma2k19-rav4-seg40/vehicle_can.log"), |line, _, i, buf| {
        let m = &db.messages[i];
        let f = frames.get(&line).unwrap_or_else(|| panic!("line {line} ({}) missing from the golden file", m.name));
        assert_eq!(f[1].as_str().unwrap(), m.name, "line {line}");
        if f[2].is_string() {
            // cantools cannot unpack PCS_HUD (its signals overlap; bitstruct refuses); we decode it.
            assert_eq!(m.name, "PCS_HUD", "line {line}: cantools error {}", f[2]);
            cantools_failed += 1;
            return;
        }
        let want = f[2].as_array().unwrap();
        for (name, w) in names[m.name.as_str()].iter().zip(want) {
            let si = m.signal_index(name).unwrap();
            match (w.as_f64(), buf.value(si)) {
                (None, None) => {}
                (Some(w), Some(v)) => assert!(close(v, w), "line {line} {}.{name}: {v} vs cantools {w}", m.name),
                (w, v) => panic!("line {line} {}.{name}: presence differs: {v:?} vs cantools {w:?}", m.name),
            }
            values += 1;
        }
        compared += 1;
    });
    eprintln!("{compared} frames ({values} values) equal to cantools; {cantools_failed} PCS_HUD frames cantools cannot unpack");
    assert_eq!(err, 0);
    assert_eq!(ok, frames.len(), "frames decoded vs frames in the golden file");
    assert_eq!(compared + cantools_failed, frames.len());
    assert!(compared > 39_000);
}

#[test]
fn wheel_speeds_match_the_drive_csv() {
    let Some(shared) = common::shared("rav4 wheel speeds") else { return };
    let db = dbc::load_file(shared.join("dbc/opendbc/toyota_2017.dbc")).unwrap();
    let drive = shared.join("drives/comma2k19-rav4-seg40");
    let csv = BufReader::new(std::fs::File::open(drive.join("can_wheel_speed.csv")).unwrap());
    let rows: Vec<Vec<f64>> =
        csv.lines().skip(1).map(|l| l.unwrap().split(',').map(|x| x.parse().unwrap()).collect()).collect();
    let ws = db.message_index("WHEEL_SPEEDS").unwrap();
    let m = &db.messages[ws];
    let idx: Vec<usize> =
        ["WHEEL_SPEED_FL", "WHEEL_SPEED_FR", "WHEEL_SPEED_RL", "WHEEL_SPEED_RR"].iter().map(|n| m.signal_index(n).unwrap()).collect();
    let mut n = 0;
    decode_log(&db, &drive.join("vehicle_can.log"), |_, t_ns, i, buf| {
        if i != ws {
            return;
        }
        let row = &rows[n];
        assert!((t_ns as f64 * 1e-9 - row[0]).abs() < 1e-6, "row {n}: time {t_ns} vs {}", row[0]);
        for (k, &si) in idx.iter().enumerate() {
            let mps = buf.value(si).unwrap() / 3.6;
            assert!((mps - row[k + 1]).abs() < 1e-8, "row {n} wheel {k}: {mps} vs {}", row[k + 1]);
        }
        n += 1;
    });
    assert_eq!(n, rows.len());
    eprintln!("{n} WHEEL_SPEEDS frames equal to can_wheel_speed.csv (km/h / 3.6, within 1e-8 m/s)");
}
