//! Replay of a recorded drive through the ECU's real chain: the log's frames (with faults injected, see
//! [`faults`]) go onto navd's bus transports, navd's pipeline maps them to samples (its `[inputs]`
//! configuration, [`navcfg`]), runs the estimator and encodes the output frames (navecu_output.dbc), which
//! come back over a bus and are decoded by a receiver ([`output`]).
//!
//! Two clocks:
//! - [`run_virtual`]: as fast as possible on the log's own clock through navd's in-memory bus
//!   (`MemoryBus`, one per drive bus). One feeder task per bus sends that bus's frames in order; the
//!   receiver merges the buses by `(time, bus)`, the order of [`crate::drive::frames::FrameLog::sort`],
//!   so the run is deterministic and equals the pipeline fed directly ([`run_offline`]) frame for frame;
//!   each epoch's six frames go out, then its vehicle event frames (NAV_EVENT, NAV_EVENT_DETAIL), then NAV_CALIB when due, as
//!   navd's service sends them;
//! - [`realtime`]: in real time (or `speed` times faster) through cannelloni UDP or SocketCAN, with navd's
//!   own service loop (`navd::service::run`) reading the transports; receive times are the host's.

pub mod faults;
pub mod navcfg;
pub mod output;
pub mod realtime;

use std::time::Instant;

use dbc::Frame;
use frames::pipeline::{Counters, Epoch, Pipeline};
use navd::config::Config;
use transport::Transport;
use transport::memory::MemoryBus;

use crate::drive::frames::FrameLog;
use crate::drive::recorded::Recorded;
use crate::error::{CosimError, Result};
use faults::{Classifier, FaultCounters, Faults, FrameSet};

/// What to replay and how.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// navd estimator name (`ekf`, `ukf`, ...).
    pub estimator: String,
    /// Output epochs per second.
    pub output_hz: f64,
    /// Faults to inject.
    pub faults: Faults,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self { estimator: "ekf".into(), output_hz: 10.0, faults: Faults::default() }
    }
}

/// A drive ready to replay: navd's configuration and databases, and the frames as they go onto the buses.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub name: String,
    pub cfg: Config,
    pub dbs: Vec<dbc::Database>,
    pub log: FrameLog,
    pub output_hz: f64,
    pub faults: FaultCounters,
}

/// Builds navd's configuration for `r`, applies drive.toml's IMU time offset (as a clock shift of the IMU
/// frames) and then the faults of `o`.
pub fn prepare(r: &Recorded, o: &ReplayOptions) -> Result<Prepared> {
    prepare_owned(r.clone(), o)
}

/// As [`prepare`], taking the drive (no copy of its frames).
pub fn prepare_owned(r: Recorded, o: &ReplayOptions) -> Result<Prepared> {
    let cfg = navcfg::navd_config(&r, &o.estimator)?;
    let cls = Classifier::new(&r.dbs, r.meta.vehicle.as_ref());
    let mut log = r.log;
    if r.meta.imu.time_offset_s != 0.0 {
        let shift = Faults { clock: vec![faults::Clock { stream: FrameSet::Imu, offset_s: r.meta.imu.time_offset_s, drift_ppm: 0.0 }], ..Faults::default() };
        faults::apply(&shift, &mut log, &cls);
    }
    let fc = faults::apply(&o.faults, &mut log, &cls);
    Ok(Prepared { name: r.meta.name, cfg, dbs: r.dbs, log, output_hz: o.output_hz, faults: fc })
}

/// The result of a replay.
#[derive(Debug, Clone)]
pub struct ReplayResult {
    /// navd's counters (frames, unknown ids, decode errors, short frames, samples, rejections, estimates).
    pub counters: Counters,
    /// navd's mapper counters.
    pub map: frames::inputs::MapCounters,
    /// Input health at the last epoch, and how often each input went bad.
    pub health: Option<frames::output::HealthBits>,
    pub health_transitions: [u64; ecu::sample::Stream::COUNT],
    /// The last estimate.
    pub last: Option<ecu::estimate::Estimate>,
    /// The output frames of the epochs (the six messages of navecu_output.dbc each epoch) as the receiver
    /// got them, with their receive times.
    pub outputs: Vec<(i64, Frame)>,
    /// The NAV_CALIB frames the receiver got (once per second of output time and when the calibration's
    /// source or re-learn count changes, docs/output-frames.md), with their receive times.
    pub calib: Vec<(i64, Frame)>,
    /// The vehicle event frames (NAV_EVENT, NAV_EVENT_DETAIL) the receiver got after them, and the
    /// records decoded from them (docs/events.md).
    pub events: output::ReceivedEvents,
    /// navd's event detector's counters of what it did not report (None with `[events] enabled = false`).
    pub event_stats: Option<ecu::events::EventStats>,
    /// Frames put onto the buses.
    pub frames_in: u64,
    /// Wall-clock time of the replay, s.
    pub wall_s: f64,
    /// Duration of the log, s.
    pub log_s: f64,
    /// The faults injected.
    pub faults: FaultCounters,
}

impl ReplayResult {
    /// Log duration over wall time.
    pub fn real_time_factor(&self) -> f64 {
        if self.wall_s > 0.0 { self.log_s / self.wall_s } else { f64::INFINITY }
    }
}

fn pipeline(p: &Prepared) -> Result<Pipeline> {
    Pipeline::with_databases(&p.cfg, p.dbs.clone(), p.output_hz).map_err(|e| CosimError::Invalid(format!("navd pipeline: {e}")))
}

fn bus_err(e: impl std::fmt::Display) -> CosimError {
    CosimError::Invalid(format!("bus: {e}"))
}

/// Tracks the epochs a run emits.
#[derive(Debug, Default)]
struct EpochSink {
    last: Option<Epoch>,
}

impl EpochSink {
    fn on(&mut self, e: &Epoch) {
        self.last = Some(*e);
    }
}

/// The result of a run; `received`: every output frame the receiver got (epoch and event frames).
fn result(pipe: &Pipeline, sink: &EpochSink, received: Vec<(i64, Frame)>, p: &Prepared, wall_s: f64) -> Result<ReplayResult> {
    let (outputs, events) = output::split_events(received)?;
    let (calib, outputs) = output::split_calib(outputs);
    Ok(ReplayResult {
        calib,
        events,
        event_stats: pipe.event_stats(),
        counters: pipe.counters,
        map: pipe.map_counters(),
        health: sink.last.map(|e| e.health),
        health_transitions: pipe.health_transitions(),
        last: sink.last.map(|e| e.estimate),
        outputs,
        frames_in: p.log.frames.len() as u64,
        wall_s,
        log_s: p.log.duration_s(),
        faults: p.faults,
    })
}

/// The reference: navd's pipeline fed the frames directly, in log order; every output frame with its
/// epoch time.
pub fn run_offline(p: &Prepared) -> Result<ReplayResult> {
    let t0 = Instant::now();
    let mut pipe = pipeline(p)?;
    let mut sink = EpochSink::default();
    let mut out = Vec::new();
    for f in &p.log.frames {
        pipe.on_frame(f.bus, f.t_ns, &f.frame, &mut |e: &Epoch| {
            sink.on(e);
            out.extend(e.all_frames().map(|fr| (e.t_ns, *fr)));
        });
    }
    result(&pipe, &sink, out, p, t0.elapsed().as_secs_f64())
}

/// Messages in flight per in-memory bus (a batched send puts up to `FRAMES_PER_MESSAGE` frames in each:
/// 8192 frames): deep enough that the feeder and the receiver take turns rarely.
const BUS_QUEUE: usize = 8192 / transport::memory::FRAMES_PER_MESSAGE;

/// As fast as possible on the log's clock through navd's in-memory buses (see the module docs).
pub fn run_virtual(p: &Prepared) -> Result<ReplayResult> {
    let rt = tokio::runtime::Builder::new_current_thread().build().map_err(|e| CosimError::io("tokio runtime", e))?;
    rt.block_on(virtual_async(p))
}

async fn virtual_async(p: &Prepared) -> Result<ReplayResult> {
    let t0 = Instant::now();
    let nb = p.cfg.bus.len();
    let mut rx = Vec::with_capacity(nb);
    let mut feeders = Vec::with_capacity(nb);
    for b in 0..nb {
        let (mut tx, end) = MemoryBus::pair(BUS_QUEUE);
        let frames: Vec<(i64, Frame)> = p.log.frames.iter().filter(|f| f.bus == b).map(|f| (f.t_ns, f.frame)).collect();
        // One batched send (navd's `send_many_at`): the receiver takes what is queued in one go, so the
        // tasks take turns once per queue-full, not once per frame.
        feeders.push(tokio::spawn(async move {
            let _ = tx.send_many_at(&frames).await;
        }));
        rx.push(end);
    }
    let (mut out_tx, mut out_rx) = MemoryBus::pair(BUS_QUEUE);
    let collector = tokio::spawn(async move {
        let mut got = Vec::new();
        while let Ok(Some(r)) = out_rx.recv().await {
            got.push((r.t_ns, r.frame));
        }
        got
    });
    let mut pipe = pipeline(p)?;
    let mut sink = EpochSink::default();
    let mut heads: Vec<Option<transport::Received>> = vec![None; nb];
    let mut open = vec![true; nb];
    let mut epochs: Vec<Epoch> = Vec::with_capacity(4);
    loop {
        for b in 0..nb {
            if heads[b].is_none() && open[b] {
                match rx[b].recv().await.map_err(bus_err)? {
                    Some(r) => heads[b] = Some(r),
                    None => open[b] = false,
                }
            }
        }
        let Some(b) = (0..nb).filter(|&b| heads[b].is_some()).min_by_key(|&b| heads[b].map(|h| (h.t_ns, b))) else { break };
        let Some(r) = heads[b].take() else { break };
        epochs.clear();
        pipe.on_frame(b, r.t_ns, &r.frame, &mut |e: &Epoch| epochs.push(*e));
        for e in &epochs {
            sink.on(e);
            out_tx.set_time_ns(e.t_ns);
            for f in e.all_frames() {
                out_tx.send(f).await.map_err(bus_err)?;
            }
        }
    }
    drop(out_tx);
    for f in feeders {
        f.await.map_err(|e| CosimError::Invalid(format!("feeder task: {e}")))?;
    }
    let outputs = collector.await.map_err(|e| CosimError::Invalid(format!("collector task: {e}")))?;
    result(&pipe, &sink, outputs, p, t0.elapsed().as_secs_f64())
}

/// A Markdown summary of a replay.
pub fn summary(p: &Prepared, r: &ReplayResult, how: &str) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let c = &r.counters;
    let _ = writeln!(s, "cosim replay: {} via {how}, estimator {:?}, {:.1} s of log in {:.3} s ({:.0} x real time)\n", p.name, p.cfg.estimator, r.log_s, r.wall_s, r.real_time_factor());
    let _ = writeln!(s, "| frames in | unknown id | decode errors | short frames | estimates | output frames | NAV_CALIB frames |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    let _ = writeln!(s, "| {} | {} | {} | {} | {} | {} | {} |\n", r.frames_in, c.unknown_id, c.decode_errors, c.short_frames, c.estimates, r.outputs.len(), r.calib.len());
    let f = &r.faults;
    if *f != FaultCounters::default() {
        let _ = writeln!(s, "| faults | dropped | bit flips | wrong DLC | garbage | clock shifted |");
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        let _ = writeln!(s, "| frames | {} | {} | {} | {} | {} |\n", f.dropped, f.bit_flipped, f.wrong_dlc, f.garbage, f.clock_shifted);
    }
    let _ = writeln!(s, "| input | samples |\n|---|---|");
    for (n, k) in frames::pipeline::SAMPLE_NAMES.iter().zip(c.samples) {
        let _ = writeln!(s, "| {n} | {k} |");
    }
    let _ = writeln!(s, "| (imu halves unpaired) | {} |\n| (gnss epochs incomplete) | {} |\n", r.map.imu_unpaired, r.map.gnss_incomplete);
    let _ = writeln!(s, "| rejected because | samples |\n|---|---|");
    for (why, k) in ecu::estimator::Rejection::ALL.iter().zip(c.rejected) {
        let _ = writeln!(s, "| {why} | {k} |");
    }
    if let Some(h) = r.health {
        let _ = writeln!(s, "\n| input health at the end | state | went bad |\n|---|---|---|");
        for ((name, state), went_bad) in ecu::sample::Stream::NAMES.iter().zip(h).zip(r.health_transitions) {
            let _ = writeln!(s, "| {name} | {state:?} | {went_bad} times |");
        }
    }
    if let Some(e) = r.last {
        let _ = writeln!(s, "\n| final estimate | value |\n|---|---|");
        let _ = writeln!(s, "| time | {:.3} s |\n| mode | {:?} |", ecu::time::ns_to_s(e.t_ns), e.mode);
        if let Some(p) = e.lat_lon_alt {
            let _ = writeln!(s, "| position | {:.7} deg, {:.7} deg, {:.2} m |", p.lat_rad.to_degrees(), p.lon_rad.to_degrees(), p.alt_m);
        }
        let _ = writeln!(s, "| speed | {:.3} m/s |\n| heading | {:.2} deg |\n| distance | {:.2} m |", e.speed_mps, e.heading_rad.to_degrees(), e.distance_m);
    }
    s.push_str(&r.events.summary(r.event_stats.as_ref()));
    s
}
