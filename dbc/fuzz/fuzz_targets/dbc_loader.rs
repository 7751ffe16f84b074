//! Any bytes given to the DBC loader give a database or an error, never a panic; a database that loads
//! decodes and encodes any payload of each of its messages without panicking.
#![no_main]

use dbc::{DecodeBuf, EncodeOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(db) = dbc::load_bytes(data, "fuzz.dbc") else { return };
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let payload: Vec<u8> = data.iter().rev().take(64).copied().collect();
    for m in &db.messages {
        let _ = m.decode_into(&payload, &mut buf);
        let values: Vec<Option<f64>> = (0..m.signals.len()).map(|i| buf.value(i)).collect();
        let _ = m.encode(&values, EncodeOptions::default());
    }
});
