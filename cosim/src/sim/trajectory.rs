//! The true trajectory of a motion profile on WGS-84, and the ideal IMU signals consistent with it.
//!
//! Vehicle model: a car on a road, no side slip, no roll: velocity along the road, body pitch = road
//! grade `theta` plus the suspension's squat and dive `kappa a` (`TrajConfig::squat_rad_per_mps2`, 0 = a
//! rigid body: velocity along the body x axis), heading `psi`. With speed `v`, `v_ned = v [cos(theta) cos(psi), cos(theta) sin(psi),
//! -sin(theta)]`. `v`, `psi`, `theta` and their rates are closed-form in each segment (see
//! [`super::profile`]); position (lat, lon, h) is integrated by RK4 from the closed-form velocity:
//! `lat' = v_N / (R_M + h)`, `lon' = v_E / ((R_N + h) cos(lat))`, `h' = -v_D`.
//!
//! Ideal IMU (vehicle body frame FRD, the strapdown equations of Groves 2013, ch. 5, NED form):
//! - specific force `f_b = C_bn^T (a_n + (2 w_ie + w_en) x v_n - g_n)`, `a_n = d v_n / dt`,
//!   `g_n = [0, 0, gamma(lat, h)]` normal gravity (gravitation + centrifugal);
//! - angular rate `w_ib_b = w_nb_b + C_bn^T (w_ie_n + w_en_n)`, with for zero roll
//!   `w_nb_b = [-psi' sin(theta_b), theta_b', psi' cos(theta_b)]`, `theta_b = theta + kappa a` the body
//!   pitch and `theta_b' = theta' + kappa a'` (the profile's jerk is closed-form too), `C_nb` of
//!   `(0, theta_b, psi)`: the body is pitched against its velocity by `kappa a`, nose up accelerating.
//!
//! With `earth_rotation = false` the Earth rate and transport rate terms are dropped (the flat, non-rotating
//! Earth approximation the thesis found acceptable for MEMS sensors, section 6 of its conclusions).
//! A still, level IMU reads `f_b = [0, 0, -gamma]`.

use std::f64::consts::TAU;

use nalgebra::Vector3;

use super::profile::Profile;
use crate::geo::{self, Lla};

/// Options of the trajectory generator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajConfig {
    /// Truth and ideal-IMU rate (Hz).
    pub rate_hz: f64,
    /// Include Earth rotation and transport rate in the ideal IMU.
    pub earth_rotation: bool,
    /// Body pitch per along-track acceleration (suspension squat and dive), rad per m/s^2.
    pub squat_rad_per_mps2: f64,
}

impl Default for TrajConfig {
    fn default() -> Self {
        Self { rate_hz: 100.0, earth_rotation: true, squat_rad_per_mps2: 0.0 }
    }
}

/// The true state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthState {
    pub t_ns: i64,
    pub pos: Lla,
    pub vel_ned_mps: Vector3<f64>,
    pub roll_rad: f64,
    pub pitch_rad: f64,
    /// Heading (rad), clockwise from north, unwrapped (continuous).
    pub yaw_rad: f64,
    /// Along-track speed (m/s), signed: negative while reversing (velocity along -x).
    pub speed_mps: f64,
    /// Along-track acceleration dv/dt (m/s^2), of the signed speed.
    pub accel_long_mps2: f64,
    /// Heading rate psi' (rad/s).
    pub yaw_rate_radps: f64,
    /// Ideal specific force in the vehicle frame FRD (m/s^2).
    pub accel_frd_mps2: Vector3<f64>,
    /// Ideal angular rate w.r.t. inertial space in the vehicle frame FRD (rad/s).
    pub gyro_frd_radps: Vector3<f64>,
}

/// Along-track kinematics at time t: (v, v', v'', psi, psi', theta, theta').
#[derive(Debug, Clone, Copy)]
struct Kin {
    v: f64,
    dv: f64,
    ddv: f64,
    psi: f64,
    dpsi: f64,
    th: f64,
    dth: f64,
}

/// Closed-form evaluator of a profile.
#[derive(Debug, Clone)]
struct Evaluator {
    /// (start time, duration, v0, psi0, th0, dv, dpsi, dth) per segment.
    segs: Vec<[f64; 8]>,
}

impl Evaluator {
    fn new(p: &Profile) -> Self {
        let (mut t, mut v, mut psi, mut th) = (0.0, 0.0, p.start_heading_deg.to_radians(), 0.0);
        let mut segs = Vec::with_capacity(p.segments.len());
        for s in &p.segments {
            let (dv, dpsi, dth) = (s.dv_mps, s.dpsi_deg.to_radians(), s.dgrade_deg.to_radians());
            segs.push([t, s.duration_s, v, psi, th, dv, dpsi, dth]);
            t += s.duration_s;
            v += dv;
            psi += dpsi;
            th += dth;
        }
        Self { segs }
    }

    fn eval(&self, t: f64) -> Kin {
        let idx = self.segs.partition_point(|s| s[0] <= t).saturating_sub(1);
        let Some(s) = self.segs.get(idx) else {
            return Kin { v: 0.0, dv: 0.0, ddv: 0.0, psi: 0.0, dpsi: 0.0, th: 0.0, dth: 0.0 };
        };
        let [t0, dur, v0, psi0, th0, dv, dpsi, dth] = *s;
        let tau = (t - t0).clamp(0.0, dur);
        // shape: integral fraction and rate factor of the raised cosine
        let w = TAU / dur;
        let frac = (tau - (w * tau).sin() / w) / dur;
        let rate = (1.0 - (w * tau).cos()) / dur;
        let rate_dot = w * (w * tau).sin() / dur;
        // a segment runs forward (v >= 0) or reversing (v <= 0): the clamp removes the rounding at v = 0
        let v = v0 + dv * frac;
        let v = if v0 >= -1e-9 && v0 + dv >= -1e-9 { v.max(0.0) } else { v.min(0.0) };
        Kin {
            v,
            dv: dv * rate,
            ddv: dv * rate_dot,
            psi: psi0 + dpsi * frac,
            dpsi: dpsi * rate,
            th: th0 + dth * frac,
            dth: dth * rate,
        }
    }
}

fn vel_ned(k: &Kin) -> Vector3<f64> {
    let (sp, cp) = k.psi.sin_cos();
    let (st, ct) = k.th.sin_cos();
    Vector3::new(k.v * ct * cp, k.v * ct * sp, -k.v * st)
}

fn accel_ned(k: &Kin) -> Vector3<f64> {
    let (sp, cp) = k.psi.sin_cos();
    let (st, ct) = k.th.sin_cos();
    Vector3::new(
        k.dv * ct * cp + k.v * (-st * k.dth * cp - ct * sp * k.dpsi),
        k.dv * ct * sp + k.v * (-st * k.dth * sp + ct * cp * k.dpsi),
        -k.dv * st - k.v * ct * k.dth,
    )
}

fn pos_rate(p: &Lla, v: &Vector3<f64>) -> Vector3<f64> {
    let (r_m, r_n) = geo::radii(p.lat_rad);
    Vector3::new(v.x / (r_m + p.alt_m), v.y / ((r_n + p.alt_m) * p.lat_rad.cos()), -v.z)
}

fn add(p: &Lla, d: &Vector3<f64>, h: f64) -> Lla {
    Lla { lat_rad: p.lat_rad + h * d.x, lon_rad: p.lon_rad + h * d.y, alt_m: p.alt_m + h * d.z }
}

/// Generates the truth of `profile` at `cfg.rate_hz`, from t = 0 to the end of the profile inclusive.
pub fn generate(profile: &Profile, cfg: &TrajConfig) -> Vec<TruthState> {
    let ev = Evaluator::new(profile);
    let dt = 1.0 / cfg.rate_hz;
    let n = (profile.duration_s() * cfg.rate_hz).round() as usize + 1;
    let mut pos = Lla::from_deg(profile.start_lat_deg, profile.start_lon_deg, profile.start_alt_m);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 * dt;
        let k = ev.eval(t);
        let v = vel_ned(&k);
        let a = accel_ned(&k);
        // the body: the road's grade plus squat and dive
        let th_b = k.th + cfg.squat_rad_per_mps2 * k.dv;
        let dth_b = k.dth + cfg.squat_rad_per_mps2 * k.ddv;
        let c_nb = geo::c_nb_from_euler(0.0, th_b, k.psi);
        let g_n = Vector3::new(0.0, 0.0, geo::normal_gravity(pos.lat_rad, pos.alt_m));
        let (st, ct) = th_b.sin_cos();
        let w_nb_b = Vector3::new(-k.dpsi * st, dth_b, k.dpsi * ct);
        let (f_n, w_in_n) = if cfg.earth_rotation {
            let w_ie = geo::omega_ie_ned(pos.lat_rad);
            let w_en = geo::omega_en_ned(&pos, &v);
            (a + (2.0 * w_ie + w_en).cross(&v) - g_n, w_ie + w_en)
        } else {
            (a - g_n, Vector3::zeros())
        };
        out.push(TruthState {
            t_ns: (i as i64) * ecu::time::period_ns(cfg.rate_hz),
            pos,
            vel_ned_mps: v,
            roll_rad: 0.0,
            pitch_rad: th_b,
            yaw_rad: k.psi,
            speed_mps: k.v,
            accel_long_mps2: k.dv,
            yaw_rate_radps: k.dpsi,
            accel_frd_mps2: c_nb.transpose() * f_n,
            gyro_frd_radps: w_nb_b + c_nb.transpose() * w_in_n,
        });
        // RK4 on position with the closed-form velocity
        let k1 = pos_rate(&pos, &v);
        let vm = vel_ned(&ev.eval(t + 0.5 * dt));
        let k2 = pos_rate(&add(&pos, &k1, 0.5 * dt), &vm);
        let k3 = pos_rate(&add(&pos, &k2, 0.5 * dt), &vm);
        let k4 = pos_rate(&add(&pos, &k3, dt), &vel_ned(&ev.eval(t + dt)));
        pos = add(&pos, &(k1 + 2.0 * k2 + 2.0 * k3 + k4), dt / 6.0);
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use nalgebra::Matrix3;

    /// Strapdown NED mechanisation (Groves 2013, 5.4) integrating the ideal IMU with RK4, IMU linearly
    /// interpolated between samples: must reproduce the generated trajectory.
    #[test]
    fn integrating_ideal_imu_reproduces_trajectory() {
        // rigid, and with 0.5 deg of squat per m/s^2 (the body pitched against its velocity)
        for (earth, squat) in [(true, 0.0), (false, 0.0), (true, 0.5f64.to_radians())] {
            let cfg = TrajConfig { rate_hz: 100.0, earth_rotation: earth, squat_rad_per_mps2: squat };
            let truth = generate(&Profile::thesis(), &cfg);
            let s0 = &truth[0];
            let mut c = geo::c_nb_from_euler(s0.roll_rad, s0.pitch_rad, s0.yaw_rad);
            let mut v = s0.vel_ned_mps;
            let mut p = s0.pos;
            let dt = 0.01;
            type St = (Matrix3<f64>, Vector3<f64>, Lla);
            let deriv = |st: &St, f: &Vector3<f64>, w: &Vector3<f64>| -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>) {
                let (c, v, p) = st;
                let (w_ie, w_en) = if earth {
                    (geo::omega_ie_ned(p.lat_rad), geo::omega_en_ned(p, v))
                } else {
                    (Vector3::zeros(), Vector3::zeros())
                };
                let w_in = w_ie + w_en;
                let dc = c * w.cross_matrix() - w_in.cross_matrix() * c;
                let g = Vector3::new(0.0, 0.0, geo::normal_gravity(p.lat_rad, p.alt_m));
                let dv = c * f + g - (2.0 * w_ie + w_en).cross(v);
                (dc, dv, pos_rate(p, v))
            };
            let step = |st: &St, d: &(Matrix3<f64>, Vector3<f64>, Vector3<f64>), h: f64| -> St {
                (st.0 + d.0 * h, st.1 + d.1 * h, add(&st.2, &d.2, h))
            };
            let mut max_dp: f64 = 0.0;
            let mut max_dv: f64 = 0.0;
            let mut max_datt: f64 = 0.0;
            let ll = geo::LocalLevel::new(&s0.pos);
            for w in truth.windows(2) {
                let (a, b) = (&w[0], &w[1]);
                let fm = 0.5 * (a.accel_frd_mps2 + b.accel_frd_mps2);
                let wm = 0.5 * (a.gyro_frd_radps + b.gyro_frd_radps);
                let st = (c, v, p);
                let k1 = deriv(&st, &a.accel_frd_mps2, &a.gyro_frd_radps);
                let k2 = deriv(&step(&st, &k1, 0.5 * dt), &fm, &wm);
                let k3 = deriv(&step(&st, &k2, 0.5 * dt), &fm, &wm);
                let k4 = deriv(&step(&st, &k3, dt), &b.accel_frd_mps2, &b.gyro_frd_radps);
                c += (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0) * (dt / 6.0);
                v += (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) * (dt / 6.0);
                p = add(&p, &(k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2), dt / 6.0);
                // re-orthonormalise
                let svd = c.svd(true, true);
                c = svd.u.unwrap() * svd.v_t.unwrap();
                max_dp = max_dp.max((ll.ned(&p) - ll.ned(&b.pos)).norm());
                max_dv = max_dv.max((v - b.vel_ned_mps).norm());
                let ct = geo::c_nb_from_euler(b.roll_rad, b.pitch_rad, b.yaw_rad);
                max_datt = max_datt.max((c.transpose() * ct - Matrix3::identity()).norm());
            }
            assert!(max_dp < 0.05, "earth={earth}: position drift {max_dp} m");
            assert!(max_dv < 2e-3, "earth={earth}: velocity drift {max_dv} m/s");
            assert!(max_datt < 1e-4, "earth={earth}: attitude drift {max_datt}");
            // the body is pitched against its velocity by exactly kappa a (nose up accelerating)
            let mut max_squat: f64 = 0.0;
            for s in truth.iter().filter(|s| s.speed_mps > 1.0) {
                let v = s.vel_ned_mps;
                let path_pitch = (-v.z).atan2(v.x.hypot(v.y));
                let d = s.pitch_rad - path_pitch;
                assert!((d - squat * s.accel_long_mps2).abs() < 1e-9, "squat {squat}: {d} rad at {} m/s^2", s.accel_long_mps2);
                max_squat = max_squat.max(d.abs());
            }
            assert!(squat == 0.0 || max_squat > 0.5 * squat, "squat {squat}: largest body pitch against the path {max_squat} rad");
        }
    }

    #[test]
    fn still_reads_minus_g_and_earth_rate() {
        let truth = generate(&Profile::thesis(), &TrajConfig::default());
        let s = &truth[100];
        let g = geo::normal_gravity(s.pos.lat_rad, s.pos.alt_m);
        assert!((s.accel_frd_mps2 - Vector3::new(0.0, 0.0, -g)).norm() < 1e-9);
        assert!((s.gyro_frd_radps.norm() - geo::OMEGA_IE).abs() < 1e-12);
        // the thesis profile moves between 82 and 175 s only
        assert!(truth[8100].speed_mps == 0.0 && truth[8300].speed_mps > 0.0);
        assert!(truth[17600].speed_mps < 1e-9);
        let vmax = truth.iter().map(|s| s.speed_mps).fold(0.0, f64::max);
        assert!((vmax - 16.67).abs() < 0.01, "{vmax}");
    }
}
