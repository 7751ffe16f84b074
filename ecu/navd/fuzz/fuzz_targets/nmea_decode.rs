//! Any byte stream given to the NMEA decoder, cut into chunks anywhere, gives samples and counted drops,
//! never a panic; every sample is finite and in range; the framer accounts for every byte; and the result
//! does not depend on where the stream was cut.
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
    let mut chunked = NmeaDecoder::default();
    let mut b = Vec::new();
    for c in stream.chunks(cut) {
        chunked.push(0, c, &mut |s| b.push(s));
    }
    assert_eq!(a, b);
    assert_eq!(whole.counters(), chunked.counters());
    assert_eq!(whole.counters().framer.bytes, stream.len() as u64);
    for s in &a {
        assert!(ecu::sample::Sample::Gnss(*s).is_finite());
        assert!(s.lat_rad.abs() <= std::f64::consts::FRAC_PI_2 && s.lon_rad.abs() <= std::f64::consts::PI);
        assert!(s.hdop.is_none_or(|h| h >= 0.0) && s.h_acc_m.is_none_or(|h| h >= 0.0));
    }
});
