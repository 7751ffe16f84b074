#![allow(clippy::unwrap_used, clippy::expect_used)]

use ecu::estimate::{Estimate, EstimateStd, Mode};

use super::map::{self, EpochView, Limiter, N, Signal, VssRelease, VssValue};
use super::{VssConfig, VssOut};

/// 2023-11-14T22:13:20.123456789Z.
const T: i64 = 1_700_000_000_123_456_789;

fn estimate() -> Estimate {
    Estimate {
        t_ns: T,
        mode: Mode::GnssAided,
        lat_lon_alt: Some(ecu::geodesy::Geodetic::from_deg(48.137, 11.575, 519.25)),
        speed_mps: 10.0,
        heading_rad: 270.0_f64.to_radians(),
        std: EstimateStd { heading_rad: Some(0.01), pos_ned_m: Some([3.0, 4.0, 2.5]), ..EstimateStd::default() },
        // braking at 2 m/s^2 in a right turn (centripetal +1.5 m/s^2 on FRD y), 0.1 m/s^2 down
        accel_frd_mps2: Some([-2.0, 1.5, 0.1]),
        ..Estimate::default()
    }
}

fn view(e: &Estimate, yaw: Option<f64>, dist: f64) -> EpochView<'_> {
    EpochView { t_ns: e.t_ns, utc_ns: e.t_ns, estimate: e, yaw_rate_radps: yaw, rate_frd_radps: yaw.map(|r| [0.02, 0.03, r]), gnss_fix: None, total_distance_m: dist }
}

/// [`view`] with a live receiver's 3-D fix: every signal has a value.
fn full_view(e: &Estimate, yaw: Option<f64>, dist: f64) -> EpochView<'_> {
    EpochView { gnss_fix: Some(ecu::sample::GnssFix::Fix3d), ..view(e, yaw, dist) }
}

fn get(v: &[Option<VssValue>; N], s: Signal) -> Option<&VssValue> {
    v[s as usize].as_ref()
}

fn f64_of(v: Option<&VssValue>) -> f64 {
    match v {
        Some(VssValue::Double(x)) => *x,
        Some(VssValue::Float(x)) => f64::from(*x),
        Some(VssValue::Uint32(x)) => f64::from(*x),
        other => panic!("not a number: {other:?}"),
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn units_and_signs_are_the_releases() {
    let e = estimate();
    let v = map::map(&full_view(&e, Some(0.1), 12_345.6), VssRelease::V4_0, true);
    assert!(close(f64_of(get(&v, Signal::Latitude)), 48.137, 1e-12));
    assert!(close(f64_of(get(&v, Signal::Longitude)), 11.575, 1e-12));
    assert!(close(f64_of(get(&v, Signal::Altitude)), 519.25, 1e-12));
    assert!(close(f64_of(get(&v, Signal::Heading)), 270.0, 1e-9));
    assert!(close(f64_of(get(&v, Signal::HorizontalAccuracy)), 5.0, 1e-12), "sqrt(3^2 + 4^2)");
    assert!(close(f64_of(get(&v, Signal::VerticalAccuracy)), 2.5, 1e-12));
    assert!(close(f64_of(get(&v, Signal::Speed)), 36.0, 1e-5), "10 m/s is 36 km/h");
    assert!(close(f64_of(get(&v, Signal::TraveledDistance)), 12.3456, 1e-5), "km in VSS 4.0");
    // A right turn is a positive FRD z rate and a negative ISO 8855 (z up) yaw rate.
    assert!(close(f64_of(get(&v, Signal::Yaw)), -0.1_f64.to_degrees(), 1e-4));
    assert_eq!(get(&v, Signal::Timestamp), Some(&VssValue::Str("2023-11-14T22:13:20.123Z".into())));
    // ISO 8855: braking is negative longitudinal, a right turn negative lateral (y left), down negative vertical.
    assert!(close(f64_of(get(&v, Signal::AccelLongitudinal)), -2.0, 1e-6));
    assert!(close(f64_of(get(&v, Signal::AccelLateral)), -1.5, 1e-6));
    assert!(close(f64_of(get(&v, Signal::AccelVertical)), -0.1, 1e-6));
    assert_eq!(Signal::AccelLateral.unit(VssRelease::V6_0), Some("m/s^2"));
    // Roll about x forward (FRD and ISO 8855 agree); pitch: nose up is a positive rate about FRD y (right)
    // and a negative one about ISO 8855 y (left), where positive pitch is nose down.
    assert!(close(f64_of(get(&v, Signal::Roll)), 0.02_f64.to_degrees(), 1e-4));
    assert!(close(f64_of(get(&v, Signal::Pitch)), -0.03_f64.to_degrees(), 1e-4));
    for s in Signal::ALL {
        let ok = matches!(
            (s.datatype(VssRelease::V4_0), get(&v, s)),
            (map::DataType::Double, Some(VssValue::Double(_)))
                | (map::DataType::Float, Some(VssValue::Float(_)))
                | (map::DataType::String, Some(VssValue::Str(_)))
        );
        assert!(ok, "{} carries its datatype", s.path());
    }
    let v6 = map::map(&view(&e, Some(0.1), 12_345.6), VssRelease::V6_0, true);
    assert_eq!(get(&v6, Signal::TraveledDistance), Some(&VssValue::Uint32(12_345)), "whole metres in VSS 6.0");
    assert_eq!(Signal::TraveledDistance.unit(VssRelease::V6_0), Some("m"));
    assert_eq!(Signal::TraveledDistance.unit(VssRelease::V5_1), Some("km"));
}

#[test]
fn unknown_values_are_not_published() {
    let mut e = estimate();
    e.mode = Mode::Aligning;
    let v = map::map(&view(&e, Some(0.1), 50.0), VssRelease::V4_0, true);
    let present: Vec<&str> = Signal::ALL.iter().filter(|s| v[**s as usize].is_some()).map(|s| s.path()).collect();
    assert_eq!(present, ["Vehicle.TraveledDistance"], "aligning: only the odometer");

    let mut e = estimate();
    e.lat_lon_alt = None;
    e.std = EstimateStd::default();
    e.speed_mps = f64::NAN;
    e.accel_frd_mps2 = Some([f64::NAN, 0.0, 0.0]);
    let v = map::map(&view(&e, None, f64::NAN), VssRelease::V4_0, true);
    assert!(v.iter().all(Option::is_none), "no position, no heading state, NaN speed, no live yaw source, NaN distance, a NaN acceleration: {v:?}");

    // No GNSS update yet, or a boot clock: no timestamp, but the position (dead reckoning from a
    // configured reference) is still sent.
    let e = estimate();
    assert!(get(&map::map(&view(&e, None, 0.0), VssRelease::V4_0, false), Signal::Timestamp).is_none());
    let mut e = estimate();
    e.t_ns = 5_000_000_000;
    let v = map::map(&view(&e, None, 0.0), VssRelease::V4_0, true);
    assert!(get(&v, Signal::Timestamp).is_none() && get(&v, Signal::Latitude).is_some());
}

#[test]
fn the_fix_type_is_the_receivers_in_the_releases_allowed_words() {
    use ecu::sample::GnssFix;
    let e = estimate();
    let mut v = view(&e, None, 0.0);
    for (f, want) in [(GnssFix::Fix3d, "THREE_D"), (GnssFix::RtkFixed, "THREE_D_GROUND_BASED_AUGMENTATION"), (GnssFix::None, "NONE")] {
        v.gnss_fix = Some(f);
        assert_eq!(get(&map::map(&v, VssRelease::V6_0, true), Signal::FixType), Some(&VssValue::Str(want.into())));
    }
    // The receiver's state is published while the filter aligns too; without a GNSS input, nothing.
    let mut e = estimate();
    e.mode = Mode::Aligning;
    let mut v = view(&e, Some(0.1), 0.0);
    v.gnss_fix = Some(GnssFix::Fix2d);
    let out = map::map(&v, VssRelease::V4_0, true);
    assert_eq!(get(&out, Signal::FixType), Some(&VssValue::Str("TWO_D".into())));
    assert!(get(&out, Signal::Roll).is_none(), "no rates while aligning");
    v.gnss_fix = None;
    assert!(get(&map::map(&v, VssRelease::V4_0, true), Signal::FixType).is_none());
}

#[test]
fn heading_wraps_into_0_360() {
    let mut e = estimate();
    e.heading_rad = -1e-15;
    let h = f64_of(get(&map::map(&view(&e, None, 0.0), VssRelease::V4_0, true), Signal::Heading));
    assert!((0.0..360.0).contains(&h), "{h}");
    e.heading_rad = 7.0;
    let h = f64_of(get(&map::map(&view(&e, None, 0.0), VssRelease::V4_0, true), Signal::Heading));
    assert!(close(h, (7.0 - std::f64::consts::TAU).to_degrees(), 1e-9));
}

#[test]
fn each_signal_keeps_its_own_rate() {
    let mut rates = [1.0; N];
    rates[Signal::Speed as usize] = 5.0;
    let mut lim = Limiter::new(rates);
    let e = estimate();
    let mut count = [0u32; N];
    // 10 s of 10 Hz epochs from a whole second (a start between two periods adds one at the start).
    for k in 0..100i64 {
        let mut v = map::map(&view(&e, Some(0.0), 1.0), VssRelease::V4_0, true);
        lim.filter(1_700_000_000_000_000_000 + k * 100_000_000, &mut v);
        for (c, x) in count.iter_mut().zip(&v) {
            *c += u32::from(x.is_some());
        }
    }
    assert_eq!(count[Signal::Speed as usize], 50);
    assert_eq!(count[Signal::Latitude as usize], 10);
    assert_eq!(count[Signal::Yaw as usize], 10);
}

fn cfg(text: &str) -> Result<VssConfig, String> {
    let c: VssConfig = toml::from_str(text).map_err(|e| e.to_string())?;
    c.validate(10.0).map_err(|e| e.to_string())?;
    Ok(c)
}

#[test]
fn config_is_checked_and_names_the_key() {
    let c = cfg("release = \"4.0\"").unwrap();
    assert_eq!(c.broker, "http://127.0.0.1:55555");
    assert_eq!(c.rates_hz(), [1.0; N]);
    assert!(cfg("").unwrap_err().contains("release"), "the release is required");
    assert!(cfg("release = \"3.0\"").is_err());
    assert!(cfg("release = \"4.0\"\nspeed = 1").unwrap_err().contains("unknown field"));
    assert!(cfg("release = \"4.0\"\nbroker = \"https://x:1\"").unwrap_err().contains("vss.broker"));
    assert!(cfg("release = \"4.0\"\nrate_hz = 20.0").unwrap_err().contains("vss.rate_hz"));
    let e = cfg("release = \"4.0\"\nrates = { \"Vehicle.Powertrain.Range\" = 1.0 }").unwrap_err();
    assert!(e.contains("does not publish"), "{e}");
    let c = cfg("release = \"6.0\"\nrates = { \"Vehicle.Speed\" = 10.0 }").unwrap();
    assert_eq!(c.rates_hz()[Signal::Speed as usize], 10.0);
    assert!(c.describe().contains("VSS 6.0") && c.describe().contains("Vehicle.Speed at 10 Hz"));
}

#[test]
fn the_whole_config_carries_the_section() {
    let base = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config");
    let demo = std::fs::read_to_string(base.join("demo.toml")).unwrap();
    let c = crate::config::Config::from_toml(&format!("{demo}\n[vss]\nrelease = \"4.0\"\n"), &base).unwrap();
    assert_eq!(c.vss.unwrap().release, VssRelease::V4_0);
    assert!(crate::config::Config::from_toml(&demo, &base).unwrap().vss.is_none(), "off by default");
    let e = crate::config::Config::from_toml(&format!("{demo}\n[vss]\nrelease = \"4.0\"\nrate_hz = 0.0\n"), &base).unwrap_err();
    assert!(e.to_string().contains("vss.rate_hz"), "{e}");
}

#[test]
fn newest_value_wins_while_the_task_is_behind() {
    let c = cfg("release = \"4.0\"\nrate_hz = 10.0").unwrap();
    let mut out = VssOut::detached(&c, 10.0).unwrap();
    let mut e = estimate();
    for k in 0..5i64 {
        e.t_ns = T + k * 100_000_000;
        e.speed_mps = k as f64;
        out.on_view(&full_view(&e, Some(0.0), 1.0));
    }
    let pending = out.take_pending();
    assert_eq!(pending.len(), N, "one entry per signal, however many epochs");
    let (_, t, v) = pending.iter().find(|(s, _, _)| *s == Signal::Speed).unwrap();
    assert_eq!(*t, T + 400_000_000);
    assert!(close(f64_of(Some(v)), 4.0 * 3.6, 1e-5));
    let c = out.counters();
    assert_eq!((c.epochs, c.queued, c.overwritten), (5, 5 * N as u64, 4 * N as u64));
    assert!(out.take_pending().is_empty());
}

#[test]
fn timestamp_to_proto() {
    let t = super::proto::Timestamp::from_ns(-1);
    assert_eq!((t.seconds, t.nanos), (-1, 999_999_999));
    let t = super::proto::Timestamp::from_ns(T);
    assert_eq!((t.seconds, t.nanos), (1_700_000_000, 123_456_789));
}

#[test]
fn event_records_queue_in_order_numbered_and_a_full_queue_drops_the_oldest() {
    use super::EventSignal;
    use ecu::events::{Event, EventKind};
    let ev = |k: i64| Event { kind: EventKind::HarshCornering, start_ns: T + k, end_ns: Some(T + k + 1), peak_mps2: Some(k as f64), direction_rad: Some(0.0), speed_at_start_mps: 1.0 };
    // off by default: nothing queued
    let mut off = VssOut::detached(&cfg("release = \"6.0\"").unwrap(), 10.0).unwrap();
    off.on_events([ev(0)].iter(), T, T);
    assert!(off.take_events().is_empty());
    let mut out = VssOut::detached(&cfg("release = \"6.0\"\nevents = true").unwrap(), 10.0).unwrap();
    let e = estimate();
    out.on_view(&full_view(&e, Some(0.0), 1.0));
    let n = super::EVENT_QUEUE as i64 + 3;
    let all: Vec<Event> = (0..n).map(ev).collect();
    out.on_events(all[..2].iter(), T, T);
    out.on_events(all[2..].iter(), T, T);
    let q = out.take_events();
    assert_eq!(q.len(), super::EVENT_QUEUE, "bounded");
    let count = |r: &super::EventRecord| match &r.values[EventSignal::Count as usize] {
        Some(VssValue::Uint32(c)) => *c,
        other => panic!("{other:?}"),
    };
    // the three oldest were dropped: Count starts at 4 and steps by one, the peaks follow in order
    assert_eq!(count(&q[0]), 4);
    assert!(q.windows(2).all(|w| count(&w[1]) == count(&w[0]) + 1));
    assert_eq!(q[0].values[EventSignal::Peak as usize], Some(VssValue::Float(3.0)));
    let c = out.counters();
    assert_eq!((c.events_queued, c.events_dropped), (n as u64, 3));
    // a GNSS-aided epoch was seen and T is a UTC: the times are there
    assert!(q[0].values[EventSignal::StartTime as usize].is_some());
}
