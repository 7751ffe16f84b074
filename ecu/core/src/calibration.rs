//! Learned calibration: what a filter has estimated about its sensors that stays true across a power cycle
//! (the biases drift slowly, the odometer scale and the mounting do not change between drives), so a
//! service can persist it and give it back to the filter at the next start instead of learning it again.
//!
//! Frames and signs (as in `fusion::state`): biases in the IMU frame, IEEE 952 sense (measured = true +
//! bias); odometer scale error `k` with `wheel = (1 + k) v_forward`; mounting residual pitch and yaw of the
//! vehicle frame relative to the IMU frame (`C_bv = R_z(yaw) R_y(pitch)`); the offset of the vehicle's own
//! (CAN) yaw-rate sensor, measured = true + offset.
//!
//! Each value carries its 1-sigma ([`CalibrationSigma`]: the square root of the filter's marginal
//! error-state variance when it was read), so a restore can start as confident as the filter was, and no
//! more. Between the save and the restore the values may have drifted: [`Calibration::aged`] grows the
//! sigmas of the random constants. The mounting and the yaw-rate offset as a random walk,
//! `sigma^2 + q^2 * age_s` with the densities [`DRIFT_MNT_RAD_PER_SQRT_S`], [`DRIFT_YRB_RADPS_PER_SQRT_S`]
//! (the filter's own in-run random walks). The odometer scale is the tyres' rolling radius, which does not
//! wander without bound: it moves with the inflation pressure from one drive to the next (tyre
//! temperature, a few tenths of a bar, [`ODO_DAY_TO_DAY_STD`] = 0.1 %, reached within [`ODO_DAY_TO_DAY_TAU_S`]
//! = 1 h off as the tyres cool) and with tread wear (about 2 % of radius over a tyre's life of some three
//! years, as a random walk of density [`ODO_WEAR_PER_SQRT_S`]):
//! `sigma^2 + s_day^2 (1 - exp(-age / tau)) + q_wear^2 age`. A tyre change or a pressure correction is
//! larger than this: the misfit test finds it. The biases' floor is applied by the filter, which knows
//! their Gauss-Markov in-run sigma.
//!
//! Besides the error states, [`Calibration::aiding`] ([`LearnedAiding`], optional: a state file of
//! version 2 or 3 has none) holds what the filter's online learners found about its aiding: the IMU white
//! noise per axis from the still periods' Allan deviation with the number of block differences behind it
//! (`fusion::selfcal`), the GNSS position and velocity sigma floors from the innovations
//! (`fusion::floor`), and the GNSS latency with its 1-sigma once the online estimate was applied
//! (`fusion::latency`). None of them grows in [`Calibration::aged`]: the white noise and the latency are
//! properties of the sensor and its firmware, not random constants that wander while the car is off, and
//! a floor is a bound the filter lowers again online when the innovations allow it (its NIS means start
//! fresh at a restore).
//!
//! [`Calibration::squat`] ([`LearnedSquat`], optional: a state file before version 5 has none) is the
//! body's pitch per longitudinal acceleration (suspension squat and dive, rad per m/s^2) with its 1-sigma.
//! It does not grow in [`Calibration::aged`] (a suspension does not wander while parked); what changes it
//! is the load (passengers, luggage), which the filter covers with a floor on the restored sigma
//! ([`SQUAT_LOAD_STD_RAD_PER_MPS2`]).

use serde::{Deserialize, Serialize};

/// Where the calibration an estimator navigates with comes from (NAV_CALIB `SOURCE`, docs/output-frames.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CalibrationSource {
    /// Learned from the configured priors since this start (nothing restored).
    Cold = 1,
    /// Restored from the state file and still being tested against this drive's innovations
    /// (`fusion::misfit`).
    Restored = 2,
    /// A restored calibration did not fit (remounted IMU, another car) and was dropped: learned again from
    /// the cold-start priors.
    Relearned = 3,
}

impl CalibrationSource {
    /// The source in words, for logs and summaries.
    pub fn word(self) -> &'static str {
        match self {
            Self::Cold => "cold start",
            Self::Restored => "restored",
            Self::Relearned => "re-learned",
        }
    }
}

/// What an estimator says of its calibration besides the values ([`Calibration`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CalibrationStatus {
    /// Where the calibration in use comes from.
    pub source: CalibrationSource,
    /// Restored calibrations dropped and re-learned since start.
    pub relearns: u64,
}

/// A filter's learned calibration.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Accelerometer bias, IMU frame, m/s^2.
    pub accel_bias_mps2: [f64; 3],
    /// Gyro bias, IMU frame, rad/s.
    pub gyro_bias_radps: [f64; 3],
    /// Odometer scale-factor error k (wheel = (1 + k) true), dimensionless.
    pub odometer_scale_error: f64,
    /// Mounting residual pitch, rad.
    pub mount_pitch_rad: f64,
    /// Mounting residual yaw, rad.
    pub mount_yaw_rad: f64,
    /// Offset of the vehicle's yaw-rate sensor, rad/s.
    pub yaw_rate_offset_radps: f64,
    /// The 1-sigma of each value (`None`: unknown, as in a state file of version 2; the restore then
    /// keeps the configured prior sigmas).
    #[serde(default)]
    pub sigma: Option<CalibrationSigma>,
    /// The learned aiding terms (`None`: none learned, or a state file of version 2 or 3; the restore
    /// then leaves the learners at their cold start).
    #[serde(default)]
    pub aiding: Option<LearnedAiding>,
    /// The body's squat and dive (`None`: not learned, or a state file before version 5; the restore
    /// then starts from the configured prior).
    #[serde(default)]
    pub squat: Option<LearnedSquat>,
}

/// The body's pitch per longitudinal acceleration the filter learned (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedSquat {
    /// Pitch of the body against its velocity per m/s^2 of longitudinal acceleration, rad per m/s^2
    /// (nose up accelerating: > 0).
    pub rad_per_mps2: f64,
    /// Its 1-sigma, rad per m/s^2.
    pub std_rad_per_mps2: f64,
}

/// The smallest 1-sigma a restored squat gain keeps, rad per m/s^2 (0.05 deg per m/s^2): a change of load
/// between drives moves a pitch gradient by some 10-20 % of its 0.2-0.4 deg per m/s^2.
pub const SQUAT_LOAD_STD_RAD_PER_MPS2: f64 = 0.05 * std::f64::consts::PI / 180.0;

/// Bound of a believable squat gain and of its sigma, rad per m/s^2 (5 deg per m/s^2, the largest prior
/// the configuration allows).
const SQUAT_BOUND_RAD_PER_MPS2: f64 = 5.0 * std::f64::consts::PI / 180.0;

impl LearnedSquat {
    /// The gain finite and within the bound, its sigma finite, positive and within it too.
    pub fn is_plausible(&self) -> bool {
        let b = SQUAT_BOUND_RAD_PER_MPS2;
        self.rad_per_mps2.is_finite()
            && self.rad_per_mps2.abs() <= b
            && self.std_rad_per_mps2.is_finite()
            && self.std_rad_per_mps2 > 0.0
            && self.std_rad_per_mps2 <= b
    }
}

/// What the filter's online learners found about its aiding, with its uncertainty (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedAiding {
    /// The IMU white noise from the still periods (`None` before the first Allan difference).
    #[serde(default)]
    pub imu_noise: Option<LearnedImuNoise>,
    /// GNSS horizontal position 1-sigma floor in use, m (within the configured floor .. 2.5 m).
    pub gnss_pos_std_floor_m: f64,
    /// GNSS velocity 1-sigma floor in use, m/s (within 0.02 .. 1 m/s).
    pub gnss_vel_std_floor_mps: f64,
    /// The GNSS latency learned from the wheel speeds, only once the online estimate was applied (`None`
    /// otherwise: the latency prior stays).
    #[serde(default)]
    pub gnss_latency: Option<LearnedGnssLatency>,
}

/// The IMU white-noise densities of the Allan deviation at tau = 1 s, per IMU axis (FRD, as the filter
/// receives the samples). The relative 1-sigma of each is `1 / sqrt(2 allan_differences)`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedImuNoise {
    /// Gyro angle random walk per axis, rad/s/sqrt(Hz).
    pub gyro_arw_radps_per_sqrt_hz: [f64; 3],
    /// Accelerometer velocity random walk per axis, m/s^2/sqrt(Hz).
    pub accel_vrw_mps2_per_sqrt_hz: [f64; 3],
    /// Block differences behind them (after the learner's forgetting, at most 600).
    pub allan_differences: f64,
}

/// The GNSS latency (time of validity before the time stamp) and its 1-sigma.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedGnssLatency {
    /// Latency, s (0 .. 1 s, the learner's lag range).
    pub latency_s: f64,
    /// Its 1-sigma, s (at most 0.02 s, the learner's gate for using it).
    pub latency_std_s: f64,
}

/// Largest plausible learned gyro ARW, rad/s/sqrt(Hz): the noise learner's cap (`fusion::selfcal`).
pub const MAX_GYRO_ARW_RADPS_PER_SQRT_HZ: f64 = crate::fusion::selfcal::GYRO_ARW_CAP;
/// Largest plausible learned accelerometer VRW, m/s^2/sqrt(Hz): the noise learner's cap.
pub const MAX_ACCEL_VRW_MPS2_PER_SQRT_HZ: f64 = crate::fusion::selfcal::ACCEL_VRW_CAP;
/// Largest number of Allan differences the noise learner keeps (its memory).
pub const MAX_ALLAN_DIFFERENCES: f64 = crate::fusion::selfcal::MAX_DIFFS;
/// Largest plausible GNSS position floor, m (the floor learner's cap).
pub const MAX_GNSS_POS_FLOOR_M: f64 = crate::fusion::floor::CAP_POS_M;
/// Largest plausible GNSS velocity floor, m/s (the floor learner's cap).
pub const MAX_GNSS_VEL_FLOOR_MPS: f64 = crate::fusion::floor::CAP_VEL_MPS;
/// Largest plausible GNSS latency, s (the latency learner's lag range).
pub const MAX_GNSS_LATENCY_S: f64 = (crate::fusion::latency::LAGS - 1) as f64 * crate::fusion::latency::LAG_STEP_S;
/// Largest plausible 1-sigma of a learned GNSS latency, s (the latency learner's gate).
pub const MAX_GNSS_LATENCY_STD_S: f64 = crate::fusion::latency::LAG_STD_MAX_S;

impl LearnedAiding {
    /// The first term that is not finite or outside its bounds (the constants above; every density, floor
    /// and sigma strictly positive, the count at least 1, the latency at least 0), by its field name.
    pub fn implausible_term(&self) -> Option<&'static str> {
        let within = |v: f64, lo_excl: f64, hi: f64| v.is_finite() && v > lo_excl && v <= hi;
        if let Some(n) = self.imu_noise {
            if !n.gyro_arw_radps_per_sqrt_hz.iter().all(|v| within(*v, 0.0, MAX_GYRO_ARW_RADPS_PER_SQRT_HZ)) {
                return Some("aiding.imu_noise.gyro_arw_radps_per_sqrt_hz");
            }
            if !n.accel_vrw_mps2_per_sqrt_hz.iter().all(|v| within(*v, 0.0, MAX_ACCEL_VRW_MPS2_PER_SQRT_HZ)) {
                return Some("aiding.imu_noise.accel_vrw_mps2_per_sqrt_hz");
            }
            if !(n.allan_differences.is_finite() && n.allan_differences >= 1.0 && n.allan_differences <= MAX_ALLAN_DIFFERENCES) {
                return Some("aiding.imu_noise.allan_differences");
            }
        }
        if !within(self.gnss_pos_std_floor_m, 0.0, MAX_GNSS_POS_FLOOR_M) {
            return Some("aiding.gnss_pos_std_floor_m");
        }
        if !within(self.gnss_vel_std_floor_mps, 0.0, MAX_GNSS_VEL_FLOOR_MPS) {
            return Some("aiding.gnss_vel_std_floor_mps");
        }
        if let Some(l) = self.gnss_latency {
            if !(l.latency_s.is_finite() && (0.0..=MAX_GNSS_LATENCY_S).contains(&l.latency_s)) {
                return Some("aiding.gnss_latency.latency_s");
            }
            if !within(l.latency_std_s, 0.0, MAX_GNSS_LATENCY_STD_S) {
                return Some("aiding.gnss_latency.latency_std_s");
            }
        }
        None
    }
}

/// 1-sigma of each learned value, in the units of [`Calibration`]'s fields.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSigma {
    /// Accelerometer bias 1-sigma per IMU axis, m/s^2.
    pub accel_bias_mps2: [f64; 3],
    /// Gyro bias 1-sigma per IMU axis, rad/s.
    pub gyro_bias_radps: [f64; 3],
    /// Odometer scale-error 1-sigma, dimensionless.
    pub odometer_scale_error: f64,
    /// Mounting pitch 1-sigma, rad.
    pub mount_pitch_rad: f64,
    /// Mounting yaw 1-sigma, rad.
    pub mount_yaw_rad: f64,
    /// Yaw-rate offset 1-sigma, rad/s.
    pub yaw_rate_offset_radps: f64,
}

/// Day-to-day 1-sigma of the odometer scale error, dimensionless: the rolling radius follows the
/// inflation pressure, which follows the tyre temperature (a 10-20 K swing is 0.1-0.2 bar; about 1-2 mm of
/// rolling radius per bar on a 0.3 m tyre gives 0.03-0.13 %).
pub const ODO_DAY_TO_DAY_STD: f64 = 1.0e-3;
/// Time off over which the day-to-day part is reached (the tyres cool to ambient), s.
pub const ODO_DAY_TO_DAY_TAU_S: f64 = 3600.0;
/// Random-walk density of the tread wear's share of the odometer scale error, 1/sqrt(s): about 2 % of
/// rolling radius (6 mm of tread on 0.3 m) over 1e8 s (three years), `0.02 / sqrt(1e8)`.
pub const ODO_WEAR_PER_SQRT_S: f64 = 2.0e-6;
/// Random-walk density of the mounting angles between a save and a restore, rad/sqrt(s).
pub const DRIFT_MNT_RAD_PER_SQRT_S: f64 = 1.0e-5;
/// Random-walk density of the CAN yaw-rate offset between a save and a restore, rad/s/sqrt(s).
pub const DRIFT_YRB_RADPS_PER_SQRT_S: f64 = 1.0e-5;

/// Bounds a calibration must be within to be believed (a value outside is a damaged file or a diverged
/// filter, not a sensor): |accel bias| <= 2 m/s^2 (0.2 g), |gyro bias| <= 0.1 rad/s (5.7 deg/s),
/// |k| <= 0.2, |mounting| <= 0.35 rad (20 deg), |yaw-rate offset| <= 0.1 rad/s; everything finite; the
/// aiding block within [`LearnedAiding::implausible_term`]'s bounds; the squat within [`LearnedSquat::is_plausible`].
impl Calibration {
    /// Whether every value is finite and within the bounds above.
    pub fn is_plausible(&self) -> bool {
        self.implausible_part().is_none()
    }

    /// Which part is implausible (for an error message): `"values"`, `"sigma"`, `"squat"` or the aiding term's
    /// field name; `None` when [`Calibration::is_plausible`].
    pub fn implausible_part(&self) -> Option<&'static str> {
        let v = flat(self.accel_bias_mps2, self.gyro_bias_radps, [self.odometer_scale_error, self.mount_pitch_rad, self.mount_yaw_rad, self.yaw_rate_offset_radps]);
        if !v.iter().zip(BOUNDS).all(|(v, b)| v.is_finite() && v.abs() <= b) {
            return Some("values");
        }
        if !self.sigma.is_none_or(|s| s.is_plausible()) {
            return Some("sigma");
        }
        if !self.squat.is_none_or(|s| s.is_plausible()) {
            return Some("squat");
        }
        self.aiding.and_then(|a| a.implausible_term())
    }

    /// The calibration `age_s` seconds after it was saved: the sigmas of the random constants grown as
    /// a random walk (module doc); a negative or non-finite age (a clock set back) counts as zero. The
    /// aiding block is returned as it is (module doc: sensor properties, no growth).
    #[must_use]
    pub fn aged(mut self, age_s: f64) -> Self {
        let t = if age_s.is_finite() { age_s.max(0.0) } else { 0.0 };
        if let Some(s) = self.sigma.as_mut() {
            let grow = |x: f64, q: f64| (x * x + q * q * t).sqrt();
            let day = ODO_DAY_TO_DAY_STD * ODO_DAY_TO_DAY_STD * (1.0 - (-t / ODO_DAY_TO_DAY_TAU_S).exp());
            s.odometer_scale_error = (s.odometer_scale_error.powi(2) + day + ODO_WEAR_PER_SQRT_S.powi(2) * t).sqrt();
            s.mount_pitch_rad = grow(s.mount_pitch_rad, DRIFT_MNT_RAD_PER_SQRT_S);
            s.mount_yaw_rad = grow(s.mount_yaw_rad, DRIFT_MNT_RAD_PER_SQRT_S);
            s.yaw_rate_offset_radps = grow(s.yaw_rate_offset_radps, DRIFT_YRB_RADPS_PER_SQRT_S);
        }
        self
    }
}

impl CalibrationSigma {
    /// Every sigma finite, positive and no larger than the bound of its value (a sigma larger than the
    /// plausible range says nothing and is damage).
    pub fn is_plausible(&self) -> bool {
        let v = flat(self.accel_bias_mps2, self.gyro_bias_radps, [self.odometer_scale_error, self.mount_pitch_rad, self.mount_yaw_rad, self.yaw_rate_offset_radps]);
        v.iter().zip(BOUNDS).all(|(v, b)| v.is_finite() && *v > 0.0 && *v <= b)
    }
}

/// The bound of each value in [`flat`]'s order (the module's bounds above).
const BOUNDS: [f64; 10] = [2.0, 2.0, 2.0, 0.1, 0.1, 0.1, 0.2, 0.35, 0.35, 0.1];

/// Accelerometer, gyro, then odometer scale, mounting pitch, yaw and yaw-rate offset, in one array.
fn flat(a: [f64; 3], g: [f64; 3], rest: [f64; 4]) -> [f64; 10] {
    let mut v = [0.0; 10];
    v[..3].copy_from_slice(&a);
    v[3..6].copy_from_slice(&g);
    v[6..].copy_from_slice(&rest);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds() {
        let mut c = Calibration { accel_bias_mps2: [0.1, -0.2, 0.05], gyro_bias_radps: [1e-3; 3], odometer_scale_error: 0.01, ..Default::default() };
        assert!(c.is_plausible());
        c.gyro_bias_radps[2] = f64::NAN;
        assert!(!c.is_plausible());
        c.gyro_bias_radps[2] = 0.0;
        c.mount_yaw_rad = 0.5;
        assert!(!c.is_plausible());
        c.mount_yaw_rad = 0.0;
        c.sigma = Some(CalibrationSigma { accel_bias_mps2: [0.01; 3], gyro_bias_radps: [1e-4; 3], odometer_scale_error: 1e-3, mount_pitch_rad: 1e-3, mount_yaw_rad: 1e-3, yaw_rate_offset_radps: 1e-4 });
        assert!(c.is_plausible());
        if let Some(s) = c.sigma.as_mut() {
            s.odometer_scale_error = 0.0;
        }
        assert!(!c.is_plausible(), "a zero sigma is a certainty no filter has");
        assert_eq!(c.implausible_part(), Some("sigma"));
    }

    fn aiding() -> LearnedAiding {
        LearnedAiding {
            imu_noise: Some(LearnedImuNoise { gyro_arw_radps_per_sqrt_hz: [7e-4, 7e-4, 5e-4], accel_vrw_mps2_per_sqrt_hz: [0.01; 3], allan_differences: 42.0 }),
            gnss_pos_std_floor_m: 0.4,
            gnss_vel_std_floor_mps: 0.05,
            gnss_latency: Some(LearnedGnssLatency { latency_s: 0.15, latency_std_s: 0.01 }),
        }
    }

    /// Each aiding term outside its bounds is named; a day off changes none of them.
    #[test]
    fn aiding_bounds_and_no_ageing() {
        let c = Calibration { aiding: Some(aiding()), ..Default::default() };
        assert!(c.is_plausible());
        assert_eq!(c.aged(86_400.0), c, "noise, floors and latency do not drift between power cycles");
        type Damage = fn(&mut LearnedAiding);
        let cases: [(Damage, &str); 7] = [
            (|a| a.imu_noise.as_mut().map_or((), |n| n.gyro_arw_radps_per_sqrt_hz[2] = 0.0), "aiding.imu_noise.gyro_arw_radps_per_sqrt_hz"),
            (|a| a.imu_noise.as_mut().map_or((), |n| n.accel_vrw_mps2_per_sqrt_hz[0] = 0.06), "aiding.imu_noise.accel_vrw_mps2_per_sqrt_hz"),
            (|a| a.imu_noise.as_mut().map_or((), |n| n.allan_differences = 601.0), "aiding.imu_noise.allan_differences"),
            (|a| a.gnss_pos_std_floor_m = f64::NAN, "aiding.gnss_pos_std_floor_m"),
            (|a| a.gnss_vel_std_floor_mps = 1.5, "aiding.gnss_vel_std_floor_mps"),
            (|a| a.gnss_latency.as_mut().map_or((), |l| l.latency_s = -0.1), "aiding.gnss_latency.latency_s"),
            (|a| a.gnss_latency.as_mut().map_or((), |l| l.latency_std_s = 0.05), "aiding.gnss_latency.latency_std_s"),
        ];
        for (damage, name) in cases {
            let mut a = aiding();
            damage(&mut a);
            let bad = Calibration { aiding: Some(a), ..c };
            assert!(!bad.is_plausible(), "{name}");
            assert_eq!(bad.implausible_part(), Some(name));
        }
    }

    /// A day off grows the mounting sigma from 1e-3 to hypot(1e-3, 1e-5 * sqrt(86400)) = 3.1e-3; the
    /// odometer sigma of 1e-4 to sqrt(1e-8 + 1e-6 (1 - e^-24) + 4e-12 * 86400) = 1.16e-3, of which a
    /// minute off to 1.6e-4 and three years off to the 2 % of wear; the biases' sigmas are left
    /// alone; a negative age changes nothing.
    #[test]
    fn aged_grows_the_constants() {
        let s = CalibrationSigma { accel_bias_mps2: [0.01; 3], gyro_bias_radps: [1e-4; 3], odometer_scale_error: 1e-4, mount_pitch_rad: 1e-3, mount_yaw_rad: 1e-3, yaw_rate_offset_radps: 1e-4 };
        let c = Calibration { sigma: Some(s), ..Default::default() };
        let a = c.aged(86_400.0).sigma.unwrap_or_default();
        let want = 1e-3f64.hypot(1e-5 * 86_400f64.sqrt());
        assert!((a.mount_yaw_rad - want).abs() < 1e-9);
        let odo = |age: f64| c.aged(age).sigma.unwrap_or_default().odometer_scale_error;
        assert!((odo(86_400.0) - 1.1643e-3).abs() < 1e-6, "{}", odo(86_400.0));
        assert!(odo(60.0) < 2e-4, "{}", odo(60.0));
        assert!((odo(1e8) - 0.02).abs() < 1e-4, "{}", odo(1e8));
        assert_eq!(a.gyro_bias_radps, s.gyro_bias_radps);
        assert_eq!(c.aged(-5.0), c);
        assert_eq!(c.aged(f64::NAN), c);
    }
}
