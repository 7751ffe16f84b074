//! The benchmark's estimator registry, and its one baseline of its own (the real filters and the
//! hold-last-velocity baseline `dr-hold`, which the benchmark's hand-computed test uses, live in the `ecu`
//! crate):
//! - `odo-gyro-dr`: classic 2-D dead reckoning: speed from the wheels (scale calibrated against GNSS
//!   speed) or, without wheels, the last GNSS speed; heading from the GNSS course while moving, else
//!   integrated from the IMU rate about the vertical (gyro bias learnt while standing still); position
//!   reset at each GNSS fix.

use nalgebra::Vector3;

use super::ecu_adapter::EcuFactory;
use super::{Nav, NavEstimate, NavFactory, Sample};
use crate::drive::DriveToml;
use crate::error::{CosimError, Result};
use crate::geo::{self, Lla};

fn fix_pos(g: &ecu::GnssSample) -> Lla {
    Lla { lat_rad: g.lat_rad, lon_rad: g.lon_rad, alt_m: g.alt_m }
}

/// Wheel-odometry + gyro dead reckoning, reset by GNSS.
#[derive(Debug, Clone)]
pub struct OdoGyroDr {
    t_ns: Option<i64>,
    pos: Option<Lla>,
    heading_rad: f64,
    heading_known: bool,
    speed_mps: f64,
    wheel_speed_mps: Option<f64>,
    wheel_scale: f64,
    gnss_speed_mps: f64,
    accel_lp: Vector3<f64>,
    gyro_bias_radps: f64,
    last_imu_ns: Option<i64>,
}

impl Default for OdoGyroDr {
    fn default() -> Self {
        Self {
            t_ns: None,
            pos: None,
            heading_rad: 0.0,
            heading_known: false,
            speed_mps: 0.0,
            wheel_speed_mps: None,
            wheel_scale: 1.0,
            gnss_speed_mps: 0.0,
            accel_lp: Vector3::new(0.0, 0.0, -9.8),
            gyro_bias_radps: 0.0,
            last_imu_ns: None,
        }
    }
}

impl OdoGyroDr {
    fn propagate(&mut self, t_ns: i64) {
        if let (Some(t0), Some(p)) = (self.t_ns, self.pos) {
            let dt = ecu::time::ns_to_s(t_ns - t0);
            if dt > 0.0 {
                let (s, c) = self.heading_rad.sin_cos();
                self.pos = Some(geo::displace(&p, &Vector3::new(c, s, 0.0).scale(self.speed_mps * dt)));
            }
        }
        self.t_ns = Some(t_ns);
    }

    /// A speed reading of the wheels (signed, m/s).
    fn wheel_speed(&mut self, v: f64) {
        self.wheel_speed_mps = Some(v);
        self.speed_mps = v * self.wheel_scale;
    }

    fn still(&self) -> bool {
        self.wheel_speed_mps.map_or(self.gnss_speed_mps < 0.2, |w| w < 0.01)
    }
}

impl Nav for OdoGyroDr {
    fn feed(&mut self, s: &Sample) {
        let t = s.t_ns();
        self.propagate(t);
        match s {
            Sample::Imu(ecu::ImuSample { accel_frd_mps2, gyro_frd_radps, .. }) => {
                let dt = self.last_imu_ns.map_or(0.0, |t0| ecu::time::ns_to_s(t - t0)).clamp(0.0, 0.1);
                self.last_imu_ns = Some(t);
                let a = Vector3::from(*accel_frd_mps2);
                let k = (dt / 1.0).min(1.0);
                self.accel_lp += (a - self.accel_lp) * k;
                // rate about the local vertical: the down direction is opposite the mean specific force
                let down = -self.accel_lp.normalize();
                let r = Vector3::from(*gyro_frd_radps).dot(&down);
                if self.still() {
                    self.gyro_bias_radps += (r - self.gyro_bias_radps) * (dt / 5.0).min(1.0);
                } else {
                    self.heading_rad += (r - self.gyro_bias_radps) * dt;
                }
            }
            Sample::WheelSpeed(w) => self.wheel_speed(w.direction.signed(w.wheels_mps.iter().sum::<f64>() / 4.0)),
            Sample::VehicleSpeed(w) => self.wheel_speed(w.direction.signed(w.speed_mps)),
            Sample::Gnss(g) => {
                self.pos = Some(fix_pos(g));
                if let Some(v) = g.vel_ned_mps {
                    let sp = v[0].hypot(v[1]);
                    self.gnss_speed_mps = sp;
                    if sp > 2.0 {
                        self.heading_rad = v[1].atan2(v[0]);
                        self.heading_known = true;
                    }
                    match self.wheel_speed_mps {
                        Some(w) if w > 2.0 && sp > 2.0 => {
                            self.wheel_scale += (sp / w - self.wheel_scale) * 0.05;
                            self.speed_mps = w * self.wheel_scale;
                        }
                        Some(_) => {}
                        None => self.speed_mps = sp,
                    }
                }
            }
            Sample::YawRate(_) | Sample::Mag(_) => {}
        }
    }

    fn estimate(&self, t_ns: i64) -> Option<NavEstimate> {
        let mut me = self.clone();
        me.propagate(t_ns);
        let pos = me.pos?;
        let (s, c) = me.heading_rad.sin_cos();
        Some(NavEstimate {
            t_ns,
            pos,
            vel_ned_mps: Vector3::new(c, s, 0.0) * me.speed_mps,
            heading_deg: me.heading_known.then(|| geo::wrap_deg_360(me.heading_rad.to_degrees())),
            pos_sigma_ned_m: None,
            vel_sigma_ned_mps: None,
            heading_sigma_deg: None,
            distance_m: None,
        })
    }
}

/// A factory from a name and a constructor.
#[derive(Debug, Clone, Copy)]
pub struct SimpleFactory {
    pub name: &'static str,
    pub make: fn(&DriveToml) -> Box<dyn Nav>,
}

impl NavFactory for SimpleFactory {
    fn name(&self) -> &str {
        self.name
    }
    fn build(&self, meta: &DriveToml) -> Result<Box<dyn Nav>> {
        Ok((self.make)(meta))
    }
}

/// The UKF variant of the production fusion filter (same error-state model, unscented time update).
pub fn fusion_ukf() -> Result<super::thesis::Named<EcuFactory>> {
    let mut cfg = ecu::EstimatorConfig::default();
    cfg.fusion.variant = ecu::fusion::FilterVariant::Ukf;
    Ok(super::thesis::Named { name: "fusion-ukf", inner: EcuFactory::new(ecu::EstimatorKind::FusionEkf, cfg)? })
}

/// The production fusion filter with its per-vehicle configuration: at build time, the drive's
/// `docs/fusion/configs/<drive name>.toml` of this repository (the `[filter]` table of a navd
/// configuration, an `ecu::EstimatorConfig`: noise from the drive's Allan analysis, receiver latency,
/// lever arm; what `navcal identify` writes goes in as it is), else the default configuration.
#[derive(Debug, Clone, Copy)]
pub struct FusionVehicleFactory {
    pub name: &'static str,
    pub variant: ecu::fusion::FilterVariant,
}

impl FusionVehicleFactory {
    /// The configuration used for a drive (and the file it came from, when any).
    pub fn config(&self, drive_name: &str) -> Result<(ecu::EstimatorConfig, Option<std::path::PathBuf>)> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/fusion/configs").join(format!("{drive_name}.toml"));
        let (mut cfg, from) = match std::fs::read_to_string(&path) {
            Ok(text) => {
                let c: ecu::FilterFile = toml::from_str(&text).map_err(|e| CosimError::Toml { path: path.clone(), msg: e.to_string() })?;
                (c.filter, Some(path))
            }
            Err(_) => (ecu::EstimatorConfig::default(), None),
        };
        cfg.fusion.variant = self.variant;
        Ok((cfg, from))
    }
}

impl NavFactory for FusionVehicleFactory {
    fn name(&self) -> &str {
        self.name
    }
    fn build(&self, meta: &DriveToml) -> Result<Box<dyn Nav>> {
        // an invalid per-vehicle file is an error naming the estimator and the drive, not empty cells
        self.config(&meta.name)
            .and_then(|(cfg, _)| EcuFactory::new(ecu::EstimatorKind::FusionEkf, cfg))
            .and_then(|f| f.build(meta))
            .map_err(|e| CosimError::Invalid(format!("{} on drive {}: {e}", self.name, meta.name)))
    }
}

/// Every estimator the benchmark knows, in report order: the cosim baseline `odo-gyro-dr`, then every estimator of
/// the `ecu` core with its default configuration, then the fusion filter's UKF variant.
pub fn all() -> Vec<Box<dyn NavFactory>> {
    let mut v: Vec<Box<dyn NavFactory>> = vec![
        Box::new(SimpleFactory { name: "odo-gyro-dr", make: |_| Box::new(OdoGyroDr::default()) }),
    ];
    for kind in ecu::EstimatorKind::ALL {
        if let Ok(f) = EcuFactory::new(kind, ecu::EstimatorConfig::default()) {
            v.push(Box::new(f));
        }
    }
    if let Ok(f) = fusion_ukf() {
        v.push(Box::new(f));
    }
    v.push(Box::new(FusionVehicleFactory { name: "fusion-ekf/vehicle", variant: ecu::fusion::FilterVariant::Ekf }));
    v.push(Box::new(FusionVehicleFactory { name: "fusion-ukf/vehicle", variant: ecu::fusion::FilterVariant::Ukf }));
    v
}

/// Estimators left out of the `default` set: the particle filter costs ~150 CPU-seconds on the
/// 10-minute default drive (1000 particles, every window replayed from the start), 30 times the rest.
pub const SLOW: [&str; 1] = ["pf"];

/// Looks estimators up by name: a comma-separated list, `all`, or `default` (all but [`SLOW`]).
pub fn by_names(list: &str) -> Result<Vec<Box<dyn NavFactory>>> {
    match list.trim() {
        "all" => return Ok(all()),
        "default" => return Ok(all().into_iter().filter(|f| !SLOW.contains(&f.name())).collect()),
        _ => {}
    }
    // the thesis table's configured variants are selectable by name too
    let known = || -> Result<Vec<Box<dyn NavFactory>>> {
        let mut v = all();
        v.extend(super::thesis::variants()?);
        Ok(v)
    };
    let names: Vec<String> = known()?.iter().map(|f| f.name().to_string()).collect();
    let mut out = Vec::new();
    for n in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let f = known()?
            .into_iter()
            .find(|f| f.name() == n)
            .ok_or_else(|| CosimError::UnknownEstimator(n.to_string(), names.join(", ")))?;
        out.push(f);
    }
    Ok(out)
}
