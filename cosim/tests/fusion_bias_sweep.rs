//! The fusion filter with its DEFAULT configuration survives the turn-on biases of a raw consumer MEMS
//! IMU (issue #19, item 1): a seeded sweep on the simulator over turn-on biases (gyro up to +-5 deg/s,
//! accelerometer up to +-80 mg per axis, the consumer datasheet ranges), start speed (still, 15 m/s,
//! 30 m/s), with and without wheel speeds + CAN yaw rate, with and without a (calibrated) magnetometer.
//!
//! Property (GNSS on throughout, 5 Hz simulated receiver, 1 Hz fed as in the benchmark): after
//! convergence (from `CONVERGE_S` after the first fix to the end) the horizontal position error never
//! exceeds `POS_SIGMAS` GNSS sigmas, and the largest horizontal velocity error stays below
//! `VEL_MAX_MPS` (a diverging filter is off by m/s to tens of m/s: 127 km/h on comma before). Printed
//! beside it for every case: the same drive (same seed, same noise) with zero turn-on biases, so the cost
//! of the biases shows. NOT asserted, because it fails: (1) against the filter's own velocity 1-sigma the
//! errors reach 4-14 sigma with AND without biases (the velocity over-confidence of docs/fusion.md,
//! "Consistency"); (2) the long form's held-out split, where two 30 m/s starts without wheels exceed the
//! position bound (docs/fusion.md "Turn-on biases"). Two known failures of before are in the short form
//! since they were fixed: the 30 m/s starts with corner biases (until the moving alignment waited for a
//! GNSS course rate) and, with the magnetometer enabled, the still starts with corner biases (until a
//! still levelling's tilt was coupled to the accelerometer bias and the magnetometer update's H took the
//! tilt: `fusion::turn_on`, `fusion::aiding::mag_update`). The GNSS horizontal sigma per axis is
//! hypot(white 0.8 m, bias 0.7 m) = 1.06 m (cosim::sim::GnssConfig::default()).
//!
//! Splits (issue #19, item 7): no filter value was chosen on either; the defaults come from datasheets
//! (docs/fusion.md, "Turn-on biases"). The "training" split is the MotionNode IMU (the simulator's
//! default grade) with seeds 1..; the held-out split is a noisier consumer grade (3x white noise, 3x bias
//! instability) with seeds 1001.. and its own bias draws. Both are reported separately.
//!
//! Reversing (issue #19, item 2): the `*_reversing_*` runs put a 10 s reverse at 3 m/s (from and to a
//! standstill) after the drive's stop, with the wheel speeds as magnitudes and no direction signal, so
//! the filter must infer the direction; the same bounds hold.
//!
//! The short form (one bias draw per case: 3 start speeds x wheels or not = 6 cases per split, each with
//! its zero-bias twin) always runs; the long form (8 draws per case, 48 runs per split) is `#[ignore]`:
//! `cargo test -p cosim --test fusion_bias_sweep -- --ignored --nocapture` (with the magnetometer long
//! forms).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use cosim::bench::{self, NavFactory, ecu_adapter::EcuFactory};
use cosim::drive::Drive;
use cosim::sim::{MagConfig, SimConfig, profile::Profile, profile::Segment, simulate};
use ecu::rng::Xoshiro256pp;

const DEG: f64 = std::f64::consts::PI / 180.0;
const G0: f64 = ecu::sample::STANDARD_GRAVITY_MPS2;
/// Turn-on bias ranges (consumer MEMS datasheets): gyro +-5 deg/s, accelerometer +-80 mg.
const GYRO_MAX_RADPS: f64 = 5.0 * DEG;
const ACCEL_MAX_MPS2: f64 = 0.080 * G0;
/// Convergence time after the first GNSS fix, s.
const CONVERGE_S: f64 = 60.0;
/// GNSS horizontal 1-sigma per axis (white and slow bias of the simulated receiver), m/s.
const GNSS_POS_SIGMA_M: f64 = 1.063;
/// "A few sigmas": the bounds asserted.
const POS_SIGMAS: f64 = 4.0;
const VEL_MAX_MPS: f64 = 1.0;

#[derive(Debug, Clone, Copy)]
struct Case {
    start_speed_mps: f64,
    wheels: bool,
    mag: bool,
    gyro_bias_radps: [f64; 3],
    accel_bias_mps2: [f64; 3],
    seed: u64,
    held_out: bool,
    /// A reverse manoeuvre after the stop, wheel speeds as magnitudes (no direction signal).
    reverse: bool,
}

#[derive(Debug, Clone, Copy)]
struct Outcome {
    pos_max_m: f64,
    vel_max_mps: f64,
    /// Largest velocity error in units of the filter's own horizontal velocity 1-sigma.
    vel_max_sigmas: f64,
    pos_rms_m: f64,
    vel_rms_mps: f64,
}

/// A drive of about 4 minutes: turns both ways, speed changes, a hill and a stop; starting still
/// (20 s) or at `v0` (the acceleration to it is simulated and then cut off, so the filter's first
/// sample is at speed). Speeds stay within 0..30 m/s.
fn profile(v0: f64, reverse: bool) -> (Profile, f64) {
    let mut p = Profile::thesis();
    p.name = format!("sweep-v{v0:.0}");
    let mut s = Vec::new();
    let cut = if v0 > 0.0 {
        s.push(Segment::accelerate(20.0, v0));
        20.0
    } else {
        s.push(Segment::still(20.0));
        s.push(Segment::accelerate(15.0, 15.0));
        0.0
    };
    let v = if v0 > 0.0 { v0 } else { 15.0 };
    s.push(Segment::cruise(20.0));
    s.push(Segment::turn(10.0, 90.0));
    s.push(Segment::brake(8.0, v * 0.5));
    s.push(Segment::turn(8.0, -120.0));
    s.push(Segment::accelerate(8.0, v * 0.5));
    s.extend(Profile::hill(5.0, 15.0, 3.0));
    s.push(Segment::turn(15.0, 60.0));
    s.push(Segment::cruise(25.0));
    s.push(Segment::turn(10.0, -45.0));
    s.push(Segment::brake(15.0, v));
    s.push(Segment::still(15.0));
    if reverse {
        // back 42 m, turning: 3 m/s for 10 s, reached and left through a standstill
        s.push(Segment::accelerate(4.0, -3.0));
        s.push(Segment::turn(10.0, -30.0));
        s.push(Segment::accelerate(4.0, 3.0));
        s.push(Segment::still(5.0));
    }
    s.push(Segment::accelerate(10.0, 10.0));
    s.push(Segment::turn(10.0, 90.0));
    s.push(Segment::cruise(20.0));
    p.segments = s;
    (p, cut)
}

fn uniform(r: &mut Xoshiro256pp, max: f64) -> f64 {
    (2.0 * r.uniform() - 1.0) * max
}

fn sim_config(c: &Case) -> SimConfig {
    let mut cfg = SimConfig::default();
    // the turn-on biases are set explicitly by the case (added to the samples), not drawn
    cfg.imu.gyro.turn_on_bias_sigma = [0.0; 3];
    cfg.imu.accel.turn_on_bias_sigma = [0.0; 3];
    if c.held_out {
        for t in [&mut cfg.imu.gyro, &mut cfg.imu.accel] {
            for k in 0..3 {
                t.white_psd[k] *= 3.0;
                t.bias_instability[k] *= 3.0;
            }
        }
    }
    if !c.wheels {
        cfg.wheels = None;
        cfg.yaw_rate = None;
    }
    if let Some(w) = cfg.wheels.as_mut() {
        w.direction_signal = !c.reverse;
    }
    // a calibrated magnetometer (no hard or soft iron) when present
    cfg.mag = c.mag.then(|| MagConfig { hard_iron_ut: [0.0; 3], soft_iron: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], ..MagConfig::default() });
    cfg
}

/// The drive of a case: simulated, turn-on biases added in the sensor frame, cut at the start speed.
fn drive(c: &Case) -> Drive {
    let (p, cut_s) = profile(c.start_speed_mps, c.reverse);
    let mut d = simulate(&p, &sim_config(c), c.seed);
    for s in &mut d.imu {
        for k in 0..3 {
            s.gyro_radps[k] += c.gyro_bias_radps[k];
            s.accel_mps2[k] += c.accel_bias_mps2[k];
        }
    }
    let t0 = (cut_s * 1e9) as i64;
    d.imu.retain(|s| s.t_ns >= t0);
    d.gnss.retain(|s| s.t_ns >= t0);
    d.wheels.retain(|s| s.t_ns >= t0);
    d.yaw_rate.retain(|s| s.t_ns >= t0);
    d.mag.retain(|s| s.t_ns >= t0);
    d.truth.retain(|s| s.t_ns >= t0);
    d
}

fn run(c: &Case) -> Outcome {
    let d = drive(c);
    let mut cfg = ecu::EstimatorConfig::default();
    if c.mag {
        cfg.fusion.mag.enabled = true;
        cfg.fusion.mag.declination_deg = MagConfig::default().declination_deg;
    }
    let factory = EcuFactory::new(ecu::EstimatorKind::FusionEkf, cfg).unwrap();
    let stream = bench::input_stream(&d);
    let truth_t: Vec<i64> = d.truth.iter().map(|t| t.t_ns).collect();
    let track = bench::replay(&factory as &dyn NavFactory, &d.meta, &stream, &truth_t, None, None).unwrap();
    let first_fix = stream.iter().find_map(|s| if let bench::Sample::Gnss(g) = s { Some(g.t_ns) } else { None }).unwrap();
    let from = first_fix + (CONVERGE_S * 1e9) as i64;
    let (mut pm, mut vm, mut ps, mut vs, mut n) = (0.0_f64, 0.0_f64, 0.0, 0.0, 0usize);
    let mut vsm = 0.0_f64;
    for (tr, e) in d.truth.iter().zip(&track) {
        if tr.t_ns < from {
            continue;
        }
        let e = e.as_ref().unwrap_or_else(|| panic!("{c:?}: no estimate at {} s", tr.t_ns as f64 * 1e-9));
        let (rm, rn) = cosim::geo::radii(tr.lat_deg.to_radians());
        let dn = (e.pos.lat_rad - tr.lat_deg.to_radians()) * (rm + tr.alt_m);
        let de = (e.pos.lon_rad - tr.lon_deg.to_radians()) * (rn + tr.alt_m) * tr.lat_deg.to_radians().cos();
        let v = tr.vel_ned_mps.unwrap();
        // velocity error in units of the filter's own horizontal 1-sigma (hypot of the N and E sigmas)
        let sv = e.vel_sigma_ned_mps.map_or(f64::NAN, |s| s.x.hypot(s.y));
        let dv = (e.vel_ned_mps.x - v[0]).hypot(e.vel_ned_mps.y - v[1]);
        vsm = vsm.max(dv / sv);
        let dp = dn.hypot(de);
        pm = pm.max(dp);
        vm = vm.max(dv);
        ps += dp * dp;
        vs += dv * dv;
        n += 1;
    }
    assert!(n > 500, "{c:?}: only {n} epochs after convergence");
    Outcome { pos_max_m: pm, vel_max_mps: vm, vel_max_sigmas: vsm, pos_rms_m: (ps / n as f64).sqrt(), vel_rms_mps: (vs / n as f64).sqrt() }
}

/// The cases of a split: every start speed x wheels x magnetometer, `draws` bias draws each. The first
/// draw of the first split puts every bias at a corner of the range (the largest offsets).
fn cases(held_out: bool, draws: usize, mag: bool, speeds: &[f64], reverse: bool) -> Vec<Case> {
    let mut r = Xoshiro256pp::seed(if held_out { 0x5eed_0001 } else { 0x5eed_0000 });
    let mut out = Vec::new();
    let mut seed = if held_out { 1001 } else { 1 };
    for k in 0..draws {
        for &v0 in &[0.0, 15.0, 30.0] {
            let skip = !speeds.contains(&v0);
            for &wheels in &[true, false] {
                {
                    let (g, a) = if k == 0 && !held_out {
                        // corners: signs by case, full range
                        let s = |b: bool| if b { 1.0 } else { -1.0 };
                        (
                            [s(wheels) * GYRO_MAX_RADPS, s(mag) * GYRO_MAX_RADPS, s(v0 > 10.0) * GYRO_MAX_RADPS],
                            [s(mag) * ACCEL_MAX_MPS2, s(!wheels) * ACCEL_MAX_MPS2, s(v0 < 20.0) * ACCEL_MAX_MPS2],
                        )
                    } else {
                        (
                            [0, 1, 2].map(|_| uniform(&mut r, GYRO_MAX_RADPS)),
                            [0, 1, 2].map(|_| uniform(&mut r, ACCEL_MAX_MPS2)),
                        )
                    };
                    if !skip {
                        out.push(Case { start_speed_mps: v0, wheels, mag, gyro_bias_radps: g, accel_bias_mps2: a, seed, held_out, reverse });
                    }
                    seed += 1;
                }
            }
        }
    }
    out
}

fn sweep(held_out: bool, draws: usize, mag: bool, speeds: &[f64]) {
    sweep_with(held_out, draws, mag, speeds, false);
}

fn sweep_with(held_out: bool, draws: usize, mag: bool, speeds: &[f64], reverse: bool) {
    let split = match (held_out, mag, reverse) {
        (false, false, false) => "training",
        (true, false, false) => "held-out",
        (false, true, false) => "training+mag",
        (true, true, false) => "held-out+mag",
        (false, _, true) => "training+reversing",
        (true, _, true) => "held-out+reversing",
    };
    let pos_lim = POS_SIGMAS * GNSS_POS_SIGMA_M;
    let mut worst = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut failures = Vec::new();
    let cs = cases(held_out, draws, mag, speeds, reverse);
    for c in &cs {
        let o = run(c);
        let base = run(&Case { gyro_bias_radps: [0.0; 3], accel_bias_mps2: [0.0; 3], ..*c });
        let vel_lim = VEL_MAX_MPS;
        eprintln!(
            "{split}: v0 {:>2.0} m/s wheels {:<5} mag {:<5} gyro bias [{:+.2}, {:+.2}, {:+.2}] deg/s accel bias [{:+.0}, {:+.0}, {:+.0}] mg: \
             pos max {:.2} m (rms {:.2}), vel max {:.3} m/s (rms {:.3}; {:.1} filter sigmas)",
            c.start_speed_mps,
            c.wheels,
            c.mag,
            c.gyro_bias_radps[0] / DEG,
            c.gyro_bias_radps[1] / DEG,
            c.gyro_bias_radps[2] / DEG,
            c.accel_bias_mps2[0] / G0 * 1e3,
            c.accel_bias_mps2[1] / G0 * 1e3,
            c.accel_bias_mps2[2] / G0 * 1e3,
            o.pos_max_m,
            o.pos_rms_m,
            o.vel_max_mps,
            o.vel_rms_mps,
            o.vel_max_sigmas
        );
        worst = (worst.0.max(o.pos_max_m), worst.1.max(o.vel_max_mps), worst.2.max(o.vel_max_sigmas));
        eprintln!(
            "    zero-bias baseline: pos max {:.2} m, vel max {:.3} m/s ({:.1} filter sigmas); with biases / without: pos {:.2}x, vel {:.2}x",
            base.pos_max_m,
            base.vel_max_mps,
            base.vel_max_sigmas,
            o.pos_max_m / base.pos_max_m,
            o.vel_max_mps / base.vel_max_mps
        );
        if o.pos_max_m > pos_lim || o.vel_max_mps > vel_lim {
            failures.push(format!("{c:?}: pos max {:.2} m, vel max {:.3} m/s (bound {vel_lim:.3})", o.pos_max_m, o.vel_max_mps));
        }
    }
    eprintln!(
        "{split}: {} runs, worst position error {:.2} m (bound {pos_lim:.2} m = {POS_SIGMAS} GNSS sigmas), worst velocity error \
         {:.3} m/s, worst {:.1} filter velocity sigmas (not asserted), {} over a bound",
        cs.len(),
        worst.0,
        worst.1,
        worst.2,
        failures.len()
    );
    assert!(failures.is_empty(), "{split}: {} of {} runs diverge:\n{}", failures.len(), cs.len(), failures.join("\n"));
}

const ALL_SPEEDS: [f64; 3] = [0.0, 15.0, 30.0];

#[test]
fn no_divergence_training_split_short() {
    // the 30 m/s starts with corner biases diverged until the moving alignment waited for a course rate
    // (docs/fusion.md, "Turn-on biases")
    sweep(false, 1, false, &ALL_SPEEDS);
}

#[test]
fn no_divergence_held_out_split_short() {
    sweep(true, 1, false, &ALL_SPEEDS);
}

#[test]
#[ignore = "long form: 8 bias draws per case, 48 runs per split (+ the zero-bias baselines)"]
fn no_divergence_training_split_long() {
    sweep(false, 8, false, &ALL_SPEEDS);
}

#[test]
#[ignore = "long form: 8 bias draws per case, 48 runs per split (+ the zero-bias baselines)"]
fn no_divergence_held_out_split_long() {
    sweep(true, 8, false, &ALL_SPEEDS);
}

#[test]
fn no_divergence_training_split_magnetometer_short() {
    sweep(false, 1, true, &ALL_SPEEDS);
}

#[test]
fn no_divergence_held_out_split_magnetometer_short() {
    sweep(true, 1, true, &ALL_SPEEDS);
}

#[test]
#[ignore = "long form: 8 bias draws per case with the magnetometer, training split"]
fn no_divergence_training_split_magnetometer_long() {
    sweep(false, 8, true, &ALL_SPEEDS);
}

#[test]
#[ignore = "long form: 8 bias draws per case with the magnetometer, held-out split"]
fn no_divergence_held_out_split_magnetometer_long() {
    sweep(true, 8, true, &ALL_SPEEDS);
}

#[test]
fn no_divergence_training_split_reversing_short() {
    sweep_with(false, 1, false, &ALL_SPEEDS, true);
}

#[test]
fn no_divergence_held_out_split_reversing_short() {
    sweep_with(true, 1, false, &[0.0], true);
}

#[test]
#[ignore = "long form: 8 bias draws per case with the reverse manoeuvre, both splits"]
fn no_divergence_reversing_long() {
    sweep_with(false, 8, false, &ALL_SPEEDS, true);
    sweep_with(true, 8, false, &ALL_SPEEDS, true);
}
