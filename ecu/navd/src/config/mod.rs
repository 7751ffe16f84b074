//! The service's configuration: one TOML file, read and validated once at start-up. Unknown keys and
//! impossible values are errors that name the key (`inputs.imu.accel.unit`, `bus[1].dbc[0]`, ...).

pub mod inputs;

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::Error;

/// Where a bus's frames come from.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TransportConfig {
    /// A SocketCAN interface (`can0`, `vcan0`).
    Socketcan {
        /// Interface name.
        iface: String,
    },
    /// CAN over UDP in the cannelloni format.
    Cannelloni {
        /// Local address (default 127.0.0.1:20000: loopback unless configured).
        #[serde(default = "default_bind")]
        bind: std::net::SocketAddr,
        /// The peer's address; only its datagrams are accepted.
        peer: std::net::SocketAddr,
    },
    /// The interface of a candump log that carries this bus's frames (for `navd replay`).
    Replay {
        /// The log's interface name for this bus (`can0`, `can1`, ...).
        log_iface: String,
    },
}

fn default_bind() -> std::net::SocketAddr {
    std::net::SocketAddr::from(([127, 0, 0, 1], 20000))
}

/// `[output]`: where and how often the navigation frames go.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// The bus the output frames are sent on.
    pub bus: String,
    /// Output epochs per second (all six frames each epoch).
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
}

fn default_rate() -> f64 {
    10.0
}

/// `[persist]`: where the lifetime distance and learned calibration are kept.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PersistConfig {
    /// The state file (e.g. /var/lib/navd/state.json); its directory must exist and be writable.
    pub path: PathBuf,
    /// Seconds between saves while running (it is also saved at shutdown).
    #[serde(default = "default_persist_interval")]
    pub interval_s: f64,
}

fn default_persist_interval() -> f64 {
    10.0
}

/// One `[[bus]]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BusConfig {
    /// Name the inputs refer to.
    pub name: String,
    /// DBC files, merged in order; relative paths are relative to the configuration file.
    pub dbc: Vec<PathBuf>,
    /// Transport.
    pub transport: TransportConfig,
    /// The rolling-counter signal checked in every message that has it (empty: no check); see
    /// [`crate::rolling`].
    #[serde(default = "default_counter_signal")]
    pub counter_signal: String,
}

fn default_counter_signal() -> String {
    "COUNTER".to_owned()
}

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Buses.
    pub bus: Vec<BusConfig>,
    /// Filter inputs.
    #[serde(default)]
    pub inputs: inputs::Inputs,
    /// Output frames.
    #[serde(default)]
    pub output: Option<OutputConfig>,
    /// Persisted state.
    #[serde(default)]
    pub persist: Option<PersistConfig>,
    /// Other outputs: `[outputs.nmea]`, NMEA 0183 for gpsd (see `crate::nmea_out`).
    #[serde(default)]
    pub outputs: crate::nmea_out::Outputs,
    /// `[vss]`: the estimates as VSS signals to a Kuksa databroker (see `crate::vss`); off when absent.
    #[serde(default)]
    pub vss: Option<crate::vss::VssConfig>,
    /// Which estimator runs; default the production fusion filter (`fusion-ekf`, docs/fusion.md), the only
    /// one that learns a calibration for the persisted state to restore.
    #[serde(default = "default_kind")]
    pub estimator: ecu::estimators::EstimatorKind,
    /// Its settings (every key optional; defaults are the thesis's).
    #[serde(default)]
    pub filter: ecu::estimators::EstimatorConfig,
}

fn default_kind() -> ecu::estimators::EstimatorKind {
    ecu::estimators::EstimatorKind::FusionEkf
}

impl Config {
    /// Parses and validates `text`; `base` resolves relative DBC paths.
    pub fn from_toml(text: &str, base: &Path) -> Result<Self, Error> {
        let mut cfg: Config = toml::from_str(text).map_err(|e| Error::Config {
            key: e.span().map(|s| format!("at byte {}", s.start)).unwrap_or_default(),
            reason: e.message().to_owned(),
        })?;
        for b in &mut cfg.bus {
            for p in &mut b.dbc {
                if p.is_relative() {
                    *p = base.join(&*p);
                }
            }
        }
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads and validates a configuration file.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { what: format!("config {}", path.display()), source })?;
        Self::from_toml(&text, path.parent().unwrap_or(Path::new(".")))
            .map_err(|e| match e {
                Error::Config { key, reason } => Error::Config { key: format!("{}: {key}", path.display()), reason },
                other => other,
            })
    }

    fn validate(&self) -> Result<(), Error> {
        let err = |key: String, reason: &str| Error::Config { key, reason: reason.to_owned() };
        if self.bus.is_empty() {
            return Err(err("bus".into(), "at least one [[bus]] is needed"));
        }
        for (i, b) in self.bus.iter().enumerate() {
            if b.name.is_empty() {
                return Err(err(format!("bus[{i}].name"), "must not be empty"));
            }
            if self.bus[..i].iter().any(|o| o.name == b.name) {
                return Err(err(format!("bus[{i}].name"), "is used by an earlier bus"));
            }
            if b.dbc.is_empty() {
                return Err(err(format!("bus[{i}].dbc"), "names no DBC file"));
            }
        }
        if let Some(o) = &self.output {
            if !self.bus.iter().any(|b| b.name == o.bus) {
                return Err(err("output.bus".into(), "names no configured bus"));
            }
            if !(o.rate_hz > 0.0 && o.rate_hz <= 100.0) {
                return Err(err("output.rate_hz".into(), "must be in (0, 100]"));
            }
        }
        if let Some(p) = &self.persist {
            if !(p.interval_s >= 0.01 && p.interval_s <= 3600.0) {
                return Err(err("persist.interval_s".into(), "must be in [0.01, 3600]"));
            }
        }
        if let Some(n) = &self.inputs.nmea {
            if self.inputs.gnss.is_some() {
                return Err(err("inputs.nmea".into(), "only one GNSS input: remove [inputs.gnss] or [inputs.nmea]"));
            }
            n.validate()?;
        }
        self.outputs.validate(self.output.as_ref().map_or(10.0, |o| o.rate_hz))?;
        if let Some(v) = &self.vss {
            v.validate(self.output.as_ref().map_or(10.0, |o| o.rate_hz))?;
        }
        self.filter.validate().map_err(|e| Error::Config { key: "filter".into(), reason: e.to_string() })
    }

    /// Loads each bus's DBC files (merged in order). Errors name the bus and file.
    pub fn load_databases(&self) -> Result<Vec<dbc::model::Database>, Error> {
        self.bus
            .iter()
            .enumerate()
            .map(|(i, b)| {
                let mut db: Option<dbc::model::Database> = None;
                for (j, p) in b.dbc.iter().enumerate() {
                    let d = dbc::load::load_file(p).map_err(|e| Error::Config { key: format!("bus[{i}].dbc[{j}]"), reason: e.to_string() })?;
                    match &mut db {
                        None => db = Some(d),
                        Some(acc) => acc.merge(d),
                    }
                }
                db.ok_or_else(|| Error::Config { key: format!("bus[{i}].dbc"), reason: "names no DBC file".into() })
            })
            .collect()
    }
}
