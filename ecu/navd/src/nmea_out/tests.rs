#![allow(clippy::unwrap_used, clippy::expect_used)]

use ecu::estimate::{Estimate, EstimateStd, Mode};
use ecu::geodesy::Geodetic;
use proptest::prelude::*;

use super::config::{NmeaOutConfig, SentenceKind};
use super::encode::{Encoder, EncoderSettings, FixStatus, KNOT_MPS, checksum, deg_min};
use super::{Schedule, UTC_PLAUSIBLE_FROM_NS};
use crate::nmea::{NmeaDecoder, NmeaSettings, Trigger};

/// 2026-12-16T22:30:15.25Z, ns since 1970.
const UTC: i64 = 1_797_460_215_250_000_000;

fn cfg() -> NmeaOutConfig {
    toml::from_str("udp = { target = \"127.0.0.1:10110\" }").unwrap()
}

fn encoder() -> Encoder {
    let mut c = cfg();
    c.max_h_sigma_m = 10.0;
    c.max_dead_reckoning_s = 20.0;
    c.geoid_separation_m = -30.0;
    Encoder::new(EncoderSettings::from_config(&c))
}

fn estimate(mode: Mode) -> Estimate {
    Estimate {
        t_ns: 0,
        mode,
        lat_lon_alt: Some(Geodetic::from_deg(37.477_013_5, -122.227_041_2, 12.34)),
        // North-east at 15 m/s: course 45 deg.
        vel_ned_mps: [15.0 / 2f64.sqrt(), 15.0 / 2f64.sqrt(), 0.0],
        speed_mps: 15.0,
        heading_rad: 45f64.to_radians(),
        std: EstimateStd { pos_ned_m: Some([1.5, 2.0, 3.0]), ..Default::default() },
        ..Default::default()
    }
}

/// The sentences of one set, each checked for `$`, checksum and CR LF; returns their bodies.
fn bodies(bytes: &[u8]) -> Vec<String> {
    let text = std::str::from_utf8(bytes).unwrap();
    assert!(text.ends_with("\r\n"));
    text.split_terminator("\r\n")
        .map(|line| {
            assert!(line.len() + 2 <= 82, "NMEA's 82-character limit: {line}");
            assert!(!line.contains('\n') && !line.contains('\r'));
            let (body, cs) = line.strip_prefix('$').unwrap().split_once('*').unwrap();
            assert_eq!(cs, format!("{:02X}", checksum(body.as_bytes())), "{line}");
            body.to_owned()
        })
        .collect()
}

fn fields<'a>(b: &'a [String], kind: &str) -> Vec<&'a str> {
    b.iter().find(|s| &s[2..5] == kind).unwrap_or_else(|| panic!("no {kind} in {b:?}")).split(',').collect()
}

#[test]
fn checksum_of_a_published_sentence() {
    // The widely published GGA example (NMEA 0183 references, gpsd's docs): checksum 47.
    assert_eq!(checksum(b"GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), 0x47);
}

#[test]
fn minutes_round_and_carry() {
    assert_eq!(deg_min(48.1173), (48, 7, 380_000));
    // 59.99999999' rounds to the next whole degree, never to 60'.
    assert_eq!(deg_min(10.0 + 59.999_999_99 / 60.0), (11, 0, 0));
    assert_eq!(deg_min(-122.5), (122, 30, 0));
}

#[test]
fn aided_epoch_fields() {
    let mut enc = encoder();
    let mut buf = Vec::new();
    let st = enc.encode(1, &estimate(Mode::GnssAided), Some(UTC), &mut buf);
    assert_eq!(st, FixStatus::Aided { valid: true });
    let b = bodies(&buf);
    assert_eq!(b.iter().map(|s| &s[..5]).collect::<Vec<_>>(), ["GNGGA", "GNRMC", "GNVTG", "GNGST", "GNZDA"]);
    let gga = fields(&b, "GGA");
    // 37.4770135 deg = 37 deg 28.620810 min; -122.2270412 deg = 122 deg 13.622472 min W.
    assert_eq!(&gga[1..7], ["223015.25", "3728.6208100", "N", "12213.6224720", "W", "1"]);
    // Altitude = h - N = 12.34 + 30, separation -30: altitude + separation is the ellipsoidal height.
    assert_eq!(&gga[9..13], ["42.34", "M", "-30.00", "M"]);
    let rmc = fields(&b, "RMC");
    assert_eq!(rmc[2], "A");
    assert_eq!(rmc[7].parse::<f64>().unwrap(), (15.0 / KNOT_MPS * 1000.0).round() / 1000.0);
    assert_eq!(rmc[8], "45.00");
    assert_eq!(rmc[9], "161226");
    assert_eq!(rmc[12], "A");
    let vtg = fields(&b, "VTG");
    assert_eq!(vtg, ["GNVTG", "45.00", "T", "", "M", "29.158", "N", "54.000", "K", "A"]);
    let gst = fields(&b, "GST");
    // Semi-major along east (2.0 > 1.5): orientation 90 deg.
    assert_eq!(gst, ["GNGST", "223015.25", "", "2.00", "1.50", "90.0", "1.50", "2.00", "3.00"]);
    assert_eq!(fields(&b, "ZDA"), ["GNZDA", "223015.25", "16", "12", "2026", "00", "00"]);
}

#[test]
fn dead_reckoning_is_estimated_then_not_valid() {
    let mut enc = encoder();
    let mut buf = Vec::new();
    let since = 1_000_000_000;
    let e = estimate(Mode::DeadReckoning { since_ns: since });
    // 20 s of dead reckoning are allowed.
    assert_eq!(enc.encode(since + 20_000_000_000, &e, Some(UTC), &mut buf), FixStatus::Estimated { valid: true });
    let b = bodies(&buf);
    assert_eq!(fields(&b, "GGA")[6], "6");
    assert_eq!((fields(&b, "RMC")[2], fields(&b, "RMC")[12]), ("A", "E"));
    assert_eq!(fields(&b, "VTG")[9], "E");
    // Past the time limit: V, still quality 6 and mode E (the position is still the best guess).
    assert_eq!(enc.encode(since + 20_000_000_001, &e, Some(UTC), &mut buf), FixStatus::Estimated { valid: false });
    let b = bodies(&buf);
    assert_eq!((fields(&b, "GGA")[6], fields(&b, "RMC")[2], fields(&b, "RMC")[12]), ("6", "V", "E"));
    // Within the time but over the sigma limit (hypot(8, 7) = 10.6 m > 10 m): V.
    let mut wide = e;
    wide.std.pos_ned_m = Some([8.0, 7.0, 9.0]);
    assert_eq!(enc.encode(since + 1, &wide, Some(UTC), &mut buf), FixStatus::Estimated { valid: false });
    // Without a covariance, dead reckoning is never called valid.
    let mut blind = e;
    blind.std.pos_ned_m = None;
    assert_eq!(enc.encode(since + 1, &blind, Some(UTC), &mut buf), FixStatus::Estimated { valid: false });
    assert!(!bodies(&buf).iter().any(|s| s.starts_with("GNGST")), "no GST without a covariance");
}

#[test]
fn degraded_counts_dead_reckoning_from_the_last_aided_epoch() {
    let mut enc = encoder();
    let mut buf = Vec::new();
    assert_eq!(enc.encode(5_000_000_000, &estimate(Mode::Degraded), None, &mut buf), FixStatus::Estimated { valid: false }, "never aided");
    enc.encode(10_000_000_000, &estimate(Mode::GnssAided), None, &mut buf);
    assert_eq!(enc.encode(29_000_000_000, &estimate(Mode::Degraded), None, &mut buf), FixStatus::Estimated { valid: true });
    assert_eq!(enc.encode(31_000_000_000, &estimate(Mode::Degraded), None, &mut buf), FixStatus::Estimated { valid: false });
}

#[test]
fn before_a_fix_and_without_time() {
    let mut enc = encoder();
    let mut buf = Vec::new();
    let mut e = estimate(Mode::Aligning);
    e.lat_lon_alt = None;
    assert_eq!(enc.encode(1, &e, None, &mut buf), FixStatus::NoFix);
    let b = bodies(&buf);
    assert_eq!(b, ["GNGGA,,,,,,0,,,,,,,,", "GNRMC,,V,,,,,,,,,,N", "GNVTG,,T,,M,,N,,K,N"], "no GST, no ZDA");
    // GGA 15 fields, RMC 13 (NMEA 2.3 with the mode indicator), VTG 10.
    assert_eq!(b.iter().map(|s| s.split(',').count()).collect::<Vec<_>>(), [15, 13, 10]);
    // A position while aligning (heading unknown) is not a fix either.
    let e = estimate(Mode::Aligning);
    assert_eq!(enc.encode(1, &e, Some(UTC), &mut buf), FixStatus::NoFix);
    assert_eq!(fields(&bodies(&buf), "GGA")[6], "0");
}

#[test]
fn course_only_when_moving() {
    let mut enc = encoder();
    let mut buf = Vec::new();
    let mut e = estimate(Mode::GnssAided);
    e.speed_mps = 0.2;
    e.vel_ned_mps = [0.2, 0.0, 0.0];
    enc.encode(1, &e, Some(UTC), &mut buf);
    let b = bodies(&buf);
    assert_eq!((fields(&b, "RMC")[8], fields(&b, "VTG")[1]), ("", ""));
    assert_eq!(fields(&b, "VTG")[7], "0.720", "0.2 m/s = 0.72 km/h");
}

#[test]
fn talker_and_sentence_choice() {
    let mut c = cfg();
    c.talker = "GP".into();
    c.sentences = vec![SentenceKind::Rmc, SentenceKind::Gga];
    let mut enc = Encoder::new(EncoderSettings::from_config(&c));
    let mut buf = Vec::new();
    enc.encode(1, &estimate(Mode::GnssAided), Some(UTC), &mut buf);
    assert_eq!(bodies(&buf).iter().map(|s| &s[..5]).collect::<Vec<_>>(), ["GPRMC", "GPGGA"]);
}

#[test]
fn the_buffer_is_reused() {
    let mut enc = encoder();
    let mut buf = Vec::with_capacity(680);
    let cap = buf.capacity();
    for k in 0..10_000i64 {
        let mut e = estimate(if k % 3 == 0 { Mode::DeadReckoning { since_ns: 0 } } else { Mode::GnssAided });
        e.lat_lon_alt = Some(Geodetic::from_deg(-89.999_999, -179.999_999, if k % 2 == 0 { -1234.56 } else { 9999.99 }));
        e.speed_mps = 299.9;
        e.std.pos_ned_m = Some([9999.0, 9999.0, 9999.0]);
        enc.encode(k, &e, Some(UTC + k * 1_000_000_000), &mut buf);
        assert!(buf.len() <= super::config::MAX_EPOCH_BYTES, "{} bytes", buf.len());
        if k % 1000 == 0 {
            // Extreme values still fit NMEA's 82 characters per sentence (checked in `bodies`).
            assert_eq!(bodies(&buf).len(), 5);
        }
    }
    assert_eq!(buf.capacity(), cap, "no reallocation");
}

#[test]
fn schedule_decimates_and_withholds_time() {
    let mut s = Schedule::new(1.0);
    let t0 = UTC_PLAUSIBLE_FROM_NS + 500_000_000;
    // 10 Hz epochs: one set per whole second; no time before the first GNSS-aided epoch.
    let mut due = Vec::new();
    for k in 0..30 {
        let mode = if k < 12 { Mode::Aligning } else { Mode::GnssAided };
        if let Some(utc) = s.due(t0 + k * 100_000_000, &mode) {
            due.push((k, utc.is_some()));
        }
    }
    assert_eq!(due, [(0, false), (5, false), (15, true), (25, true)]);
    // A boot clock (1970 + minutes) is never taken as UTC.
    let mut s = Schedule::new(1.0);
    assert_eq!(s.due(60_000_000_000, &Mode::GnssAided), Some(None));
}

#[test]
fn config_rejects_what_cannot_work() {
    let bad = |text: &str, key: &str| {
        let c: NmeaOutConfig = toml::from_str(text).unwrap();
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains(key), "{e}");
    };
    bad("talker = \"gn\"\nudp = { target = \"127.0.0.1:1\" }", "outputs.nmea.talker");
    bad("rate_hz = 20.0\nudp = { target = \"127.0.0.1:1\" }", "outputs.nmea.rate_hz");
    bad("rate_hz = 1.0", "configures no sink");
    bad("sentences = [\"gga\", \"gga\"]\nudp = { target = \"127.0.0.1:1\" }", "gga is listed twice");
    bad("rate_hz = 2.0\nserial = { path = \"/dev/ttyS1\", baud = 4800 }", "outputs.nmea.serial.baud");
    bad("serial = { path = \"/dev/ttyS1\", baud = 1234 }", "outputs.nmea.serial.baud");
    assert!(toml::from_str::<NmeaOutConfig>("udp = { target = \"127.0.0.1:1\" }\nspeed = 1").is_err(), "unknown keys are errors");
    cfg().validate().unwrap();
}

fn aided_sets() -> impl Strategy<Value = (f64, f64, f64, f64, f64, [f64; 3])> {
    (-89.9..89.9f64, -179.9..179.9f64, -400.0..8000.0f64, 0.0..60.0f64, 0.0..360.0f64, [0.01..50.0f64, 0.01..50.0f64, 0.01..50.0f64])
}

proptest! {
    /// navd's own NMEA input decoder, as a second reader, gets back what the encoder was given, within the
    /// sentences' resolution (1e-7 minute, 1 cm of height, 0.001 kn, 0.01 deg, 0.01 m of sigma); the
    /// decoder reads speed and sigma as f32, hence the relative terms.
    #[test]
    fn round_trip_through_navds_nmea_input((lat, lon, h, v, cog, sd) in aided_sets(), n in -100.0..100.0f64) {
        let mut c = cfg();
        c.geoid_separation_m = n;
        c.max_h_sigma_m = 1000.0;
        c.course_min_speed_mps = 0.5;
        let mut enc = Encoder::new(EncoderSettings::from_config(&c));
        let mut e = estimate(Mode::GnssAided);
        e.lat_lon_alt = Some(Geodetic::from_deg(lat, lon, h));
        e.speed_mps = v;
        e.vel_ned_mps = [v * cog.to_radians().cos(), v * cog.to_radians().sin(), 0.0];
        e.std.pos_ned_m = Some(sd);
        let mut buf = Vec::new();
        prop_assert_eq!(enc.encode(1, &e, Some(UTC), &mut buf), FixStatus::Aided { valid: true });
        let mut dec = NmeaDecoder::new(NmeaSettings { trigger: Trigger::Gst, ..Default::default() });
        let mut got = Vec::new();
        dec.push(7, &buf, &mut |g| got.push(g));
        prop_assert_eq!(got.len(), 1, "{:?} from {}", dec.counters(), String::from_utf8_lossy(&buf));
        let g = got[0];
        let min_deg = 1e-7 / 60.0;
        prop_assert!((g.lat_rad.to_degrees() - lat).abs() <= 0.6 * min_deg + 1e-12, "lat {} vs {}", g.lat_rad.to_degrees(), lat);
        prop_assert!((g.lon_rad.to_degrees() - lon).abs() <= 0.6 * min_deg + 1e-12, "lon {} vs {}", g.lon_rad.to_degrees(), lon);
        prop_assert!((g.alt_m - h).abs() <= 0.0101, "height {} vs {}", g.alt_m, h);
        let kn_res = 0.0005 * KNOT_MPS + v * 1e-6;
        if v >= 0.5 {
            let vel = g.vel_ned_mps.unwrap();
            prop_assert!((vel[0] - e.vel_ned_mps[0]).abs() <= kn_res + v * 0.005f64.to_radians() + 1e-5, "vn {} vs {}", vel[0], e.vel_ned_mps[0]);
            prop_assert!((vel[1] - e.vel_ned_mps[1]).abs() <= kn_res + v * 0.005f64.to_radians() + 1e-5, "ve {} vs {}", vel[1], e.vel_ned_mps[1]);
        } else if v < 0.049 {
            // Below the course threshold the course is empty; navd's decoder takes a speed under 0.05 m/s
            // without a course as standing still, and a faster one without a course as no velocity.
            prop_assert_eq!(g.vel_ned_mps, Some([0.0; 3]));
        } else if v > 0.051 {
            prop_assert_eq!(g.vel_ned_mps, None);
        }
        let h_acc = sd[0].hypot(sd[1]);
        prop_assert!((g.h_acc_m.unwrap() - h_acc).abs() <= 0.0075 + h_acc * 1e-6, "h_acc {:?} vs {}", g.h_acc_m, h_acc);
    }

    /// Dead-reckoning sets are never taken as a measurement by a reader that honours GGA quality 6.
    #[test]
    fn navds_input_refuses_dead_reckoning((lat, lon, h, v, cog, sd) in aided_sets()) {
        let mut enc = encoder();
        let mut e = estimate(Mode::DeadReckoning { since_ns: 0 });
        e.lat_lon_alt = Some(Geodetic::from_deg(lat, lon, h));
        e.speed_mps = v;
        e.vel_ned_mps = [v * cog.to_radians().cos(), v * cog.to_radians().sin(), 0.0];
        e.std.pos_ned_m = Some(sd);
        let mut buf = Vec::new();
        enc.encode(1, &e, Some(UTC), &mut buf);
        let mut dec = NmeaDecoder::new(NmeaSettings { trigger: Trigger::Gst, ..Default::default() });
        let mut n = 0;
        dec.push(7, &buf, &mut |_| n += 1);
        prop_assert_eq!(n, 0);
        prop_assert_eq!(dec.counters().invalid_fix, 1);
    }
}
