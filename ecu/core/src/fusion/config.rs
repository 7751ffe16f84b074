//! Configuration of the production fusion filter (`[fusion]` in the estimator TOML).
//!
//! Every key names its unit. Noise terms follow IEEE Std 952: white noise as a continuous-time density
//! (velocity random walk of the accelerometer `N_a` in m/s^2/sqrt(Hz) = m/s/sqrt(s), angle random walk of
//! the gyro `N_g` in rad/s/sqrt(Hz) = rad/sqrt(s)); bias instability as a first-order Gauss-Markov process
//! with its steady-state 1-sigma and correlation time.

use crate::error::{Result, ensure};
use serde::{Deserialize, Serialize};

/// IMU noise model (IEEE 952 terms) of the IMU after the configured mounting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuNoiseConfig {
    /// Accelerometer white noise (velocity random walk), m/s^2/sqrt(Hz). Includes model error.
    pub accel_vrw_mps2_per_sqrt_hz: f64,
    /// Gyro white noise (angle random walk) of the x and y axes (and of z unless
    /// `gyro_arw_z_radps_per_sqrt_hz` is given), rad/s/sqrt(Hz).
    pub gyro_arw_radps_per_sqrt_hz: f64,
    /// Angle random walk of the z (yaw) gyro when it differs from x/y, rad/s/sqrt(Hz). On drive0708 the
    /// Allan deviation of the still periods at tau = 1 s is ~7e-4 rad/s for x/y (engine vibration) but
    /// ~1.1e-4 for z: one isotropic value either over-trusts the tilt or under-trusts the heading.
    pub gyro_arw_z_radps_per_sqrt_hz: Option<f64>,
    /// Accelerometer bias, Gauss-Markov steady-state 1-sigma, m/s^2: the in-run variation only (the
    /// turn-on offset is `accel_bias_initial_std_mps2`). Default 0.01 m/s^2 (1 mg) at `accel_bias_gm_tau_s`
    /// = 600 s, i.e. a driving noise of `sigma sqrt(2 / tau)` = 0.035 m/s^2/sqrt(h): above the thesis's
    /// characterisation of its low-cost IMU (Table 3.1, acceleration random walk K <= 0.0051 m/s^2/sqrt(h);
    /// Table 3.3, in-run change ~1e-3 m/s^2 over minutes) and covering a warm-up drift of 0.01 m/s^2 over
    /// its first 5 minutes at 1 sigma (docs/fusion.md, "In-run accelerometer bias"). It was 0.02 while it
    /// was also the initial bias uncertainty (before the turn-on prior).
    pub accel_bias_gm_std_mps2: f64,
    /// Accelerometer bias correlation time, s.
    pub accel_bias_gm_tau_s: f64,
    /// Gyro bias, Gauss-Markov steady-state 1-sigma, rad/s.
    pub gyro_bias_gm_std_radps: f64,
    /// Gyro bias correlation time, s.
    pub gyro_bias_gm_tau_s: f64,
    /// Accelerometer turn-on bias, 1-sigma per axis, m/s^2: the uncertainty of the bias at power-up,
    /// before anything measured it (the Gauss-Markov terms above are the in-run variation after that).
    /// Consumer MEMS datasheets give zero-g offsets up to +-80 mg; 0.4 m/s^2 (~40 mg) puts that bound at
    /// 2 sigma. Still at the start, the component along gravity is measured instead (`|f| - g`).
    pub accel_bias_initial_std_mps2: f64,
    /// Gyro turn-on bias, 1-sigma per axis, rad/s: consumer MEMS zero-rate offsets reach +-5 deg/s;
    /// 0.0436 rad/s (2.5 deg/s) puts that at 2 sigma. Still at the start, the mean rate measures it.
    pub gyro_bias_initial_std_radps: f64,
    /// Accelerometer bias repeatability, 1-sigma per axis, m/s^2: how far one power cycle moves the bias of
    /// the same part (its turn-on-to-turn-on variation, on top of the in-run Gauss-Markov term). A restored
    /// calibration's accelerometer bias is never trusted better than this (`fusion::calibration`).
    /// Tactical-grade datasheets quote "bias repeatability" at a few mg; consumer parts do not quote it and
    /// are no better: 0.05 m/s^2 (5 mg).
    pub accel_bias_repeatability_std_mps2: f64,
    /// Gyro bias repeatability, 1-sigma per axis, rad/s (as above, for the zero-rate offset; a standstill
    /// measures it again): 0.003 rad/s (0.17 deg/s).
    pub gyro_bias_repeatability_std_radps: f64,
    /// A standstill before alignment at least this long initialises the biases (gyro = mean rate minus
    /// Earth rate, accelerometer along gravity = `|f| - g`), s.
    pub still_bias_min_s: f64,
    /// Learn the white noise (gyro ARW, accelerometer VRW) online from the Allan deviation at 1 s of the
    /// still periods and use `max(configured, learned)`, capped (`fusion::selfcal`, docs/fusion.md
    /// "Self-calibration"). On by default since the zero-config adoption (docs/fusion.md, "The default
    /// configuration is the self-calibrating one"), together with `gnss.latency_prior_max_s` and
    /// `integrity.learn_gnss_floor`.
    pub learn_noise: bool,
}

impl Default for ImuNoiseConfig {
    fn default() -> Self {
        Self {
            accel_vrw_mps2_per_sqrt_hz: 0.005,
            gyro_arw_radps_per_sqrt_hz: 2.0e-4,
            gyro_arw_z_radps_per_sqrt_hz: None,
            accel_bias_gm_std_mps2: 0.01,
            accel_bias_gm_tau_s: 600.0,
            gyro_bias_gm_std_radps: 1.0e-3,
            gyro_bias_gm_tau_s: 600.0,
            accel_bias_initial_std_mps2: 0.4,
            gyro_bias_initial_std_radps: 0.0436,
            accel_bias_repeatability_std_mps2: 0.05,
            gyro_bias_repeatability_std_radps: 0.003,
            still_bias_min_s: 1.0,
            learn_noise: true,
        }
    }
}

/// IMU-to-vehicle residual misalignment (after the drive's `to_vehicle`): pitch and yaw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MountingConfig {
    /// Estimate the residual pitch/yaw online (from NHC and the odometer).
    pub estimate: bool,
    /// Configured residual pitch of the vehicle frame relative to the IMU frame, deg.
    pub pitch_deg: f64,
    /// Configured residual yaw, deg.
    pub yaw_deg: f64,
    /// Initial 1-sigma of the estimated residual, deg.
    pub initial_std_deg: f64,
    /// A still IMU whose specific force differs from g by more than this is reported, m/s^2.
    pub still_accel_tolerance_mps2: f64,
    /// A still IMU tilted by more than this (|roll| or |pitch|) is reported, deg.
    pub still_tilt_warning_deg: f64,
}

impl Default for MountingConfig {
    fn default() -> Self {
        Self {
            estimate: true,
            pitch_deg: 0.0,
            yaw_deg: 0.0,
            initial_std_deg: 3.0,
            still_accel_tolerance_mps2: 0.5,
            still_tilt_warning_deg: 20.0,
        }
    }
}

/// GNSS aiding.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GnssConfig {
    /// Antenna position from the IMU, vehicle FRD, m.
    pub lever_arm_m: [f64; 3],
    /// 1-sigma per axis of `lever_arm_m`, m: above 0 the filter learns the lever arm (a state per axis,
    /// observed by the GNSS position as the heading turns and by the GNSS velocity through `w x l`);
    /// 0 (default) = the lever arm is known exactly (measured with a tape). Not on by default: with a 1 m
    /// prior it learns a simulated 1.5 m lever arm within 0.2 m in 90 s, but it costs cars without one
    /// (docs/fusion/selfcal.md, "GNSS antenna lever arm").
    pub lever_arm_std_m: f64,
    /// Use the receiver's horizontal velocity when present.
    pub use_velocity: bool,
    /// Also use the receiver's vertical velocity (only for receivers that report one: an importer that
    /// writes 0 for an unknown vertical, like comma2k19's, must leave this off). It observes the vertical
    /// channel, and with the NHC (no vertical vehicle velocity: `v_d = v_fwd tan(pitch)`) the pitch and
    /// the gyro/accelerometer biases that turn into along-track velocity error in an outage.
    pub use_vertical_velocity: bool,
    /// Vertical velocity 1-sigma = this times the horizontal one (receiver Doppler geometry).
    pub vertical_velocity_factor: f64,
    /// Horizontal position 1-sigma by fix type when the receiver gives no accuracy, m:
    /// [2-D, 3-D, DGNSS, RTK float, RTK fixed].
    pub pos_std_by_fix_m: [f64; 5],
    /// Floor of the horizontal position 1-sigma, m (applied to reported accuracies too).
    pub pos_std_floor_m: f64,
    /// Vertical 1-sigma = this times the horizontal one.
    pub vertical_factor: f64,
    /// Horizontal velocity 1-sigma when the receiver gives none, m/s.
    pub vel_std_mps: f64,
    /// Receiver latency: the fix is valid this long before its time stamp, s (position and velocity are
    /// compared with the state moved back by it). Measure it without truth by cross-correlating the GNSS
    /// speed with the wheel speed (comma2k19: 0.16 s).
    pub latency_s: f64,
    /// When `latency_s` is 0 (not measured): learn it online from the GNSS speed against the wheel speeds
    /// (`fusion::latency`, docs/fusion.md "Self-calibration") and use it once its 1-sigma is <= 0.02 s.
    pub learn_latency: bool,
    /// Use a learned latency restored from navd's state file from the first sample (and its 1-sigma in
    /// place of the prior), before this drive's own estimate is applied. Off by default: on the
    /// simulator the restored latency made the first five minutes' position less consistent (share inside
    /// the 95 % ellipse 0.171 cold, 0.033 restored, 0.186 restoring everything else), because the wide
    /// prior's budget in R was covering the coloured GNSS error the filter does not model
    /// (docs/fusion/selfcal.md, "The learned aiding terms"). Off, the restored latency is kept and saved
    /// again until this drive's estimate replaces it.
    pub restore_latency: bool,
    /// Prior of a latency nobody measured: uniform on 0..this, s (consumer receivers stamp a fix 0 to
    /// ~0.2 s after its time of validity, docs/fusion.md "Integrity of the reported sigmas"). While
    /// `latency_s` is 0, the latency not compensated (prior, narrowed by the online estimate) goes into
    /// the GNSS noise through the velocity (`fusion::latency`). Default 0.2 s (docs/fusion.md, "The
    /// default configuration is the self-calibrating one"); 0 = no latency term, the stamps taken as the
    /// time of validity (what a receiver that stamps its fixes at their time of validity, such as RTKLIB's
    /// output, should say).
    pub latency_prior_max_s: f64,
    /// Estimate the latency as an error state of the filter (`fusion::latency`, "Latency state"): its
    /// prior is the uniform `0..latency_prior_max_s`, the GNSS position and velocity see it through the
    /// velocity and the acceleration (`H = -v`, `-a`), from the first epoch on. Off: the latency term in
    /// the GNSS noise and the wheel-speed cross-correlation's switched compensation instead.
    pub latency_state: bool,
    /// No accepted GNSS update for longer than this = outage (mode dead reckoning), s.
    pub outage_s: f64,
    /// This many consecutive gated GNSS positions (or twice as many velocities) = glitch or divergence:
    /// reset to GNSS.
    pub glitch_reset_count: u32,
}

impl GnssConfig {
    /// Whether the GNSS latency is an error state: asked for, a prior to start from, none configured.
    pub fn learns_latency_state(&self, configured_latency_s: f64) -> bool {
        self.latency_state && self.latency_prior_max_s > 0.0 && configured_latency_s == 0.0
    }
}

impl Default for GnssConfig {
    fn default() -> Self {
        Self {
            lever_arm_m: [0.0; 3],
            lever_arm_std_m: 0.0,
            use_velocity: true,
            use_vertical_velocity: false,
            vertical_velocity_factor: 1.5,
            pos_std_by_fix_m: [10.0, 2.5, 1.0, 0.5, 0.05],
            pos_std_floor_m: 0.03,
            vertical_factor: 2.0,
            vel_std_mps: 0.15,
            latency_s: 0.0,
            learn_latency: true,
            restore_latency: false,
            latency_prior_max_s: 0.2,
            latency_state: false,
            outage_s: 1.5,
            glitch_reset_count: 5,
        }
    }
}

/// Which wheels make the odometer speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum WheelMean {
    /// Mean of the two rear wheels.
    Rear,
    /// Mean of all four wheels.
    #[default]
    All,
}

/// Wheel-speed (odometer) aiding.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelConfig {
    /// Use wheel or vehicle speed.
    pub enabled: bool,
    /// Which wheels to average.
    pub mean: WheelMean,
    /// 1-sigma of one odometer speed update (at `update_period_s`), m/s.
    pub speed_std_mps: f64,
    /// Initial 1-sigma of the odometer scale factor (measured = (1 + k) true), dimensionless.
    pub scale_initial_std: f64,
    /// Averaging period of the wheel speeds before one update, s.
    pub update_period_s: f64,
    /// All wheels below this = still (for ZUPT), m/s.
    pub still_speed_mps: f64,
    /// This many consecutive gated odometer updates = the state's speed has left the wheels' (after an
    /// IMU silence the car went on changing speed, a damaged sample): the velocity variance is inflated by
    /// the squared innovation so the wheels are accepted again (counted in `FusionStats::wheel_resets`),
    /// as for the NHC. Without it a dead-reckoning state locked out of its odometer drifts unbounded.
    pub gated_reset_count: u32,
}

impl Default for WheelConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            mean: WheelMean::All,
            speed_std_mps: 0.05,
            scale_initial_std: 0.03,
            update_period_s: 0.1,
            still_speed_mps: 0.05,
            gated_reset_count: 20,
        }
    }
}

/// Direction of travel (reversing, docs/fusion.md "Reversing"): a direction given with the speeds (gear
/// or direction signal, or a signed speed) is used as it is; without one, it is inferred from the IMU.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReverseConfig {
    /// Infer the direction from the IMU when the speeds carry none. `false`: a speed magnitude without a
    /// direction is taken as forward (the behaviour before reversing was known).
    pub infer: bool,
    /// Length of one inference step (velocity changes compared over it), s.
    pub step_s: f64,
    /// 1-sigma of the IMU acceleration against the wheel kinematics (vibration, residual bias and tilt,
    /// wheel-speed quantisation), m/s^2.
    pub accel_std_mps2: f64,
    /// Log-likelihood ratio (forward against reverse, natural log) at which the direction is decided;
    /// 9.2 = odds of 10^4.
    pub decide_llr: f64,
    /// A direction from a signal older than this is no longer known, s.
    pub signal_timeout_s: f64,
}

impl Default for ReverseConfig {
    fn default() -> Self {
        Self { infer: true, step_s: 0.2, accel_std_mps2: 0.3, decide_llr: 9.2, signal_timeout_s: 1.0 }
    }
}

/// Non-holonomic constraints: no lateral and no vertical velocity of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NhcConfig {
    /// Apply the constraints.
    pub enabled: bool,
    /// Lateral velocity 1-sigma, m/s.
    pub lateral_std_mps: f64,
    /// Vertical velocity 1-sigma, m/s.
    pub vertical_std_mps: f64,
    /// Added lateral 1-sigma per rad/s of yaw rate (IMU not on the rear axle, side slip), m/s per rad/s.
    pub lateral_std_per_yaw_rate_mps_per_radps: f64,
    /// Position of the IMU from the point whose velocity the constraints hold for (the middle of the rear
    /// axle for a front-steered car), vehicle FRD, m. The IMU then moves with `v_imu = v_axle + w x l`:
    /// in a turn it slides sideways by `w_z l_x`, and a body pitch rate moves it vertically by `-w_y l_x`;
    /// the constraints are applied to `v_imu - w x l`. Zero = the constraints at the IMU.
    pub imu_from_axle_m: [f64; 3],
    /// Update period, s.
    pub update_period_s: f64,
    /// Below this estimated forward speed the constraints are not applied, m/s, unless every wheel reports
    /// standstill (a standing car has no lateral nor vertical velocity either, and at a standstill that the
    /// IMU's still detector does not see the NHC is the only aiding of those axes).
    pub min_speed_mps: f64,
    /// This many consecutive gated NHC updates = the velocity has diverged from the constraint (e.g. a
    /// velocity error that a turn made lateral): the horizontal velocity variance is inflated by the
    /// squared innovation so the constraint is accepted again (counted in `FusionStats::nhc_resets`).
    pub gated_reset_count: u32,
    /// Prior 1-sigma of the body's pitch per unit longitudinal acceleration (suspension squat and dive),
    /// deg per m/s^2, learned online as an error state (docs/fusion.md "Squat and dive"); 0 = not
    /// estimated (the body taken as rigid on its wheels).
    pub pitch_per_accel_std_deg_per_mps2: f64,
}

impl NhcConfig {
    /// Whether the squat and dive gain is an estimated state (`pitch_per_accel_std_deg_per_mps2` > 0).
    pub fn learns_squat(&self) -> bool {
        self.pitch_per_accel_std_deg_per_mps2 > 0.0
    }
}

impl Default for NhcConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            lateral_std_mps: 0.1,
            vertical_std_mps: 0.1,
            lateral_std_per_yaw_rate_mps_per_radps: 2.0,
            imu_from_axle_m: [0.0; 3],
            update_period_s: 0.1,
            min_speed_mps: 0.5,
            gated_reset_count: 20,
            pitch_per_accel_std_deg_per_mps2: 0.3,
        }
    }
}

/// Zero-velocity and zero-angular-rate updates when still.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ZuptConfig {
    /// Apply ZUPT and ZARU.
    pub enabled: bool,
    /// Time constant of the IMU mean/variance detector, s.
    pub detector_tau_s: f64,
    /// Accelerometer 1-sigma (over the detector window) below which the IMU is quiet, m/s^2.
    pub accel_std_max_mps2: f64,
    /// Gyro 1-sigma below which the IMU is quiet, rad/s.
    pub gyro_std_max_radps: f64,
    /// ZUPT velocity 1-sigma, m/s.
    pub vel_std_mps: f64,
    /// ZARU angular-rate 1-sigma, rad/s.
    pub rate_std_radps: f64,
    /// Update period, s.
    pub update_period_s: f64,
    /// This many consecutive gated ZUPTs = the velocity has diverged while the vehicle stands (a standstill
    /// is a fact the detector and the wheels agree on): the velocity variance is inflated by the squared
    /// innovation so the update is accepted again (counted in `FusionStats::zupt_resets`), as for the NHC.
    pub gated_reset_count: u32,
}

impl Default for ZuptConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            detector_tau_s: 0.5,
            accel_std_max_mps2: 0.2,
            gyro_std_max_radps: 0.06,
            vel_std_mps: 0.02,
            rate_std_radps: 0.005,
            update_period_s: 0.1,
            gated_reset_count: 10,
        }
    }
}

/// Magnetometer heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MagConfig {
    /// Use the magnetometer heading (off by default: an uncalibrated magnetometer in a car is biased by
    /// tens of degrees; calibrate it first).
    pub enabled: bool,
    /// Magnetic declination (true = magnetic + declination), deg, east positive.
    pub declination_deg: f64,
    /// Heading 1-sigma, deg.
    pub heading_std_deg: f64,
    /// Update period, s.
    pub update_period_s: f64,
}

impl Default for MagConfig {
    fn default() -> Self {
        Self { enabled: false, declination_deg: 0.0, heading_std_deg: 5.0, update_period_s: 1.0 }
    }
}

/// Vehicle yaw rate (CAN) as an extra rate sensor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct YawRateConfig {
    /// Use it.
    pub enabled: bool,
    /// 1-sigma of one update, rad/s.
    pub std_radps: f64,
    /// Initial 1-sigma of the sensor's offset (estimated as a state), rad/s.
    pub offset_initial_std_radps: f64,
    /// Update period, s.
    pub update_period_s: f64,
}

impl Default for YawRateConfig {
    fn default() -> Self {
        Self { enabled: true, std_radps: 0.005, offset_initial_std_radps: 0.02, update_period_s: 0.1 }
    }
}

/// Alignment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlignConfig {
    /// GNSS speed above which the course sets the heading, m/s.
    pub course_min_speed_mps: f64,
    /// Time constant of the accelerometer low-pass used for roll/pitch, s.
    pub level_tau_s: f64,
    /// Initial roll/pitch 1-sigma, deg.
    pub tilt_std_deg: f64,
    /// Initial heading 1-sigma, deg.
    pub heading_std_deg: f64,
    /// Heading 1-sigma above which the heading counts as lost (re-alignment from the course), deg.
    pub realign_heading_std_deg: f64,
    /// When still with no heading source (no course, no magnetometer): align anyway, level from the
    /// accelerometer and the heading unknown (1-sigma twice `realign_heading_std_deg`), so position and
    /// velocity are published from the first fix; the heading comes from the GNSS course once moving
    /// (the re-alignment rule). The mode stays `aligning` while the heading is unknown.
    pub still_unknown_heading: bool,
    /// Level on the move with the vehicle's acceleration removed from the low-passed specific force:
    /// along-track from the last two GNSS speeds, centripetal = speed x yaw rate. Without it, aligning
    /// while accelerating at a tilts the solution by atan(a / g) (comma2k19: 2 m/s^2 at the first fix).
    pub compensate_acceleration: bool,
}

impl Default for AlignConfig {
    fn default() -> Self {
        Self {
            course_min_speed_mps: 3.0,
            level_tau_s: 1.0,
            tilt_std_deg: 2.0,
            heading_std_deg: 5.0,
            realign_heading_std_deg: 30.0,
            still_unknown_heading: false,
            compensate_acceleration: true,
        }
    }
}

/// Integrity: gating and adaptive noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrityConfig {
    /// Chi-square gate probability for every measurement (e.g. 0.999).
    pub gate_probability: f64,
    /// Innovation-based adaptive R (per measurement type, a scale on R from the normalised NIS).
    pub adaptive_r: bool,
    /// Adaptive Q: scale the accelerometer white noise from the GNSS velocity NIS.
    pub adaptive_q: bool,
    /// Learn the GNSS position and velocity sigma floors from the innovations (a floor raised while the
    /// mean NIS is persistently above its 1 % bound, `fusion::floor`, docs/fusion.md "Self-calibration";
    /// `gnss.pos_std_floor_m` is where it starts and its lowest value). On by default with the other
    /// learners (docs/fusion.md, "The default configuration is the self-calibrating one"; alone, on
    /// drive0708, it made the 30 s and 60 s outage medians worse).
    pub learn_gnss_floor: bool,
    /// Forgetting factor of the adaptive scales per update (0..1).
    pub adaptive_rate: f64,
    /// Bounds of the adaptive scales.
    pub adaptive_min: f64,
    /// Upper bound.
    pub adaptive_max: f64,
    /// Mode stays `degraded` this long after a glitch reset, s.
    pub degraded_hold_s: f64,
}

impl Default for IntegrityConfig {
    fn default() -> Self {
        Self {
            gate_probability: 0.9999,
            adaptive_r: true,
            adaptive_q: false,
            learn_gnss_floor: true,
            adaptive_rate: 0.02,
            adaptive_min: 0.5,
            adaptive_max: 25.0,
            degraded_hold_s: 5.0,
        }
    }
}

/// Which filter runs on the (shared) error-state model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FilterVariant {
    /// Error-state EKF: covariance propagated with the linearised F (`state::error_dynamics`).
    #[default]
    Ekf,
    /// Error-state UKF: covariance propagated by the unscented transform of the error state through the
    /// nonlinear strapdown mechanisation (`fusion::ukf`); the measurement updates are the EKF's.
    Ukf,
}

/// The whole fusion configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct FusionConfig {
    /// EKF or UKF on the same error-state model.
    pub variant: FilterVariant,
    /// IMU noise.
    pub imu: ImuNoiseConfig,
    /// Mounting.
    pub mounting: MountingConfig,
    /// GNSS.
    pub gnss: GnssConfig,
    /// Wheels.
    pub wheels: WheelConfig,
    /// Direction of travel (reversing).
    pub reverse: ReverseConfig,
    /// NHC.
    pub nhc: NhcConfig,
    /// ZUPT/ZARU.
    pub zupt: ZuptConfig,
    /// Magnetometer.
    pub mag: MagConfig,
    /// CAN yaw rate.
    pub yaw_rate: YawRateConfig,
    /// Alignment.
    pub align: AlignConfig,
    /// Integrity.
    pub integrity: IntegrityConfig,
}

fn pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

impl FusionConfig {
    /// Validate every value.
    pub fn validate(&self) -> Result<()> {
        let i = &self.imu;
        ensure(pos(i.accel_vrw_mps2_per_sqrt_hz) && pos(i.gyro_arw_radps_per_sqrt_hz), "fusion.imu.*_per_sqrt_hz", "must be > 0")?;
        ensure(i.gyro_arw_z_radps_per_sqrt_hz.is_none_or(pos), "fusion.imu.gyro_arw_z_radps_per_sqrt_hz", "must be > 0")?;
        ensure(pos(i.accel_bias_gm_std_mps2) && pos(i.gyro_bias_gm_std_radps), "fusion.imu.*_gm_std", "must be > 0")?;
        ensure(pos(i.accel_bias_gm_tau_s) && pos(i.gyro_bias_gm_tau_s), "fusion.imu.*_gm_tau_s", "must be > 0")?;
        ensure(pos(i.accel_bias_initial_std_mps2) && pos(i.gyro_bias_initial_std_radps), "fusion.imu.*_bias_initial_std_*", "must be > 0")?;
        ensure(
            pos(i.accel_bias_repeatability_std_mps2) && pos(i.gyro_bias_repeatability_std_radps),
            "fusion.imu.*_bias_repeatability_std_*",
            "must be > 0",
        )?;
        ensure(i.still_bias_min_s.is_finite() && i.still_bias_min_s >= 0.1, "fusion.imu.still_bias_min_s", "must be >= 0.1 s")?;
        let m = &self.mounting;
        ensure(m.pitch_deg.abs() <= 45.0 && m.yaw_deg.abs() <= 45.0, "fusion.mounting.pitch_deg/yaw_deg", "must be within +-45 deg (put large rotations in to_vehicle)")?;
        ensure(pos(m.initial_std_deg) && pos(m.still_accel_tolerance_mps2) && pos(m.still_tilt_warning_deg), "fusion.mounting.*", "must be > 0")?;
        let g = &self.gnss;
        ensure(g.lever_arm_m.iter().all(|x| x.is_finite() && x.abs() <= 20.0), "fusion.gnss.lever_arm_m", "must be finite, within 20 m")?;
        ensure(g.lever_arm_std_m.is_finite() && (0.0..=10.0).contains(&g.lever_arm_std_m), "fusion.gnss.lever_arm_std_m", "must be within 0..10 m")?;
        ensure(g.pos_std_by_fix_m.iter().all(|x| pos(*x)) && pos(g.pos_std_floor_m), "fusion.gnss.pos_std_*", "must be > 0")?;
        ensure(pos(g.vertical_factor) && pos(g.vertical_velocity_factor) && pos(g.vel_std_mps) && pos(g.outage_s), "fusion.gnss.*", "must be > 0")?;
        ensure(g.latency_s.is_finite() && (0.0..=1.0).contains(&g.latency_s), "fusion.gnss.latency_s", "must be within 0..1 s")?;
        ensure(
            g.latency_prior_max_s.is_finite() && (0.0..=1.0).contains(&g.latency_prior_max_s),
            "fusion.gnss.latency_prior_max_s",
            "must be within 0..1 s",
        )?;
        ensure(g.glitch_reset_count >= 1, "fusion.gnss.glitch_reset_count", "must be >= 1")?;
        let w = &self.wheels;
        ensure(pos(w.speed_std_mps) && pos(w.scale_initial_std) && pos(w.update_period_s) && pos(w.still_speed_mps), "fusion.wheels.*", "must be > 0")?;
        let rv = &self.reverse;
        ensure(pos(rv.step_s) && pos(rv.accel_std_mps2) && pos(rv.decide_llr) && pos(rv.signal_timeout_s), "fusion.reverse.*", "must be > 0")?;
        let n = &self.nhc;
        ensure(pos(n.lateral_std_mps) && pos(n.vertical_std_mps) && pos(n.update_period_s), "fusion.nhc.*", "must be > 0")?;
        ensure(n.lateral_std_per_yaw_rate_mps_per_radps >= 0.0 && n.min_speed_mps >= 0.0, "fusion.nhc.*", "must be >= 0")?;
        ensure(n.imu_from_axle_m.iter().all(|x| x.is_finite() && x.abs() <= 10.0), "fusion.nhc.imu_from_axle_m", "must be finite, within 10 m")?;
        ensure(n.gated_reset_count >= 1, "fusion.nhc.gated_reset_count", "must be >= 1")?;
        ensure(
            n.pitch_per_accel_std_deg_per_mps2.is_finite() && (0.0..=5.0).contains(&n.pitch_per_accel_std_deg_per_mps2),
            "fusion.nhc.pitch_per_accel_std_deg_per_mps2",
            "must be within 0..5 deg per m/s^2",
        )?;
        let z = &self.zupt;
        ensure(pos(z.detector_tau_s) && pos(z.accel_std_max_mps2) && pos(z.gyro_std_max_radps), "fusion.zupt.*", "must be > 0")?;
        ensure(pos(z.vel_std_mps) && pos(z.rate_std_radps) && pos(z.update_period_s), "fusion.zupt.*", "must be > 0")?;
        ensure(z.gated_reset_count >= 1, "fusion.zupt.gated_reset_count", "must be >= 1")?;
        ensure(self.wheels.gated_reset_count >= 1, "fusion.wheels.gated_reset_count", "must be >= 1")?;
        ensure(self.mag.declination_deg.abs() <= 180.0 && pos(self.mag.heading_std_deg) && pos(self.mag.update_period_s), "fusion.mag.*", "declination within +-180, std and period > 0")?;
        ensure(pos(self.yaw_rate.std_radps) && pos(self.yaw_rate.offset_initial_std_radps) && pos(self.yaw_rate.update_period_s), "fusion.yaw_rate.*", "must be > 0")?;
        let a = &self.align;
        ensure(a.course_min_speed_mps >= 0.5, "fusion.align.course_min_speed_mps", "must be >= 0.5")?;
        ensure(pos(a.level_tau_s) && pos(a.tilt_std_deg) && pos(a.heading_std_deg), "fusion.align.*", "must be > 0")?;
        ensure(a.realign_heading_std_deg > a.heading_std_deg, "fusion.align.realign_heading_std_deg", "must exceed heading_std_deg")?;
        let t = &self.integrity;
        ensure(t.gate_probability > 0.5 && t.gate_probability < 1.0, "fusion.integrity.gate_probability", "must be in (0.5, 1)")?;
        ensure(t.adaptive_rate > 0.0 && t.adaptive_rate < 1.0, "fusion.integrity.adaptive_rate", "must be in (0, 1)")?;
        ensure(pos(t.adaptive_min) && t.adaptive_min <= 1.0 && t.adaptive_max >= 1.0, "fusion.integrity.adaptive_min/max", "need 0 < min <= 1 <= max")?;
        ensure(t.degraded_hold_s >= 0.0, "fusion.integrity.degraded_hold_s", "must be >= 0")
    }
}
