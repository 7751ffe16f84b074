//! Soak of navd's service (#14): a drive, looped with its time shifted, goes end to end through navd's
//! in-process service loop (`navd::service::run`, the loop `navd run` uses, with its tick and live status) on
//! the in-memory bus, as fast as the machine goes, with seeded random faults and state saves and restarts at
//! random moments. Invariants are checked at every epoch and at the end (see [`Checks`] and [`Outcome::check`]).
//!
//! - Drive: `NAVD_SOAK_LOG` (a candump -L log, e.g. the simulator's drive that `scripts/soak.sh` records with
//!   `cosim record --drive sim:thesis`) with `NAVD_SOAK_CONFIG` (its navd configuration), else the
//!   project's demo drive with config/demo.toml. Every lap follows the previous one in
//!   time; the senders' rolling counters are renumbered to run on across laps (a sender that keeps sending),
//!   so only the injected faults break them; the GNSS position jumps back to the start at each seam.
//! - Time: navd's clock is the simulated one. Frames are stamped with drive time; the service's tick reads
//!   [`SIM_NOW`], which the feeder moves on once per 100 ms slice after navd has taken every frame sent, so
//!   a silence (outage, flood of other ids) looks to navd as it would live: frames stop, the clock goes on.
//! - Faults (per simulated minute or per frame, from one seeded SplitMix64 stream, `NAVD_SOAK_SEED`):
//!   sensor silences (one stream or all) and GNSS outages, single-frame drops, bit flips, truncated frames
//!   (wrong DLC), rolling-counter jumps, repeated frames, frames replaced by garbage of an unknown id, remote
//!   and error frames, floods of unknown ids, clock shifts (one stream delayed by 20-150 ms for a while),
//!   GNSS glitches (position 0.01 deg off, or no fix). The sensor DBC has no CRC signal: damage inside the
//!   payload is visible to navd only through the counter, the length and the id; the rest reaches the filter
//!   as wrong values (which must still give finite output).
//! - Saves hand the state to `navd::service::StateSaver` (its own thread, as navd does) at random epochs;
//!   a restart stops the service and builds a new one from the saved state file (`persist::restore`): a
//!   clean stop saves the last epoch's state first (SIGTERM), a crash does not (SIGKILL: the last periodic
//!   save is what survives).
//!
//! Why the faults are injected here and not by `cosim::replay::faults`: cosim depends on navd, so navd's
//! tests cannot depend on cosim (a cycle); cosim's injector also works on a whole recorded log offline,
//! while the soak needs faults drawn slice by slice on an endless drive, with the expected count of every
//! rejection kept alongside.
//!
//! The short form runs always (`NAVD_SOAK_SHORT_H` simulated hours, default 1.5: 15-25 s of a debug build
//! on a loaded 2-core machine); the long form is `#[ignore]`d, `NAVD_SOAK_HOURS` simulated hours (default 24), run by
//! `scripts/soak.sh` in release.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "soak/drive.rs"]
mod drive;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dbc::Frame;
use dbc::codec::DecodeBuf;
use navd::config::Config;
use navd::persist::{self, PersistedState, Restored};
use navd::pipeline::{Counters, Epoch, Pipeline};
use navd::service::{LiveStatus, Options, RunReport, StateSaver, run};
use transport::memory::MemoryBus;
use transport::{Error, Received, Transport};

use drive::{CounterOracle, Injected, Injector, Rng, Source};

/// Output period, ns (10 Hz, as the demo config's default).
const PERIOD_NS: i64 = 100_000_000;
/// The feeder's slice of drive time.
const SLICE_NS: i64 = PERIOD_NS;
/// Longest gap allowed between output epochs of one service run on navd's clock: the last frame-driven
/// epoch is up to one period before the last input, a silence is reported after two periods more
/// ([`Pipeline::tick`]), and the tick's clock moves in steps of one period (as navd's tick at the output
/// rate does): four periods.
const MAX_EPOCH_GAP_NS: i64 = 4 * PERIOD_NS;
/// The feeder moves navd's clock on only when an epoch at most this old has come out: while inputs flow
/// that is the last slice's, in a silence it is the tick's (due once the silence is two periods long), so
/// the tick is evaluated at every slice, as navd's own tick at the output rate is.
const WAIT_EPOCH_NS: i64 = 3 * PERIOD_NS;
/// The estimators' largest IMU gap integrated in one step (`common.max_imu_gap_s`, default; the demo
/// config does not set it), s.
const MAX_IMU_GAP_S: f64 = 0.5;
/// How long after silent payload damage (a bit flip outside the counter, a GNSS position glitch) a
/// distance step beyond speed x dt is put down to it.
const SILENT_DAMAGE_NS: i64 = 5_000_000_000;
/// Wall-clock time the service may take to answer one slice before the soak calls it stalled.
const STALL: Duration = Duration::from_secs(10);

/// navd's clock for the tick (see the module doc).
static SIM_NOW: AtomicI64 = AtomicI64::new(0);
/// Ticks the service took (each reads the clock once).
static TICKS: AtomicU64 = AtomicU64::new(0);
fn sim_now() -> i64 {
    TICKS.fetch_add(1, Ordering::Relaxed);
    SIM_NOW.load(Ordering::Relaxed)
}

/// The input end navd reads: counts the frames navd has taken (so the feeder knows navd is through them).
struct Counted {
    bus: MemoryBus,
    taken: Arc<AtomicU64>,
}

impl Transport for Counted {
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        let r = self.bus.recv().await;
        if let Ok(Some(_)) = r {
            self.taken.fetch_add(1, Ordering::Release);
        }
        r
    }
    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        self.bus.send(frame).await
    }
}

/// Invariants checked at every epoch (in `on_epoch`, on the service's thread) and what they measured.
#[derive(Debug, Default)]
struct Checks {
    epochs: u64,
    last_t_ns: Option<i64>,
    max_gap_ns: i64,
    /// Set at a (re)start: the first epoch of a run is not compared with the previous run's last.
    fresh_run: bool,
    /// Longest gap from a run's last epoch to the next run's first (a restart: not an invariant).
    max_restart_gap_ns: i64,
    last_total_m: Option<f64>,
    /// Largest (distance step) / (speed x dt allowance).
    max_step_ratio: f64,
    /// The epoch of the largest ratio, in words.
    worst_step: String,
    max_speed_mps: f64,
    last_speed_mps: f64,
    /// Where the fastest estimated speed was, in words.
    fastest: String,
    /// The drive's fastest wheel speed, m/s ([`Source::max_speed_mps`]).
    drive_max_speed_mps: f64,
    non_finite: u64,
    decreases: u64,
    jumps: u64,
    /// Steps beyond speed x dt within [`SILENT_DAMAGE_NS`] after silent payload damage.
    jumps_after_damage: u64,
    /// [`drive::Injector::last_silent_damage_ns`], copied before every slice.
    last_silent_damage_ns: Option<i64>,
    saves: u64,
    /// The last state handed to the saver, and the last epoch's.
    last_saved: Option<PersistedState>,
    last_state: Option<PersistedState>,
}

impl Checks {
    fn on_epoch(&mut self, e: &Epoch) {
        self.epochs += 1;
        let est = &e.estimate;
        let mut vals = vec![e.total_distance_m, e.yaw_rate_radps, est.speed_mps, est.heading_rad, est.distance_m];
        vals.extend(est.vel_ned_mps);
        vals.extend(est.pos_ned_m.into_iter().flatten());
        vals.extend(est.lat_lon_alt.into_iter().flat_map(|g| [g.lat_rad, g.lon_rad, g.alt_m]));
        if vals.iter().any(|v| !v.is_finite()) {
            self.non_finite += 1;
        }
        if est.speed_mps.abs() > self.max_speed_mps {
            self.max_speed_mps = est.speed_mps.abs();
            self.fastest = format!("at {:.1} s, mode {}", e.t_ns as f64 * 1e-9, est.mode.name());
        }
        if let (Some(t0), Some(d0)) = (self.last_t_ns, self.last_total_m) {
            let dt = (e.t_ns - t0) as f64 * 1e-9;
            if std::mem::take(&mut self.fresh_run) {
                self.max_restart_gap_ns = self.max_restart_gap_ns.max(e.t_ns - t0);
            } else {
                self.max_gap_ns = self.max_gap_ns.max(e.t_ns - t0);
            }
            let step = e.total_distance_m - d0;
            if step < 0.0 {
                self.decreases += 1;
            }
            // The filter integrates its own speed, and before it is aligned the wheels' (its estimate then
            // says 0), at every IMU sample: after an IMU silence of up to `max_imu_gap_s` the first sample
            // adds the whole gap's distance at once (a longer gap is not integrated). So a step may not
            // exceed the faster of the two epochs' speeds and the drive's fastest wheel speed over dt plus
            // one such gap, with a margin for the speed changing within it.
            let v = self.last_speed_mps.max(est.speed_mps.abs()).max(self.drive_max_speed_mps);
            let allowed = (v + 2.0) * (dt + MAX_IMU_GAP_S) + 0.1;
            if step / allowed > self.max_step_ratio {
                self.max_step_ratio = step / allowed;
                self.worst_step = format!("{step:.2} m in {:.0} ms at {:.1} s, speeds {:.2} and {:.2} m/s, mode {}", dt * 1e3, e.t_ns as f64 * 1e-9, self.last_speed_mps, est.speed_mps, est.mode.name());
            }
            if step > allowed {
                // Payload damage the sensor bus cannot show (it has no CRC) reaches the filter as a wrong
                // value; a step within a few seconds of one is counted apart (see the module doc).
                if self.last_silent_damage_ns.is_some_and(|t| e.t_ns - t <= SILENT_DAMAGE_NS) {
                    self.jumps_after_damage += 1;
                } else {
                    self.jumps += 1;
                }
            }
        }
        self.last_t_ns = Some(e.t_ns);
        self.last_total_m = Some(e.total_distance_m);
        self.last_speed_mps = est.speed_mps.abs();
    }
}

/// The wire: every output frame decoded with the output DBC.
#[derive(Debug, Default, Clone, Copy)]
struct Wire {
    frames: u64,
    /// Of them, vehicle-event records (NAV_EVENT, NAV_EVENT_DETAIL: GenMsgCycleTime 0, not per epoch).
    event_frames: u64,
    /// Of them, NAV_CALIB (1 Hz and on change, its own COUNTER).
    calib_frames: u64,
    bad_crc: u64,
    non_finite: u64,
    out_of_range: u64,
    counter_breaks: u64,
    /// NAV_DISTANCE TOTAL_DISTANCE, km, of the last frame.
    total_km: f64,
}

async fn read_wire(mut out: MemoryBus) -> Wire {
    let db = dbc::load::load_str(navd::output::OUTPUT_DBC, "navecu_output.dbc").unwrap();
    let mut buf = DecodeBuf::with_capacity(db.max_signals());
    let mut w = Wire::default();
    let mut counters: HashMap<u32, u8> = HashMap::new();
    while let Ok(Some(r)) = out.recv().await {
        w.frames += 1;
        if !navd::output::check_crc(&r.frame) {
            w.bad_crc += 1;
        }
        let Some(Ok(m)) = db.decode(&r.frame, &mut buf) else {
            w.non_finite += 1;
            continue;
        };
        let msg = &db.messages[m];
        // Event records are sent when something happens, not per epoch (their GenMsgCycleTime is 0).
        if !msg.cycle_time_ms.is_some_and(|c| c > 0) {
            w.event_frames += 1;
        }
        let calib = r.frame.id == navd::calib::MESSAGE_ID;
        w.calib_frames += u64::from(calib);
        for (i, v) in buf.iter() {
            let s = &msg.signals[i];
            if !v.is_finite() {
                w.non_finite += 1;
            } else if s.min.is_some_and(|lo| v < lo - 1e-9) || s.max.is_some_and(|hi| v > hi + 1e-9) {
                w.out_of_range += 1;
            }
            match s.name.as_str() {
                "COUNTER" => {
                    let c = v as u8;
                    if counters.insert(r.frame.id, c).is_some_and(|p| (p + 1) % 16 != c) {
                        w.counter_breaks += 1;
                    }
                }
                "TOTAL_DISTANCE" => w.total_km = v,
                _ => {}
            }
        }
    }
    w
}

/// One running service.
struct Service {
    feeder: MemoryBus,
    taken: Arc<AtomicU64>,
    stop: tokio::sync::oneshot::Sender<()>,
    task: tokio::task::JoinHandle<(Pipeline, RunReport)>,
    wire: tokio::task::JoinHandle<Wire>,
    saver: Arc<StateSaver>,
    checks: Arc<Mutex<Checks>>,
}

fn start(cfg: &Config, state_path: &Path, checks: Arc<Mutex<Checks>>, seed: u64) -> Service {
    checks.lock().unwrap().fresh_run = true;
    let mut pipe = Pipeline::new(cfg, 1e9 / PERIOD_NS as f64).unwrap();
    match persist::restore(state_path, &mut pipe) {
        Restored::Fresh | Restored::State { .. } => {}
        Restored::Unusable { error, .. } => panic!("the saved state is unusable: {error}"),
    }
    let (feeder, navd_in) = MemoryBus::pair(64);
    let (navd_out, out) = MemoryBus::pair(64);
    let taken = Arc::new(AtomicU64::new(0));
    let input = Counted { bus: navd_in, taken: taken.clone() };
    let saver = Arc::new(StateSaver::start(state_path.to_owned(), LiveStatus::default()).unwrap());
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let (s2, c2) = (saver.clone(), checks.clone());
    let mut rng = Rng(seed);
    let on_epoch = move |e: &Epoch| {
        let mut c = c2.lock().unwrap();
        c.on_epoch(e);
        // As navd run does: a calibration outside its plausible bounds is not saved.
        let calibration = e.calibration.filter(ecu::calibration::Calibration::is_plausible);
        let state = PersistedState { version: persist::VERSION, total_distance_m: e.total_distance_m, calibration, saved_at_ns: e.t_ns };
        // A save at random moments: on average every 5 s of driving.
        if rng.chance(1.0 / 50.0) {
            s2.save(state);
            c.last_saved = Some(state);
            c.saves += 1;
        }
        c.last_state = Some(state);
    };
    let live = LiveStatus { health_every: Duration::from_secs(10), ..LiveStatus::default() };
    let opts = Options { tick: Some((Duration::from_millis(1), sim_now)), live: Some(live), ..Options::default() };
    let task = tokio::spawn(async move {
        let shutdown = async {
            let _ = stopped.await;
        };
        let r = run(&mut pipe, vec![(0, input)], Some(navd_out), shutdown, on_epoch, opts, |_, e| panic!("input error: {e}")).await.unwrap();
        (pipe, r)
    });
    let wire = tokio::spawn(read_wire(out));
    Service { feeder, taken, stop, task, wire, saver, checks }
}

/// Sums over the service runs of one soak.
#[derive(Debug, Default)]
struct Totals {
    counters: Counters,
    oracle: (u64, u64, u64),
    /// GNSS_ALT_QUALITY frames sent without a fix the config knows.
    no_fix_frames: u64,
    wire: Wire,
    frames_sent_by_navd: u64,
    send_errors: u64,
    input_errors: u64,
    /// Distance lost at crashes (driven after the last periodic save), m.
    crash_loss_m: f64,
}

impl Totals {
    fn add(&mut self, p: &Pipeline, r: &RunReport, w: &Wire, o: &CounterOracle, sent: u64) {
        let c = &p.counters;
        assert_eq!(c.frames, sent, "every frame sent reached the pipeline");
        let t = &mut self.counters;
        t.frames += c.frames;
        t.unknown_id += c.unknown_id;
        t.decode_errors += c.decode_errors;
        t.not_data += c.not_data;
        t.short_frames += c.short_frames;
        t.counter_jumps += c.counter_jumps;
        t.counter_lost += c.counter_lost;
        t.counter_repeats += c.counter_repeats;
        t.stale_samples += c.stale_samples;
        t.estimates += c.estimates;
        for (a, b) in t.samples.iter_mut().zip(c.samples) {
            *a += b;
        }
        for (a, b) in t.rejected.iter_mut().zip(c.rejected) {
            *a += b;
        }
        self.oracle = (self.oracle.0 + o.jumps, self.oracle.1 + o.lost, self.oracle.2 + o.repeats);
        self.no_fix_frames += o.no_fix;
        let x = &mut self.wire;
        (x.frames, x.event_frames, x.bad_crc, x.non_finite, x.out_of_range, x.counter_breaks, x.total_km) =
            (x.frames + w.frames, x.event_frames + w.event_frames, x.bad_crc + w.bad_crc, x.non_finite + w.non_finite, x.out_of_range + w.out_of_range, x.counter_breaks + w.counter_breaks, w.total_km);
        x.calib_frames += w.calib_frames;
        self.frames_sent_by_navd += r.frames_sent;
        self.send_errors += r.send_errors;
        self.input_errors += r.input_errors;
    }
}

/// Resident set size now, KiB (`/proc/self/statm`, pages of 4 KiB).
fn rss_kib() -> f64 {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap();
    s.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap() * 4.0
}

/// Least-squares slope of `(x, y)`.
fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx > 0.0 { sxy / sxx } else { 0.0 }
}

async fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(t0.elapsed() < STALL, "navd stalled: {what}: not within {STALL:?} of wall time");
        tokio::task::yield_now().await;
    }
}

/// Stops `svc` (a clean stop saves the last epoch's state, a crash does not) and starts the next one from
/// the state file; checks what the restore gave back.
async fn restart(svc: Service, crash: bool, next: Option<(&Config, &Path, u64)>, totals: &mut Totals, oracle: &mut CounterOracle, sent: u64) -> Option<Service> {
    let _ = svc.stop.send(());
    let (pipe, report) = svc.task.await.unwrap();
    let wire = svc.wire.await.unwrap();
    totals.add(&pipe, &report, &wire, oracle, sent);
    *oracle = CounterOracle::default();
    let saver = Arc::try_unwrap(svc.saver).expect("the service released the saver");
    let (last_state, last_saved) = {
        let c = svc.checks.lock().unwrap();
        (c.last_state, c.last_saved)
    };
    let expect = if crash {
        // The saver's thread finishes the save in flight (the disk keeps what was written before the kill).
        drop(saver);
        last_saved
    } else {
        let (st, ok) = saver.finish(last_state).expect("a state was saved");
        assert!(ok, "the final save failed");
        svc.checks.lock().unwrap().last_saved = Some(st);
        Some(st)
    };
    let (cfg, path, seed) = next?;
    let svc = start(cfg, path, svc.checks, seed);
    // Let the new loop take its first tick (an interval's first tick is at once) at the restart's time:
    // otherwise a fast feeder could move navd's clock on before it, and a restart in a silence would count
    // the silence from later than it began (a navd's tick runs in real time, which a soak outruns).
    let ticks = TICKS.load(Ordering::Relaxed);
    wait_for("the restarted loop's first tick", || TICKS.load(Ordering::Relaxed) > ticks).await;
    let restored = persist::load(path).unwrap().map(|s| s.total_distance_m);
    assert_eq!(restored, expect.map(|s| s.total_distance_m), "restored lifetime distance is the last saved one");
    let mut c = svc.checks.lock().unwrap();
    if crash {
        let d = restored.unwrap_or(0.0);
        totals.crash_loss_m += c.last_total_m.unwrap_or(0.0) - d;
        // The loss is SIGKILL's (documented); the check goes on from what was restored.
        c.last_total_m = Some(d);
    }
    drop(c);
    Some(svc)
}

/// What one soak measured.
#[derive(Debug)]
struct Outcome {
    sim_h: f64,
    wall_s: f64,
    n: Injected,
    t: Totals,
    checks: Checks,
    rss_slope_kib_per_h: f64,
    rss_first_last_kib: (f64, f64),
}

fn soak(hours: f64, seed: u64) -> Outcome {
    static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());
    let _g = ONE_AT_A_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
    rt.block_on(soak_async(hours, seed))
}

async fn soak_async(hours: f64, seed: u64) -> Outcome {
    let cfg_path = std::env::var_os("NAVD_SOAK_CONFIG").filter(|p| !p.is_empty()).map_or_else(|| common::here().join("config/demo.toml"), PathBuf::from);
    let cfg = Config::load(&cfg_path).unwrap();
    let frames = match std::env::var_os("NAVD_SOAK_LOG") {
        Some(p) if !p.is_empty() => common::read_log(Path::new(&p), std::env::var("NAVD_SOAK_IFACE").ok().as_deref()),
        _ => common::demo_frames(),
    };
    assert!(frames.len() > 100, "the drive has {} frames", frames.len());
    let dir: PathBuf = std::env::temp_dir().join(format!("navd-soak-{}-{seed}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("state.json");
    let mut src = Source::new(frames);
    let mut inj = Injector { rng: Rng(seed), windows: Vec::new(), pending: Vec::new(), n: Injected::default(), last_silent_damage_ns: None };
    let mut rng = Rng(seed ^ 0x5EED);
    let checks = Arc::new(Mutex::new(Checks { drive_max_speed_mps: src.max_speed_mps, ..Checks::default() }));
    let mut svc = start(&cfg, &path, checks, rng.next());
    let (mut oracle, mut totals) = (CounterOracle::default(), Totals::default());
    let t_start = src.peek_t();
    SIM_NOW.store(t_start, Ordering::Relaxed);
    let slices = (hours * 3600e9 / SLICE_NS as f64).ceil() as i64;
    let mut batch = Vec::new();
    let mut sent_run = 0u64;
    let mut run_start = t_start;
    let mut rss = Vec::new();
    let wall = Instant::now();
    for k in 0..slices {
        let (s, end) = (t_start + k * SLICE_NS, t_start + (k + 1) * SLICE_NS);
        inj.slice(&mut src, s, end, &mut batch);
        for (_, f) in &batch {
            oracle.see(f);
        }
        svc.checks.lock().unwrap().last_silent_damage_ns = inj.last_silent_damage_ns;
        svc.feeder.send_many_at(&batch).await.unwrap();
        sent_run += batch.len() as u64;
        let taken = svc.taken.clone();
        wait_for("taking the frames sent", || taken.load(Ordering::Acquire) >= sent_run).await;
        // navd has every frame up to `end`: its clock may move there (a silence now looks like one).
        SIM_NOW.store(end - 1, Ordering::Relaxed);
        // The next epoch within the bound (a run's first three periods excepted: a restart in a silence
        // waits two periods of its own before its first epoch).
        let c = svc.checks.clone();
        if end - 1 - run_start > WAIT_EPOCH_NS {
            let t0 = Instant::now();
            while c.lock().unwrap().last_t_ns.is_none_or(|t| t < end - 1 - WAIT_EPOCH_NS) {
                let last = c.lock().unwrap().last_t_ns.unwrap_or(0) as f64 * 1e-9;
                assert!(
                    t0.elapsed() < STALL,
                    "navd stalled: no output epoch at or after {:.3} s within {STALL:?} of wall time (navd's clock at {:.3} s, the last epoch at {last:.3} s; {sent_run} frames sent in this run, which started at {:.3} s; service loop ended: {}; ticks so far {})",
                    (end - 1 - WAIT_EPOCH_NS) as f64 * 1e-9,
                    (end - 1) as f64 * 1e-9,
                    run_start as f64 * 1e-9,
                    svc.task.is_finished(),
                    TICKS.load(Ordering::Relaxed)
                );
                tokio::task::yield_now().await;
            }
        }
        if k % 600 == 0 {
            rss.push(((s - t_start) as f64 / 3600e9, rss_kib()));
        }
        // A restart on average every 3 simulated minutes, half of them crashes.
        if rng.chance(SLICE_NS as f64 / 180e9) {
            let crash = rng.chance(0.5);
            if crash {
                inj.n.crash_restarts += 1;
            } else {
                inj.n.clean_restarts += 1;
            }
            let seed = rng.next();
            svc = restart(svc, crash, Some((&cfg, &path, seed)), &mut totals, &mut oracle, sent_run).await.unwrap();
            sent_run = 0;
            run_start = end;
        }
    }
    let checks = svc.checks.clone();
    restart(svc, false, None, &mut totals, &mut oracle, sent_run).await;
    let _ = std::fs::remove_dir_all(&dir);
    let checks = Arc::try_unwrap(checks).unwrap().into_inner().unwrap();
    inj.n.saves = checks.saves;
    // RSS slope after a warm-up of the first tenth of the drive.
    let warm = rss.len() / 10;
    let rss_slope_kib_per_h = slope(&rss[warm..]);
    let rss_first_last_kib = (rss[warm].1, rss.last().unwrap().1);
    Outcome { sim_h: hours, wall_s: wall.elapsed().as_secs_f64(), n: inj.n, t: totals, checks, rss_slope_kib_per_h, rss_first_last_kib }
}

impl Outcome {
    /// The soak's figures, in words and units.
    fn print(&self) {
        let (n, t, c) = (&self.n, &self.t, &self.checks);
        let k = &t.counters;
        let r = &k.rejected;
        println!("soak: {:.2} h of driving time in {:.1} s of wall time ({:.0}x real time), {} output epochs", self.sim_h, self.wall_s, self.sim_h * 3600.0 / self.wall_s, c.epochs);
        println!("  frames: {} from the drive, {} sent to navd, {} taken by its pipeline", n.drive_frames, n.sent, k.frames);
        println!(
            "  faults survived: {} ({} sensor silences over {} frames, {} GNSS outages over {} frames, {} single drops, {} bit flips, {} truncated frames, {} counter jumps, {} repeated frames, {} garbage frames, {} remote and {} error frames, {} floods of {} unknown-id frames, {} clock shifts of {} frames, {} GNSS position glitches over {} fixes, {} no-fix glitches over {} frames)",
            n.faults(), n.silences, n.silenced_frames, n.gnss_outages, n.outage_frames, n.single_drops, n.bit_flips, n.wrong_dlc, n.counter_jumps, n.repeats, n.garbage, n.remote, n.error_frames, n.floods, n.flood_frames, n.clock_shifts, n.shifted_frames, n.pos_glitches, n.pos_glitched_frames, n.nofix_glitches, n.nofix_frames
        );
        println!("  state: {} saves handed to the saver, {} clean restarts, {} crash restarts ({:.1} m of distance lost in crashes: driven after the last save)", n.saves, n.clean_restarts, n.crash_restarts, t.crash_loss_m);
        println!(
            "  navd counted: unknown id {} (injected {}), remote/error {} (injected {}), short frames {} (injected {}), decode errors {}, counter jumps {} (frames as sent: {}), messages lost {} ({}), counter repeats {} ({}), stale samples {}",
            k.unknown_id, n.garbage + n.flood_frames, k.not_data, n.remote + n.error_frames, k.short_frames, n.wrong_dlc, k.decode_errors, k.counter_jumps, t.oracle.0, k.counter_lost, t.oracle.1, k.counter_repeats, t.oracle.2, k.stale_samples
        );
        println!(
            "  estimator rejections: non-finite {}, out of range {}, duplicate {}, out of order {}, time gap {}, no fix {} (frames sent without a known fix {}, {} of them from no-fix glitches), numerical {}",
            r[0], r[1], r[2], r[3], r[4], r[5], t.no_fix_frames, n.nofix_frames, r[6]
        );
        println!(
            "  invariants: longest gap between epochs {:.0} ms on navd's clock (bound {} ms; across a restart {:.0} ms), {} epochs with a non-finite value, on the wire {} frames: {} bad CRCs, {} non-finite and {} out-of-range signals, {} counter breaks; lifetime distance {:.1} km ({:.1} km on the wire), {} decreases, {} steps beyond speed x dt ({} more within 5 s of silent payload damage; largest step {:.2} of the allowance: {}; fastest estimated speed {:.1} m/s {}, the drive's {:.1} m/s)",
            c.max_gap_ns as f64 / 1e6, MAX_EPOCH_GAP_NS / 1_000_000, c.max_restart_gap_ns as f64 / 1e6, c.non_finite, t.wire.frames, t.wire.bad_crc, t.wire.non_finite, t.wire.out_of_range, t.wire.counter_breaks,
            c.last_total_m.unwrap_or(0.0) / 1e3, t.wire.total_km, c.decreases, c.jumps, c.jumps_after_damage, c.max_step_ratio, c.worst_step, c.max_speed_mps, c.fastest, c.drive_max_speed_mps
        );
        println!(
            "  RSS {:.1} -> {:.1} MB after the warm-up; slope {:+.3} MB per simulated hour",
            self.rss_first_last_kib.0 / 1024.0, self.rss_first_last_kib.1 / 1024.0, self.rss_slope_kib_per_h / 1024.0
        );
    }

    /// The invariants; `rss_slope_mb_per_h` bounds the RSS slope.
    fn check(&self, rss_slope_mb_per_h: f64) {
        let (n, t, c) = (&self.n, &self.t, &self.checks);
        let k = &t.counters;
        assert!(c.max_gap_ns <= MAX_EPOCH_GAP_NS, "output epochs stalled: {} ms", c.max_gap_ns / 1_000_000);
        assert_eq!((c.non_finite, t.wire.non_finite, t.wire.out_of_range), (0, 0, 0), "non-finite or out-of-range output");
        assert_eq!((t.wire.bad_crc, t.wire.counter_breaks), (0, 0), "output frames damaged");
        assert_eq!(t.wire.frames - t.wire.event_frames - t.wire.calib_frames, 6 * c.epochs, "six navigation frames on the wire per epoch (besides {} event frames and {} NAV_CALIB)", t.wire.event_frames, t.wire.calib_frames);
        // NAV_CALIB at 1 Hz of output time: one per ten epochs at 10 Hz, one more after each restart, and a
        // few more where the injected gaps and clock shifts left fewer than ten epochs in a second (measured
        // on the default seed: 1.1 % above one per ten epochs; 5 % allowed).
        assert!(t.wire.calib_frames >= c.epochs / 10 && t.wire.calib_frames <= c.epochs / 10 + c.epochs / 200 + n.clean_restarts + n.crash_restarts + 2, "{} NAV_CALIB for {} epochs", t.wire.calib_frames, c.epochs);
        assert_eq!((t.send_errors, t.input_errors), (0, 0));
        assert_eq!((c.decreases, c.jumps), (0, 0), "the lifetime distance went back or jumped");
        // Every rejection under its reason: the counts equal what was injected (ids, kinds, lengths) and
        // what the counters of the frames as sent say (jumps, messages lost, repeats).
        assert_eq!(k.frames, n.sent);
        assert_eq!(k.unknown_id, n.garbage + n.flood_frames, "unknown ids");
        assert_eq!(k.not_data, n.remote + n.error_frames, "remote and error frames");
        assert_eq!(k.short_frames, n.wrong_dlc, "short frames");
        assert_eq!(k.decode_errors, 0);
        assert_eq!((k.counter_jumps, k.counter_lost, k.counter_repeats), t.oracle, "rolling counters");
        assert!(k.rejected[5] <= t.no_fix_frames, "no-fix rejections ({}) beyond the frames sent without a fix ({})", k.rejected[5], t.no_fix_frames);
        assert!(n.nofix_frames == 0 || k.rejected[5] > 0, "no-fix GNSS fixes were injected and none was rejected");
        let mb_h = self.rss_slope_kib_per_h / 1024.0;
        assert!(mb_h.abs() <= rss_slope_mb_per_h, "RSS slope {mb_h:.3} MB per simulated hour (bound {rss_slope_mb_per_h})");
    }
}

fn env_f64(name: &str, default: f64) -> f64 {
    std::env::var(name).ok().map_or(default, |v| v.parse().unwrap_or_else(|_| panic!("{name}={v:?} is not a number")))
}

fn seed() -> u64 {
    std::env::var("NAVD_SOAK_SEED").ok().map_or(14, |v| v.parse().unwrap_or_else(|_| panic!("NAVD_SOAK_SEED={v:?} is not an integer")))
}

/// The short form, always: a few simulated minutes with every fault kind, restarts and saves.
#[test]
fn soak_short() {
    let o = soak(env_f64("NAVD_SOAK_SHORT_H", 1.5), seed());
    o.print();
    assert!(o.n.silences > 0 && o.n.floods > 0 && o.n.gnss_outages > 0 && o.n.clean_restarts + o.n.crash_restarts > 0, "every kind of fault drawn: {:?}", o.n);
    // A short run's RSS still settles (allocator, first DBC loads): a looser bound than the long form's.
    o.check(4.0);
}

/// The long form (`scripts/soak.sh`): `NAVD_SOAK_HOURS` of driving time (24 by default).
#[test]
#[ignore = "long: run by scripts/soak.sh (NAVD_SOAK_HOURS, NAVD_SOAK_LOG, NAVD_SOAK_SEED)"]
fn soak_long() {
    let o = soak(env_f64("NAVD_SOAK_HOURS", 24.0), seed());
    o.print();
    o.check(env_f64("NAVD_SOAK_RSS_MB_PER_H", 0.5));
}
