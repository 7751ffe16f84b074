//! Any datagram given to the cannelloni decoder gives frames and/or an error, never a panic; the frames it
//! delivers re-encode and decode to themselves.
#![no_main]

use libfuzzer_sys::fuzz_target;
use navd::cannelloni::{decode, encode};

fuzz_target!(|data: &[u8]| {
    let mut frames = Vec::new();
    let r = decode(data, |f| frames.push(f));
    let mut out = vec![0u8; 5 + frames.len() * 70];
    let (n, k) = encode(r.as_ref().map_or(0, |h| h.seq), &frames, &mut out);
    assert_eq!(k, frames.len());
    let mut again = Vec::new();
    assert!(decode(&out[..n], |f| again.push(f)).is_ok());
    assert_eq!(again, frames);
    if r.is_ok() {
        // A complete datagram is exactly what encode writes for its frames.
        assert_eq!(&out[..n], data);
    }
});
