//! Random frames of every message of every DBC in ../shared/dbc decode as cantools 45.1 decodes them
//! (golden file from `dbc/scripts/make_golden_opendbc.py`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::io::Read;

use dbc::DecodeBuf;

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

#[test]
fn random_frames_decode_like_cantools() {
    let Some(shared) = common::shared("opendbc random-frame golden") else { return };
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/opendbc_random.json.gz");
    let mut s = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap()).read_to_string(&mut s).unwrap();
    let g: serde_json::Value = serde_json::from_str(&s).unwrap();
    for name in common::OPENDBC {
        let db = dbc::load_file(shared.join("dbc/opendbc").join(name)).unwrap();
        let gd = &g[name];
        let mut buf = DecodeBuf::with_capacity(db.max_signals());
        let (mut frames, mut values, mut mux_errors, mut overlap_skips) = (0, 0, 0, 0);
        for f in gd["frames"].as_array().unwrap() {
            let mname = f[0].as_str().unwrap();
            let hex = f[1].as_str().unwrap();
            let data: Vec<u8> = (0..hex.len()).step_by(2).map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap()).collect();
            let m = db.message_by_name(mname).unwrap_or_else(|| panic!("{name}: no message {mname}"));
            let r = m.decode_into(&data, &mut buf);
            if let Some(err) = f[2].as_str() {
                if err.contains("unpacking failed") {
                    // cantools' bitstruct refuses overlapping signals (e.g. toyota PCS_HUD); we decode them.
                    assert!(r.is_ok());
                    overlap_skips += 1;
                } else {
                    assert!(err.contains("multiplexer"), "{name} {mname} {hex}: unexpected cantools error {err}");
                    assert!(r.is_err(), "{name} {mname} {hex}: cantools fails ({err}), we decoded");
                    mux_errors += 1;
                }
                continue;
            }
            r.unwrap_or_else(|e| panic!("{name} {mname} {hex}: {e}"));
            let names = gd["messages"][mname].as_array().unwrap();
            for (sn, want) in names.iter().zip(f[2].as_array().unwrap()) {
                let si = m.signal_index(sn.as_str().unwrap()).unwrap();
                match (want.as_f64(), buf.value(si)) {
                    (None, None) => {}
                    (Some(w), Some(v)) => assert!(close(v, w), "{name} {mname}.{sn} {hex}: {v} vs cantools {w}"),
                    (w, v) => panic!("{name} {mname}.{sn} {hex}: presence {v:?} vs cantools {w:?}"),
                }
                values += 1;
            }
            frames += 1;
        }
        eprintln!("{name}: {frames} frames ({values} values) equal; {mux_errors} bad-multiplexer errors agree; {overlap_skips} overlap frames cantools cannot unpack");
        assert!(frames > 0);
    }
}
