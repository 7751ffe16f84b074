//! Adapter from the benchmark's [`Nav`] to the `ecu` crate's [`ecu::Estimator`] trait, so every estimator
//! of the core (LKF, KGCA, IKF, EKF, AEKF, UKF, PF, dr-hold) runs in the benchmark unchanged.
//!
//! Mapping of the inputs (both sides are vehicle frame FRD, SI, ns):
//! - IMU as is; wheels: the four wheel speeds when present, else the vehicle speed; yaw rate as is;
//! - magnetometer: uT -> T;
//! - GNSS: degrees -> radians; fix code of the generic CSV (0 none, 1 single, 2 differential/float,
//!   4 RTK fixed) -> `GnssFix`; an unknown fix (empty column) is taken as a 3-D fix.
//!
//! Output: the estimator's geodetic position (or its NED position at its reference), extrapolated with
//! its velocity from its time of validity to the asked truth epoch (at most one IMU period).

use nalgebra::Vector3;

use super::{Nav, NavEstimate, NavFactory, Sample};
use crate::drive::DriveToml;
use crate::error::{CosimError, Result};
use crate::geo::{self, Lla};

/// wheels.csv's direction as the core's.
pub fn to_ecu_direction(d: crate::drive::WheelDirection) -> ecu::Direction {
    match d {
        crate::drive::WheelDirection::Forward => ecu::Direction::Forward,
        crate::drive::WheelDirection::Reverse => ecu::Direction::Reverse,
        crate::drive::WheelDirection::Unknown => ecu::Direction::Unknown,
    }
}

/// Converts one benchmark sample to the core's sample type.
pub fn to_ecu(s: &Sample) -> Option<ecu::Sample> {
    Some(match s {
        Sample::Imu { t_ns, accel_frd_mps2, gyro_frd_radps } => ecu::Sample::Imu(ecu::ImuSample {
            t_ns: *t_ns,
            accel_frd_mps2: *accel_frd_mps2,
            gyro_frd_radps: *gyro_frd_radps,
        }),
        Sample::Wheels(w) => match (w.wheels_mps, w.speed_mps) {
            (Some(ws), _) => ecu::Sample::WheelSpeed(ecu::WheelSpeedSample { t_ns: w.t_ns, wheels_mps: ws, direction: to_ecu_direction(w.direction) }),
            (None, Some(v)) => ecu::Sample::VehicleSpeed(ecu::VehicleSpeedSample { t_ns: w.t_ns, speed_mps: v, direction: to_ecu_direction(w.direction) }),
            (None, None) => return None,
        },
        Sample::YawRate(y) => {
            ecu::Sample::YawRate(ecu::YawRateSample { t_ns: y.t_ns, yaw_rate_radps: y.yaw_rate_radps })
        }
        Sample::Mag(m) => ecu::Sample::Mag(ecu::MagSample {
            t_ns: m.t_ns,
            mag_frd_t: [m.mag_ut[0] * 1e-6, m.mag_ut[1] * 1e-6, m.mag_ut[2] * 1e-6],
        }),
        Sample::Gnss(g) => ecu::Sample::Gnss(ecu::GnssSample {
            t_ns: g.t_ns,
            lat_rad: g.lat_deg.to_radians(),
            lon_rad: g.lon_deg.to_radians(),
            alt_m: g.alt_m,
            vel_ned_mps: g.vel_ned_mps,
            fix: match g.fix {
                None | Some(1) => ecu::GnssFix::Fix3d,
                Some(0) => ecu::GnssFix::None,
                Some(2) | Some(3) => ecu::GnssFix::Dgnss,
                Some(_) => ecu::GnssFix::RtkFixed,
            },
            num_sats: None,
            hdop: None,
            h_acc_m: g.h_acc_m,
            speed_acc_mps: None,
        }),
    })
}

/// One core estimator in the benchmark.
#[derive(Debug, Clone)]
pub struct EcuNav {
    inner: Box<dyn ecu::Estimator>,
}

impl Nav for EcuNav {
    fn feed(&mut self, s: &Sample) {
        if let Some(e) = to_ecu(s) {
            // a rejection is counted by the estimator itself; the benchmark keeps going
            let _ = self.inner.process(&e);
        }
    }

    fn estimate(&self, t_ns: i64) -> Option<NavEstimate> {
        let e = self.inner.estimate();
        let pos = match (e.lat_lon_alt, e.pos_ned_m, e.ref_geodetic) {
            (Some([la, lo, h]), _, _) => Lla { lat_rad: la, lon_rad: lo, alt_m: h },
            (None, Some(p), Some([la, lo, h])) => {
                geo::LocalLevel::new(&Lla { lat_rad: la, lon_rad: lo, alt_m: h }).lla(&Vector3::from(p))
            }
            _ => return None,
        };
        if !(pos.lat_rad.is_finite() && pos.lon_rad.is_finite()) {
            return None;
        }
        let v = Vector3::from(e.vel_ned_mps);
        let dt = ((t_ns - e.t_ns) as f64 * 1e-9).clamp(0.0, 0.05);
        Some(NavEstimate {
            t_ns,
            pos: geo::displace(&pos, &(v * dt)),
            vel_ned_mps: v,
            heading_deg: Some(geo::wrap_deg_360(e.heading_rad.to_degrees())),
            pos_sigma_ned_m: e.std.pos_ned_m.map(Vector3::from),
            vel_sigma_ned_mps: e.std.vel_ned_mps.map(Vector3::from),
            heading_sigma_deg: e.std.heading_rad.map(f64::to_degrees),
            distance_m: Some(e.distance_m + e.speed_mps * dt),
        })
    }
}

/// A [`NavFactory`] for one core estimator kind and configuration.
#[derive(Debug, Clone)]
pub struct EcuFactory {
    kind: ecu::EstimatorKind,
    cfg: ecu::EstimatorConfig,
}

impl EcuFactory {
    /// Checks that the configuration builds.
    pub fn new(kind: ecu::EstimatorKind, cfg: ecu::EstimatorConfig) -> Result<Self> {
        ecu::build(kind, &cfg).map_err(|e| CosimError::Invalid(format!("estimator {kind}: {e}")))?;
        Ok(Self { kind, cfg })
    }
}

/// A placeholder that never estimates (only if a validated configuration later fails to build).
#[derive(Debug, Clone, Default)]
struct NoNav;

impl Nav for NoNav {
    fn feed(&mut self, _: &Sample) {}
    fn estimate(&self, _: i64) -> Option<NavEstimate> {
        None
    }
}

impl NavFactory for EcuFactory {
    fn name(&self) -> &str {
        self.kind.as_str()
    }
    fn build(&self, _meta: &DriveToml) -> Box<dyn Nav> {
        match ecu::build(self.kind, &self.cfg) {
            Ok(inner) => Box::new(EcuNav { inner }),
            Err(_) => Box::new(NoNav),
        }
    }
}
