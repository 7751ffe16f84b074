//! 1-D navigation EKF with the accelerometer scale factor in the state (thesis Section 5.4), as an error-state
//! filter with feedback: the errors estimated at each update are fed back into the nominal state and the
//! error state is reset to zero, which keeps it small (Fig. 5.3). With [`AdaptiveConfig`] it is the
//! adaptive EKF of Section 6.1.
//!
//! Nominal state `[s, v, b, k]` (distance m, speed m/s, bias m/s^2, scale-factor error), sensor model
//! `f_x = (1 + k) a + b + noise` (level road, as Section 5.2). Propagation over `T`:
//! ```text
//! a = (f_x - b) / (1 + k),   s+ = s + v T + a T^2 / 2,   v+ = v + a T
//! error dynamics  d(ds)/dt = dv,  d(dv)/dt = c_b db + c_k dk,  c_b = -1/(1+k),  c_k = -a/(1+k)
//! Phi = I + F T + F^2 T^2 / 2 (exact: F is nilpotent of order 3)
//! Q = q_a [[T^3/3, T^2/2], [T^2/2, T]] on (s, v)  +  diag(q_b T, q_k T) on (b, k)
//! ```
//! Measurement `z = [S_GPS - s, v_GPS - v]` (Eq. 5.3 distance, GNSS velocity along the track heading), `H = [I_2 0]`, Joseph update
//! exactly as filterpy's `KalmanFilter.update`, then feedback `nominal += dx`, `dx = 0`.

use super::adaptive::{AdaptiveConfig, InnovationWindow};
use super::common::{GnssFrontEnd, GnssObs, PlanarTrack, joseph_update, mode_for};
use super::CommonConfig;
use crate::error::{Result, ensure};
use crate::estimate::{Estimate, EstimateStd, wrap_2pi};
use crate::estimator::{Estimator, InputGuard, Rejection, RejectionCounts};
use crate::sample::{Sample, Stream};
use nalgebra::{SMatrix, SVector, Vector2};
use serde::{Deserialize, Serialize};

/// Distance offset.
pub const DIST: usize = 0;
/// Speed offset.
pub const VEL: usize = 1;
/// Accelerometer bias offset.
pub const BIAS: usize = 2;
/// Accelerometer scale-factor error offset.
pub const SCALE: usize = 3;
/// State dimension.
pub const N: usize = 4;
type Vn = SVector<f64, N>;
type Mn = SMatrix<f64, N, N>;
type H2 = SMatrix<f64, 2, N>;

/// EKF configuration (`[ekf]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EkfConfig {
    /// Accelerometer white noise, m/s^2/sqrt(Hz).
    pub accel_noise_mps2_per_sqrt_hz: f64,
    /// Accelerometer bias random walk, m/s^3/sqrt(Hz).
    pub accel_bias_rw_mps3_per_sqrt_hz: f64,
    /// Scale-factor random walk, 1/sqrt(s).
    pub scale_rw_per_sqrt_s: f64,
    /// GNSS speed 1-sigma, m/s (when the receiver gives no accuracy).
    pub gnss_speed_std_mps: f64,
    /// GNSS distance 1-sigma, m.
    pub gnss_dist_std_m: f64,
    /// Initial 1-sigma of [s, v, b, k].
    pub init_std: [f64; 4],
}

impl Default for EkfConfig {
    fn default() -> Self {
        Self {
            accel_noise_mps2_per_sqrt_hz: 0.02,
            accel_bias_rw_mps3_per_sqrt_hz: 1e-3,
            scale_rw_per_sqrt_s: 1e-4,
            gnss_speed_std_mps: 0.2,
            gnss_dist_std_m: 2.0,
            init_std: [1.0, 1.0, 0.1, 0.02],
        }
    }
}

impl EkfConfig {
    /// Validate.
    pub fn validate(&self) -> Result<()> {
        ensure(self.accel_noise_mps2_per_sqrt_hz > 0.0, "ekf.accel_noise_mps2_per_sqrt_hz", "must be > 0")?;
        ensure(self.accel_bias_rw_mps3_per_sqrt_hz >= 0.0 && self.scale_rw_per_sqrt_s >= 0.0, "ekf.*_rw", "must be >= 0")?;
        ensure(self.gnss_speed_std_mps > 0.0 && self.gnss_dist_std_m > 0.0, "ekf.gnss_*_std", "must be > 0")?;
        ensure(self.init_std.iter().all(|s| *s > 0.0), "ekf.init_std", "must be > 0")
    }
}

/// The (adaptive) EKF.
#[derive(Debug, Clone)]
pub struct Ekf {
    cfg: EkfConfig,
    common: CommonConfig,
    adaptive: Option<(AdaptiveConfig, InnovationWindow<2>)>,
    /// Nominal state.
    nominal: Vn,
    p: Mn,
    /// Process noise densities [q_a, q_b, q_k] in use (adapted by the AEKF).
    q_density: [f64; 3],
    /// Measurement variances [r_s, r_v] last used.
    r_used: [f64; 2],
    guard: InputGuard,
    gnss: GnssFrontEnd,
    track: PlanarTrack,
    s_gnss: f64,
    last_update_ns: Option<i64>,
    now_ns: i64,
    initialised: bool,
    degraded: bool,
}

impl Ekf {
    /// New EKF; `adaptive` makes it the AEKF of Section 6.1.
    pub fn new(cfg: EkfConfig, common: CommonConfig, adaptive: Option<AdaptiveConfig>) -> Self {
        let mut p = Mn::zeros();
        for i in 0..N {
            p[(i, i)] = cfg.init_std[i].powi(2);
        }
        Self {
            cfg,
            common,
            adaptive: adaptive.map(|a| (a, InnovationWindow::new(a.window))),
            nominal: Vn::zeros(),
            p,
            q_density: Self::nominal_q(&cfg),
            r_used: [cfg.gnss_dist_std_m.powi(2), cfg.gnss_speed_std_mps.powi(2)],
            guard: InputGuard::new(common.max_imu_gap_s),
            gnss: GnssFrontEnd::default(),
            track: PlanarTrack::new(common.gyro_noise_radps_per_sqrt_hz, common.course_min_speed_mps, common.initial_heading_rad),
            s_gnss: 0.0,
            last_update_ns: None,
            now_ns: 0,
            initialised: false,
            degraded: false,
        }
    }

    fn nominal_q(cfg: &EkfConfig) -> [f64; 3] {
        [cfg.accel_noise_mps2_per_sqrt_hz.powi(2), cfg.accel_bias_rw_mps3_per_sqrt_hz.powi(2), cfg.scale_rw_per_sqrt_s.powi(2)]
    }

    /// Set the nominal state and covariance (tests, golden comparison).
    pub fn set_state(&mut self, nominal: Vn, p: Mn) {
        self.nominal = nominal;
        self.p = p;
    }
    /// Nominal state `[s, v, b, k]`.
    pub fn state(&self) -> &Vn {
        &self.nominal
    }
    /// Error-state covariance.
    pub fn covariance(&self) -> &Mn {
        &self.p
    }
    /// Process noise densities in use `[q_a, q_b, q_k]`.
    pub fn q_density(&self) -> [f64; 3] {
        self.q_density
    }
    /// Measurement variances last used `[r_s, r_v]`.
    pub fn r_used(&self) -> [f64; 2] {
        self.r_used
    }

    /// Transition matrix Phi and process noise Q over `dt` (module doc); returns also `a`.
    pub fn transition(&self, dt: f64, f_x: f64) -> (Mn, Mn, f64) {
        let (b, k) = (self.nominal[BIAS], self.nominal[SCALE]);
        let a = (f_x - b) / (1.0 + k);
        let c_b = -1.0 / (1.0 + k);
        let c_k = -a / (1.0 + k);
        let mut phi = Mn::identity();
        phi[(DIST, VEL)] = dt;
        phi[(VEL, BIAS)] = c_b * dt;
        phi[(VEL, SCALE)] = c_k * dt;
        phi[(DIST, BIAS)] = c_b * dt * dt / 2.0;
        phi[(DIST, SCALE)] = c_k * dt * dt / 2.0;
        let [qa, qb, qk] = self.q_density;
        let mut q = Mn::zeros();
        q[(DIST, DIST)] = qa * dt * dt * dt / 3.0;
        q[(DIST, VEL)] = qa * dt * dt / 2.0;
        q[(VEL, DIST)] = q[(DIST, VEL)];
        q[(VEL, VEL)] = qa * dt;
        q[(BIAS, BIAS)] = qb * dt;
        q[(SCALE, SCALE)] = qk * dt;
        (phi, q, a)
    }

    /// Propagate nominal state and error covariance over `dt` with forward specific force `f_x`.
    pub fn predict(&mut self, dt: f64, f_x: f64) {
        let (phi, q, a) = self.transition(dt, f_x);
        self.nominal[DIST] += self.nominal[VEL] * dt + 0.5 * a * dt * dt;
        self.nominal[VEL] += a * dt;
        self.p = phi * self.p * phi.transpose() + q;
    }

    /// Error-state update with the measurement `z_abs = [S_GPS, v_GPS]` and variances `r`, then feedback.
    /// With the adaptive configuration, `r` is replaced by the adapted R (Section 6.1) and Q adapted.
    pub fn update_measurement(&mut self, z_abs: Vector2<f64>, r_nominal: [f64; 2], gnss_interval_s: f64) -> std::result::Result<(), Rejection> {
        let h = H2::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        let y = z_abs - h * self.nominal; // innovation of the error state (dx = 0 before the update)
        let hph = h * self.p * h.transpose();
        let mut r = SMatrix::<f64, 2, 2>::new(r_nominal[0], 0.0, 0.0, r_nominal[1]);
        let mut cov_nu = None;
        if let Some((acfg, win)) = self.adaptive.as_mut() {
            win.push(y);
            if win.len() >= 2 {
                let c = win.covariance();
                if acfg.adapt_r {
                    for i in 0..2 {
                        let r_hat = c[(i, i)] - hph[(i, i)];
                        r[(i, i)] = r_hat.clamp(acfg.r_bounds[0] * r_nominal[i], acfg.r_bounds[1] * r_nominal[i]);
                    }
                }
                cov_nu = Some(c);
            }
        }
        let s = hph + r;
        let Some(si) = s.try_inverse() else {
            return Err(self.guard.reject(Rejection::NumericalFailure));
        };
        let k = self.p * h.transpose() * si;
        let mut dx = Vn::zeros();
        let p0 = self.p;
        joseph_update(&mut dx, &mut self.p, &k, &h, &r, &y);
        if !super::common::all_finite(&self.p) || !super::common::all_finite(&dx) {
            self.p = p0;
            return Err(self.guard.reject(Rejection::NumericalFailure));
        }
        self.nominal += dx; // feedback, dx reset to 0
        self.r_used = [r[(0, 0)], r[(1, 1)]];
        if let (Some((acfg, win)), Some(c)) = (self.adaptive.as_ref(), cov_nu)
            && acfg.adapt_q
            && win.is_full()
            && gnss_interval_s.is_finite()
            && gnss_interval_s > 0.0
        {
            let q_hat = k * c * k.transpose();
            let nom = Self::nominal_q(&self.cfg);
            // per-update-interval Q_hat -> densities: speed row gives q_a, bias row q_b, scale row q_k
            let est = [q_hat[(VEL, VEL)] / gnss_interval_s, q_hat[(BIAS, BIAS)] / gnss_interval_s, q_hat[(SCALE, SCALE)] / gnss_interval_s];
            for i in 0..3 {
                if nom[i] > 0.0 {
                    self.q_density[i] = est[i].clamp(acfg.q_bounds[0] * nom[i], acfg.q_bounds[1] * nom[i]);
                }
            }
        }
        Ok(())
    }

    fn gnss_update(&mut self, obs: &GnssObs) -> std::result::Result<(), Rejection> {
        if !self.initialised || obs.dt_since_prev_s > self.common.gnss_outage_s {
            self.s_gnss = self.nominal[DIST];
        } else if obs.speed_mps() >= self.common.gnss_still_speed_mps {
            self.s_gnss += obs.dist_increment_m; // Eq. 5.3; a still fix adds nothing (see lkf module doc)
        }
        let sv = obs.speed_acc_mps.unwrap_or(self.cfg.gnss_speed_std_mps);
        self.update_measurement(Vector2::new(self.s_gnss, self.track.along_track_mps(obs, self.common.gnss_still_speed_mps)), [self.cfg.gnss_dist_std_m.powi(2), sv * sv], obs.dt_since_prev_s)?;
        self.initialised = true;
        self.last_update_ns = Some(obs.t_ns);
        Ok(())
    }
}

impl Estimator for Ekf {
    fn name(&self) -> &'static str {
        if self.adaptive.is_some() { "aekf" } else { "ekf" }
    }

    fn process(&mut self, s: &Sample) -> std::result::Result<(), Rejection> {
        let prev_imu = self.guard.last_ns(Stream::Imu);
        let dt = match self.guard.admit(s) {
            Ok(dt) => dt,
            Err(Rejection::TimeGap) => {
                let gap = prev_imu.map_or(0.0, |p| crate::time::ns_to_s(s.t_ns() - p));
                self.now_ns = s.t_ns();
                let [qa, qb, qk] = self.q_density;
                self.p[(VEL, VEL)] += qa * gap + (self.common.gap_accel_std_mps2 * gap).powi(2);
                self.track.heading_var += (self.common.gap_yaw_rate_std_radps * gap).powi(2);
                self.p[(DIST, DIST)] += self.p[(VEL, VEL)] * gap * gap;
                self.p[(BIAS, BIAS)] += qb * gap;
                self.p[(SCALE, SCALE)] += qk * gap;
                self.degraded = true;
                return Err(Rejection::TimeGap);
            }
            Err(e) => return Err(e),
        };
        self.now_ns = self.now_ns.max(s.t_ns());
        match s {
            Sample::Imu(imu) => {
                if let Some(dt_ns) = dt {
                    let dt = crate::time::ns_to_s(dt_ns);
                    self.predict(dt, imu.accel_frd_mps2[0]);
                    self.track.propagate(dt, imu.gyro_frd_radps[2], self.nominal[VEL], self.p[(VEL, VEL)]);
                }
                Ok(())
            }
            Sample::Gnss(g) => {
                let Some(obs) = self.gnss.observe(g) else {
                    return Err(self.guard.reject(Rejection::NoFix));
                };
                self.gnss_update(&obs)?;
                self.degraded = false;
                self.track.gnss(&obs, g.h_acc_m.unwrap_or(self.cfg.gnss_dist_std_m).powi(2));
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn estimate(&self) -> Estimate {
        let v = self.nominal[VEL];
        let (sn, cs) = self.track.heading_rad.sin_cos();
        let ned = self.gnss.ned();
        let (pos, lla) = self.track.position(ned);
        let ps = self.track.pos_var.max(0.0).sqrt();
        Estimate {
            t_ns: self.now_ns,
            mode: mode_for(self.initialised, self.last_update_ns, self.now_ns, self.common.gnss_outage_s, self.degraded),
            pos_ned_m: pos,
            ref_geodetic: ned.map(|n| n.origin),
            lat_lon_alt: lla,
            vel_ned_mps: [v * cs, v * sn, 0.0],
            speed_mps: v.abs(),
            heading_rad: wrap_2pi(self.track.heading_rad),
            distance_m: self.nominal[DIST],
            accel_bias_frd_mps2: [self.nominal[BIAS], 0.0, 0.0],
            gyro_bias_frd_radps: [0.0; 3],
            accel_scale_x: Some(self.nominal[SCALE]),
            std: EstimateStd {
                speed_mps: self.p[(VEL, VEL)].max(0.0).sqrt(),
                distance_m: self.p[(DIST, DIST)].max(0.0).sqrt(),
                vel_ned_mps: None,
                heading_rad: Some(self.track.heading_var.max(0.0).sqrt()),
                pos_ned_m: Some([ps, ps, ps]),
            },
            // no 3-D attitude to take gravity out with, no still detector: no vehicle-frame acceleration
            ..Estimate::default()
        }
    }

    fn rejections(&self) -> &RejectionCounts {
        &self.guard.counts
    }
}
