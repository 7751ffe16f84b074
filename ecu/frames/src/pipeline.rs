//! The one-way chain, sans-IO: frames -> codec -> samples -> estimator -> estimates.
//!
//! [`Pipeline`] owns the per-bus databases, the input mapper and the estimator; [`Pipeline::on_frame`] takes
//! one received frame with its bus index and hands the estimates it produces, at the configured output
//! period on the frame clock, to a callback. The live service and `navd replay` drive the same code, so a
//! replay of a recording gives exactly what the service gave in the car.

use dbc::Frame;
use dbc::model::Database;
use ecu::estimate::Estimate;
use ecu::estimator::{Estimator, Rejection};
use ecu::events::{EventDetector, EventStats};
use ecu::sample::{Sample, Stream};

use crate::Error;
use crate::calib::CalibEncoder;
use crate::config::inputs::Inputs;
use crate::events::{EpochEvents, EventEncoder};
use crate::health::HealthMonitor;
use crate::inputs::MapCounters;
use crate::nmea::{NmeaCounters, NmeaDecoder};
use crate::output::{HealthBits, OutputEncoder, ServiceStatus, Status};
pub use crate::stage::SampleStage;

/// What a [`Pipeline`] is built from: the caller's configuration (navd's `Config`), seen through the parts
/// the frames layer needs. The caller keeps its own error type (`Self::Error`, which every [`Error`] of
/// this crate converts into) and its own way of loading DBC files: the frames layer reads no files.
pub trait PipelineConfig {
    /// The caller's error type.
    type Error: From<Error>;
    /// Every bus, in the order of the databases: its name and its rolling-counter signal (`""`: no
    /// check; see [`crate::rolling`]).
    fn buses(&self) -> Vec<(&str, &str)>;
    /// The `[inputs]` tables.
    fn inputs(&self) -> &Inputs;
    /// Which estimator runs.
    fn estimator(&self) -> ecu::estimators::EstimatorKind;
    /// Its settings.
    fn filter(&self) -> &ecu::estimators::EstimatorConfig;
    /// The vehicle event detector's settings.
    fn events(&self) -> ecu::events::EventsConfig;
    /// One database per bus, in [`PipelineConfig::buses`] order (for [`Pipeline::new`]; the service reads
    /// its DBC files here, a caller with DBC texts parses them).
    fn load_databases(&self) -> Result<Vec<Database>, Self::Error>;
    /// Places an error found in the configuration (a name the DBC does not have) where its key is written,
    /// when the caller knows; by default the error as it is.
    fn locate(&self, e: Error) -> Self::Error {
        e.into()
    }
}

/// One output epoch: the estimate, the input health, the six encoded output frames and, when due, NAV_CALIB.
#[derive(Debug, Clone, Copy)]
pub struct Epoch {
    /// Output time (the frame clock).
    pub t_ns: i64,
    /// The estimate.
    pub estimate: Estimate,
    /// Bias-corrected yaw rate about FRD z, rad/s.
    pub yaw_rate_radps: f64,
    /// The last IMU sample's rate corrected by the estimated gyro bias, FRD, rad/s (`None` before the
    /// first IMU sample); [`Epoch::health`] says whether the IMU is still live.
    pub rate_frd_radps: Option<[f64; 3]>,
    /// The fix type of the last GNSS sample decoded (`None` before the first); [`Epoch::health`] says
    /// whether the receiver is still live.
    pub gnss_fix: Option<ecu::sample::GnssFix>,
    /// The epoch on the UTC scale, ns since 1970-01-01: the receiver's last time (`[inputs.gnss.time]` or
    /// the NMEA input's RMC date and time) plus the time elapsed on navd's clock since it was received
    /// (see [`crate::gnss_time`]); `None` before the first receiver time.
    pub utc_ns: Option<i64>,
    /// Lifetime distance, m (persisted base plus this trip).
    pub total_distance_m: f64,
    /// The estimator's learned calibration, when it learns one (to persist).
    pub calibration: Option<ecu::calibration::Calibration>,
    /// Input health.
    pub health: HealthBits,
    /// Which inputs' health changed since the previous epoch.
    pub health_changed: [bool; Stream::COUNT],
    /// NAV_POS_LAT, NAV_POS_LON, NAV_VELOCITY, NAV_HEADING, NAV_DISTANCE, NAV_STATUS.
    pub frames: [Frame; crate::output::FRAMES_PER_EPOCH],
    /// Where the calibration in use comes from and the re-learn count (`None`: the estimator learns none).
    pub calibration_status: Option<ecu::calibration::CalibrationStatus>,
    /// NAV_CALIB with this epoch's COUNTER, in the epochs it is due (once per second of output time and
    /// when `SOURCE` or `RELEARNS` changes, [`crate::calib`]); sent last ([`Epoch::all_frames`]).
    pub calibration_frame: Option<Frame>,
    /// Vehicle event records that came out since the previous epoch, with their NAV_EVENT and
    /// NAV_EVENT_DETAIL frames (docs/events.md); empty without `[events]` or when nothing happened.
    pub events: EpochEvents,
}

impl Epoch {
    /// Every output frame of the epoch in sending order: the six of [`Epoch::frames`], the event records'
    /// NAV_EVENT and NAV_EVENT_DETAIL, then NAV_CALIB when due. The one order every sender uses: the ids
    /// ascend within an epoch (0x400 .. 0x408), which is how `hil latency` tells where an epoch starts.
    pub fn all_frames(&self) -> impl Iterator<Item = &Frame> {
        self.frames.iter().chain(self.events.iter().flat_map(|(_, f)| f)).chain(self.calibration_frame.iter())
    }
}

/// Timeouts per input, indexed by [`Stream`]: configured override, else 5 x `GenMsgCycleTime`, else a
/// default (IMU 0.1 s, GNSS 3 s, others 0.5 s). `None` for inputs that are not configured.
fn timeouts_ns(cfg: &impl PipelineConfig, dbs: &[Database]) -> [Option<i64>; Stream::COUNT] {
    let buses = cfg.buses();
    let cycle = |bus: &str, msg: &str| -> Option<f64> {
        let b = buses.iter().position(|(name, _)| *name == bus)?;
        let m = dbs.get(b)?.message_by_name(msg)?;
        m.cycle_time_ms.map(|c| c as f64 * 5.0)
    };
    let pick = |over: Option<f64>, bus: &str, msg: &str, default_ms: f64| -> i64 {
        (over.or_else(|| cycle(bus, msg)).unwrap_or(default_ms) * 1e6) as i64
    };
    let i = cfg.inputs();
    let mut t = [None; Stream::COUNT];
    t[Stream::Imu as usize] = i.imu.as_ref().map(|c| pick(c.accel.timeout_ms, &c.bus, &c.accel.message, 100.0));
    t[Stream::Gnss as usize] = match (&i.gnss, &i.nmea) {
        (Some(c), _) => Some(pick(c.lat.timeout_ms, &c.bus, &c.trigger, 3000.0)),
        (None, Some(n)) => Some((n.timeout_ms.unwrap_or(3000.0) * 1e6) as i64),
        (None, None) => None,
    };
    t[Stream::WheelSpeed as usize] = i.wheels.as_ref().map(|c| pick(c.timeout_ms, &c.bus, &c.message, 500.0));
    t[Stream::YawRate as usize] = i.yaw_rate.as_ref().map(|c| pick(c.signal.timeout_ms, &c.bus, &c.signal.message, 500.0));
    t[Stream::VehicleSpeed as usize] =
        i.vehicle_speed.as_ref().map(|c| pick(c.signal.timeout_ms, &c.bus, &c.signal.message, 500.0));
    t[Stream::Mag as usize] = i.mag.as_ref().map(|c| pick(c.field.timeout_ms, &c.bus, &c.field.message, 500.0));
    t
}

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
    /// Frames shorter than their DBC length (decoded zero-padded, as cantools does; counted).
    pub short_frames: u64,
    /// Messages whose rolling counter skipped values (frames lost on the way), see [`crate::rolling`].
    pub counter_jumps: u64,
    /// Messages lost, summed over the jumps.
    pub counter_lost: u64,
    /// Messages whose rolling counter repeated the previous one (stale data sent again).
    pub counter_repeats: u64,
    /// Samples completed by a message with a repeated counter: reported to health, not given to the
    /// estimator.
    pub stale_samples: u64,
    /// Samples produced, by kind: IMU, wheels, vehicle speed, GNSS, magnetometer, yaw rate.
    pub samples: [u64; Stream::COUNT],
    /// Samples the estimator rejected, by [`Rejection::ALL`] order.
    pub rejected: [u64; 7],
    /// Estimates emitted.
    pub estimates: u64,
    /// Event records that could not be encoded (none expected: every value is finite and clamped).
    pub event_encode_errors: u64,
}

/// Index of a sample kind in [`Counters::samples`] and [`SAMPLE_NAMES`]: its [`Stream`].
pub fn sample_index(s: &Sample) -> usize {
    s.stream() as usize
}

/// Names for [`Counters::samples`] and every other per-input array: [`Stream::NAMES`].
pub const SAMPLE_NAMES: [&str; Stream::COUNT] = Stream::NAMES;

/// A [`Feeder`] borrowing the pipeline's fields (a macro, so the other fields stay free to borrow).
macro_rules! feeder {
    ($p:expr) => {
        Feeder {
            est: $p.estimator.as_mut(),
            rejected: [0; 7],
            health: &mut $p.health,
            gyro: &mut $p.last_gyro,
            yaw_rate: &mut $p.last_yaw_rate,
            gnss_fix: &mut $p.last_gnss_fix,
            events: $p.events.as_mut(),
        }
    };
}

/// Where a sample goes after the [`SampleStage`] (or the NMEA decoder) counted it: seen by the health
/// monitor, then given to the estimator.
struct Feeder<'a> {
    est: &'a mut dyn Estimator,
    /// Rejections by [`Rejection::ALL`] order, added to [`Counters::rejected`] by the caller.
    rejected: [u64; 7],
    health: &'a mut HealthMonitor,
    gyro: &'a mut Option<[f64; 3]>,
    yaw_rate: &'a mut Option<f64>,
    gnss_fix: &'a mut Option<ecu::sample::GnssFix>,
    /// The event detector sees the samples the estimator accepted, and the estimate after each IMU one.
    events: Option<&'a mut EventDetector>,
}

impl Feeder<'_> {
    /// `stale`: the sample comes from a message whose rolling counter repeated: health sees it, the
    /// estimator not.
    fn feed(&mut self, s: &Sample, stale: bool) {
        self.health.on_sample(s);
        if stale {
            self.health.mark_stale(s);
            return;
        }
        match s {
            Sample::Imu(i) => *self.gyro = Some(i.gyro_frd_radps),
            Sample::YawRate(y) => *self.yaw_rate = Some(y.yaw_rate_radps),
            Sample::Gnss(g) => *self.gnss_fix = Some(g.fix),
            _ => {}
        }
        match self.est.process(s) {
            Err(r) => {
                let i = Rejection::ALL.iter().position(|x| *x == r).unwrap_or(0);
                self.rejected[i] += 1;
            }
            Ok(()) => {
                if let Some(d) = self.events.as_deref_mut() {
                    d.on_sample(s);
                    if matches!(s, Sample::Imu(_)) {
                        d.on_estimate(&self.est.estimate());
                    }
                }
            }
        }
    }

    /// Adds the rejections to the pipeline's counters.
    fn finish(self, counters: &mut Counters) {
        for (c, r) in counters.rejected.iter_mut().zip(self.rejected) {
            *c += r;
        }
    }
}

/// The chain for one configuration.
#[derive(Debug)]
pub struct Pipeline {
    stage: SampleStage,
    estimator: Box<dyn Estimator>,
    output_period_ns: i64,
    next_output_ns: Option<i64>,
    health: HealthMonitor,
    nmea: Option<NmeaDecoder>,
    encoder: OutputEncoder,
    calib_encoder: CalibEncoder,
    events: Option<EventDetector>,
    event_encoder: EventEncoder,
    last_gyro: Option<[f64; 3]>,
    last_yaw_rate: Option<f64>,
    last_gnss_fix: Option<ecu::sample::GnssFix>,
    /// When an input last drove the output (a frame that decoded, NMEA bytes), or when the service's
    /// tick first saw silence: the start of the current silence for [`Pipeline::tick`].
    last_input_ns: Option<i64>,
    /// Lifetime distance before this trip (from the persisted state), m.
    pub total_distance_base_m: f64,
    /// Counters.
    pub counters: Counters,
}

impl Pipeline {
    /// Loads the DBC files, resolves the inputs and builds the estimator. `output_hz` is the estimate rate.
    pub fn new<C: PipelineConfig>(cfg: &C, output_hz: f64) -> Result<Self, C::Error> {
        let dbs = cfg.load_databases()?;
        Self::with_databases(cfg, dbs, output_hz)
    }

    /// As [`Pipeline::new`] with databases already loaded (one per `cfg.bus`, in order).
    pub fn with_databases<C: PipelineConfig>(cfg: &C, dbs: Vec<Database>, output_hz: f64) -> Result<Self, C::Error> {
        if !(output_hz > 0.0 && output_hz <= 1000.0) {
            return Err(Error::Config { key: "output rate".into(), reason: "must be in (0, 1000] Hz".into() }.into());
        }
        let health = HealthMonitor::new(timeouts_ns(cfg, &dbs));
        // a name or value the DBC does not have is placed at its file:line:column (`check-config`)
        let stage = SampleStage::new(cfg.inputs(), &cfg.buses(), dbs).map_err(|e| cfg.locate(e))?;
        let estimator = ecu::estimators::build(cfg.estimator(), cfg.filter())
            .map_err(|e| Error::Config { key: "filter".into(), reason: e.to_string() })?;
        let nmea = cfg.inputs().nmea.as_ref().map(|n| n.validate().map(NmeaDecoder::new)).transpose()?;
        let events_cfg = cfg.events();
        let events = events_cfg
            .enabled
            .then(|| EventDetector::new(events_cfg))
            .transpose()
            .map_err(|e| Error::Config { key: "events".into(), reason: e.to_string() })?;
        Ok(Self {
            events,
            event_encoder: EventEncoder::new()?,
            health,
            nmea,
            encoder: OutputEncoder::new()?,
            calib_encoder: CalibEncoder::new()?,
            last_gyro: None,
            last_yaw_rate: None,
            last_gnss_fix: None,
            last_input_ns: None,
            total_distance_base_m: 0.0,
            stage,
            estimator,
            output_period_ns: ecu::time::period_ns(output_hz),
            next_output_ns: None,
            counters: Counters::default(),
        })
    }

    /// The mapper's drop counters.
    pub fn map_counters(&self) -> MapCounters {
        self.stage.map_counters()
    }

    /// The event detector's counters (None without `[events]`).
    pub fn event_stats(&self) -> Option<EventStats> {
        self.events.as_ref().map(EventDetector::stats)
    }

    /// The estimator.
    pub fn estimator(&self) -> &dyn Estimator {
        self.estimator.as_ref()
    }

    /// Gives the estimator a persisted calibration (before the first frame); `false` if it takes none.
    pub fn restore_calibration(&mut self, c: &ecu::calibration::Calibration) -> bool {
        self.estimator.restore_calibration(c)
    }

    /// Health of every input at `now_ns` (the frame clock).
    pub fn health(&self, now_ns: i64) -> HealthBits {
        self.health.status(now_ns)
    }

    /// Times each input went from healthy to not healthy.
    pub fn health_transitions(&self) -> [u64; Stream::COUNT] {
        self.health.transitions
    }

    /// One frame of bus `bus` received at `t_ns`. The output epochs due by `t_ns` go to `out`.
    pub fn on_frame(&mut self, bus: usize, t_ns: i64, frame: &Frame, out: &mut impl FnMut(&Epoch)) {
        // Frames that decode to nothing (unknown ids, remote and error frames, decode errors) are counted
        // and drive no output: they do not count as input for the tick either, so other traffic on the bus
        // never holds the silent-input epochs back.
        let mut feed = feeder!(self);
        let decoded = self.stage.on_frame(bus, t_ns, frame, &mut self.counters, &mut |s, stale| feed.feed(s, stale));
        feed.finish(&mut self.counters);
        // A bus no input reads (the output bus, where navd's own frames come back) is no input either.
        if decoded && self.stage.reads_bus(bus) {
            self.input_at(t_ns);
            self.emit_due(t_ns, out);
        }
    }

    /// Bytes from the NMEA source, received at `t_ns`; the GNSS samples they complete go to the estimator
    /// and the output epochs due by `t_ns` to `out`. Without `[inputs.nmea]` the bytes are ignored.
    pub fn on_nmea(&mut self, t_ns: i64, bytes: &[u8], out: &mut impl FnMut(&Epoch)) {
        let Some(mut dec) = self.nmea.take() else { return };
        self.input_at(t_ns);
        let mut feed = feeder!(self);
        let counters = &mut self.counters;
        dec.push(t_ns, bytes, &mut |g| {
            let s = Sample::Gnss(g);
            counters.samples[sample_index(&s)] += 1;
            feed.feed(&s, false);
        });
        feed.finish(&mut self.counters);
        self.nmea = Some(dec);
        self.emit_due(t_ns, out);
    }

    /// What the next epochs' NAV_STATUS says of the live service (save failing, input faults); never set in
    /// replays, where those signals stay 0.
    pub fn set_service_status(&mut self, s: ServiceStatus) {
        self.encoder.set_service(s);
    }

    /// The receiver's last time with its receive time: the newer of the CAN time message's
    /// (`[inputs.gnss.time]`) and the NMEA input's (RMC date and time); `None` before the first.
    pub fn receiver_time(&self) -> Option<crate::gnss_time::ReceiverTime> {
        let nmea = self.nmea.as_ref().and_then(NmeaDecoder::receiver_time);
        match (self.stage.receiver_time(), nmea) {
            (Some(a), Some(b)) => Some(if b.rx_ns > a.rx_ns { b } else { a }),
            (a, b) => a.or(b),
        }
    }

    /// The NMEA decoder's counters (all zero without `[inputs.nmea]`).
    pub fn nmea_counters(&self) -> NmeaCounters {
        self.nmea.as_ref().map(NmeaDecoder::counters).unwrap_or_default()
    }

    /// The service's clock tick while inputs are silent: when no input has driven the output for two output
    /// periods before `now_ns` (no frame that decoded, no NMEA bytes; frames of other ids, remote and error
    /// frames do not count), the due epoch is emitted anyway, with input health judged at `now_ns` (so
    /// receivers see the inputs as stopped in NAV_STATUS instead of seeing nothing). Before the first input
    /// the silence counts from the first tick, so a service that never hears a sensor still reports every
    /// input stopped. While inputs flow this does nothing, so a live run and the offline replay of its
    /// recording stay identical. `now_ns` must be on the clock that stamps the frames.
    pub fn tick(&mut self, now_ns: i64, out: &mut impl FnMut(&Epoch)) {
        let last = *self.last_input_ns.get_or_insert(now_ns);
        let next = self.next_output_ns.unwrap_or(now_ns);
        if now_ns.saturating_sub(last) > 2 * self.output_period_ns && now_ns >= next {
            self.emit_due(now_ns, out);
        }
    }

    /// Input at `t_ns`. The first input, and the first after a silence of more than two output periods (in
    /// which the tick may have sent status-only epochs on the service's clock), sets the output phase anew:
    /// the epochs follow the inputs' stamps only, so a live run and the offline replay of its recording
    /// emit the same epochs at the same instants from there on (the replay has no clock and no tick).
    fn input_at(&mut self, t_ns: i64) {
        if self.last_input_ns.is_none_or(|last| t_ns.saturating_sub(last) > 2 * self.output_period_ns) {
            self.next_output_ns = None;
            // NAV_CALIB's 1 s follows the new phase too (crate::calib), so live and replay agree.
            self.calib_encoder.restart();
        }
        self.last_input_ns = Some(t_ns);
    }

    /// Emits the estimate at every output instant up to `t_ns` that has passed (on the frame clock): the
    /// first frame sets the phase, after that one estimate per period, never two for one instant.
    fn emit_due(&mut self, t_ns: i64, out: &mut impl FnMut(&Epoch)) {
        let next = *self.next_output_ns.get_or_insert(t_ns);
        if t_ns >= next {
            let e = self.estimator.estimate();
            // The IMU's rate corrected by the estimated bias; the vehicle's own yaw rate when there is no IMU.
            let rate_frd_radps = self.last_gyro.map(|g| [0, 1, 2].map(|k| g[k] - e.gyro_bias_frd_radps[k]));
            let yaw_rate_radps = match (rate_frd_radps, self.last_yaw_rate) {
                (Some(g), _) => g[2],
                (None, Some(y)) => y,
                (None, None) => 0.0,
            };
            let (health, health_changed) = self.health.update(t_ns);
            let status = Status { health, rejected: self.counters.rejected.iter().sum() };
            // Without a live IMU the estimate is not being propagated: say so in the mode.
            let mut e = e;
            let imu = health[Stream::Imu as usize];
            if imu != crate::output::Health::Ok && imu != crate::output::Health::NotConfigured {
                e.mode = ecu::estimate::Mode::Degraded;
            }
            let total_distance_m = self.total_distance_base_m + e.distance_m.max(0.0);
            let frames = self.encoder.encode(t_ns, &e, yaw_rate_radps, total_distance_m, &status);
            let calibration = self.estimator.calibration();
            let calibration_status = self.estimator.calibration_status();
            let calibration_frame = self.calib_encoder.on_epoch(t_ns, calibration_status, calibration.as_ref());
            let events = self.take_events();
            let gnss_fix = self.last_gnss_fix;
            let utc_ns = self.receiver_time().map(|r| r.utc_at(t_ns));
            out(&Epoch { t_ns, estimate: e, yaw_rate_radps, rate_frd_radps, gnss_fix, utc_ns, total_distance_m, calibration, calibration_status, calibration_frame, health, health_changed, frames, events });
            self.counters.estimates += 1;
            // Skip instants missed during a gap rather than bursting stale copies.
            let periods = (t_ns - next) / self.output_period_ns + 1;
            self.next_output_ns = Some(next + periods * self.output_period_ns);
        }
    }

    /// The detector's records for this epoch (at most [`crate::events::MAX_PER_EPOCH`]; more wait).
    fn take_events(&mut self) -> EpochEvents {
        let mut out = EpochEvents::default();
        let Some(d) = self.events.as_mut() else { return out };
        while !out.is_full() {
            let Some(ev) = d.pop() else { break };
            match self.event_encoder.encode(&ev) {
                Ok(frames) => {
                    out.push(ev, frames);
                }
                Err(_) => self.counters.event_encode_errors += 1,
            }
        }
        out
    }
}
