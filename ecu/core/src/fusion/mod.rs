//! The production fusion filter (issue 5): a loosely coupled error-state EKF with 3-D strapdown
//! mechanisation at IMU rate in the local-level NED frame (WGS-84 f64 geodesy, Earth rotation and
//! transport rate), aided by GNSS position/velocity (lever arm), wheel speeds with an odometer scale
//! state, non-holonomic constraints, ZUPT/ZARU when still, magnetometer heading and CAN yaw rate.
//!
//! - [`config`]: the `[fusion]` TOML section (units in every key, IEEE 952 noise terms).
//! - [`state`]: error-state layout (named offsets), nominal state, mechanisation, F and Q.
//! - [`aiding`]: the measurement models and the one gated, adaptive update.
//! - [`earth`]: radii, gravity, Earth and transport rates, chi-square quantiles.
//!
//! Sans-IO and deterministic: samples in, [`Estimate`] out; fixed-size nalgebra, no allocation per step.
//! Mode: `Aligning` until the heading is known; `GnssAided` while GNSS updates are accepted;
//! `DeadReckoning { since_ns }` after `gnss.outage_s` without one; `Degraded` for
//! `integrity.degraded_hold_s` after a glitch reset or an IMU time gap.
//! - `reverse`: the direction of travel (gear/direction signal or inferred) for the odometer and the
//!   course alignment.
//! - `turn_on`: the turn-on bias prior and its initialisation at a standstill before alignment.
//! - [`floor`]: online GNSS position/velocity sigma floors from the innovations (NIS).
//! - [`latency`]: online GNSS latency from the GNSS speed against the wheel speeds.
//! - [`misfit`]: the windowed NIS test of a restored calibration (re-learned when it does not fit).
//! - [`selfcal`]: online self-calibration (IMU white noise from the still periods' Allan deviation).
//! - [`ukf`]: the UKF variant (`fusion.variant = "ukf"`): unscented time update on the same error state.

pub mod aiding;
mod calibration;
pub mod config;
pub mod earth;
pub mod floor;
pub mod latency;
pub mod misfit;
mod reverse;
pub mod selfcal;
pub mod state;
mod turn_on;
pub mod ukf;

pub use config::{FilterVariant, FusionConfig};

use crate::estimate::{Estimate, EstimateStd, Mode, wrap_2pi};
use crate::estimator::{Estimator, InputGuard, Rejection, RejectionCounts};
use crate::estimators::CommonConfig;
use crate::geodesy::{Geodetic, LocalNed};
use crate::sample::{GnssSample, ImuSample, Sample};
use aiding::{MeasKind, MeasStats};
use nalgebra::{UnitQuaternion, Vector3};
use state::{ATT, BA, BG, GLAT, LEV, MNT, Mn, Nominal, ODO, POS, SQUAT, VEL, Vn, YRB};

/// Counters beyond the input rejections: per measurement type, plus alignment/integrity events.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FusionStats {
    /// Per measurement kind (indexed by [`MeasKind`]).
    pub meas: [MeasStats; MeasKind::COUNT],
    /// Heading (re-)alignments from the GNSS course or the magnetometer (the first one included).
    pub alignments: u64,
    /// Resets to GNSS after `glitch_reset_count` consecutive gated GNSS positions.
    pub glitch_resets: u64,
    /// Resets that did not take the receiver's velocity because it was implausible (it disagreed with
    /// the wheels or changed faster than a car can since the previous fix).
    pub reset_velocity_refused: u64,
    /// Still periods whose specific force was far from [0, 0, -g] (bad mounting or a faulty IMU).
    pub still_accel_anomalies: u64,
    /// The mean specific force (vehicle FRD, m/s^2) at the start of the last such still period.
    pub last_still_accel_anomaly_frd_mps2: Option<[f64; 3]>,
    /// IMU steps taken while still (ZUPT active).
    pub still_steps: u64,
    /// Velocity-variance inflations after `nhc.gated_reset_count` consecutive gated NHC updates.
    pub nhc_resets: u64,
    /// Times `zupt.gated_reset_count` consecutive gated ZUPTs inflated the velocity variance.
    pub zupt_resets: u64,
    /// Times `wheels.gated_reset_count` consecutive gated odometer updates inflated it.
    pub wheel_resets: u64,
    /// UKF time updates that fell back to the EKF step (covariance not positive definite).
    pub ukf_fallbacks: u64,
    /// Alignments whose biases were initialised from a standstill (`imu.still_bias_min_s` or longer).
    pub still_bias_inits: u64,
    /// Alignments whose CAN yaw-rate offset was measured on that standstill ([`turn_on`]).
    pub still_yaw_rate_offset_inits: u64,
    /// GNSS epochs whose course was not used to align the heading because the vehicle was reversing.
    pub course_refused_reversing: u64,
    /// Odometer updates made with a reversing (negative) speed.
    pub reverse_odometer_updates: u64,
    /// Restored calibrations dropped and re-learned because their updates were inconsistent ([`misfit`]).
    pub calibration_relearns: u64,
}

/// Running sums for the mean over an update period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Acc {
    sum: f64,
    n: u32,
    t0_ns: Option<i64>,
}

impl Acc {
    fn push(&mut self, t_ns: i64, x: f64) {
        if self.t0_ns.is_none() {
            self.t0_ns = Some(t_ns);
        }
        self.sum += x;
        self.n += 1;
    }
    /// Mean, when the period has elapsed (then the accumulator restarts).
    fn take(&mut self, t_ns: i64, period_s: f64) -> Option<f64> {
        let t0 = self.t0_ns?;
        if crate::time::ns_to_s(t_ns - t0) + 1e-9 < period_s || self.n == 0 {
            return None;
        }
        let m = self.sum / f64::from(self.n);
        *self = Acc::default();
        Some(m)
    }
}

/// The error-state EKF.
#[derive(Debug, Clone)]
pub struct FusionEkf {
    cfg: FusionConfig,
    common: CommonConfig,
    guard: InputGuard,
    nom: Nominal,
    p: Mn,
    aligned: bool,
    t_ns: i64,
    reference: Option<LocalNed>,
    last_fix: Option<GnssSample>,
    /// The horizontal velocity (NED, m/s) the last GNSS epoch gave (the receiver's, or its position
    /// difference) and that epoch's time: the pair behind the kinematic acceleration of the levelling.
    last_gnss_vel: Option<(i64, Vector3<f64>)>,
    last_gnss_update_ns: Option<i64>,
    degraded_until_ns: i64,
    gnss_gated_run: u32,
    gnss_vel_gated_run: u32,
    /// Consecutive gated updates per kind, for the divergence rule (`aiding::divergence_rule`: NHC,
    /// odometer, ZUPT).
    gated_run: [u32; MeasKind::COUNT],
    /// Whether this fix's velocity changed at most `aiding::MAX_VEHICLE_ACCEL_MPS2` since the previous fix's.
    gnss_vel_change_plausible: bool,
    // IMU detector: mean and variance (EMA) of the specific force and the rate, IMU frame
    acc_mean: Vector3<f64>,
    acc_var: Vector3<f64>,
    pub(super) gyr_mean: Vector3<f64>,
    gyr_var: Vector3<f64>,
    detector_ready: bool,
    /// The sums over the standstill before alignment that the alignment uses: the newest one of at least
    /// `imu.still_bias_min_s` ([`turn_on::StillSums`]), for the turn-on biases
    /// ([`FusionEkf::init_biases_from_still`]) and the CAN yaw-rate offset
    /// ([`FusionEkf::init_yaw_rate_offset_from_still`]).
    still_used: turn_on::StillSums,
    /// The sums of the standstill in progress (or the last one, when shorter than the minimum).
    still_cur: turn_on::StillSums,
    /// Kinematic acceleration of the vehicle (FRD) from the last two GNSS velocities and the yaw rate,
    /// removed from the low-passed specific force before levelling on the move.
    kin_accel_frd: Vector3<f64>,
    /// Acceleration in NED of the last IMU step (specific force + gravity), m/s^2.
    acc_ned: Vector3<f64>,
    last_gyro: Vector3<f64>,
    wheel_speed_mps: Option<(i64, f64, bool)>,
    /// Direction of travel: the last signal and the inference ([`reverse`]).
    dir: reverse::DirectionState,
    /// Ground speed of the last GNSS epoch (its time, m/s): the odometer's source before alignment when
    /// there are no wheel speeds.
    gnss_speed_mps: Option<(i64, f64)>,
    still: bool,
    was_still: bool,
    wheel_acc: Acc,
    yaw_acc: Acc,
    gyro_z_acc: Acc,
    nhc_last_ns: i64,
    zupt_last_ns: i64,
    mag_last_ns: i64,
    /// Before alignment: the latest magnetometer heading (vehicle, rad) and the field it came from.
    mag_pending: Option<(f64, Vector3<f64>)>,
    distance_m: f64,
    distance_std_m: f64,
    adapt: [f64; MeasKind::COUNT],
    accel_q_scale: f64,
    /// Chi-square gates for 1, 2, 3 degrees of freedom at `integrity.gate_probability`.
    gates: [f64; 3],
    stats: FusionStats,
    /// The IMU noise as configured (`cfg.imu` holds the terms in use: these raised to the learned ones).
    configured_imu: config::ImuNoiseConfig,
    /// Allan deviation of the still periods ([`selfcal`]).
    noise: selfcal::NoiseLearner,
    /// `gnss.latency_s` as configured (`cfg.gnss.latency_s` holds the one in use).
    configured_latency_s: f64,
    /// GNSS speed against wheel speed cross-correlation ([`latency`]).
    latency: latency::LatencyLearner,
    /// NIS, squared horizontal innovation and its predicted part per axis of the last tested update of
    /// each kind (for [`floor`]).
    last_innov: [Option<(f64, f64, f64)>; MeasKind::COUNT],
    /// Learned GNSS position floor (`cfg.gnss.pos_std_floor_m` holds the one in use).
    pos_floor: floor::NisFloor,
    /// Learned GNSS velocity floor.
    vel_floor: floor::NisFloor,
    /// The calibration restored at start-up ([`calibration`]), and its sigmas for the prior at alignment.
    restored: Option<crate::calibration::Calibration>,
    restored_sigma: Option<crate::calibration::CalibrationSigma>,
    /// The NIS test of the restored calibration ([`misfit`]).
    misfit: misfit::MisfitMonitor,
    /// The drift test of the restored car constants ([`misfit::DriftTest`]).
    drift: misfit::DriftTest,
}

/// What two consecutive GNSS epochs give the levelling ([`FusionEkf::gnss_pair`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct GnssPair {
    /// Change of the ground speed over the interval, m/s^2.
    a_fwd_mps2: f64,
    /// Change of the course over the interval, rad/s (None when a speed is below the course minimum).
    course_rate_radps: Option<f64>,
}

/// Time constant of the NED acceleration used to move a late GNSS velocity to its time of validity, s.
const ACC_NED_TAU_S: f64 = 0.1;

fn deg(x: f64) -> f64 {
    x.to_radians()
}

impl FusionEkf {
    /// A filter with its configuration (validate first: [`FusionConfig::validate`]).
    pub fn new(cfg: FusionConfig, common: CommonConfig) -> Self {
        let nom = Nominal {
            lat_rad: 0.0,
            lon_rad: 0.0,
            alt_m: 0.0,
            vel_ned: Vector3::zeros(),
            q_nb: UnitQuaternion::identity(),
            accel_bias: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
            odo_scale: 0.0,
            mount_pitch_rad: deg(cfg.mounting.pitch_deg),
            mount_yaw_rad: deg(cfg.mounting.yaw_deg),
            yaw_rate_offset_radps: 0.0,
            lever_arm_m: Vector3::from(cfg.gnss.lever_arm_m),
            squat_rad_per_mps2: 0.0,
            gnss_latency_s: [if cfg.gnss.learns_latency_state(cfg.gnss.latency_s) {
                0.5 * cfg.gnss.latency_prior_max_s
            } else {
                cfg.gnss.latency_s
            }; 2],
        };
        Self {
            cfg,
            common,
            guard: InputGuard::new(common.max_imu_gap_s),
            nom,
            p: Mn::identity(),
            aligned: false,
            t_ns: 0,
            reference: None,
            last_fix: None,
            last_gnss_vel: None,
            last_gnss_update_ns: None,
            degraded_until_ns: i64::MIN,
            gnss_gated_run: 0,
            gnss_vel_gated_run: 0,
            gated_run: [0; MeasKind::COUNT],
            gnss_vel_change_plausible: true,
            acc_mean: Vector3::zeros(),
            acc_var: Vector3::zeros(),
            gyr_mean: Vector3::zeros(),
            gyr_var: Vector3::zeros(),
            detector_ready: false,
            still_used: turn_on::StillSums::default(),
            still_cur: turn_on::StillSums::default(),
            kin_accel_frd: Vector3::zeros(),
            acc_ned: Vector3::zeros(),
            last_gyro: Vector3::zeros(),
            wheel_speed_mps: None,
            dir: reverse::DirectionState::default(),
            gnss_speed_mps: None,
            still: false,
            was_still: false,
            wheel_acc: Acc::default(),
            yaw_acc: Acc::default(),
            gyro_z_acc: Acc::default(),
            nhc_last_ns: i64::MIN,
            zupt_last_ns: i64::MIN,
            mag_last_ns: i64::MIN,
            mag_pending: None,
            distance_m: 0.0,
            distance_std_m: 0.0,
            adapt: [1.0; MeasKind::COUNT],
            accel_q_scale: 1.0,
            gates: [1, 2, 3].map(|m| earth::chi2_quantile(m, cfg.integrity.gate_probability)),
            stats: FusionStats::default(),
            configured_imu: cfg.imu,
            noise: selfcal::NoiseLearner::default(),
            configured_latency_s: cfg.gnss.latency_s,
            latency: latency::LatencyLearner::default(),
            last_innov: [None; MeasKind::COUNT],
            pos_floor: floor::NisFloor::new(cfg.gnss.pos_std_floor_m, floor::CAP_POS_M),
            vel_floor: floor::NisFloor::new(floor::VEL_FLOOR_MPS, floor::CAP_VEL_MPS),
            restored: None,
            restored_sigma: None,
            misfit: misfit::MisfitMonitor::default(),
            drift: misfit::DriftTest::default(),
        }
    }

    /// Counters of the measurement updates and integrity events.
    pub fn stats(&self) -> &FusionStats {
        &self.stats
    }

    /// The nominal state (for tests and diagnostics).
    pub fn nominal(&self) -> &Nominal {
        &self.nom
    }

    /// The error-state covariance.
    pub fn covariance(&self) -> &Mn {
        &self.p
    }

    /// True once the heading is initialised.
    pub fn is_aligned(&self) -> bool {
        self.aligned
    }

    /// True when the still detector fires (wheels and IMU).
    pub fn is_still(&self) -> bool {
        self.still
    }

    fn initial_covariance(&self, pos_std: f64, vel_std: f64, heading_std_rad: f64) -> Mn {
        let c = &self.cfg;
        let mut d = Vn::zeros();
        let tilt = deg(c.align.tilt_std_deg);
        let mnt = if c.mounting.estimate { deg(c.mounting.initial_std_deg) } else { 1e-6 };
        let odo = if c.wheels.enabled { c.wheels.scale_initial_std } else { 1e-6 };
        for k in 0..3 {
            d[POS + k] = pos_std * pos_std;
            d[VEL + k] = vel_std * vel_std;
            // the turn-on bias is unknown to its datasheet range until something measures it
            d[BA + k] = c.imu.accel_bias_initial_std_mps2.powi(2);
            d[BG + k] = c.imu.gyro_bias_initial_std_radps.powi(2);
        }
        d[POS + 2] *= c.gnss.vertical_factor.powi(2);
        d[ATT] = tilt * tilt;
        d[ATT + 1] = tilt * tilt;
        d[ATT + 2] = heading_std_rad * heading_std_rad;
        d[ODO] = odo * odo;
        d[MNT] = mnt * mnt;
        d[MNT + 1] = mnt * mnt;
        d[YRB] = c.yaw_rate.offset_initial_std_radps.powi(2);
        // the horizontal lever arm is learned when gnss.lever_arm_std_m > 0; the vertical one is always
        // taken as configured, and a lever arm taken as known keeps a negligible variance (the UKF's
        // Cholesky needs P > 0; docs/fusion/selfcal.md "GNSS antenna lever arm")
        let lev = if c.gnss.lever_arm_std_m > 0.0 { c.gnss.lever_arm_std_m } else { 1e-6 };
        d[LEV] = lev * lev;
        d[LEV + 1] = lev * lev;
        d[LEV + 2] = 1e-12;
        // squat and dive: a prior over the cars, learned by the vertical NHC; 0 = a rigid body (the UKF's
        // Cholesky needs P > 0)
        d[SQUAT] = if c.nhc.learns_squat() { deg(c.nhc.pitch_per_accel_std_deg_per_mps2).powi(2) } else { 1e-16 };
        // the GNSS latency: the uniform prior's variance (fusion::latency, "Latency state")
        d[GLAT] = if self.learns_latency_state() { c.gnss.latency_prior_max_s.powi(2) / 12.0 } else { 1e-16 };
        d[GLAT + 1] = d[GLAT];
        self.apply_restored_sigma(&mut d);
        Mn::from_diagonal(&d)
    }

    /// Initialise the attitude (roll/pitch from the low-passed accelerometer, heading of the vehicle
    /// given), the velocity and the position (antenna fix minus the rotated lever arm).
    fn align(&mut self, fix: &GnssSample, vel_ned: Vector3<f64>, vehicle_heading_rad: f64, heading_std_rad: f64) {
        // levelling: gravity is the low-passed specific force minus the vehicle's own acceleration
        // (f = a - g, so -g = f - a), which on the move would tilt the solution by atan(a / g)
        let kin = if self.cfg.align.compensate_acceleration { self.kin_accel_frd } else { Vector3::zeros() };
        let (roll, pitch) = crate::attitude::roll_pitch_from_accel(&(self.acc_mean - kin));
        let yaw_imu = vehicle_heading_rad - self.nom.mount_yaw_rad;
        self.nom.q_nb = UnitQuaternion::from_euler_angles(roll, pitch, yaw_imu);
        self.nom.lat_rad = fix.lat_rad;
        self.nom.lon_rad = fix.lon_rad;
        self.nom.alt_m = fix.alt_m;
        let lever = self.nom.q_nb * self.nom.lever_arm_m;
        let mut dx = Vn::zeros();
        dx.fixed_rows_mut::<3>(POS).copy_from(&(-lever));
        self.nom.inject(&dx);
        self.nom.vel_ned = vel_ned;
        let pos_std = self.gnss_pos_std(fix);
        self.p = self.initial_covariance(pos_std, 1.0, heading_std_rad);
        self.couple_position_to_lever_arm();
        self.init_biases_at_alignment();
        self.init_yaw_rate_offset_from_still();
        self.start_drift_test();
        self.aligned = true;
        self.stats.alignments += 1;
        self.last_gnss_update_ns = Some(fix.t_ns);
    }

    fn on_imu(&mut self, s: &ImuSample, dt_ns: Option<i64>) {
        let f = Vector3::from(s.accel_frd_mps2);
        let w = Vector3::from(s.gyro_frd_radps);
        self.last_gyro = w;
        self.t_ns = s.t_ns;
        let dt = dt_ns.map_or(0.0, crate::time::ns_to_s);
        self.update_detector(&f, &w, dt);
        self.gyro_z_acc.push(s.t_ns, w.z);
        if dt <= 0.0 {
            return;
        }
        self.learn_noise_step(&f, &w, dt);
        if !self.aligned {
            self.update_still_reference();
            let (a_v, w_z, hp) = self.direction_imu_terms(&f, &w, None);
            self.infer_direction_step(&a_v, w_z, dt, hp);
            self.count_unaligned_distance(dt);
            return;
        }
        let f_n = match self.cfg.variant {
            FilterVariant::Ekf => self.ekf_time_update(dt, &f, &w),
            FilterVariant::Ukf => self.ukf_time_update(dt, &f, &w),
        };
        // low-passed over ~0.1 s: the instantaneous specific force carries the vibration
        let a_now = f_n + Vector3::new(0.0, 0.0, earth::gravity_mps2(self.nom.lat_rad, self.nom.alt_m));
        self.acc_ned += (a_now - self.acc_ned) * (dt / ACC_NED_TAU_S).min(1.0);
        let (a_v, w_z, hp) = self.direction_imu_terms(&f, &w, Some(a_now));
        self.infer_direction_step(&a_v, w_z, dt, hp);
        let vh = self.nom.vel_ned.xy().norm();
        if !self.still {
            self.distance_m += vh * dt;
            self.distance_std_m += self.speed_std() * dt;
        } else {
            self.stats.still_steps += 1;
        }
        self.apply_periodic_aiding(s.t_ns);
    }

    /// The last wheel speed (m/s as measured) and whether every wheel was still, when wheels are used and
    /// it is under 0.5 s old.
    fn fresh_wheel_speed(&self) -> Option<(f64, bool)> {
        match self.wheel_speed_mps {
            Some((t, z, still)) if self.cfg.wheels.enabled && (self.t_ns - t) < 500_000_000 => Some((z, still)),
            _ => None,
        }
    }

    /// The odometer before alignment. There is no navigation solution yet, but the vehicle may already be
    /// driving (a GNSS receiver still acquiring, or moving too slowly for a course), and the distance
    /// driven must not be lost: integrate the wheel speed divided by the odometer scale (`z = (1 + s) v`,
    /// the wheel model of `on_speed`) while it is fresh, else the last GNSS ground speed (at most 2 s
    /// old). Nothing is counted while still, nor with no fresh speed at all.
    fn count_unaligned_distance(&mut self, dt: f64) {
        if self.still {
            return;
        }
        let (v, std) = match (self.fresh_wheel_speed(), self.gnss_speed_mps) {
            (Some((z, _)), _) => {
                let sf = 1.0 + self.nom.odo_scale;
                (z.abs() / sf, self.cfg.wheels.speed_std_mps.hypot(z.abs() * self.cfg.wheels.scale_initial_std))
            }
            (None, Some((t, v))) if self.t_ns.saturating_sub(t) <= 2_000_000_000 => (v, self.cfg.gnss.vel_std_mps),
            _ => return,
        };
        self.distance_m += v * dt;
        self.distance_std_m += std * dt;
    }

    /// The EKF time update: mechanisation, then `P <- Phi P Phi^T + Q_d` with `Phi = I + F dt` (only F's
    /// dynamic block is non-zero: `state::propagate_covariance`).
    fn ekf_time_update(&mut self, dt: f64, f: &Vector3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
        let f_n = self.nom.propagate(dt, f, w);
        let fc = state::error_dynamics(&self.nom, &f_n, &self.cfg);
        let phi_dyn = state::Mdyn::identity() + fc * dt;
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        self.p = state::propagate_covariance(&self.p, &phi_dyn) + state::process_noise(&self.cfg, &c_nb, self.accel_q_scale, dt);
        f_n
    }

    fn update_detector(&mut self, f: &Vector3<f64>, w: &Vector3<f64>, dt: f64) {
        if !self.detector_ready {
            self.acc_mean = *f;
            self.gyr_mean = *w;
            self.acc_var = Vector3::repeat(1.0);
            self.gyr_var = Vector3::repeat(1.0);
            self.detector_ready = true;
            return;
        }
        let a = (dt / self.cfg.zupt.detector_tau_s).clamp(0.0, 1.0);
        let al = (dt / self.cfg.align.level_tau_s).clamp(0.0, 1.0);
        let da = f - self.acc_mean;
        let dg = w - self.gyr_mean;
        self.acc_var += (da.component_mul(&da) - self.acc_var) * a;
        self.gyr_var += (dg.component_mul(&dg) - self.gyr_var) * a;
        self.acc_mean += da * al;
        self.gyr_mean += dg * a;
        if self.still && !self.aligned {
            self.still_cur.acc += f * dt;
            self.still_cur.gyr += w * dt;
            self.still_cur.s += dt;
            self.publish_still();
        }
        let quiet = self.acc_var.sum().sqrt() < self.cfg.zupt.accel_std_max_mps2
            && self.gyr_var.sum().sqrt() < self.cfg.zupt.gyro_std_max_radps;
        let wheels_still = self.fresh_wheel_speed().is_none_or(|(_, still)| still);
        let slow = !self.aligned || self.nom.vel_ned.norm() < 1.0;
        self.was_still = self.still;
        self.still = quiet && wheels_still && slow;
        if self.still && !self.was_still && !self.aligned {
            // a new standstill before alignment: its means replace the last one's once it is long enough
            // (the detector flickers as the car pulls away: a moment of "still" must not discard the stop)
            self.still_cur = turn_on::StillSums::default();
        }
        if self.still && !self.was_still {
            let g = earth::gravity_mps2(self.nom.lat_rad, self.nom.alt_m);
            let (roll, pitch) = crate::attitude::roll_pitch_from_accel(&self.acc_mean);
            let lim = deg(self.cfg.mounting.still_tilt_warning_deg);
            if (self.acc_mean.norm() - g).abs() > self.cfg.mounting.still_accel_tolerance_mps2 || roll.abs() > lim || pitch.abs() > lim {
                self.stats.still_accel_anomalies += 1;
                self.stats.last_still_accel_anomaly_frd_mps2 = Some(self.acc_mean.into());
            }
        }
    }

    fn on_gnss(&mut self, g: &GnssSample) -> Result<(), Rejection> {
        if g.fix == crate::sample::GnssFix::None {
            return Err(self.guard.reject(Rejection::NoFix));
        }
        let geo = Geodetic { lat_rad: g.lat_rad, lon_rad: g.lon_rad, alt_m: g.alt_m };
        if self.reference.is_none() {
            self.reference = Some(LocalNed::new(geo));
        }
        let prev = self.last_fix.replace(*g);
        let vel = match (g.vel_ned_mps, prev) {
            (Some(v), _) if self.cfg.gnss.use_velocity => Some(Vector3::new(v[0], v[1], 0.0)),
            (_, Some(p)) if g.t_ns > p.t_ns && g.t_ns - p.t_ns <= 2_000_000_000 => {
                let ned = LocalNed::new(Geodetic { lat_rad: p.lat_rad, lon_rad: p.lon_rad, alt_m: p.alt_m });
                let d = ned.geodetic_to_ned(&geo) / crate::time::ns_to_s(g.t_ns - p.t_ns);
                Some(Vector3::new(d.x, d.y, 0.0))
            }
            _ => None,
        };
        // along-track acceleration over the last fix interval and centripetal acceleration v w_z, FRD
        let pair = self.gnss_pair(vel, g.t_ns);
        self.gnss_vel_change_plausible = match (vel, self.last_gnss_vel) {
            (Some(v), Some((tp, pv))) if g.t_ns > tp => {
                (v - pv).norm() <= aiding::MAX_VEHICLE_ACCEL_MPS2 * crate::time::ns_to_s(g.t_ns - tp)
            }
            _ => true,
        };
        self.last_gnss_vel = vel.map(|v| (g.t_ns, v));
        let a_fwd = pair.map_or(0.0, |p| p.a_fwd_mps2);
        let speed = vel.map_or(0.0, |v| v.xy().norm());
        self.gnss_speed_mps = vel.map(|_| (g.t_ns, speed));
        if g.vel_ned_mps.is_some() && self.fresh_wheel_speed().is_some() {
            self.learn_latency_gnss(g.t_ns, speed);
        }
        // reversing: v_x = -speed, so the along-track and centripetal accelerations change sign
        let sign = if self.reversing() { -1.0 } else { 1.0 };
        let course_rate = pair.and_then(|p| p.course_rate_radps);
        self.kin_accel_frd = Vector3::new(sign * a_fwd, sign * speed * self.levelling_yaw_rate(course_rate), 0.0);
        if !self.aligned {
            self.try_align(g, vel, course_rate.is_some());
            return Ok(());
        }
        self.t_ns = self.t_ns.max(g.t_ns);
        let vel_d = g.vel_ned_mps.filter(|_| self.cfg.gnss.use_velocity && self.cfg.gnss.use_vertical_velocity).map(|v| v[2]);
        self.gnss_update(g, vel, vel_d);
        self.maybe_realign(g, vel);
        Ok(())
    }

    /// What the previous GNSS epoch (at most 2 s before `t_ns`) and this one's horizontal velocity `vel`
    /// give: the along-track acceleration over the interval and, when both speeds allow a course
    /// (`align.course_min_speed_mps`), the course rate. None without a previous epoch's velocity.
    fn gnss_pair(&self, vel: Option<Vector3<f64>>, t_ns: i64) -> Option<GnssPair> {
        let (v, (tp, pv)) = (vel?, self.last_gnss_vel?);
        if t_ns <= tp || t_ns - tp > 2_000_000_000 {
            return None;
        }
        let dt = crate::time::ns_to_s(t_ns - tp);
        let vmin = self.cfg.align.course_min_speed_mps;
        let course_rate_radps = (v.xy().norm() >= vmin && pv.xy().norm() >= vmin)
            .then(|| crate::estimate::wrap_pi(v.y.atan2(v.x) - pv.y.atan2(pv.x)) / dt);
        Some(GnssPair { a_fwd_mps2: (v.xy().norm() - pv.xy().norm()) / dt, course_rate_radps })
    }

    /// The yaw rate of the centripetal term removed before levelling, rad/s: the GNSS course rate over the
    /// last fix interval when there is one (it carries no gyro bias, which before alignment is unknown: a
    /// 3.9 deg/s turn-on offset at 8 m/s would be 0.54 m/s^2, a 3 deg roll error), else the low-passed
    /// gyro z minus its nominal bias.
    fn levelling_yaw_rate(&self, course_rate_radps: Option<f64>) -> f64 {
        course_rate_radps.unwrap_or(self.gyr_mean.z - self.nom.gyro_bias.z)
    }

    /// True (and counted) when the GNSS course at speed `v` must not give the heading: the vehicle is
    /// reversing (its course is 180 deg from its heading).
    fn course_refused(&mut self, v: &Vector3<f64>) -> bool {
        if v.xy().norm() >= self.cfg.align.course_min_speed_mps && self.reversing() {
            self.stats.course_refused_reversing += 1;
            return true;
        }
        false
    }

    /// Aligns when the fix allows it. On the move the levelling removes the vehicle's acceleration
    /// (`align.compensate_acceleration`), whose centripetal part needs the yaw rate: `have_course_rate` says
    /// whether this fix and the one before gave a GNSS course rate. Without one the moving alignment waits
    /// for the next fix instead of taking the yaw rate from the gyro, whose turn-on offset is unknown
    /// before alignment (5 deg/s at 30 m/s is 2.6 m/s^2 of centripetal acceleration: 15 deg of roll, far
    /// outside the tilt prior `align.tilt_std_deg`, from which the filter does not recover; the
    /// turn-on bias sweep's 30 m/s starts, docs/fusion.md "Turn-on biases").
    fn try_align(&mut self, g: &GnssSample, vel: Option<Vector3<f64>>, have_course_rate: bool) {
        if let Some(v) = vel
            && v.xy().norm() >= self.cfg.align.course_min_speed_mps
            && !self.course_refused(&v) {
                if self.cfg.align.compensate_acceleration && !have_course_rate {
                    return;
                }
                let course = v.y.atan2(v.x);
                self.align(g, v, course, deg(self.cfg.align.heading_std_deg));
                return;
            }
        // still: from the magnetometer, else (`align.still_unknown_heading`) with no heading source
        let pending = self.mag_pending;
        if !self.still || (pending.is_none() && !self.cfg.align.still_unknown_heading) {
            return;
        }
        // aligned with an unknown heading; a still alignment levels on the standstill's mean specific
        // force, so its tilt error is the horizontal accelerometer bias over g (`couple_tilt_to_accel_bias`);
        // then one magnetometer update, whose H gives the heading its variance and its correlation with the
        // tilt (`mag_update`)
        self.align(g, Vector3::zeros(), pending.map_or(0.0, |(h, _)| h), 2.0 * deg(self.cfg.align.realign_heading_std_deg));
        self.couple_tilt_to_accel_bias();
        if let Some((_, m)) = pending {
            self.mag_update(&m);
        }
    }

    /// Aligned, but the heading 1-sigma is above the re-alignment threshold (heading unknown).
    fn heading_lost(&self) -> bool {
        self.p[(ATT + 2, ATT + 2)].sqrt() > deg(self.cfg.align.realign_heading_std_deg)
    }

    fn maybe_realign(&mut self, g: &GnssSample, vel: Option<Vector3<f64>>) {
        let Some(v) = vel else { return };
        if self.heading_lost() && v.xy().norm() >= self.cfg.align.course_min_speed_mps && !self.course_refused(&v) {
            let course = v.y.atan2(v.x);
            self.align(g, v, course, deg(self.cfg.align.heading_std_deg));
        }
    }

    fn speed_std(&self) -> f64 {
        let v = self.nom.vel_ned;
        let n = v.xy().norm();
        if n < 1e-3 {
            return self.p[(VEL, VEL)].max(self.p[(VEL + 1, VEL + 1)]).sqrt();
        }
        let u = Vector3::new(v.x / n, v.y / n, 0.0);
        let pv = self.p.fixed_view::<3, 3>(VEL, VEL);
        (u.transpose() * pv * u)[(0, 0)].max(0.0).sqrt()
    }

    fn vehicle_heading_rad(&self) -> f64 {
        let c_nv = self.nom.q_nb.to_rotation_matrix().into_inner() * self.nom.c_bv();
        wrap_2pi(c_nv[(1, 0)].atan2(c_nv[(0, 0)]))
    }

    fn mode(&self) -> Mode {
        if !self.aligned || self.heading_lost() {
            return Mode::Aligning;
        }
        if self.t_ns < self.degraded_until_ns {
            return Mode::Degraded;
        }
        match self.last_gnss_update_ns {
            Some(t) if crate::time::ns_to_s(self.t_ns - t) <= self.cfg.gnss.outage_s => Mode::GnssAided,
            Some(t) => Mode::DeadReckoning { since_ns: t },
            None => Mode::DeadReckoning { since_ns: self.t_ns },
        }
    }

    fn on_time_gap(&mut self, t_ns: i64) {
        self.noise.on_gap();
        if !self.aligned {
            return;
        }
        // the guard has already moved its clock; the gap is the time since our last IMU step
        let gap = crate::time::ns_to_s(t_ns - self.t_ns).max(0.0);
        let qa = (self.common.gap_accel_std_mps2 * gap).powi(2);
        let qy = (self.common.gap_yaw_rate_std_radps * gap).powi(2);
        for k in 0..3 {
            self.p[(VEL + k, VEL + k)] += qa;
            self.p[(POS + k, POS + k)] += qa * gap * gap / 3.0;
        }
        self.p[(ATT + 2, ATT + 2)] += qy;
        self.t_ns = t_ns;
        self.degraded_until_ns = t_ns + crate::time::s_to_ns_trunc(self.cfg.integrity.degraded_hold_s);
    }
}

impl Estimator for FusionEkf {
    fn still_force_anomaly(&self) -> Option<crate::estimator::StillForceAnomaly> {
        let f = self.stats.last_still_accel_anomaly_frd_mps2?;
        Some(crate::estimator::StillForceAnomaly {
            periods: self.stats.still_accel_anomalies,
            last_f_frd_mps2: f,
            gravity_mps2: earth::gravity_mps2(self.nom.lat_rad, self.nom.alt_m),
        })
    }

    fn name(&self) -> &'static str {
        match self.cfg.variant {
            FilterVariant::Ekf => "fusion-ekf",
            FilterVariant::Ukf => "fusion-ukf",
        }
    }

    fn process(&mut self, s: &Sample) -> Result<(), Rejection> {
        let dt = match self.guard.admit(s) {
            Ok(dt) => dt,
            Err(Rejection::TimeGap) => {
                self.on_time_gap(s.t_ns());
                return Err(Rejection::TimeGap);
            }
            Err(e) => return Err(e),
        };
        match s {
            Sample::Imu(i) => {
                self.on_imu(i, dt);
                self.check_drift();
                Ok(())
            }
            Sample::Gnss(g) => self.on_gnss(g),
            Sample::WheelSpeed(w) => {
                let v = match self.cfg.wheels.mean {
                    config::WheelMean::Rear => 0.5 * (w.wheels_mps[2] + w.wheels_mps[3]),
                    config::WheelMean::All => 0.25 * w.wheels_mps.iter().sum::<f64>(),
                };
                let still = w.wheels_mps.iter().all(|x| x.abs() < self.cfg.wheels.still_speed_mps);
                let z = self.note_speed_direction(w.t_ns, v, w.direction, still);
                self.latency.on_speed(w.t_ns, z);
                self.on_speed(w.t_ns, z, still);
                Ok(())
            }
            Sample::VehicleSpeed(v) => {
                let still = v.speed_mps.abs() < self.cfg.wheels.still_speed_mps;
                let z = self.note_speed_direction(v.t_ns, v.speed_mps, v.direction, still);
                self.latency.on_speed(v.t_ns, z);
                self.on_speed(v.t_ns, z, still);
                Ok(())
            }
            Sample::Mag(m) => {
                self.on_mag(m.t_ns, &Vector3::from(m.mag_frd_t));
                Ok(())
            }
            Sample::YawRate(y) => {
                if self.still && !self.aligned {
                    self.still_cur.yaw_rate_sum_radps += y.yaw_rate_radps;
                    self.still_cur.yaw_rates += 1;
                    self.publish_still();
                }
                self.yaw_acc.push(y.t_ns, y.yaw_rate_radps);
                Ok(())
            }
        }
    }

    fn estimate(&self) -> Estimate {
        let geo = Geodetic { lat_rad: self.nom.lat_rad, lon_rad: self.nom.lon_rad, alt_m: self.nom.alt_m };
        let pos_ned = self.reference.map(|r| {
            let p = r.geodetic_to_ned(&geo);
            [p.x, p.y, p.z]
        });
        let d = |k: usize| self.p[(k, k)].max(0.0).sqrt();
        let v = self.nom.vel_ned;
        let c_nv = self.nom.q_nb.to_rotation_matrix().into_inner() * self.nom.c_bv();
        let (roll, pitch, _) = nalgebra::Rotation3::from_matrix_unchecked(c_nv).euler_angles();
        Estimate {
            t_ns: self.t_ns,
            mode: self.mode(),
            pos_ned_m: if self.aligned { pos_ned } else { None },
            ref_geodetic: self.reference.map(|r| r.origin),
            lat_lon_alt: self.aligned.then_some(geo),
            vel_ned_mps: [v.x, v.y, v.z],
            speed_mps: v.xy().norm(),
            heading_rad: self.vehicle_heading_rad(),
            distance_m: self.distance_m,
            accel_bias_frd_mps2: [self.nom.accel_bias.x, self.nom.accel_bias.y, self.nom.accel_bias.z],
            gyro_bias_frd_radps: [self.nom.gyro_bias.x, self.nom.gyro_bias.y, self.nom.gyro_bias.z],
            accel_scale_x: None,
            std: EstimateStd {
                speed_mps: self.speed_std(),
                distance_m: self.distance_std_m,
                vel_ned_mps: Some([d(VEL), d(VEL + 1), d(VEL + 2)]),
                heading_rad: Some((self.p[(ATT + 2, ATT + 2)] + self.p[(MNT + 1, MNT + 1)]).max(0.0).sqrt()),
                pos_ned_m: Some([d(POS), d(POS + 1), d(POS + 2)]),
            },
            accel_frd_mps2: self.aligned.then(|| (c_nv.transpose() * self.acc_ned).into()),
            roll_pitch_rad: self.aligned.then_some([roll, pitch]),
            still: Some(self.still),
        }
    }

    fn rejections(&self) -> &RejectionCounts {
        &self.guard.counts
    }

    fn calibration(&self) -> Option<crate::calibration::Calibration> {
        Some(self.learned_calibration())
    }

    fn calibration_status(&self) -> Option<crate::calibration::CalibrationStatus> {
        use crate::calibration::CalibrationSource as S;
        let relearns = self.stats.calibration_relearns;
        let source = match (&self.restored, relearns) {
            (Some(_), _) => S::Restored,
            (None, 0) => S::Cold,
            (None, _) => S::Relearned,
        };
        Some(crate::calibration::CalibrationStatus { source, relearns })
    }
    fn restore_calibration(&mut self, c: &crate::calibration::Calibration) -> bool {
        self.restore_learned_calibration(c)
    }
}
