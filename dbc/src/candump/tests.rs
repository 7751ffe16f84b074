#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;
use proptest::prelude::*;

fn rec(line: &str) -> Record<'_> {
    parse_line(line).expect("parses").expect("is a frame")
}

#[test]
fn standard_frame_with_microseconds() {
    let r = rec("(1436509052.249713) vcan0 044#2A366C2BBA");
    assert_eq!(r.t_ns, 1_436_509_052_249_713_000);
    assert_eq!(r.iface, "vcan0");
    assert_eq!(r.frame.id, 0x44);
    assert!(!r.frame.extended);
    assert_eq!(r.frame.kind, FrameKind::Classic);
    assert_eq!(r.frame.data(), &[0x2A, 0x36, 0x6C, 0x2B, 0xBA]);
    assert_eq!(r.direction, None);
}

#[test]
fn nanosecond_timestamps_tabs_and_direction() {
    let r = rec("  (0000046408.584930123)\tcan0 \t 18FEF100#0102 T\r\n");
    assert_eq!(r.t_ns, 46_408_584_930_123);
    assert!(r.frame.extended);
    assert_eq!(r.frame.id, 0x18FE_F100);
    assert_eq!(r.direction, Some(Direction::Tx));
    assert_eq!(rec("(1.5) can1 123# R").direction, Some(Direction::Rx));
    assert_eq!(rec("(1.5) can1 123#").t_ns, 1_500_000_000);
}

#[test]
fn remote_fd_len8_and_error_frames() {
    let r = rec("(1.000000) can0 123#R");
    assert_eq!(r.frame.kind, FrameKind::Remote);
    assert_eq!(r.frame.len, 0);
    let r = rec("(1.000000) can0 123#R8_F");
    assert_eq!((r.frame.len, r.frame.len8_dlc), (8, Some(15)));
    let r = rec("(1.000000) can0 1ABCDEF0#R3");
    assert_eq!((r.frame.kind, r.frame.len, r.frame.extended), (FrameKind::Remote, 3, true));

    let r = rec("(1.000000) can0 123##5112233445566778899AABBCC");
    assert_eq!(r.frame.kind, FrameKind::Fd { brs: true, esi: false });
    assert_eq!(r.frame.len, 12);
    let r = rec("(1.000000) can0 123##2");
    assert_eq!(r.frame.kind, FrameKind::Fd { brs: false, esi: true });
    assert_eq!(r.frame.len, 0);

    let r = rec("(1.000000) can0 123#1122334455667788_9");
    assert_eq!(r.frame.len8_dlc, Some(9));
    assert_eq!(r.frame.dlc(), 9);

    let r = rec("(1.000000) can0 20000080#0000000000000000");
    assert_eq!(r.frame.kind, FrameKind::Error);
    assert_eq!(r.frame.id, 0x80);

    let r = rec("(1.000000) can0 123#11.22.33");
    assert_eq!(r.frame.data(), &[0x11, 0x22, 0x33]);
}

#[test]
fn skipped_lines() {
    for l in ["", "   ", "# comment", "; comment", "DROPCOUNT: received 3 CAN frames", "\n"] {
        assert_eq!(parse_line(l), Ok(None), "{l:?}");
    }
}

#[test]
fn malformed_lines_say_why() {
    let cases = [
        ("1.0 can0 123#00", "timestamp must be in parentheses"),
        ("(1) can0 123#00", "timestamp has no fractional part"),
        ("(1.0123456789) can0 123#00", "timestamp fraction is not 1 to 9 digits"),
        ("(1.0x) can0 123#00", "timestamp fraction is not 1 to 9 digits"),
        ("(1.0) can0", "no frame"),
        ("(999999999999.0) can0 123#00", "timestamp beyond the year 2262"),
        ("(1.0) 123#00", "no interface name before the frame"),
        ("(1.0) can0 12#00", "frame id must have 3 or 8 hex digits"),
        ("(1.0) can0 800#00", "11-bit id above 0x7FF"),
        ("(1.0) can0 G23#00", "frame id is not hex"),
        ("(1.0) can0 123#0", "odd number of hex digits in data"),
        ("(1.0) can0 123#0G", "bad hex digit in data"),
        ("(1.0) can0 123#112233445566778899", "classic CAN frame longer than 8 bytes (CAN FD needs '##')"),
        ("(1.0) can0 123##0112233445566778899", "CAN FD length is not one of 0-8, 12, 16, 20, 24, 32, 48, 64"),
        ("(1.0) can0 123##", "CAN FD frame has no flags nibble"),
        ("(1.0) can0 123#R9", "remote frame length must be 0 to 8"),
        ("(1.0) can0 123#1122_9", "len8_dlc needs 8 data bytes"),
        ("(1.0) can0 123#1122334455667788_8", "len8_dlc must be 9 to F"),
        ("(1.0) can0 123#00 X", "unexpected text after the frame"),
        ("(1.0) can0 123#00 R R", "unexpected text after the direction"),
        ("(1.0) can0 123###00", "CAN XL frames are not supported"),
        ("(1.0) can0 1230", "frame has no '#'"),
    ];
    for (line, why) in cases {
        assert_eq!(parse_line(line), Err(why), "{line}");
    }
}

#[test]
fn reader_reports_line_numbers_or_counts() {
    let text: &[u8] = b"(1.0) can0 123#00\n# note\n(2.0) can0 123#0\n(3.0) can0 124#01\n\xff\xfe\n(4.0) can1 7FF#";
    let mut r = Reader::new(text, "x.log");
    assert_eq!(r.next_record().unwrap().unwrap().t_ns, 1_000_000_000);
    let e = r.next_record().unwrap().unwrap_err();
    assert_eq!(e.to_string(), "x.log:3: bad candump line: odd number of hex digits in data");
    assert_eq!(r.next_record().unwrap().unwrap().frame.id, 0x124);
    let e = r.next_record().unwrap().unwrap_err();
    assert!(e.to_string().starts_with("x.log:5:"), "{e}");
    let last = r.next_record().unwrap().unwrap();
    assert_eq!((last.iface, last.frame.id), ("can1", 0x7FF));
    assert_eq!(r.line_number(), 6);
    assert!(r.next_record().is_none());

    let mut r = Reader::new(text, "x.log").skip_bad_lines(true);
    let mut n = 0;
    while let Some(rec) = r.next_record() {
        rec.unwrap();
        n += 1;
    }
    assert_eq!((n, r.bad_lines()), (3, 2));
}

#[test]
fn writer_matches_candump_layout() {
    let mut out = Vec::new();
    let f = Frame::new(0x44, false, &[0x2A, 0x36], false).unwrap();
    write_record(&mut out, 1_436_509_052_249_713_999, "vcan0", &f).unwrap();
    let f = Frame::new(0x18FE_F100, true, &[], false).unwrap();
    write_record(&mut out, 5_000, "can1", &f).unwrap();
    let f = Frame::remote(0x123, false, 4).unwrap();
    write_record(&mut out, 0, "can0", &f).unwrap();
    let f = Frame::from_parts(0x7FF, false, FrameKind::Fd { brs: true, esi: false }, &[1; 12], None).unwrap();
    write_record_ns(&mut out, 1_000_000_001, "can0", &f).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert_eq!(
        text,
        "(1436509052.249713) vcan0 044#2A36\n\
         (0000000000.000005) can1 18FEF100#\n\
         (0000000000.000000) can0 123#R4\n\
         (0000000001.000000001) can0 7FF##5010101010101010101010101\n"
    );
}

fn arb_frame() -> impl Strategy<Value = Frame> {
    let classic = (0u32..0x800, proptest::collection::vec(any::<u8>(), 0..=8))
        .prop_map(|(id, d)| Frame::new(id, false, &d, false).unwrap());
    let ext = (0u32..0x2000_0000, proptest::collection::vec(any::<u8>(), 0..=8))
        .prop_map(|(id, d)| Frame::new(id, true, &d, false).unwrap());
    let fd = (0u32..0x800, 0usize..16, any::<bool>(), any::<bool>(), any::<[u8; 64]>()).prop_map(|(id, dlc, brs, esi, d)| {
        let n = crate::frame::FD_LENGTHS[dlc];
        Frame::from_parts(id, false, FrameKind::Fd { brs, esi }, &d[..n], None).unwrap()
    });
    let remote = (0u32..0x800, 0u8..=8).prop_map(|(id, n)| Frame::remote(id, false, n).unwrap());
    let len8 = (0u32..0x800, any::<[u8; 8]>(), 9u8..=15).prop_map(|(id, d, dlc)| {
        let mut f = Frame::new(id, false, &d, false).unwrap();
        f.len8_dlc = Some(dlc);
        f
    });
    let err = (0u32..0x2000_0000, any::<[u8; 8]>()).prop_map(|(id, d)| Frame::from_parts(id, true, FrameKind::Error, &d, None).unwrap());
    prop_oneof![classic, ext, fd, remote, len8, err]
}

proptest! {
    #[test]
    fn write_then_read_round_trips(f in arb_frame(), t_us in 0i64..4_000_000_000_000_000, ns in any::<bool>()) {
        let mut out = Vec::new();
        let t_ns = t_us * 1000 + if ns { 123 } else { 0 };
        if ns { write_record_ns(&mut out, t_ns, "can7", &f).unwrap() } else { write_record(&mut out, t_ns, "can7", &f).unwrap() }
        let text = String::from_utf8(out).unwrap();
        let r = rec(&text);
        prop_assert_eq!(r.t_ns, t_ns);
        prop_assert_eq!(r.iface, "can7");
        prop_assert_eq!(r.frame, f);
    }

    #[test]
    fn parse_line_never_panics(s in "\\PC{0,80}") {
        let _ = parse_line(&s);
    }

    /// The fast path either declines a line or gives exactly the general parser's record.
    #[test]
    fn canonical_fast_path_equals_the_general_parser(s in "\\(?[0-9]{0,13}\\.?[0-9]{0,10}\\)? ?[a-z0-9#\t]{0,5} ?[0-9A-Fa-fRr#_.]{0,20}( [RT])?") {
        if let Some(fast) = parse_line_canonical(&s) {
            prop_assert_eq!(parse_line_general(&s), Ok(Some(fast)));
        }
    }

    /// Every line candump writes for a classic data frame takes the fast path.
    #[test]
    fn written_classic_frames_take_the_fast_path(id in 0u32..0x2000_0000, ext in any::<bool>(), d in proptest::collection::vec(any::<u8>(), 0..=8), t_us in 0i64..4_000_000_000_000_000, ns in any::<bool>()) {
        let f = Frame::new(if ext { id } else { id & 0x7FF }, ext, &d, false).unwrap();
        let mut out = Vec::new();
        if ns { write_record_ns(&mut out, t_us * 1000 + 7, "vcan0", &f).unwrap() } else { write_record(&mut out, t_us * 1000, "vcan0", &f).unwrap() }
        let text = String::from_utf8(out).unwrap();
        let line = text.trim_end();
        let fast = parse_line_canonical(line);
        prop_assert!(fast.is_some(), "{} declined", line);
        prop_assert_eq!(parse_line_general(line), Ok(fast));
    }

    #[test]
    fn parse_line_never_panics_on_near_misses(s in "\\([0-9]{0,12}\\.[0-9]{0,10}\\) [a-z0-9]{0,5} [0-9A-Fa-fRr#_.]{0,40}( [RTX])?") {
        let _ = parse_line(&s);
    }
}

#[test]
fn reads_the_real_rav4_log_without_a_bad_line() {
    let Some(path) = shared_data::path("reads_the_real_rav4_log_without_a_bad_line", "drives/comma2k19-rav4-seg40/vehicle_can.log") else {
        return;
    };
    let file = std::fs::File::open(&path).expect("vehicle_can.log of the comma2k19 drive");
    let mut r = Reader::new(std::io::BufReader::new(file), &path);
    let (mut n, mut last_t, mut ifaces) = (0u64, 0i64, std::collections::BTreeSet::new());
    let mut first: Option<(i64, u32, Vec<u8>)> = None;
    while let Some(rec) = r.next_record() {
        let rec = rec.unwrap();
        assert!(rec.t_ns >= last_t, "time goes back at line {}", r.line_number());
        last_t = rec.t_ns;
        ifaces.insert(rec.iface.to_owned());
        if first.is_none() {
            first = Some((rec.t_ns, rec.frame.id, rec.frame.data().to_vec()));
        }
        n += 1;
    }
    // Every line of the real log gives the general parser's record, and all of them take the fast path.
    let text = std::fs::read_to_string(&path).unwrap();
    for line in text.lines() {
        let fast = parse_line_canonical(line);
        assert!(fast.is_some(), "fast path declined {line:?}");
        assert_eq!(parse_line_general(line), Ok(fast));
    }
    // Figures from ../shared/drives/README.md and the log's first line.
    assert_eq!(n, 135_468);
    assert!(ifaces.contains("can0"));
    assert_eq!(first, Some((46_408_584_930_000, 0x260, vec![0x08, 0xFF, 0xFB, 0x00, 0x00, 0x00, 0x18, 0x84])));
}

#[test]
fn hex_table_equals_hex_val_for_every_byte() {
    for c in 0..=255u8 {
        assert_eq!(hex_lut(c), hex_val(c), "byte {c:#04x}");
    }
}
