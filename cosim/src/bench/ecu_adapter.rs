//! The `ecu` crate's estimators ([`ecu::Estimator`]) as the benchmark's [`Nav`], so every estimator of the
//! core (LKF, KGCA, IKF, EKF, AEKF, UKF, PF, dr-hold, fusion) runs in the benchmark unchanged. The
//! benchmark's samples are the core's own ([`ecu::Sample`]), so they go to the estimator as they are.
//!
//! Output: the estimator's geodetic position (or its NED position at its reference), extrapolated with
//! its velocity from its time of validity to the asked truth epoch (at most 50 ms).

use nalgebra::Vector3;

use super::{Nav, NavEstimate, NavFactory, Sample};
use crate::drive::DriveToml;
use crate::error::{CosimError, Result};
use crate::geo::{self, Lla};

/// One core estimator in the benchmark.
#[derive(Debug, Clone)]
pub struct EcuNav {
    inner: Box<dyn ecu::Estimator>,
}

impl Nav for EcuNav {
    fn feed(&mut self, s: &Sample) {
        // a rejection is counted by the estimator itself; the benchmark keeps going
        let _ = self.inner.process(s);
    }

    fn estimate(&self, t_ns: i64) -> Option<NavEstimate> {
        let e = self.inner.estimate();
        let pos = match (e.lat_lon_alt, e.pos_ned_m, e.ref_geodetic) {
            (Some(g), _, _) => Lla { lat_rad: g.lat_rad, lon_rad: g.lon_rad, alt_m: g.alt_m },
            (None, Some(p), Some(r)) => {
                geo::LocalLevel::new(&Lla { lat_rad: r.lat_rad, lon_rad: r.lon_rad, alt_m: r.alt_m }).lla(&Vector3::from(p))
            }
            _ => return None,
        };
        if !(pos.lat_rad.is_finite() && pos.lon_rad.is_finite()) {
            return None;
        }
        let v = Vector3::from(e.vel_ned_mps);
        let dt = ecu::time::ns_to_s(t_ns - e.t_ns).clamp(0.0, 0.05);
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

impl NavFactory for EcuFactory {
    fn name(&self) -> &str {
        self.kind.as_str()
    }
    fn build(&self, _meta: &DriveToml) -> Result<Box<dyn Nav>> {
        let inner = ecu::build(self.kind, &self.cfg).map_err(|e| CosimError::Invalid(format!("estimator {}: {e}", self.kind)))?;
        Ok(Box::new(EcuNav { inner }))
    }
}
