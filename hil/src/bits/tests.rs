use super::*;
use proptest::prelude::*;

fn classic(id: u32, ext: bool, data: &[u8]) -> Frame {
    Frame::new(id, ext, data, false).unwrap()
}

fn bits_of(bytes: &[u8]) -> Vec<bool> {
    bytes.iter().flat_map(|b| (0..8).rev().map(move |i| (b >> i) & 1 == 1)).collect()
}

/// The CRC catalogue's check value of CRC-15/CAN: "123456789" gives 0x059E.
#[test]
fn crc15_check_value() {
    assert_eq!(crc15(&bits_of(b"123456789")), 0x059E);
}

#[test]
fn unstuffed_lengths_are_the_standard_ones() {
    for n in 0..=8usize {
        let d = vec![0xA5; n];
        let s = wire_bits(&classic(0x123, false, &d), Stuffing::None).unwrap();
        assert_eq!(s.total(), 47 + 8 * n as u32);
        let e = wire_bits(&classic(0x1234_5678, true, &d), Stuffing::None).unwrap();
        assert_eq!(e.total(), 67 + 8 * n as u32);
        assert_eq!(s.data + e.data, 0);
    }
}

/// The worst case is can-utils' `55 + 10 n` (11-bit) and `80 + 10 n` (29-bit).
#[test]
fn worst_case_is_the_can_utils_formula() {
    for n in 0..=8usize {
        let d = vec![0u8; n];
        assert_eq!(wire_bits(&classic(0x7FF, false, &d), Stuffing::WorstCase).unwrap().total(), 55 + 10 * n as u32);
        assert_eq!(wire_bits(&classic(0x1FFF_FFFF, true, &d), Stuffing::WorstCase).unwrap().total(), 80 + 10 * n as u32);
    }
}

/// ID 0, no data: SOF..DLC and the CRC (0 over all-zero bits) are 34 zeros, stuffed after every fifth:
/// 6 stuff bits.
#[test]
fn all_zero_frame_has_six_stuff_bits() {
    let w = wire_bits(&classic(0, false, &[]), Stuffing::Exact).unwrap();
    assert_eq!(w.stuff, 6);
    assert_eq!(w.total(), 47 + 6);
}

/// A stuff bit starts the next run: 00000 (1) 1111 needs a second stuff bit after the four ones.
#[test]
fn stuff_bit_counts_towards_the_next_run() {
    let b: Vec<bool> = [0, 0, 0, 0, 0, 1, 1, 1, 1].iter().map(|&x| x == 1).collect();
    assert_eq!(stuff_count(&b, usize::MAX).0, 2);
    let alt: Vec<bool> = (0..40).map(|i| i % 2 == 1).collect();
    assert_eq!(stuff_count(&alt, usize::MAX).0, 0);
    // Split: the second stuff bit follows index 8.
    assert_eq!(stuff_count(&b, 6), (2, 1));
}

#[test]
fn remote_and_error_frames() {
    let r = Frame::remote(0x321, false, 4).unwrap();
    assert_eq!(wire_bits(&r, Stuffing::None).unwrap().total(), 47);
    let e = Frame::from_parts(0x4, true, FrameKind::Error, &[0; 8], None).unwrap();
    assert_eq!(wire_bits(&e, Stuffing::Exact), None);
}

/// CAN FD, 11-bit, 8 bytes, no stuffing: 17 arbitration + 5 (ESI, DLC) + 64 + 4 + 17 + 1 + 12 = 120 bits;
/// with BRS, ESI..CRC delimiter (91 bits) go at the data rate. 64 bytes use CRC-21.
#[test]
fn fd_lengths_and_phases() {
    let brs = Frame::from_parts(0x42, false, FrameKind::Fd { brs: true, esi: false }, &[0x55; 8], None).unwrap();
    let w = wire_bits(&brs, Stuffing::None).unwrap();
    assert_eq!((w.nominal, w.data), (17 + 12, 5 + 64 + 4 + 17 + 1));
    let slow = Frame::from_parts(0x42, false, FrameKind::Fd { brs: false, esi: false }, &[0x55; 8], None).unwrap();
    assert_eq!(wire_bits(&slow, Stuffing::None).unwrap(), WireBits { nominal: 120, data: 0, stuff: 0 });
    let big = Frame::from_parts(0x42, true, FrameKind::Fd { brs: true, esi: false }, &[0x55; 64], None).unwrap();
    let w = wire_bits(&big, Stuffing::None).unwrap();
    assert_eq!((w.nominal, w.data), (36 + 12, 5 + 512 + 4 + 21 + 1));
    // Counted by hand: SOF and the base ID (0) are 12 zeros (2 stuff bits), SRR IDE = 11, the extension
    // 0x42 starts with 11 zeros (2 more), the rest and the 0x55 data alternate: 4 dynamic stuff bits, all
    // before BRS, plus CRC-21's 7 fixed ones in the data phase.
    let w = wire_bits(&big, Stuffing::Exact).unwrap();
    assert_eq!(w.stuff, 4 + 7);
    assert_eq!(w.nominal, 36 + 4 + 12);
    assert_eq!(w.data, 5 + 512 + 4 + 21 + 1 + 7);
    // At 1 Mbit/s nominal and 5 Mbit/s data.
    assert!((w.duration_s(1e6, 5e6) - (f64::from(w.nominal) * 1e-6 + f64::from(w.data) * 0.2e-6)).abs() < 1e-12);
}

fn arb_frame() -> impl Strategy<Value = Frame> {
    (any::<bool>(), any::<u32>(), prop::collection::vec(any::<u8>(), 0..=64), 0u8..4).prop_filter_map("valid", |(ext, id, data, k)| {
        let id = if ext { id & 0x1FFF_FFFF } else { id & 0x7FF };
        match k {
            0 | 1 => Frame::new(id, ext, &data[..data.len().min(8)], false),
            2 => {
                let n = dbc::frame::FD_LENGTHS.iter().rev().find(|&&l| l <= data.len()).copied().unwrap_or(0);
                Frame::from_parts(id, ext, FrameKind::Fd { brs: data.len() % 2 == 0, esi: false }, &data[..n], None)
            }
            _ => Frame::remote(id, ext, (data.len() % 9) as u8),
        }
    })
}

proptest! {
    /// none <= exact <= worst case, per phase too.
    #[test]
    fn exact_is_between_the_bounds(f in arb_frame()) {
        let n = wire_bits(&f, Stuffing::None).unwrap();
        let e = wire_bits(&f, Stuffing::Exact).unwrap();
        let w = wire_bits(&f, Stuffing::WorstCase).unwrap();
        prop_assert!(n.total() <= e.total() && e.total() <= w.total(), "{n:?} {e:?} {w:?}");
        prop_assert_eq!(e.total() - e.stuff, n.total());
        prop_assert_eq!(w.total() - w.stuff, n.total());
    }

    /// The count equals the stuff bits of a stream built by looking at the output itself: whenever its
    /// last five bits are equal, a complementary bit follows; that stream has no run of six.
    #[test]
    fn count_matches_a_stream_built_from_the_output(bits in prop::collection::vec(any::<bool>(), 1..300)) {
        let mut out: Vec<bool> = Vec::new();
        let mut inserted = 0u32;
        for &b in &bits {
            out.push(b);
            let n = out.len();
            if n >= 5 && out[n - 5..].iter().all(|&x| x == b) {
                out.push(!b);
                inserted += 1;
            }
        }
        prop_assert_eq!(inserted, stuff_count(&bits, usize::MAX).0);
        prop_assert!(!out.windows(6).any(|w| w.iter().all(|&x| x == w[0])));
    }
}
