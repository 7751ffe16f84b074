#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;
use proptest::prelude::*;

fn decode_all(buf: &[u8]) -> (Result<Header, Error>, Vec<Frame>) {
    let mut v = Vec::new();
    let r = decode(buf, |f| v.push(f));
    (r, v)
}

/// A datagram written out byte by byte from the format description, not by `encode`.
#[test]
fn decodes_a_hand_built_datagram() {
    let buf = [
        2, 0, 7, 0, 4, // version 2, DATA, seq 7, 4 frames
        0x00, 0x00, 0x01, 0x23, 2, 0xAB, 0xCD, // 0x123, classic, 2 bytes
        0x98, 0xFE, 0xF1, 0x00, 0, // 0x18FEF100 extended, empty
        0x40, 0x00, 0x07, 0xFF, 4, // 0x7FF remote, length 4, no data
        0x00, 0x00, 0x00, 0x10, 0x80 | 12, 0x01, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, // FD with BRS
    ];
    let (r, frames) = decode_all(&buf);
    assert_eq!(r.ok(), Some(Header { seq: 7, count: 4 }));
    assert_eq!(frames[0], Frame::new(0x123, false, &[0xAB, 0xCD], false).unwrap());
    assert_eq!(frames[1], Frame::new(0x18FE_F100, true, &[], false).unwrap());
    assert_eq!(frames[2], Frame::remote(0x7FF, false, 4).unwrap());
    assert_eq!(frames[3].kind, FrameKind::Fd { brs: true, esi: false });
    assert_eq!(frames[3].data(), &[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12]);
    // And encode writes exactly those bytes back.
    let mut out = [0u8; 64];
    let (n, k) = encode(7, &frames, &mut out);
    assert_eq!((k, &out[..n]), (4, &buf[..]));
}

#[test]
fn truncated_and_inconsistent_datagrams_say_where() {
    let good = {
        let mut out = [0u8; 64];
        let frames = [Frame::new(0x100, false, &[1, 2, 3], false).unwrap(), Frame::new(0x101, false, &[4], false).unwrap()];
        let (n, _) = encode(1, &frames, &mut out);
        out[..n].to_vec()
    };
    // Every strict prefix is an error, and the frames before the cut are delivered.
    for cut in 0..good.len() {
        let (r, frames) = decode_all(&good[..cut]);
        assert!(r.is_err(), "prefix of {cut} bytes decoded");
        assert!(frames.len() <= 1);
        if cut >= 13 {
            assert_eq!(frames.len(), 1);
        }
    }
    let (r, _) = decode_all(&good);
    assert!(r.is_ok());
    let mut extra = good.clone();
    extra.push(0);
    assert!(matches!(decode_all(&extra).0, Err(Error::Cannelloni { reason: "bytes left after the announced frames", .. })));
    let mut v1 = good.clone();
    v1[0] = 1;
    assert!(matches!(decode_all(&v1).0, Err(Error::Cannelloni { reason: "unsupported protocol version (only 2 is spoken)", .. })));
    let mut ack = good.clone();
    ack[1] = 1;
    assert!(matches!(decode_all(&ack).0, Err(Error::Cannelloni { reason: "op code is not DATA", .. })));
    let mut long = good;
    long[9] = 9;
    assert!(decode_all(&long).0.is_err());
    let bad_fd = [2, 0, 0, 0, 1, 0, 0, 1, 0, 0x80 | 13, 0];
    assert!(matches!(decode_all(&bad_fd).0, Err(Error::Cannelloni { reason: "datagram ends inside frame data", .. })));
    let std_high = [2, 0, 0, 0, 1, 0, 0, 0x08, 0, 0];
    assert!(matches!(decode_all(&std_high).0, Err(Error::Cannelloni { reason: "standard id with bits above 0x7FF", .. })));
}

/// Found by the `cannelloni_decode` fuzz target: id word 0xE00100F4 (EFF | RTR | ERR) decoded as a remote
/// frame that re-encoded without the error flag. Both flags at once are refused.
#[test]
fn remote_and_error_flags_together_are_refused() {
    let (r, frames) = decode_all(&[2, 0, 2, 0, 1, 0xE0, 0x01, 0x00, 0xF4, 1]);
    assert!(matches!(r, Err(Error::Cannelloni { reason: "both the remote and the error flag are set", .. })), "{r:?}");
    assert!(frames.is_empty());
    // Also found by fuzzing: 0xBE000540 (EFF | ERR | class bits) re-encoded without EFF.
    let (r, frames) = decode_all(&[2, 0, 255, 0, 1, 0xBE, 0x00, 0x05, 0x40, 0]);
    assert!(matches!(r, Err(Error::Cannelloni { reason: "error frame with the extended flag", .. })), "{r:?}");
    assert!(frames.is_empty());
}

#[test]
fn encode_splits_when_the_buffer_is_full() {
    let frames: Vec<Frame> = (0..200).map(|i| Frame::new(i, false, &[i as u8; 8], false).unwrap()).collect();
    let mut out = [0u8; 1472];
    let mut sent = 0;
    let mut seq = 0u8;
    let mut got = Vec::new();
    while sent < frames.len() {
        let (n, k) = encode(seq, &frames[sent..], &mut out);
        assert!(k > 0 && n <= out.len());
        let h = decode(&out[..n], |f| got.push(f)).unwrap();
        assert_eq!((h.seq, usize::from(h.count)), (seq, k));
        sent += k;
        seq = seq.wrapping_add(1);
    }
    assert_eq!(got, frames);
    assert_eq!(seq, 2, "13 bytes a frame: 113 fit in 1472 bytes, so 200 frames take 2 datagrams");
}

fn arb_frame() -> impl Strategy<Value = Frame> {
    let classic = (0u32..0x800, any::<bool>(), proptest::collection::vec(any::<u8>(), 0..=8)).prop_map(|(id, ext, d)| {
        Frame::new(if ext { id << 18 | id } else { id }, ext, &d, false).unwrap()
    });
    let fd = (0u32..0x800, 0usize..16, any::<bool>(), any::<bool>(), any::<[u8; 64]>()).prop_map(|(id, dlc, brs, esi, d)| {
        Frame::from_parts(id, false, FrameKind::Fd { brs, esi }, &d[..FD_LENGTHS[dlc]], None).unwrap()
    });
    let remote = (0u32..0x2000_0000, 0u8..=8).prop_map(|(id, n)| Frame::remote(id, true, n).unwrap());
    let err = (0u32..0x2000_0000, any::<[u8; 8]>()).prop_map(|(id, d)| Frame::from_parts(id, true, FrameKind::Error, &d, None).unwrap());
    prop_oneof![classic, fd, remote, err]
}

proptest! {
    #[test]
    fn round_trip(frames in proptest::collection::vec(arb_frame(), 0..40), seq in any::<u8>()) {
        let mut out = vec![0u8; 4096];
        let (n, k) = encode(seq, &frames, &mut out);
        prop_assert_eq!(k, frames.len());
        let (r, got) = decode_all(&out[..n]);
        prop_assert_eq!(r.ok(), Some(Header { seq, count: frames.len() as u16 }));
        prop_assert_eq!(got, frames);
    }

    #[test]
    fn decode_never_panics(buf in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = decode_all(&buf);
    }

    #[test]
    fn decode_never_panics_on_plausible_headers(mut buf in proptest::collection::vec(any::<u8>(), 5..300), count in 0u16..50) {
        buf[0] = 2;
        buf[1] = 0;
        buf[3..5].copy_from_slice(&count.to_be_bytes());
        let _ = decode_all(&buf);
    }
}
