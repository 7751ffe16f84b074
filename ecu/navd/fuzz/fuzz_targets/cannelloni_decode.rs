//! Any datagram given to the cannelloni decoder gives frames and/or an error, never a panic; the frames it
//! delivers re-encode and decode to themselves, and a complete datagram re-encodes to its own bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use transport::cannelloni::{decode, encode};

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
        // A complete datagram is what encode writes for its frames, byte for byte except the FD flags
        // byte's ignored bits (CANFD_FDF, reserved), which encode does not write.
        assert_eq!(n, data.len());
        let (mut a, mut b) = (out[..n].to_vec(), data.to_vec());
        mask_fd_flags(&mut a);
        mask_fd_flags(&mut b);
        assert_eq!(a, b);
    }
});

/// Clears the bits above BRS and ESI in every FD flags byte of a well-formed datagram.
fn mask_fd_flags(d: &mut [u8]) {
    let count = usize::from(u16::from_be_bytes([d[3], d[4]]));
    let mut at = 5;
    for _ in 0..count {
        let word = u32::from_be_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]]);
        let len_byte = d[at + 4];
        at += 5;
        let len = usize::from(len_byte & 0x7F);
        if len_byte & 0x80 != 0 {
            d[at] &= 0x03;
            at += 1;
        }
        if word & 0x4000_0000 == 0 {
            at += len;
        }
    }
}
