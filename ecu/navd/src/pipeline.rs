//! The one-way chain, sans-IO: frames -> codec -> samples -> estimator -> estimates.
//!
//! [`Pipeline`] owns the per-bus databases, the input mapper and the estimator; [`Pipeline::on_frame`] takes
//! one received frame with its bus index and hands the estimates it produces, at the configured output
//! period on the frame clock, to a callback. The live service and `navd replay` drive the same code, so a
//! replay of a recording gives exactly what the service gave in the car.

use dbc::Frame;
use dbc::codec::DecodeBuf;
use dbc::model::Database;
use ecu::estimate::Estimate;
use ecu::estimator::{Estimator, Rejection};
use ecu::sample::Sample;

use crate::Error;
use crate::config::Config;
use crate::inputs::{BusDb, MapCounters, Mapper};

/// What happened to every frame and sample, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Frames received.
    pub frames: u64,
    /// Frames whose id no DBC of their bus defines.
    pub unknown_id: u64,
    /// Frames that failed to decode (length, multiplexer value).
    pub decode_errors: u64,
    /// Remote and error frames.
    pub not_data: u64,
    /// Samples produced, by kind: IMU, wheels, vehicle speed, GNSS, magnetometer, yaw rate.
    pub samples: [u64; 6],
    /// Samples the estimator rejected, by [`Rejection::ALL`] order.
    pub rejected: [u64; 7],
    /// Estimates emitted.
    pub estimates: u64,
}

/// Index of a sample kind in [`Counters::samples`].
pub fn sample_index(s: &Sample) -> usize {
    match s {
        Sample::Imu(_) => 0,
        Sample::WheelSpeed(_) => 1,
        Sample::VehicleSpeed(_) => 2,
        Sample::Gnss(_) => 3,
        Sample::Mag(_) => 4,
        Sample::YawRate(_) => 5,
    }
}

/// Names for [`Counters::samples`].
pub const SAMPLE_NAMES: [&str; 6] = ["imu", "wheels", "vehicle_speed", "gnss", "mag", "yaw_rate"];

/// The chain for one configuration.
#[derive(Debug)]
pub struct Pipeline {
    dbs: Vec<Database>,
    mapper: Mapper,
    estimator: Box<dyn Estimator>,
    buf: DecodeBuf,
    output_period_ns: i64,
    next_output_ns: Option<i64>,
    /// Counters.
    pub counters: Counters,
}

impl Pipeline {
    /// Loads the DBC files, resolves the inputs and builds the estimator. `output_hz` is the estimate rate.
    pub fn new(cfg: &Config, output_hz: f64) -> Result<Self, Error> {
        let dbs = cfg.load_databases()?;
        Self::with_databases(cfg, dbs, output_hz)
    }

    /// As [`Pipeline::new`] with databases already loaded (one per `cfg.bus`, in order).
    pub fn with_databases(cfg: &Config, dbs: Vec<Database>, output_hz: f64) -> Result<Self, Error> {
        if !(output_hz > 0.0 && output_hz <= 1000.0) {
            return Err(Error::Config { key: "output rate".into(), reason: "must be in (0, 1000] Hz".into() });
        }
        let mapper = {
            let buses: Vec<BusDb<'_>> = cfg.bus.iter().zip(&dbs).map(|(b, db)| BusDb { name: &b.name, db }).collect();
            Mapper::new(&cfg.inputs, &buses)?
        };
        let estimator = ecu::estimators::build(cfg.estimator, &cfg.filter)
            .map_err(|e| Error::Config { key: "filter".into(), reason: e.to_string() })?;
        let n = dbs.iter().map(Database::max_signals).max().unwrap_or(0);
        Ok(Self {
            dbs,
            mapper,
            estimator,
            buf: DecodeBuf::with_capacity(n),
            output_period_ns: (1e9 / output_hz).round() as i64,
            next_output_ns: None,
            counters: Counters::default(),
        })
    }

    /// The mapper's drop counters.
    pub fn map_counters(&self) -> MapCounters {
        self.mapper.counters
    }

    /// The estimator.
    pub fn estimator(&self) -> &dyn Estimator {
        self.estimator.as_ref()
    }

    /// One frame of bus `bus` received at `t_ns`. Estimates due by `t_ns` go to `out`.
    pub fn on_frame(&mut self, bus: usize, t_ns: i64, frame: &Frame, out: &mut impl FnMut(&Estimate)) {
        self.counters.frames += 1;
        let Some(db) = self.dbs.get(bus) else {
            self.counters.unknown_id += 1;
            return;
        };
        if matches!(frame.kind, dbc::FrameKind::Remote | dbc::FrameKind::Error) {
            self.counters.not_data += 1;
            return;
        }
        let msg = match db.decode(frame, &mut self.buf) {
            None => {
                self.counters.unknown_id += 1;
                return;
            }
            Some(Err(_)) => {
                self.counters.decode_errors += 1;
                return;
            }
            Some(Ok(m)) => m,
        };
        let (est, counters) = (&mut self.estimator, &mut self.counters);
        self.mapper.on_decoded(bus, t_ns, msg, &self.buf, &mut |s: Sample| {
            counters.samples[sample_index(&s)] += 1;
            if let Err(r) = est.process(&s) {
                let i = Rejection::ALL.iter().position(|x| *x == r).unwrap_or(0);
                counters.rejected[i] += 1;
            }
        });
        self.emit_due(t_ns, out);
    }

    /// Emits the estimate at every output instant up to `t_ns` that has passed (on the frame clock): the
    /// first frame sets the phase, after that one estimate per period, never two for one instant.
    fn emit_due(&mut self, t_ns: i64, out: &mut impl FnMut(&Estimate)) {
        let next = *self.next_output_ns.get_or_insert(t_ns);
        if t_ns >= next {
            let e = self.estimator.estimate();
            out(&e);
            self.counters.estimates += 1;
            // Skip instants missed during a gap rather than bursting stale copies.
            let periods = (t_ns - next) / self.output_period_ns + 1;
            self.next_output_ns = Some(next + periods * self.output_period_ns);
        }
    }
}
