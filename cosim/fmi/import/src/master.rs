//! The master loop: steps a plant FMU on a fixed communication step, reads its outputs by variable name
//! (the `[map]` table of the TOML config), turns them into truth states, adds cosim's sensor noise models
//! (`cosim::sim::imu::ImuModel`, `sensors::WheelModel`, `sensors::gnss_samples`, each seeded), encodes the
//! drive as CAN frames with the sensor DBC and decodes it back (`cosim::drive::recorded`, the same path as
//! a recorded drive), and runs cosim's outage benchmark over the ECU estimators.
//!
//! Lockstep, not feedback: the estimators do not act on the plant (there is no controller in the loop),
//! so the plant is run to the end first and its sensor stream replayed into the estimators afterwards.
//! Wheel speeds are produced by cosim's wheel model from the FMU's speed and yaw rate (the FMU's own
//! ideal wheel outputs are read and checked against FMPy, but the noise model recomputes the four wheels
//! with its scale, slip and quantisation).

use crate::error::{FmiError, Result};
use crate::fmu::Fmu;
use crate::model_description::BaseType;
use cosim::drive::{Drive, TruthSample};
use cosim::geo::Lla;
use cosim::sim::imu::{ImuConfig, ImuModel, default_mounting};
use cosim::sim::sensors::{GnssConfig, WheelConfig, WheelModel, gnss_samples};
use cosim::sim::trajectory::TruthState;
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// FMU variable names of the signals the master needs.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalMap {
    pub lat_deg: String,
    pub lon_deg: String,
    pub alt_m: String,
    pub vel_n_mps: String,
    pub vel_e_mps: String,
    pub heading_rad: String,
    pub speed_mps: String,
    pub yaw_rate_radps: String,
    pub accel_frd_mps2: [String; 3],
    pub gyro_frd_radps: [String; 3],
    /// Extra outputs recorded in the plant table only (e.g. wheel speeds).
    #[serde(default)]
    pub extra: Vec<String>,
}

/// Master configuration (TOML).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MasterConfig {
    /// Communication step (s); the IMU is sampled at every step.
    pub step_s: f64,
    pub duration_s: f64,
    pub seed: u64,
    /// Wheel samples every `wheel_every` steps.
    pub wheel_every: usize,
    /// FMU parameters by name: a float sets a Real, an integer sets an Integer.
    #[serde(default)]
    pub parameters: BTreeMap<String, toml::Value>,
    pub map: SignalMap,
}

/// The project's sensor DBC (`dbc/data/navecu_sensors.dbc`), embedded at compile time: the default of
/// `fmi-cosim --dbc`, so that the binary runs from any folder.
pub const PROJECT_DBC: &str = frames::dbc_text::SENSOR_DBC;

/// The master configuration of the project's plant FMU (`config/plant_200s.toml`: the 200 s urban
/// scenario at a 0.01 s step), embedded at compile time: the default of `--config`.
pub const DEFAULT_CONFIG: &str = include_str!("../config/plant_200s.toml");

/// How the default configuration is named in messages.
pub const DEFAULT_CONFIG_NAME: &str = "<built-in cosim/fmi/import/config/plant_200s.toml>";

impl MasterConfig {
    /// Reads and checks a TOML file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FmiError::Config { path: path.to_path_buf(), reason: e.to_string() })?;
        Self::parse(&text, path)
    }

    /// `from_file` of `path`, or the embedded [`DEFAULT_CONFIG`] when `None`.
    pub fn from_file_or_default(path: Option<&Path>) -> Result<Self> {
        match path {
            Some(p) => Self::from_file(p),
            None => Self::parse(DEFAULT_CONFIG, Path::new(DEFAULT_CONFIG_NAME)),
        }
    }

    /// Parses and checks the TOML text of `origin` (named in the errors, which carry the line and column).
    pub fn parse(text: &str, origin: &Path) -> Result<Self> {
        let cfg_err = |reason: String| FmiError::Config { path: origin.to_path_buf(), reason };
        let c: Self = toml::from_str(text).map_err(|e| cfg_err(e.to_string()))?;
        if !(c.step_s > 0.0 && c.duration_s > c.step_s && c.wheel_every >= 1) {
            return Err(cfg_err("step_s > 0, duration_s > step_s and wheel_every >= 1 are required".into()));
        }
        Ok(c)
    }
}

/// The plant outputs at every communication point: `names` are the columns of `rows` (after `t_s`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantTable {
    pub names: Vec<String>,
    pub t_s: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl PlantTable {
    /// Column index of a name.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
}

pub fn mapped_names(m: &SignalMap) -> Vec<String> {
    let mut v = vec![
        m.lat_deg.clone(),
        m.lon_deg.clone(),
        m.alt_m.clone(),
        m.vel_n_mps.clone(),
        m.vel_e_mps.clone(),
        m.heading_rad.clone(),
        m.speed_mps.clone(),
        m.yaw_rate_radps.clone(),
    ];
    v.extend(m.accel_frd_mps2.iter().cloned());
    v.extend(m.gyro_frd_radps.iter().cloned());
    v.extend(m.extra.iter().cloned());
    v
}

/// Instantiates the plant and sets the `[parameters]` of the config; returns the instance in
/// initialisation mode (the caller exits it).
pub fn start_plant<'a>(fmu: &'a Fmu, cfg: &MasterConfig) -> Result<crate::fmu::Instance<'a>> {
    let mut inst = fmu.instantiate("navecu_master")?;
    inst.setup(0.0, Some(cfg.duration_s))?;
    inst.enter_initialization()?;
    for (name, value) in &cfg.parameters {
        match value {
            toml::Value::Float(x) => inst.set_real(fmu.vr(name, BaseType::Real)?, *x, name)?,
            toml::Value::Integer(i) => {
                let v = i32::try_from(*i).map_err(|_| FmiError::Config {
                    path: fmu.path.clone(),
                    reason: format!("parameter `{name}` = {i} does not fit an fmi2Integer"),
                })?;
                inst.set_integer(fmu.vr(name, BaseType::Integer)?, v, name)?
            }
            other => {
                return Err(FmiError::Config {
                    path: fmu.path.clone(),
                    reason: format!("parameter `{name}` = {other}: only floats and integers"),
                });
            }
        }
    }
    Ok(inst)
}

/// Steps the FMU from 0 to `duration_s` and returns the mapped outputs at every communication point
/// (including t = 0). Communication points are `k * step_s` (no accumulated rounding).
pub fn run_plant(fmu: &Fmu, cfg: &MasterConfig) -> Result<PlantTable> {
    let names = mapped_names(&cfg.map);
    let vrs: Vec<u32> = names.iter().map(|n| fmu.vr(n, BaseType::Real)).collect::<Result<_>>()?;
    let mut inst = start_plant(fmu, cfg)?;
    inst.exit_initialization()?;
    let n_steps = (cfg.duration_s / cfg.step_s).round() as usize;
    let mut t_s = Vec::with_capacity(n_steps + 1);
    let mut rows = Vec::with_capacity(n_steps + 1);
    let mut buf = vec![0.0; vrs.len()];
    for k in 0..=n_steps {
        if k > 0 {
            // step to the exact point k * step_s
            let h = k as f64 * cfg.step_s - inst.t_s;
            inst.do_step(h)?;
            inst.t_s = k as f64 * cfg.step_s;
        }
        inst.get_real(&vrs, &mut buf, &names)?;
        t_s.push(inst.t_s);
        rows.push(buf.clone());
    }
    inst.terminate()?;
    Ok(PlantTable { names, t_s, rows })
}

/// The truth state of one table row (flat-Earth plant: no roll or pitch); `r` in `mapped_names` order.
pub fn truth_state(t_s: f64, r: &[f64]) -> TruthState {
    TruthState {
        t_ns: ecu::time::s_to_ns(t_s),
        pos: Lla { lat_rad: r[0].to_radians(), lon_rad: r[1].to_radians(), alt_m: r[2] },
        vel_ned_mps: Vector3::new(r[3], r[4], 0.0),
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: r[5],
        speed_mps: r[6],
        accel_long_mps2: r[8],
        yaw_rate_radps: r[7],
        accel_frd_mps2: Vector3::new(r[8], r[9], r[10]),
        gyro_frd_radps: Vector3::new(r[11], r[12], r[13]),
    }
}

/// Truth states from the table.
pub fn truth_states(t: &PlantTable) -> Vec<TruthState> {
    t.t_s.iter().zip(&t.rows).map(|(&ts, r)| truth_state(ts, r)).collect()
}

/// A drive from the plant table with cosim's default noise models (MotionNode IMU on its side, default
/// wheels, 5 Hz GNSS), seeded with `seed`.
pub fn noisy_drive(t: &PlantTable, cfg: &MasterConfig) -> Drive {
    let truth = truth_states(t);
    let mut d = Drive::empty("fmi-plant");
    let mounting = default_mounting();
    d.meta.set_to_vehicle(&mounting);
    let mut rng_imu = ChaCha20Rng::seed_from_u64(cfg.seed);
    let mut rng_wheel = ChaCha20Rng::seed_from_u64(cfg.seed.wrapping_add(1));
    let mut rng_gnss = ChaCha20Rng::seed_from_u64(cfg.seed.wrapping_add(2));
    let imu_cfg = ImuConfig { rate_hz: 1.0 / cfg.step_s, ..ImuConfig::default() };
    let mut imu = ImuModel::new(&imu_cfg, mounting, &mut rng_imu);
    let wheel_cfg = WheelConfig { rate_hz: 1.0 / (cfg.step_s * cfg.wheel_every as f64), ..WheelConfig::default() };
    let wheels = WheelModel::new(&wheel_cfg, &mut rng_wheel);
    for (k, s) in truth.iter().enumerate() {
        let ts = ecu::time::ns_to_s(s.t_ns);
        let (a, g) = imu.measure(&s.accel_frd_mps2, &s.gyro_frd_radps, ts, &mut rng_imu);
        d.imu.push(cosim::drive::ImuSample { t_ns: s.t_ns, accel_mps2: [a.x, a.y, a.z], gyro_radps: [g.x, g.y, g.z] });
        if k % cfg.wheel_every == 0 {
            d.wheels.push(wheels.measure(s, &mut rng_wheel));
        }
        if k % 10 == 0 {
            d.truth.push(TruthSample {
                t_ns: s.t_ns,
                lat_deg: s.pos.lat_rad.to_degrees(),
                lon_deg: s.pos.lon_rad.to_degrees(),
                alt_m: s.pos.alt_m,
                vel_ned_mps: Some([s.vel_ned_mps.x, s.vel_ned_mps.y, 0.0]),
                roll_deg: Some(0.0),
                pitch_deg: Some(0.0),
                heading_deg: Some(s.yaw_rad.to_degrees()),
            });
        }
    }
    d.gnss = gnss_samples(&truth, &GnssConfig::default(), &mut rng_gnss);
    d
}

/// Encodes the drive as CAN frames with the sensor DBC and decodes it back (recorded-drive path).
pub fn through_dbc(d: &Drive, dbc: &Path, dir: &Path) -> Result<Drive> {
    let io = |e: cosim::error::CosimError| FmiError::Io { path: dir.to_path_buf(), reason: e.to_string() };
    // absolute: the recorded drive stores the DBC path, which cosim resolves from the drive folder
    let dbc = std::fs::canonicalize(dbc).map_err(|e| FmiError::Io { path: dbc.to_path_buf(), reason: e.to_string() })?;
    cosim::drive::recorded::write_recorded(d, dir, &dbc).map_err(io)?;
    cosim::drive::recorded::read_recorded(dir).map_err(io)
}

/// [`through_dbc`] with the embedded [`PROJECT_DBC`] (written into `dir` next to the recorded drive).
pub fn through_project_dbc(d: &Drive, dir: &Path) -> Result<Drive> {
    let dbc = dir.join("navecu_sensors.dbc");
    std::fs::write(&dbc, PROJECT_DBC).map_err(|e| FmiError::Io { path: dbc.clone(), reason: e.to_string() })?;
    through_dbc(d, &dbc, dir)
}

/// Runs cosim's outage benchmark for the estimators `list` ("default", "all" or names).
pub fn benchmark(d: &Drive, list: &str) -> Result<Vec<cosim::bench::BenchReport>> {
    let io = |e: cosim::error::CosimError| FmiError::Io { path: "benchmark".into(), reason: e.to_string() };
    let factories = cosim::bench::estimators::by_names(list).map_err(io)?;
    factories.iter().map(|f| cosim::bench::run(d, f.as_ref()).map_err(io)).collect()
}

/// The plant table as CSV text (`time` + the variable names, shortest round-trip floats).
pub fn csv_text(t: &PlantTable) -> String {
    let rows = t.rows.iter().map(|r| r.iter().map(|&x| crate::fmu::Value::Real(x)).collect()).collect();
    crate::simulate::csv_text(&crate::simulate::SimTable { names: t.names.clone(), t_s: t.t_s.clone(), rows })
}

/// Writes the plant table as CSV ([`csv_text`]).
pub fn write_csv(t: &PlantTable, path: &Path) -> Result<()> {
    std::fs::write(path, csv_text(t)).map_err(|e| FmiError::Io { path: path.to_path_buf(), reason: e.to_string() })
}
