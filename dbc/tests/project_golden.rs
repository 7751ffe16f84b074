//! The project's own DBCs and demo log decode as cantools 45.1 decodes them (golden file from
//! `dbc/scripts/make_golden_project.py`; needs nothing from ../shared).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::io::{BufReader, Read};

use dbc::DecodeBuf;
use dbc::candump::Reader;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data");

fn golden() -> serde_json::Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/project.json.gz");
    let mut s = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap()).read_to_string(&mut s).unwrap();
    serde_json::from_str(&s).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

fn compare(m: &dbc::Message, buf: &DecodeBuf, names: &serde_json::Value, want: &[serde_json::Value], what: &str) -> usize {
    let mut n = 0;
    for (sn, w) in names.as_array().unwrap().iter().zip(want) {
        let si = m.signal_index(sn.as_str().unwrap()).unwrap();
        match (w.as_f64(), buf.value(si)) {
            (None, None) => {}
            (Some(w), Some(v)) => assert!(close(v, w), "{what} {}.{sn}: {v} vs cantools {w}", m.name),
            (w, v) => panic!("{what} {}.{sn}: presence {v:?} vs cantools {w:?}", m.name),
        }
        n += 1;
    }
    n
}

#[test]
fn demo_drive_decodes_like_cantools() {
    let g = golden();
    let db = dbc::load_file(format!("{DATA}/navecu_sensors.dbc")).unwrap();
    let frames: HashMap<u64, &serde_json::Value> =
        g["demo"]["frames"].as_array().unwrap().iter().map(|f| (f[0].as_u64().unwrap(), f)).collect();
    let path = format!("{DATA}/demo_drive.log");
    let mut r = Reader::new(BufReader::new(std::fs::File::open(&path).unwrap()), &path);
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let (mut n, mut values) = (0, 0);
    loop {
        let frame = match r.next_record() {
            None => break,
            Some(rec) => rec.unwrap().frame,
        };
        let Some(res) = db.decode(&frame, &mut buf) else { continue };
        let m = &db.messages[res.unwrap()];
        let f = frames[&r.line_number()];
        assert_eq!(f[1].as_str().unwrap(), m.name);
        values += compare(m, &buf, &g["demo"]["messages"][m.name.as_str()], f[2].as_array().unwrap(), "demo");
        n += 1;
    }
    assert_eq!(n, frames.len());
    eprintln!("demo_drive.log: {n} frames, {values} values equal to cantools");
}

#[test]
fn project_dbcs_random_frames_decode_like_cantools() {
    let g = golden();
    let mut files = 0;
    for (name, gd) in g["random"].as_object().unwrap() {
        let db = dbc::load_file(format!("{DATA}/{name}")).unwrap();
        let mut buf = DecodeBuf::with_capacity(db.max_signals());
        let mut values = 0;
        for f in gd["frames"].as_array().unwrap() {
            let m = db.message_by_name(f[0].as_str().unwrap()).unwrap();
            let hex = f[1].as_str().unwrap();
            let data: Vec<u8> = (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect();
            let r = m.decode_into(&data, &mut buf);
            if f[2].is_string() {
                assert!(r.is_err(), "{name} {} {hex}: cantools fails ({}), we decoded", m.name, f[2]);
                continue;
            }
            r.unwrap();
            values += compare(m, &buf, &gd["messages"][m.name.as_str()], f[2].as_array().unwrap(), name);
        }
        eprintln!("{name}: {values} random-frame values equal to cantools");
        files += 1;
    }
    assert!(files >= 2);
}
