//! LKF for accelerometer + GNSS fusion along the track (thesis Section 5.2, total state, bias in the
//! state), with the still-vehicle zeroing rule of Section 2.4, and the two LKF refinements that share this
//! model: KGCA (Section 5.1, Eq. 5.1-5.2) and the intelligent KF distance rule (Section 5.3, Eq. 5.3-5.4).
//!
//! Model (1-D, along the vehicle's x axis, level road: the forward specific force `f_x` equals the
//! longitudinal acceleration plus the bias; pitch is not compensated, as in the thesis's levelled set-up):
//! state `x = [s, v, b]` (distance m, speed m/s, accelerometer bias m/s^2, `f_x = a + b + noise`),
//! ```text
//! a = f_x - b   (zeroed by the Section 2.4 rule when |f_x - b| < k * sigma_static)
//! s+ = s + v T + a T^2 / 2,   v+ = v + a T,   b+ = b
//! F = [[1, T, -T^2/2], [0, 1, -T], [0, 0, 1]]  (bias columns zero when the rule zeroed a)
//! Q = q_a [[T^3/3, T^2/2, 0], [T^2/2, T, 0], [0, 0, 0]] + diag(0, 0, q_b T)
//! ```
//! with `q_a` the accelerometer white-noise PSD and `q_b` the bias random-walk PSD. Measurement at each
//! GNSS fix `z = [S_GPS, v_GPS]`: the GNSS distance of Eq. 5.3 (sum of ECEF distances between fixes) and the
//! GNSS velocity projected on the track heading ([`PlanarTrack::along_track_mps`]). A fix whose GNSS speed is below `common.gnss_still_speed_mps` adds nothing to
//! `S_GPS` (when still, the ECEF displacement between fixes is position noise only, and summing its
//! magnitude is a bias that grows ~ sigma_pos per second); the IKF replaces this test by Eq. 5.4. After an outage (no fix for more than `common.gnss_outage_s`), `S_GPS` is re-anchored
//! to the filter distance (a chord across the outage would cut corners).

use super::common::{GnssFrontEnd, GnssObs, PlanarTrack, joseph_update, mode_for, symmetrise};
use super::CommonConfig;
use crate::error::{Result, ensure};
use crate::estimate::{Estimate, EstimateStd, wrap_2pi};
use crate::estimator::{Estimator, InputGuard, Rejection, RejectionCounts};
use crate::sample::{ImuSample, Sample};
use nalgebra::{SMatrix, SVector, Vector2};
use serde::{Deserialize, Serialize};

/// State offsets.
pub const DIST: usize = 0;
/// Speed offset.
pub const VEL: usize = 1;
/// Accelerometer bias offset.
pub const BIAS: usize = 2;
const N: usize = 3;
type Vn = SVector<f64, N>;
type Mn = SMatrix<f64, N, N>;

/// The Section 2.4 rule: replace the corrected acceleration by zero when its magnitude is below
/// `k_sigma * static_std_mps2` (the standard deviation of the still accelerometer signal).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StillZeroing {
    /// Standard deviation of the static accelerometer signal, m/s^2 (from a still record / Allan analysis).
    pub static_std_mps2: f64,
    /// Multiplier on the standard deviation (thesis: 1).
    pub k_sigma: f64,
}

/// LKF configuration (`[lkf]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LkfConfig {
    /// Accelerometer white noise, m/s^2/sqrt(Hz) (velocity random walk, IEEE 952).
    pub accel_noise_mps2_per_sqrt_hz: f64,
    /// Accelerometer bias random walk, m/s^3/sqrt(Hz) (rate random walk).
    pub accel_bias_rw_mps3_per_sqrt_hz: f64,
    /// GNSS speed 1-sigma, m/s (used when the receiver gives no accuracy).
    pub gnss_speed_std_mps: f64,
    /// GNSS distance (Eq. 5.3) 1-sigma, m.
    pub gnss_dist_std_m: f64,
    /// Initial speed 1-sigma, m/s.
    pub init_speed_std_mps: f64,
    /// Initial bias 1-sigma, m/s^2.
    pub init_bias_std_mps2: f64,
    /// The Section 2.4 still-vehicle zeroing rule; `None` disables it.
    pub still_zeroing: Option<StillZeroing>,
}

impl Default for LkfConfig {
    fn default() -> Self {
        Self {
            accel_noise_mps2_per_sqrt_hz: 0.02,
            accel_bias_rw_mps3_per_sqrt_hz: 1e-3,
            gnss_speed_std_mps: 0.2,
            gnss_dist_std_m: 2.0,
            init_speed_std_mps: 1.0,
            init_bias_std_mps2: 0.1,
            still_zeroing: Some(StillZeroing { static_std_mps2: 0.01, k_sigma: 1.0 }),
        }
    }
}

/// KGCA configuration (`[kgca]`), Eq. 5.1-5.2: `f_l(t) = A_l exp(-B (t - t_D)^2)` added to gain element
/// `(l, l)` (distance row/distance column and speed row/speed column) after an acceleration change at `t_D`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KgcaConfig {
    /// A for the distance and the speed gain (dimensionless), Eq. 5.2.
    pub a: [f64; 2],
    /// B, 1/s^2, Eq. 5.2.
    pub b_per_s2: f64,
    /// Detection: change of the low-passed acceleration from its last reference value that marks t_D, m/s^2.
    pub accel_change_mps2: f64,
    /// Time constant of the acceleration low-pass used for detection, s.
    pub lowpass_tau_s: f64,
}

impl Default for KgcaConfig {
    fn default() -> Self {
        Self { a: [0.2, 0.2], b_per_s2: 0.02, accel_change_mps2: 0.5, lowpass_tau_s: 0.5 }
    }
}

/// Intelligent KF configuration (`[ikf]`), Eq. 5.4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkfConfig {
    /// Threshold gamma on the estimated acceleration, m/s^2. Thesis optima: 0.04-0.05 (low dynamics, up to
    /// 50 km/h), 0.16-0.18 (moderate dynamics, up to 90 km/h).
    pub gamma_mps2: f64,
}

impl Default for IkfConfig {
    fn default() -> Self {
        Self { gamma_mps2: 0.045 }
    }
}

impl LkfConfig {
    /// Validate.
    pub fn validate(&self) -> Result<()> {
        ensure(self.accel_noise_mps2_per_sqrt_hz > 0.0, "lkf.accel_noise_mps2_per_sqrt_hz", "must be > 0")?;
        ensure(self.accel_bias_rw_mps3_per_sqrt_hz >= 0.0, "lkf.accel_bias_rw_mps3_per_sqrt_hz", "must be >= 0")?;
        ensure(self.gnss_speed_std_mps > 0.0, "lkf.gnss_speed_std_mps", "must be > 0")?;
        ensure(self.gnss_dist_std_m > 0.0, "lkf.gnss_dist_std_m", "must be > 0")?;
        ensure(self.init_speed_std_mps > 0.0 && self.init_bias_std_mps2 > 0.0, "lkf.init_*", "must be > 0")?;
        if let Some(z) = self.still_zeroing {
            ensure(z.static_std_mps2 >= 0.0 && z.k_sigma >= 0.0, "lkf.still_zeroing", "must be >= 0")?;
        }
        Ok(())
    }
}
impl KgcaConfig {
    /// Validate.
    pub fn validate(&self) -> Result<()> {
        ensure(self.a.iter().all(|a| (0.0..=1.0).contains(a)), "kgca.a", "each A must be in [0, 1]")?;
        ensure(self.b_per_s2 > 0.0, "kgca.b_per_s2", "must be > 0")?;
        ensure(self.accel_change_mps2 > 0.0 && self.lowpass_tau_s > 0.0, "kgca.accel_change_mps2", "must be > 0")
    }
}
impl IkfConfig {
    /// Validate.
    pub fn validate(&self) -> Result<()> {
        ensure(self.gamma_mps2 >= 0.0 && self.gamma_mps2 < 2.0, "ikf.gamma_mps2", "must be in [0, 2)")
    }
}

/// Eq. 5.2: `f_l(t) = A_l exp(-B (t - t_D)^2)` for the distance and speed gains, `dt_s = t - t_D`.
pub fn kgca_f(cfg: &KgcaConfig, dt_s: f64) -> [f64; 2] {
    let g = (-cfg.b_per_s2 * dt_s * dt_s).exp();
    [cfg.a[0] * g, cfg.a[1] * g]
}

/// Which refinement runs on top of the LKF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Variant {
    /// Plain LKF.
    Plain,
    /// KGCA, Eq. 5.1-5.2.
    Kgca(KgcaConfig),
    /// Intelligent KF, Eq. 5.3-5.4.
    Ikf(IkfConfig),
}

/// The LKF (and its KGCA / IKF variants).
#[derive(Debug, Clone)]
pub struct Lkf {
    cfg: LkfConfig,
    common: CommonConfig,
    variant: Variant,
    x: Vn,
    p: Mn,
    guard: InputGuard,
    gnss: GnssFrontEnd,
    track: PlanarTrack,
    s_gnss: f64,
    last_update_ns: Option<i64>,
    now_ns: i64,
    initialised: bool,
    degraded: bool,
    // KGCA detector state
    a_lp: f64,
    a_ref: f64,
    t_d_ns: Option<i64>,
    // IKF: sum of a over the current GNSS interval, and |mean a| of the last three intervals (Eq. 5.4)
    abs_a_sum: f64,
    abs_a_n: u32,
    abs_a_hist: [f64; 3],
    abs_a_hist_n: usize,
}

impl Lkf {
    /// New filter (configs validated by the factory).
    pub fn new(cfg: LkfConfig, common: CommonConfig, variant: Variant) -> Self {
        let mut p = Mn::zeros();
        p[(DIST, DIST)] = 1.0;
        p[(VEL, VEL)] = cfg.init_speed_std_mps.powi(2);
        p[(BIAS, BIAS)] = cfg.init_bias_std_mps2.powi(2);
        Self {
            cfg,
            common,
            variant,
            x: Vn::zeros(),
            p,
            guard: InputGuard::new(common.max_imu_gap_s),
            gnss: GnssFrontEnd::default(),
            track: PlanarTrack::new(common.gyro_noise_radps_per_sqrt_hz, common.course_min_speed_mps, common.initial_heading_rad),
            s_gnss: 0.0,
            last_update_ns: None,
            now_ns: 0,
            initialised: false,
            degraded: false,
            a_lp: 0.0,
            a_ref: 0.0,
            t_d_ns: None,
            abs_a_sum: 0.0,
            abs_a_n: 0,
            abs_a_hist: [0.0; 3],
            abs_a_hist_n: 0,
        }
    }

    /// State vector `[s, v, b]`.
    pub fn state(&self) -> &Vn {
        &self.x
    }
    /// Covariance.
    pub fn covariance(&self) -> &Mn {
        &self.p
    }

    /// Time of the last detected acceleration change t_D (KGCA), ns.
    pub fn last_acceleration_change_ns(&self) -> Option<i64> {
        self.t_d_ns
    }

    /// The Eq. 5.3 GNSS distance S_GPS accumulated so far (IKF: after the Eq. 5.4 rule), m.
    pub fn gnss_distance_m(&self) -> f64 {
        self.s_gnss
    }

    /// Corrected acceleration with the Section 2.4 zeroing rule; returns (a, zeroed).
    fn accel(&self, f_x: f64) -> (f64, bool) {
        let a = f_x - self.x[BIAS];
        match self.cfg.still_zeroing {
            Some(z) if a.abs() < z.k_sigma * z.static_std_mps2 => (0.0, true),
            _ => (a, false),
        }
    }

    /// Predict over `dt` s with forward specific force `f_x` (model in the module doc).
    pub fn predict(&mut self, dt: f64, f_x: f64) {
        let (a, zeroed) = self.accel(f_x);
        let mut f = Mn::identity();
        f[(DIST, VEL)] = dt;
        if !zeroed {
            f[(DIST, BIAS)] = -0.5 * dt * dt;
            f[(VEL, BIAS)] = -dt;
        }
        self.x[DIST] += self.x[VEL] * dt + 0.5 * a * dt * dt;
        self.x[VEL] += a * dt;
        let qa = self.cfg.accel_noise_mps2_per_sqrt_hz.powi(2);
        let qb = self.cfg.accel_bias_rw_mps3_per_sqrt_hz.powi(2);
        let mut q = Mn::zeros();
        q[(DIST, DIST)] = qa * dt.powi(3) / 3.0;
        q[(DIST, VEL)] = qa * dt * dt / 2.0;
        q[(VEL, DIST)] = q[(DIST, VEL)];
        q[(VEL, VEL)] = qa * dt;
        q[(BIAS, BIAS)] = qb * dt;
        self.p = f * self.p * f.transpose() + q;
        // detectors
        let alpha = (dt / self.kgca_tau()).min(1.0);
        self.a_lp += alpha * (f_x - self.x[BIAS] - self.a_lp);
        if let Variant::Kgca(k) = self.variant
            && (self.a_lp - self.a_ref).abs() > k.accel_change_mps2
        {
            self.t_d_ns = Some(self.now_ns);
            self.a_ref = self.a_lp;
        }
        self.abs_a_sum += f_x - self.x[BIAS];
        self.abs_a_n += 1;
    }

    fn kgca_tau(&self) -> f64 {
        match self.variant {
            Variant::Kgca(k) => k.lowpass_tau_s,
            _ => 0.5,
        }
    }

    /// Eq. 5.4: add the GNSS increment only if the estimated acceleration exceeded gamma at the last three
    /// GNSS epochs. "a_x at epoch t_j", the *estimated* acceleration, is taken as |mean(f_x - b)| over the
    /// IMU samples of the GNSS interval ending at t_j (a single IMU sample would be dominated by its white
    /// noise; the interval mean is the acceleration estimate at the GNSS rate). Mixed cases (some above,
    /// some below) are undefined in the thesis; here they count as moving (the increment is added).
    fn ikf_moving(&self, gamma: f64) -> bool {
        if self.abs_a_hist_n < 3 {
            return true;
        }
        self.abs_a_hist.iter().any(|a| *a > gamma)
    }

    /// GNSS update with z = [S_GPS, v_GPS] (Section 5.2) and the KGCA / IKF refinements.
    pub fn update(&mut self, obs: &GnssObs) -> std::result::Result<(), Rejection> {
        // IKF history: close the current interval
        if self.abs_a_n > 0 {
            self.abs_a_hist.rotate_left(1);
            self.abs_a_hist[2] = (self.abs_a_sum / self.abs_a_n as f64).abs();
            self.abs_a_hist_n = (self.abs_a_hist_n + 1).min(3);
        }
        self.abs_a_sum = 0.0;
        self.abs_a_n = 0;
        let mut z_v = self.track.along_track_mps(obs, self.common.gnss_still_speed_mps);
        if !self.initialised || obs.dt_since_prev_s > self.common.gnss_outage_s {
            self.s_gnss = self.x[DIST];
        } else {
            let moving = match self.variant {
                Variant::Ikf(c) => self.ikf_moving(c.gamma_mps2),
                _ => obs.speed_mps() >= self.common.gnss_still_speed_mps,
            };
            if moving {
                self.s_gnss += obs.dist_increment_m; // Eq. 5.3
            } else {
                z_v = 0.0; // Eq. 5.4 second line: the vehicle is taken as not moving
            }
        }
        let h = SMatrix::<f64, 2, N>::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let sv = obs.speed_acc_mps.unwrap_or(self.cfg.gnss_speed_std_mps);
        let r = SMatrix::<f64, 2, 2>::new(self.cfg.gnss_dist_std_m.powi(2), 0.0, 0.0, sv * sv);
        let z = Vector2::new(self.s_gnss, z_v);
        let y = z - h * self.x;
        let s = h * self.p * h.transpose() + r;
        let Some(si) = s.try_inverse() else {
            return Err(self.guard.reject(Rejection::NumericalFailure));
        };
        let mut k = self.p * h.transpose() * si;
        if let (Variant::Kgca(c), Some(td)) = (self.variant, self.t_d_ns) {
            // Eq. 5.1-5.2: K_corrected = K + diag(f), f = A exp(-B (t - t_D)^2); capped at 1.
            let f = kgca_f(&c, crate::time::ns_to_s(obs.t_ns - td));
            for l in 0..2 {
                k[(l, l)] = (k[(l, l)] + f[l]).min(1.0);
            }
        }
        let (x0, p0) = (self.x, self.p);
        joseph_update(&mut self.x, &mut self.p, &k, &h, &r, &y);
        symmetrise(&mut self.p);
        if !super::common::all_finite(&self.p) || !super::common::all_finite(&self.x) {
            self.x = x0;
            self.p = p0;
            return Err(self.guard.reject(Rejection::NumericalFailure));
        }
        self.initialised = true;
        self.last_update_ns = Some(obs.t_ns);
        Ok(())
    }

    fn on_imu(&mut self, imu: &ImuSample, dt_ns: Option<i64>) {
        if let Some(dt_ns) = dt_ns {
            let dt = crate::time::ns_to_s(dt_ns);
            self.predict(dt, imu.accel_frd_mps2[0]);
            let v = self.x[VEL];
            self.track.propagate(dt, imu.gyro_frd_radps[2], v, self.p[(VEL, VEL)]);
        }
    }

    fn on_gap(&mut self, gap_s: f64) {
        let qa = self.cfg.accel_noise_mps2_per_sqrt_hz.powi(2);
        let qb = self.cfg.accel_bias_rw_mps3_per_sqrt_hz.powi(2);
        self.p[(VEL, VEL)] += qa * gap_s + (self.common.gap_accel_std_mps2 * gap_s).powi(2);
        self.track.heading_var += (self.common.gap_yaw_rate_std_radps * gap_s).powi(2);
        self.p[(DIST, DIST)] += qa * gap_s.powi(3) / 3.0 + self.p[(VEL, VEL)] * gap_s * gap_s;
        self.p[(BIAS, BIAS)] += qb * gap_s;
        self.degraded = true;
    }
}

impl Estimator for Lkf {
    fn name(&self) -> &'static str {
        match self.variant {
            Variant::Plain => "lkf",
            Variant::Kgca(_) => "kgca",
            Variant::Ikf(_) => "ikf",
        }
    }

    fn process(&mut self, s: &Sample) -> std::result::Result<(), Rejection> {
        let prev_imu = self.guard.last_ns(crate::sample::Stream::Imu);
        let dt = match self.guard.admit(s) {
            Ok(dt) => dt,
            Err(Rejection::TimeGap) => {
                self.now_ns = s.t_ns();
                self.on_gap(prev_imu.map_or(0.0, |p| crate::time::ns_to_s(s.t_ns() - p)));
                return Err(Rejection::TimeGap);
            }
            Err(e) => return Err(e),
        };
        self.now_ns = self.now_ns.max(s.t_ns());
        match s {
            Sample::Imu(imu) => {
                self.on_imu(imu, dt);
                Ok(())
            }
            Sample::Gnss(g) => {
                let Some(obs) = self.gnss.observe(g) else {
                    return Err(self.guard.reject(Rejection::NoFix));
                };
                self.update(&obs)?;
                self.degraded = false;
                let pv = g.h_acc_m.unwrap_or(self.cfg.gnss_dist_std_m).powi(2);
                self.track.gnss(&obs, pv);
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn estimate(&self) -> Estimate {
        let v = self.x[VEL];
        let (sn, cs) = self.track.heading_rad.sin_cos();
        let ned = self.gnss.ned();
        let (pos, lla) = self.track.position(ned);
        let sp = self.p[(VEL, VEL)].max(0.0).sqrt();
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
            distance_m: self.x[DIST],
            accel_bias_frd_mps2: [self.x[BIAS], 0.0, 0.0],
            gyro_bias_frd_radps: [0.0; 3],
            accel_scale_x: None,
            std: EstimateStd {
                speed_mps: sp,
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
