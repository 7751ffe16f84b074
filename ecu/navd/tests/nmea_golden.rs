//! The NMEA decoder against an independent implementation: `scripts/make_golden_nmea.py` writes a stream
//! with pynmea2 (checksums, varied fixes and hemispheres, empty courses, invalid RMC status, garbage) and
//! pynmea2's own reading of it; the decoder must give the same samples and count the same drops.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::here;
use ecu::sample::{GnssFix, GnssSample};
use navd::nmea::{NmeaDecoder, NmeaSettings, Trigger};

#[test]
fn decoder_matches_pynmea2_on_the_golden_stream() {
    let stream = std::fs::read(here().join("tests/golden/nmea_stream.bin")).unwrap();
    let want: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(here().join("tests/golden/nmea_expected.json")).unwrap()).unwrap();
    assert_eq!(want["trigger"], "gga");
    let mut d = NmeaDecoder::new(NmeaSettings { trigger: Trigger::Gga, ..Default::default() });
    let mut got: Vec<GnssSample> = Vec::new();
    // Fed in 37-byte pieces, as a serial line would deliver it.
    for c in stream.chunks(37) {
        d.push(0, c, &mut |s| got.push(s));
    }
    let samples = want["samples"].as_array().unwrap();
    assert_eq!(got.len(), samples.len());
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    for (k, (g, w)) in got.iter().zip(samples).enumerate() {
        assert!((g.lat_rad.to_degrees() - f(&w["lat_deg"])).abs() < 1e-9, "{k}: lat {} vs {}", g.lat_rad.to_degrees(), w["lat_deg"]);
        assert!((g.lon_rad.to_degrees() - f(&w["lon_deg"])).abs() < 1e-9, "{k}: lon");
        // Heights and HDOP are f32 in the nmea crate: 1e-3 m and 1e-5 are their resolution here.
        assert!((g.alt_m - f(&w["alt_m"])).abs() < 1e-3, "{k}: alt {} vs {}", g.alt_m, w["alt_m"]);
        assert!((g.hdop.unwrap() - f(&w["hdop"])).abs() < 1e-5, "{k}: hdop");
        assert!((g.h_acc_m.unwrap() - f(&w["h_acc_m"])).abs() < 1e-5, "{k}: h_acc");
        assert_eq!(u64::from(g.num_sats.unwrap()), w["num_sats"].as_u64().unwrap(), "{k}: sats");
        let fix: GnssFix = serde_json::from_value(w["fix"].clone()).unwrap();
        assert_eq!(g.fix, fix, "{k}: fix");
        match (&g.vel_ned_mps, w["vel_ned_mps"].as_array()) {
            (None, None) => {}
            (Some(v), Some(e)) => {
                for i in 0..3 {
                    assert!((v[i] - f(&e[i])).abs() < 1e-4, "{k}: vel {v:?} vs {e:?}");
                }
            }
            (a, b) => panic!("{k}: velocity {a:?} vs {b:?}"),
        }
        assert!(ecu::sample::Sample::Gnss(*g).is_finite());
    }
    let c = d.counters();
    let n = |key: &str| want["counts"][key].as_u64().unwrap();
    assert_eq!(c.samples, n("samples"));
    assert_eq!(c.bad_checksum, n("bad_checksum"));
    assert_eq!(c.framer.half, n("half"));
    assert_eq!(c.framer.noise_bytes, n("noise_bytes"));
    assert_eq!(c.unsupported, n("unsupported"));
    assert_eq!(c.invalid_fix, n("invalid_fix"));
    assert_eq!((c.malformed, c.implausible, c.incomplete, c.repeated, c.framer.overlong, c.framer.bad_chars), (0, 0, 0, 0, 0, 0), "{c:?}");
}
