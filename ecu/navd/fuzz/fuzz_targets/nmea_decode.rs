//! Any byte stream given to the NMEA decoder, cut into chunks anywhere, gives samples and counted drops,
//! never a panic; every sample is finite and in range; the framer accounts for every byte; and what the
//! decoder makes of the stream does not depend on where it was cut: the same epochs are completed (each
//! read gives at most one sample, the newest epoch it completes, the older ones being `superseded`), the
//! same drops are counted, and the newest epoch is the same sample.
#![no_main]

use libfuzzer_sys::fuzz_target;
use navd::nmea::NmeaDecoder;

fuzz_target!(|data: &[u8]| {
    // The first byte picks the chunk size, the rest is the stream.
    let Some((&cut, stream)) = data.split_first() else { return };
    let cut = usize::from(cut % 64) + 1;
    let mut whole = NmeaDecoder::default();
    let mut a = Vec::new();
    whole.push(0, stream, &mut |s| a.push(s));
    assert!(a.len() <= 1, "one read, one sample at most");
    let mut chunked = NmeaDecoder::default();
    let mut b = Vec::new();
    for c in stream.chunks(cut) {
        let before = b.len();
        // every read on one clock tick, so that no part ages out of its epoch's window in one case only
        chunked.push(0, c, &mut |s| b.push(s));
        assert!(b.len() - before <= 1);
    }
    let (cw, cc) = (whole.counters(), chunked.counters());
    assert_eq!(cw.samples + cw.superseded, cc.samples + cc.superseded, "the same epochs completed");
    let same_drops = |c: navd::nmea::NmeaCounters| navd::nmea::NmeaCounters { samples: 0, superseded: 0, ..c };
    assert_eq!(same_drops(cw), same_drops(cc));
    assert_eq!(cw.framer.bytes, stream.len() as u64);
    if let (Some(x), Some(y)) = (a.last(), b.last()) {
        assert_eq!(navd_sample_without_time(x), navd_sample_without_time(y), "the newest epoch");
    }
    assert!(b.windows(2).all(|w| w[1].t_ns > w[0].t_ns), "sample times strictly increase");
    for s in a.iter().chain(&b) {
        assert!(ecu::sample::Sample::Gnss(*s).is_finite());
        assert!(s.lat_rad.abs() <= std::f64::consts::FRAC_PI_2 && s.lon_rad.abs() <= std::f64::consts::PI);
        assert!(s.hdop.is_none_or(|h| h >= 0.0) && s.h_acc_m.is_none_or(|h| h >= 0.0));
    }
});

fn navd_sample_without_time(s: &ecu::sample::GnssSample) -> ecu::sample::GnssSample {
    ecu::sample::GnssSample { t_ns: 0, ..*s }
}
