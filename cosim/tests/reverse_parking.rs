//! Reversing and parking (issue #19, item 2) on the simulator with the fusion filter's DEFAULT
//! configuration: `Profile::parking` (drive in, a 45 s / 82 m reverse into a bay, a three-point turn,
//! drive out) with a GNSS outage over the whole reverse, so only the IMU and the wheels carry it.
//!
//! Three ways the wheel speeds reach the filter, same seed and noise:
//! - `given`: the car has a direction signal (the simulator's `direction_signal`, speeds signed);
//! - `inferred`: magnitudes only, the filter infers the direction (`fusion.reverse.infer`, default);
//! - `old`: magnitudes only, taken as forward (`fusion.reverse.infer = false`, the behaviour before).
//!
//! Asserted for `given` and `inferred`: the distance over the reverse within 2 % of the truth, the
//! position error at the end of the outage within 3 m, no GNSS glitch reset, no NHC reset, and the
//! heading never more than 20 deg off after alignment (a heading taken from a reversing course would be
//! 180 deg off). Printed for all three, so the cost of the old behaviour shows.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench;
use cosim::sim::{Profile, Segment, SimConfig, Window, simulate};
use ecu::Estimator;

#[derive(Debug, Clone, Copy)]
struct Outcome {
    /// Estimated minus true distance over the reverse window, m, and the true distance.
    dist_err_m: f64,
    true_dist_m: f64,
    /// Horizontal position error at the end of the outage, m, and its maximum over the drive.
    pos_end_m: f64,
    pos_max_m: f64,
    /// Largest heading error where the filter's heading 1-sigma is under 10 deg, deg.
    heading_max_deg: f64,
    glitch_resets: u64,
    nhc_resets: u64,
    reverse_updates: u64,
    course_refused: u64,
}

fn wrap_deg(x: f64) -> f64 {
    (x + 180.0).rem_euclid(360.0) - 180.0
}

/// Runs `profile` with GNSS off over `outage` (s); `signal`: the car has a direction signal.
fn run(profile: &Profile, outage: (f64, f64), signal: bool, infer: bool, seed: u64) -> Outcome {
    let mut sc = SimConfig::default();
    sc.gnss.outages = vec![Window { start_s: outage.0, end_s: outage.1 }];
    if let Some(w) = sc.wheels.as_mut() {
        w.direction_signal = signal;
    }
    let d = simulate(profile, &sc, seed);
    let mut cfg = ecu::EstimatorConfig::default();
    cfg.fusion.reverse.infer = infer;
    let mut f = ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common);
    let stream = bench::input_stream(&d);
    let (w0, w1) = ((outage.0 * 1e9) as i64, (outage.1 * 1e9) as i64);
    let (mut ti, mut dist_true, mut d0, mut d1) = (0usize, 0.0, None, None);
    let (mut pos_end, mut pos_max, mut hmax) = (f64::NAN, 0.0_f64, 0.0_f64);
    for s in &stream {
        let e = *s;
        let _ = f.process(&e);
        if !matches!(e, ecu::Sample::Imu(_)) {
            continue;
        }
        while ti < d.truth.len() && d.truth[ti].t_ns <= e.t_ns() {
            let tr = &d.truth[ti];
            let est = f.estimate();
            if ti > 0 && tr.t_ns > w0 && tr.t_ns <= w1 {
                let p = &d.truth[ti - 1];
                let (rm, rn) = cosim::geo::radii(tr.lat_deg.to_radians());
                let dn = (tr.lat_deg - p.lat_deg).to_radians() * rm;
                let de = (tr.lon_deg - p.lon_deg).to_radians() * rn * tr.lat_deg.to_radians().cos();
                dist_true += dn.hypot(de);
            }
            if tr.t_ns >= w0 && d0.is_none() {
                d0 = Some(est.distance_m);
            }
            if tr.t_ns >= w1 && d1.is_none() {
                d1 = Some(est.distance_m);
            }
            if let Some(ecu::geodesy::Geodetic { lat_rad: la, lon_rad: lo, .. }) = est.lat_lon_alt {
                let (rm, rn) = cosim::geo::radii(tr.lat_deg.to_radians());
                let dn = (la - tr.lat_deg.to_radians()) * rm;
                let de = (lo - tr.lon_deg.to_radians()) * rn * tr.lat_deg.to_radians().cos();
                let dp = dn.hypot(de);
                pos_max = pos_max.max(dp);
                if tr.t_ns <= w1 {
                    pos_end = dp;
                }
                // where the filter claims to know its heading (1-sigma under 10 deg)
                if est.std.heading_rad.is_some_and(|s| s < 10f64.to_radians()) {
                    let h = tr.heading_deg.unwrap();
                    hmax = hmax.max(wrap_deg(est.heading_rad.to_degrees() - h).abs());
                }
            }
            ti += 1;
        }
    }
    let st = f.stats();
    Outcome {
        dist_err_m: d1.unwrap_or(0.0) - d0.unwrap_or(0.0) - dist_true,
        true_dist_m: dist_true,
        pos_end_m: pos_end,
        pos_max_m: pos_max,
        heading_max_deg: hmax,
        glitch_resets: st.glitch_resets,
        nhc_resets: st.nhc_resets,
        reverse_updates: st.reverse_odometer_updates,
        course_refused: st.course_refused_reversing,
    }
}

fn report(name: &str, o: &Outcome) {
    eprintln!(
        "{name:<9}: distance over the reverse {:+.2} m of {:.1} m ({:+.2} %), position error at the outage's end {:.2} m \
         (max over the drive {:.2} m), heading error max {:.1} deg, glitch resets {}, NHC resets {}, reversing odometer \
         updates {}, courses refused {}",
        o.dist_err_m,
        o.true_dist_m,
        100.0 * o.dist_err_m / o.true_dist_m,
        o.pos_end_m,
        o.pos_max_m,
        o.heading_max_deg,
        o.glitch_resets,
        o.nhc_resets,
        o.reverse_updates,
        o.course_refused
    );
}

fn assert_keeps(name: &str, o: &Outcome) {
    assert!(o.dist_err_m.abs() < 0.02 * o.true_dist_m, "{name}: distance {o:?}");
    assert!(o.pos_end_m < 3.0, "{name}: position error at the end of the outage {o:?}");
    assert_eq!((o.glitch_resets, o.nhc_resets), (0, 0), "{name}: a divergence reset {o:?}");
    assert!(o.heading_max_deg < 20.0, "{name}: heading {o:?}");
    assert!(o.reverse_updates > 100, "{name}: the odometer did not run while reversing {o:?}");
}

#[test]
fn a_long_reverse_in_an_outage_keeps_the_odometer() {
    let p = Profile::parking();
    let (a, b) = Profile::reverse_window_s();
    let w = (a - 1.0, b + 2.0);
    let given = run(&p, w, true, true, 7);
    let inferred = run(&p, w, false, true, 7);
    let old = run(&p, w, false, false, 7);
    report("given", &given);
    report("inferred", &inferred);
    report("old", &old);
    assert_keeps("given", &given);
    assert_keeps("inferred", &inferred);
    // what the old behaviour (magnitudes taken as forward) gets wrong, measured at seed 7: +5.32 m
    // (+6.5 %) over the 82 m reverse, 105 m off at the outage's end, a glitch reset
    assert!(old.dist_err_m > 0.04 * old.true_dist_m, "old: the reverse distance is no longer overcounted {old:?}");
    assert!(old.pos_end_m > 30.0, "old: the outage no longer ends far off {old:?}");
    assert!(old.glitch_resets + old.nhc_resets > 0, "old: no divergence reset any more {old:?}");
}

/// Reversing out of a parking space at the start, before the heading is known: the GNSS course then is
/// 180 deg from the heading; it must not align the filter (GNSS on throughout).
#[test]
fn no_heading_from_a_reversing_course() {
    let mut p = Profile::parking();
    p.segments = vec![
        Segment::still(20.0),
        Segment::accelerate(4.0, -4.0),
        Segment::cruise(20.0),
        Segment::accelerate(4.0, 4.0),
        Segment::still(3.0),
        Segment::accelerate(6.0, 8.0),
        Segment::turn(8.0, 60.0),
        Segment::cruise(30.0),
    ];
    let never = (1.0e6, 1.0e6 + 1.0);
    for (name, signal) in [("given", true), ("inferred", false)] {
        let o = run(&p, never, signal, true, 11);
        report(name, &o);
        assert!(o.course_refused > 0, "{name}: the reversing course was not refused {o:?}");
        assert!(o.heading_max_deg < 20.0, "{name}: heading {o:?}");
    }
    // the old behaviour (magnitudes taken as forward) aligns from the reversing course: 180 deg off
    let old = run(&p, never, false, false, 11);
    report("old", &old);
    assert!(old.heading_max_deg > 150.0, "the test drive no longer shows the 180 deg alignment {old:?}");
}
