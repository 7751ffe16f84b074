//! Hand-written bit-layout cases on a small DBC written for these tests (`tests/dbc/layouts.dbc`).
//!
//! The payloads and values the `layouts.dbc` cases expect are what cantools 45.1 (`strict=False`) gives:
//! `dbc/scripts/make_golden_layouts.py` writes them to `tests/golden/bit_layouts.json`, and
//! `layouts_match_the_cantools_golden` checks every one of them against this codec, so a constant below that
//! disagreed with cantools would fail there or here. Not from cantools: the J1939 PGN matching rules (cantools
//! matches exact ids), the zero-padding of short payloads, the clamp and missing-value policies, the
//! `BA_DEF_DEF_` start values, and the cp1252 / 64-bit / error-message cases, whose expectations follow
//! from the bytes each test builds.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use dbc::{Database, DecodeBuf, EncodeOptions, Error, Frame, Missing, OutOfRange};

fn db() -> Database {
    dbc::load_file(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/dbc/layouts.dbc")).unwrap()
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
}

/// Decoded `(name, value)` pairs of a payload for message `name`.
fn decode(db: &Database, name: &str, data: &[u8]) -> Result<Vec<(String, f64)>, Error> {
    let m = db.message_by_name(name).unwrap();
    let mut buf = DecodeBuf::with_capacity(m.signals.len());
    m.decode_into(data, &mut buf)?;
    Ok(buf.iter().map(|(i, v)| (m.signals[i].name.clone(), v)).collect())
}

fn get(v: &[(String, f64)], name: &str) -> Option<f64> {
    v.iter().find(|(n, _)| n == name).map(|(_, x)| *x)
}

#[test]
fn motorola_signals_crossing_bytes() {
    let db = db();
    // CROSS12: MSB at bit 3 of byte 0, 12 bits: low nibble of byte 0 + all of byte 1.
    let v = decode(&db, "MOTO", &hex("A5C3000000000000")).unwrap();
    assert_eq!(get(&v, "CROSS12"), Some(1475.0)); // 0x5C3
    assert_eq!(get(&v, "NEG10"), Some(-1.0));
    // NEG10: signed 10 bits, MSB bit 23 (byte 2 bit 7) into the top 2 bits of byte 3.
    let v = decode(&db, "MOTO", &hex("00000180FF1F0000")).unwrap();
    assert_eq!(get(&v, "NEG10"), Some(2.0));
    assert_eq!(get(&v, "INTEL_SIGNED"), Some(3.1));
    let v = decode(&db, "MOTO", &hex("0000C0000000C540")).unwrap();
    assert_eq!(get(&v, "NEG10"), Some(-129.0));
    assert_eq!(get(&v, "INTEL_SIGNED"), Some(128.0));
}

#[test]
fn sign_magnitude_and_twos_complement_encode_like_cantools() {
    let db = db();
    let m = db.message_by_name("MOTO").unwrap();
    let f = m
        .encode_named(
            &[("CROSS12", 1475.0), ("NEG10", -2.5), ("INTEL_SIGNED", -0.1), ("MAG", 0.37), ("MAG_SIGN", 1.0)],
            EncodeOptions::default(),
        )
        .unwrap();
    assert_eq!(f.data(), hex("05C3FF4000FF1F65").as_slice());
    // Sign-magnitude (as vw_mqb's yaw rate): magnitude unsigned, the sign a separate bit.
    let v = decode(&db, "MOTO", f.data()).unwrap();
    let signed = get(&v, "MAG").unwrap() * if get(&v, "MAG_SIGN") == Some(1.0) { -1.0 } else { 1.0 };
    assert_eq!(signed, -0.37);
    assert_eq!(m.signals[m.signal_index("MAG_SIGN").unwrap()].choice(1), Some("negative"));
    // Two's complement -1 at 13 bits is all ones.
    assert_eq!(get(&v, "INTEL_SIGNED"), Some(-0.1));
}

#[test]
#[allow(clippy::approx_constant)] // 3.14159 is just a value with a fraction, not meant as pi
fn ieee_float_and_double_via_sig_valtype() {
    let db = db();
    let m = db.message_by_name("FLOATS").unwrap();
    let f = m.encode_named(&[("F32", 3.14159), ("F64M", -123.456)], EncodeOptions::default()).unwrap();
    // 16-byte message: CAN FD length.
    assert!(f.is_fd());
    assert_eq!(f.data(), hex("D00F4940C04F1D2F1A9FBE7700000000").as_slice());
    let v = decode(&db, "FLOATS", f.data()).unwrap();
    assert_eq!(get(&v, "F32"), Some(f64::from(3.14159f32)));
    assert_eq!(get(&v, "F64M"), Some(-123.456));
}

#[test]
fn extended_multiplexing_follows_sg_mul_val() {
    let db = db();
    let v = decode(&db, "EXTMUX", &hex("0011000000000009")).unwrap();
    assert_eq!(v, vec![("MUX_A".into(), 0.0), ("SIG_A0".into(), 17.0), ("ALWAYS".into(), 9.0)]);
    let v = decode(&db, "EXTMUX", &hex("0121000000000009")).unwrap();
    assert_eq!(get(&v, "MUX_B"), Some(0.0));
    assert_eq!(get(&v, "SIG_B_LOW"), Some(33.0));
    assert_eq!(get(&v, "SIG_A0"), None);
    let v = decode(&db, "EXTMUX", &hex("4122330000000009")).unwrap();
    assert_eq!((get(&v, "MUX_B"), get(&v, "SIG_B_HIGH"), get(&v, "SIG_B_LOW")), (Some(4.0), Some(51.0), None));
    let v = decode(&db, "EXTMUX", &hex("5122330000000009")).unwrap();
    assert_eq!((get(&v, "SIG_B_LOW"), get(&v, "SIG_B_HIGH")), (Some(34.0), None));
    // Values no signal is multiplexed on are errors, as in cantools.
    assert!(matches!(decode(&db, "EXTMUX", &hex("0201000000000009")), Err(Error::Decode { .. })));
    assert!(matches!(decode(&db, "EXTMUX", &hex("A100000000000009")), Err(Error::Decode { .. })));
    // Encoding writes only the selected branch.
    let m = db.message_by_name("EXTMUX").unwrap();
    let f = m
        .encode_named(&[("MUX_A", 1.0), ("MUX_B", 4.0), ("SIG_B_HIGH", 51.0), ("ALWAYS", 9.0)], EncodeOptions::default())
        .unwrap();
    assert_eq!(f.data(), hex("4100330000000009").as_slice());
}

#[test]
fn extended_ids_and_j1939_pgn_matching() {
    let db = db();
    assert!(db.j1939);
    let m = db.message_by_name("J1939_EEC1").unwrap();
    assert_eq!((m.id, m.extended), (0x18FE_F100, true));
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let payload = [0, 0, 0, 0x40, 0x1F, 0, 0, 0];
    // Same PGN 0xFEF1, other priority and source address: still this message.
    for id in [0x18FE_F100, 0x0CFE_F117, 0x1CFE_F1FE] {
        let f = Frame::new(id, true, &payload, false).unwrap();
        let i = db.decode(&f, &mut buf).unwrap().unwrap();
        assert_eq!(db.messages[i].name, "J1939_EEC1");
        assert_eq!(buf.value(0), Some(1000.0));
    }
    // Another PGN, and an 11-bit frame, do not match.
    assert!(db.decode(&Frame::new(0x18FE_F200, true, &payload, false).unwrap(), &mut buf).is_none());
    assert!(db.decode(&Frame::new(100, true, &payload, false).unwrap(), &mut buf).is_none());
    assert!(db.decode(&Frame::new(100, false, &payload, false).unwrap(), &mut buf).is_some());
}

#[test]
fn short_frames_are_zero_padded_and_long_ones_cut() {
    let db = db();
    let short = decode(&db, "MOTO", &hex("A5C3")).unwrap();
    assert_eq!(short, decode(&db, "MOTO", &hex("A5C3000000000000")).unwrap());
    let long = decode(&db, "MOTO", &[0xA5; 12]).unwrap();
    assert_eq!(long, decode(&db, "MOTO", &[0xA5; 8]).unwrap());
}

#[test]
fn attributes_start_values_and_encode_policies() {
    let db = db();
    let m = db.message_by_name("MOTO").unwrap();
    assert_eq!(m.cycle_time_ms, Some(20));
    assert_eq!(db.message_by_name("FLOATS").unwrap().cycle_time_ms, None);
    let cross = &m.signals[m.signal_index("CROSS12").unwrap()];
    assert_eq!(cross.start_value_raw, Some(291.0));
    assert_eq!(cross.min, Some(0.0));
    // GenSigStartValue fills CROSS12 (291 = 0x123); the others default to BA_DEF_DEF_ 0.
    let f = m.encode(&vec![None; m.signals.len()], EncodeOptions::default()).unwrap();
    assert_eq!(get(&decode(&db, "MOTO", f.data()).unwrap(), "CROSS12"), Some(291.0));
    // Python's round: half to even.
    for (v, raw) in [(0.5, 0.0), (1.5, 2.0), (2.5, 2.0)] {
        let f = m.encode_named(&[("CROSS12", v)], EncodeOptions::default()).unwrap();
        assert_eq!(get(&decode(&db, "MOTO", f.data()).unwrap(), "CROSS12"), Some(raw));
    }
    let e = m.encode_named(&[("CROSS12", 5000.0)], EncodeOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Encode { ref signal, .. } if signal == "CROSS12"), "{e}");
    let clamp = EncodeOptions { out_of_range: OutOfRange::Clamp, missing: Missing::Error };
    let f = m.encode_named(&[("CROSS12", 5000.0)], clamp).unwrap();
    assert_eq!(get(&decode(&db, "MOTO", f.data()).unwrap(), "CROSS12"), Some(4095.0));
    // Beyond the raw range of a signal without min/max: 13-bit signed, factor 0.1 -> [-409.6, 409.5].
    assert!(m.encode_named(&[("INTEL_SIGNED", 409.6)], EncodeOptions::default()).is_err());
    assert!(m.encode_named(&[("INTEL_SIGNED", -409.6)], EncodeOptions::default()).is_ok());
}

const SNIPPET_HEAD: &str = "VERSION \"\"\r\n\r\nNS_ :\r\n\r\nBS_:\r\n\r\nBU_: A\r\n\r\n";

#[test]
fn cp1252_crlf_and_64_bit_raw_values() {
    let mut text = SNIPPET_HEAD.as_bytes().to_vec();
    text.extend_from_slice(b"BO_ 2147484672 BIG: 64 A\r\n SG_ U64 : 0|64@1+ (1,0) [0|0] \"\xB0C\" A\r\n");
    text.extend_from_slice(b" SG_ S64 : 64|64@1- (1,0) [0|0] \"\" A\r\n SG_ TAIL : 511|8@0+ (1,0) [0|0] \"\" A\r\n\r\n");
    text.extend_from_slice(b"BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\",\"StandardCAN_FD\",\"ExtendedCAN_FD\";\r\n");
    text.extend_from_slice(b"BA_ \"VFrameFormat\" BO_ 2147484672 3;\r\nCM_ SG_ 2147484672 U64 \"a; comment\";\r\n");
    let db = dbc::load_bytes(&text, "cp1252.dbc").unwrap();
    let m = db.message_by_name("BIG").unwrap();
    assert_eq!((m.id, m.extended, m.size, m.is_fd), (0x400, true, 64, true));
    assert_eq!(m.frame_format.as_deref(), Some("ExtendedCAN_FD"));
    assert_eq!(m.signals[0].unit, "\u{b0}C");
    assert_eq!(m.signals[0].comment.as_deref(), Some("a; comment"));
    let mut data = [0u8; 64];
    data[..8].copy_from_slice(&u64::MAX.to_le_bytes());
    data[8..16].copy_from_slice(&i64::MIN.to_le_bytes());
    data[63] = 0xAB;
    let mut buf = DecodeBuf::with_capacity(3);
    m.decode_into(&data, &mut buf).unwrap();
    assert_eq!(buf.raw(0), Some(dbc::Raw::Unsigned(u64::MAX)));
    assert_eq!(buf.raw(1), Some(dbc::Raw::Signed(i64::MIN)));
    assert_eq!(buf.value(2), Some(171.0));
    let f = m.encode_named(&[("U64", 0.0), ("S64", -1.0), ("TAIL", 7.0)], EncodeOptions::default()).unwrap();
    assert_eq!((f.len, f.is_fd(), f.extended), (64, true, true));
    assert_eq!(f.data()[63], 7);
}

#[test]
fn errors_name_file_line_message_and_signal() {
    let bad = format!("{SNIPPET_HEAD}BO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0 [0|0] \"\" A\n");
    match dbc::load_str(&bad, "bad.dbc") {
        Err(Error::DbcSyntax { file, line, .. }) => {
            assert_eq!(file.to_str(), Some("bad.dbc"));
            assert_eq!(line, 10);
        }
        other => panic!("{other:?}"),
    }
    let outside = format!("{SNIPPET_HEAD}BO_ 1 M: 2 A\n SG_ S : 8|16@1+ (1,0) [0|0] \"\" A\n");
    let e = dbc::load_str(&outside, "outside.dbc").unwrap_err();
    assert!(matches!(&e, Error::DbcDefinition { message, signal: Some(s), line: 10, .. } if message == "M" && s == "S"), "{e}");
    assert!(e.to_string().starts_with("outside.dbc:10: message M (0x1) signal S:"), "{e}");
    let float16 = format!("{SNIPPET_HEAD}BO_ 1 M: 8 A\n SG_ F : 0|16@1+ (1,0) [0|0] \"\" A\n\nSIG_VALTYPE_ 1 F : 1;\n");
    assert!(dbc::load_str(&float16, "f16.dbc").is_err());
    // A GenSigStartValue outside the signal's own [min|max] (ford_lincoln has such) is sent as the raw value.
    let start = format!(
        "{SNIPPET_HEAD}BO_ 1 M: 2 A\n SG_ S : 0|10@1+ (0.04,-20.4) [-20.4|20.44] \"\" A\n\n\
         BA_DEF_ SG_ \"GenSigStartValue\" INT 0 1023;\nBA_ \"GenSigStartValue\" SG_ 1 S 1022;\n"
    );
    let db = dbc::load_str(&start, "start.dbc").unwrap();
    let m = db.message_by_name("M").unwrap();
    let f = m.encode(&[None], EncodeOptions::default()).unwrap();
    assert_eq!(f.data(), &[0xFE, 0x03]);
    // ... while the same physical value given explicitly is out of range; a decoded in-range raw re-encodes.
    assert!(m.encode(&[Some(1022.0 * 0.04 - 20.4)], EncodeOptions::default()).is_err());
    assert!(m.encode(&[Some(1021.0 * 0.04 - 20.4)], EncodeOptions::default()).is_ok());
    // References to unknown signals are ignored, as cantools ignores them.
    let unknown = format!("{SNIPPET_HEAD}BO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" A\n\nVAL_ 1 NOPE 0 \"x\";\nCM_ SG_ 7 S \"?\";\n");
    assert!(dbc::load_str(&unknown, "unknown.dbc").is_ok());
}

fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

#[test]
fn layouts_match_the_cantools_golden() {
    let db = db();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/bit_layouts.json");
    let g: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for case in g["decode"].as_array().unwrap() {
        let (name, payload) = (case[0].as_str().unwrap(), case[1].as_str().unwrap());
        let ours = decode(&db, name, &hex(payload));
        match case[2].as_object() {
            None => assert!(ours.is_err(), "{name} {payload}: cantools fails ({}), we decoded {ours:?}", case[2]),
            Some(want) => {
                let ours = ours.unwrap_or_else(|e| panic!("{name} {payload}: {e}"));
                assert_eq!(ours.len(), want.len(), "{name} {payload}: {ours:?} vs cantools {want:?}");
                for (sig, w) in want {
                    let v = get(&ours, sig).unwrap_or_else(|| panic!("{name} {payload}: no {sig}"));
                    assert!(close(v, w.as_f64().unwrap()), "{name}.{sig} {payload}: {v} vs cantools {w}");
                }
            }
        }
    }
    for case in g["encode"].as_array().unwrap() {
        let name = case[0].as_str().unwrap();
        let pairs: Vec<(&str, f64)> = case[1].as_object().unwrap().iter().map(|(k, v)| (k.as_str(), v.as_f64().unwrap())).collect();
        let ours = db.message_by_name(name).unwrap().encode_named(&pairs, EncodeOptions::default());
        match case[2].as_str() {
            Some(err) if err.starts_with("error: ") => assert!(ours.is_err(), "{name} {pairs:?}: cantools fails ({err}), we encoded"),
            Some(want) => {
                let f = ours.unwrap_or_else(|e| panic!("{name} {pairs:?}: {e}"));
                assert_eq!(f.data(), hex(want).as_slice(), "{name} {pairs:?}");
            }
            None => panic!("bad golden case {case}"),
        }
    }
    for (name, sigs) in g["start_values"].as_object().unwrap() {
        let m = db.message_by_name(name).unwrap();
        for (sig, raw) in sigs.as_object().unwrap() {
            assert_eq!(m.signals[m.signal_index(sig).unwrap()].start_value_raw, raw.as_f64(), "{name}.{sig}");
        }
    }
    for (name, ms) in g["cycle_time_ms"].as_object().unwrap() {
        assert_eq!(db.message_by_name(name).unwrap().cycle_time_ms, ms.as_u64(), "{name}");
    }
}
