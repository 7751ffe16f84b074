//! The one interface every estimator implements, the rejection reasons, and the input guard that
//! applies the bad-input rules the same way for all of them.
//!
//! # Bad-input rules (documented, counted)
//! Checked in this order, per sample, by [`InputGuard::admit`]:
//! 1. [`Rejection::NonFinite`]: any NaN/Inf field (including present optional GNSS fields). Dropped.
//! 2. [`Rejection::OutOfRange`]: IMU specific force above 16 g or rate above 35 rad/s on any axis, GNSS
//!    latitude outside [-pi/2, pi/2] or longitude outside [-2 pi, 2 pi], height outside [-1e4, 1e5] m,
//!    speeds below -30 m/s (a signed source reversing; no car reverses at 108 km/h) or above 150 m/s.
//!    Dropped.
//! 3. [`Rejection::Duplicate`]: a timestamp equal to the last accepted one *of the same stream*. Dropped.
//! 4. [`Rejection::OutOfOrder`]: older than the last accepted one of the same stream. Dropped.
//!    (Different streams may interleave freely; a GNSS sample is applied at the filter's current time.)
//! 5. [`Rejection::TimeGap`]: an IMU sample more than `max_imu_gap_s` after the previous IMU sample. The
//!    sample is *not* integrated (integrating one huge step would be wrong), but it re-anchors the IMU
//!    clock: the estimator inflates its covariance by the process noise over the gap plus an assumed
//!    unknown acceleration and yaw rate (`common.gap_accel_std_mps2`, `common.gap_yaw_rate_std_radps`)
//!    times the gap, forgets the previous
//!    IMU sample (so the trapezoid of Eq. 5.13-5.15 restarts), and the next IMU sample propagates normally.
//! 6. [`Rejection::NoFix`] (by the estimators): GNSS with fix `None`: treated as outage.
//! 7. [`Rejection::NumericalFailure`] (by the estimators): a Cholesky/inversion that failed even after
//!    repair, or particle weights that all underflowed: the step is undone/reset, never NaN.
//!
//! Rejected samples never change the state except in the `TimeGap` case described above.

use crate::estimate::Estimate;
use crate::sample::{Sample, Stream};
use serde::{Deserialize, Serialize};

/// Why a sample was not used. Every rejection is counted in [`RejectionCounts`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "kebab-case")]
pub enum Rejection {
    /// NaN or infinite field.
    #[error("non-finite value")]
    NonFinite,
    /// Physically implausible value.
    #[error("value out of range")]
    OutOfRange,
    /// Same timestamp as the previous sample of this stream.
    #[error("duplicate timestamp")]
    Duplicate,
    /// Older than the previous sample of this stream.
    #[error("out-of-order timestamp")]
    OutOfOrder,
    /// IMU time gap above the configured maximum (sample re-anchors the clock, see module doc).
    #[error("time gap above maximum")]
    TimeGap,
    /// GNSS sample without a fix.
    #[error("GNSS without fix")]
    NoFix,
    /// Numerical failure (Cholesky, inversion, weight underflow) even after repair.
    #[error("numerical failure")]
    NumericalFailure,
}

impl Rejection {
    /// All reasons, in counter order.
    pub const ALL: [Rejection; 7] = [
        Rejection::NonFinite,
        Rejection::OutOfRange,
        Rejection::Duplicate,
        Rejection::OutOfOrder,
        Rejection::TimeGap,
        Rejection::NoFix,
        Rejection::NumericalFailure,
    ];
}

/// Counters of rejections by reason, plus counted numerical repairs that did succeed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RejectionCounts {
    /// Per reason, indexed like [`Rejection::ALL`].
    pub by_reason: [u64; 7],
    /// Covariance repairs that succeeded (symmetrisation + jitter before a Cholesky), not rejections.
    pub repairs: u64,
}

impl RejectionCounts {
    /// Count one rejection.
    pub fn count(&mut self, r: Rejection) {
        self.by_reason[r as usize] += 1;
    }
    /// Count of one reason.
    pub fn get(&self, r: Rejection) -> u64 {
        self.by_reason[r as usize]
    }
    /// Total rejections.
    pub fn total(&self) -> u64 {
        self.by_reason.iter().sum()
    }
}

/// The interface every estimator implements. Sans-IO: samples in, estimate out; time comes only from
/// the samples. Deterministic; no allocation per call.
pub trait Estimator: EstimatorClone + Send + core::fmt::Debug {
    /// Short name, as in [`crate::estimators::EstimatorKind`] (e.g. `"ukf"`).
    fn name(&self) -> &'static str;
    /// Feed one sample. `Err` means it was rejected (and counted); the state stays finite.
    fn process(&mut self, s: &Sample) -> Result<(), Rejection>;
    /// The current estimate.
    fn estimate(&self) -> Estimate;
    /// Rejection counters.
    fn rejections(&self) -> &RejectionCounts;
    /// The learned calibration to persist, for estimators that learn one (default: none).
    fn calibration(&self) -> Option<crate::calibration::Calibration> {
        None
    }
    /// Where the calibration in use comes from and how often a restored one was dropped, for estimators
    /// that learn one (default: none).
    fn calibration_status(&self) -> Option<crate::calibration::CalibrationStatus> {
        None
    }
    /// Starts from a persisted calibration (call before the first sample). `true` when it was taken;
    /// `false` when this estimator learns none or the values are implausible (default: not taken).
    fn restore_calibration(&mut self, _c: &crate::calibration::Calibration) -> bool {
        false
    }
    /// Still periods whose specific force was far from what a level, correctly mounted IMU reads
    /// ([0, 0, -g] in FRD), for estimators that check it (default: not checked).
    fn still_force_anomaly(&self) -> Option<StillForceAnomaly> {
        None
    }
}

/// What the still detector saw when the specific force at rest was far from [0, 0, -g] (vehicle FRD): a
/// wrong `to_vehicle`, a faulty accelerometer, or a vehicle parked on a steep slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StillForceAnomaly {
    /// Still periods that started with such a force.
    pub periods: u64,
    /// Mean specific force at the start of the last one, vehicle FRD, m/s^2.
    pub last_f_frd_mps2: [f64; 3],
    /// Local gravity there, m/s^2.
    pub gravity_mps2: f64,
}

impl StillForceAnomaly {
    /// The axis (0 = x forward, 1 = y right, 2 = z down) and sign of the largest component of the still
    /// specific force. A correctly mounted, level IMU reads (2, -1): the reaction to gravity points up, -z.
    pub fn dominant_axis(&self) -> (usize, f64) {
        let f = self.last_f_frd_mps2;
        let i = (0..3).max_by(|&a, &b| f[a].abs().total_cmp(&f[b].abs())).unwrap_or(2);
        (i, if f[i] >= 0.0 { 1.0 } else { -1.0 })
    }

    /// A correction for the mounting: the smallest rotation among the 24 axis-aligned ones that turns the
    /// measured still force's dominant axis onto -z, to pre-multiply the configured `to_vehicle` with
    /// (`to_vehicle_new = R to_vehicle`). `None` when the force is already on -z. Gravity alone cannot
    /// tell a rotation about the vertical: the heading of the mounting must still be checked by driving
    /// straight (the GNSS course against the forward axis).
    pub fn axis_correction(&self) -> Option<[[f64; 3]; 3]> {
        let (axis, sign) = self.dominant_axis();
        if axis == 2 && sign < 0.0 {
            return None;
        }
        let mut best: Option<([[f64; 3]; 3], f64)> = None;
        for perm in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
            for signs in 0..8u8 {
                let mut r = [[0.0; 3]; 3];
                for (row, &col) in perm.iter().enumerate() {
                    r[row][col] = if signs & (1 << row) != 0 { -1.0 } else { 1.0 };
                }
                let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
                    + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
                // R maps the sensor's dominant axis (unit vector e_axis * sign) to -z
                if det < 0.5 || r[2][axis] * sign > -0.5 {
                    continue;
                }
                // the smallest rotation (largest trace); between equals, the one that keeps the forward axis
                let score = 10.0 * (r[0][0] + r[1][1] + r[2][2]) + r[0][0];
                if best.is_none_or(|(_, t)| score > t) {
                    best = Some((r, score));
                }
            }
        }
        best.map(|(r, _)| r)
    }
}

/// A copy of a boxed estimator in its current state: the outage benchmark replays a drive once and forks
/// the estimator at each outage start instead of replaying every window from the beginning (the state is
/// plain data, so the fork continues exactly as a replay from the start would). Implemented for every
/// `Clone` estimator; not used in the per-sample path.
pub trait EstimatorClone {
    /// The copy.
    fn clone_box(&self) -> Box<dyn Estimator>;
}

impl<T: Estimator + Clone + 'static> EstimatorClone for T {
    fn clone_box(&self) -> Box<dyn Estimator> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn Estimator> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Shared per-sample validation (the rules in the module doc). Each estimator owns one.
#[derive(Debug, Clone)]
pub struct InputGuard {
    last_ns: [Option<i64>; Stream::COUNT],
    max_imu_gap_ns: i64,
    /// The counters (estimators add their own NoFix / NumericalFailure here too).
    pub counts: RejectionCounts,
}

const G: f64 = crate::sample::STANDARD_GRAVITY_MPS2;

impl InputGuard {
    /// A guard with the given maximum IMU gap, s.
    pub fn new(max_imu_gap_s: f64) -> Self {
        Self { last_ns: [None; Stream::COUNT], max_imu_gap_ns: crate::time::s_to_ns_trunc(max_imu_gap_s), counts: RejectionCounts::default() }
    }

    /// Last accepted timestamp of a stream.
    pub fn last_ns(&self, s: Stream) -> Option<i64> {
        self.last_ns[s as usize]
    }

    /// Apply rules 1-5. On `Ok(Some(dt_ns))` the IMU sample follows the previous one by `dt_ns`; on
    /// `Ok(None)` it is the first of its stream (or not an IMU sample). On `Err(TimeGap)` the clock has
    /// been re-anchored (see module doc); every `Err` has been counted.
    pub fn admit(&mut self, s: &Sample) -> Result<Option<i64>, Rejection> {
        let r = self.check(s);
        if let Err(e) = r {
            self.counts.count(e);
        }
        r
    }

    fn check(&mut self, s: &Sample) -> Result<Option<i64>, Rejection> {
        if !s.is_finite() {
            return Err(Rejection::NonFinite);
        }
        if !in_range(s) {
            return Err(Rejection::OutOfRange);
        }
        let t = s.t_ns();
        let slot = &mut self.last_ns[s.stream() as usize];
        let prev = *slot;
        match prev {
            Some(p) if t == p => return Err(Rejection::Duplicate),
            Some(p) if t < p => return Err(Rejection::OutOfOrder),
            _ => {}
        }
        *slot = Some(t);
        match (s, prev) {
            (Sample::Imu(_), Some(p)) => {
                let dt = t - p;
                if dt > self.max_imu_gap_ns { Err(Rejection::TimeGap) } else { Ok(Some(dt)) }
            }
            _ => Ok(None),
        }
    }

    /// Count a rejection decided by the estimator (NoFix, NumericalFailure) and return it.
    pub fn reject(&mut self, r: Rejection) -> Rejection {
        self.counts.count(r);
        r
    }
}

fn in_range(s: &Sample) -> bool {
    let speed_ok = |v: f64| (-30.0..=150.0).contains(&v);
    match s {
        Sample::Imu(i) => {
            i.accel_frd_mps2.iter().all(|a| a.abs() <= 16.0 * G) && i.gyro_frd_radps.iter().all(|w| w.abs() <= 35.0)
        }
        Sample::WheelSpeed(w) => w.wheels_mps.iter().all(|v| speed_ok(*v)),
        Sample::VehicleSpeed(v) => speed_ok(v.speed_mps),
        Sample::Gnss(g) => {
            g.lat_rad.abs() <= core::f64::consts::FRAC_PI_2
                && g.lon_rad.abs() <= core::f64::consts::TAU
                && (-1e4..=1e5).contains(&g.alt_m)
                && g.vel_ned_mps.is_none_or(|v| v.iter().all(|c| c.abs() <= 150.0))
                && g.h_acc_m.is_none_or(|a| a >= 0.0)
                && g.speed_acc_mps.is_none_or(|a| a >= 0.0)
        }
        Sample::Mag(m) => m.mag_frd_t.iter().all(|b| b.abs() <= 1e-2),
        Sample::YawRate(y) => y.yaw_rate_radps.abs() <= 35.0,
    }
}
