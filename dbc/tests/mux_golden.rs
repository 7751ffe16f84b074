//! Multiplexer values that select no signal decode as cantools 45.1 decodes them: every value of the switch
//! of every message of `tests/dbc/mux_edges.dbc` (golden file from `dbc/scripts/make_golden_mux.py`).
//!
//! cantools decodes the switch and the plain signals when the value is one of the switch's value-table
//! keys even if no signal is multiplexed on it (negative keys of a signed switch included), and fails the
//! whole frame for any other value that selects nothing; a switch with neither children nor value table
//! takes any value.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use dbc::DecodeBuf;

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

#[test]
fn every_switch_value_decodes_or_fails_like_cantools() {
    let db = dbc::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dbc/mux_edges.dbc")).unwrap();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/mux_edges.json");
    let g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let (mut decoded, mut selects_nothing, mut errors) = (0, 0, 0);
    for f in g["frames"].as_array().unwrap() {
        let (mname, hex) = (f[0].as_str().unwrap(), f[1].as_str().unwrap());
        let data: Vec<u8> = (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect();
        let m = db.message_by_name(mname).unwrap_or_else(|| panic!("no message {mname}"));
        let r = m.decode_into(&data, &mut buf);
        if let Some(err) = f[2].as_str() {
            assert!(err.contains("multiplexer"), "{mname} {hex}: unexpected cantools error {err}");
            assert!(r.is_err(), "{mname} {hex}: cantools fails ({err}), we decoded");
            errors += 1;
            continue;
        }
        r.unwrap_or_else(|e| panic!("{mname} {hex}: cantools decodes, we fail: {e}"));
        let names = g["messages"][mname].as_array().unwrap();
        assert_eq!(names.len(), m.signals.len(), "{mname}: signal count");
        let mut present = 0;
        for (sn, want) in names.iter().zip(f[2].as_array().unwrap()) {
            let si = m.signal_index(sn.as_str().unwrap()).unwrap();
            match (want.as_f64(), buf.value(si)) {
                (None, None) => {}
                (Some(w), Some(v)) => {
                    assert!(close(v, w), "{mname}.{sn} {hex}: {v} vs cantools {w}");
                    present += 1;
                }
                (w, v) => panic!("{mname}.{sn} {hex}: presence {v:?} vs cantools {w:?}"),
            }
        }
        // Only switches and plain signals present: the value selected no multiplexed signal.
        if m.signals.iter().filter(|s| s.mux.is_none()).count() == present {
            selects_nothing += 1;
        }
        decoded += 1;
    }
    eprintln!("{decoded} frames decode as in cantools ({selects_nothing} of them with a switch value that selects no signal); {errors} fail in both");
    // The golden covers both outcomes, and the case this file is about.
    assert!(decoded > 0 && errors > 0 && selects_nothing > 0);
}
