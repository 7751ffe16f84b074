//! Any bytes given to the candump reader give records or errors, never a panic; records re-written and
//! re-read give the same frame.
#![no_main]

use std::io::Cursor;

use dbc::candump::{Reader, parse_line, write_record_ns};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut r = Reader::new(Cursor::new(data), "fuzz.log").skip_bad_lines(true);
    let mut out = Vec::new();
    while let Some(rec) = r.next_record() {
        let Ok(rec) = rec else { continue };
        let (t_ns, frame, iface) = (rec.t_ns, rec.frame, rec.iface.to_string());
        out.clear();
        if write_record_ns(&mut out, t_ns, &iface, &frame).is_ok() {
            if let Ok(s) = std::str::from_utf8(&out) {
                if let Ok(Some(again)) = parse_line(s) {
                    assert_eq!(again.frame, frame, "re-read of {s:?}");
                }
            }
        }
    }
    let mut strict = Reader::new(Cursor::new(data), "fuzz.log");
    while let Some(rec) = strict.next_record() {
        if rec.is_err() {
            break;
        }
    }
});
