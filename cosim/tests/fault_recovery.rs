//! The fusion filter recovers from faults that once locked it out of its own aiding (found by navd's
//! soak, `ecu/navd/scripts/soak.sh`, where the estimated speed reached 344 m/s on a drive whose fastest
//! is 16.8 m/s). On the simulator's default drive (590 s) with wheels, default configuration:
//!
//! - **A state that left its odometer, in a GNSS outage.** Once the speed error is far beyond the state's
//!   sigma (the soak: a filter aligned one second before an outage, then an all-sensor silence), every
//!   odometer innovation is beyond the gate, and nothing else measures the along-track speed in an outage.
//!   `wheels.gated_reset_count` consecutive gated odometer updates inflate the velocity variance (as the
//!   NHC's rule does). Made here by 10 s of silent wheels with the accelerometer 0.5 m/s^2 off meanwhile:
//!   asserted, the speed error is under 1 m/s from 5 s after and to the outage's end; without the rule
//!   (count out of reach) it is not.
//! - **A reset to GNSS whose fix carries a damaged velocity.** The sensor bus has no CRC: a bit flip in a
//!   receiver velocity reaches the filter as a value. A glitch reset takes the fix without a gate; the
//!   velocity is taken only when plausible (agrees with the wheels, a change a car can make since the
//!   previous fix): asserted, a reset on a fix whose north velocity is 131 m/s off keeps the state's
//!   speed within 1 m/s of the truth and counts the refusal.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench;
use cosim::sim::{Profile, SimConfig, simulate};
use ecu::Estimator;
use ecu::sample::Sample;

/// The default drive's truth speed at each stream sample's time, and the stream.
fn drive() -> (Vec<Sample>, Vec<(i64, f64)>) {
    let d = simulate(&Profile::default_drive(), &SimConfig::default(), 7);
    let truth = d.truth.iter().map(|t| (t.t_ns, t.vel_ned_mps.map_or(0.0, |v| v[0].hypot(v[1])))).collect();
    (bench::input_stream(&d), truth)
}

fn truth_at(truth: &[(i64, f64)], t: i64) -> f64 {
    let k = truth.partition_point(|(tt, _)| *tt <= t).saturating_sub(1);
    truth[k].1
}

/// The first time after `after_ns` at which the moving car's speed changes by more than 3 m/s over 2 s
/// and it is still moving 20 s later.
fn speed_change(truth: &[(i64, f64)], after_ns: i64) -> i64 {
    truth
        .iter()
        .find(|(t, v)| {
            *t > after_ns && *v > 3.0 && (truth_at(truth, t + 2_000_000_000) - v).abs() > 3.0 && truth_at(truth, t + 20_000_000_000) > 3.0
        })
        .expect("the default drive changes speed")
        .0
}

/// Largest speed error from `from_ns` to `to_ns`, m/s.
fn run(stream: &[Sample], truth: &[(i64, f64)], cfg: ecu::EstimatorConfig, from_ns: i64, to_ns: i64) -> (f64, ecu::fusion::FusionStats) {
    let mut f = ecu::fusion::FusionEkf::new(cfg.fusion, cfg.common);
    let mut worst: f64 = 0.0;
    for s in stream {
        let _ = f.process(s);
        if matches!(s, Sample::Imu(_)) && (from_ns..to_ns).contains(&s.t_ns()) {
            let err = (f.estimate().speed_mps - truth_at(truth, s.t_ns())).abs();
            worst = worst.max(err);
        }
    }
    (worst, *f.stats())
}

#[test]
fn the_odometer_is_taken_again_after_the_state_left_it() {
    let (stream, truth) = drive();
    let t0 = stream[0].t_ns();
    // 20 s into a 60 s outage, as the car changes speed, the wheels fall silent for 10 s and the
    // accelerometer reads 0.5 m/s^2 more along x meanwhile (a fault the filter has no model for): the
    // state leaves the wheels' speed by about 5 m/s, far beyond its own sigma
    let t = speed_change(&truth, t0 + 150_000_000_000);
    let (s0, s1) = (t, t + 10_000_000_000);
    let (o0, o1) = (t - 20_000_000_000, t + 40_000_000_000);
    let faulted: Vec<Sample> = stream
        .iter()
        .filter(|s| match s {
            Sample::WheelSpeed(w) => !(s0..s1).contains(&w.t_ns),
            Sample::VehicleSpeed(w) => !(s0..s1).contains(&w.t_ns),
            Sample::Gnss(g) => !(o0..o1).contains(&g.t_ns),
            _ => true,
        })
        .map(|s| match s {
            Sample::Imu(i) if (s0..s1).contains(&i.t_ns) => {
                let mut i = *i;
                i.accel_frd_mps2[0] += 0.5;
                Sample::Imu(i)
            }
            s => *s,
        })
        .collect();
    let from = s1 + 5_000_000_000;
    let (with, st) = run(&faulted, &truth, ecu::EstimatorConfig::default(), from, o1);
    let mut cfg = ecu::EstimatorConfig::default();
    cfg.fusion.wheels.gated_reset_count = u32::MAX;
    let (without, _) = run(&faulted, &truth, cfg, from, o1);
    eprintln!(
        "wheels silent and accelerometer off by 0.5 m/s^2 for 10 s at {:.1} s in an outage: largest speed error from 5 s after {with:.2} m/s ({} odometer resets), {without:.2} m/s without the rule",
        (s0 - t0) as f64 * 1e-9,
        st.wheel_resets
    );
    assert!(with < 1.0, "speed error {with:.2} m/s");
    assert!(st.wheel_resets >= 1);
    assert!(without > 2.0 * with.max(0.5), "the case does not need the rule: {without:.2} m/s without it");
}

#[test]
fn a_reset_does_not_take_a_damaged_receiver_velocity() {
    let (stream, truth) = drive();
    let t0 = stream[0].t_ns();
    let cfg = ecu::EstimatorConfig::default();
    let n = cfg.fusion.gnss.glitch_reset_count as usize;
    // positions 0.01 deg off for `n` fixes after 120 s (a reset on the n-th), the n-th's velocity damaged
    let gnss_t: Vec<i64> = stream.iter().filter_map(|s| if let Sample::Gnss(g) = s { Some(g.t_ns) } else { None }).filter(|t| *t > t0 + 120_000_000_000).take(n).collect();
    let faulted: Vec<Sample> = stream
        .iter()
        .map(|s| match s {
            Sample::Gnss(g) if gnss_t.contains(&g.t_ns) => {
                let mut g = *g;
                g.lat_rad += 0.01f64.to_radians();
                if g.t_ns == *gnss_t.last().unwrap() {
                    g.vel_ned_mps = g.vel_ned_mps.map(|v| [v[0] - 131.0, v[1], v[2]]);
                }
                Sample::Gnss(g)
            }
            s => *s,
        })
        .collect();
    let reset_ns = *gnss_t.last().unwrap();
    let (worst, st) = run(&faulted, &truth, cfg, reset_ns, reset_ns + 10_000_000_000);
    eprintln!("reset at {:.0} s on a damaged velocity: largest speed error in the 10 s after {worst:.2} m/s, resets {}, velocities refused {}", (reset_ns - t0) as f64 * 1e-9, st.glitch_resets, st.reset_velocity_refused);
    assert!(st.glitch_resets >= 1 && st.reset_velocity_refused >= 1, "{st:?}");
    assert!(worst < 1.0, "speed error {worst:.2} m/s");
}
