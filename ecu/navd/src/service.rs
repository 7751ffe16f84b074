//! The running service: input transports feed the [`Pipeline`], output epochs go to the output transport.
//!
//! The loop reads the first input transport itself (its `recv` is a branch of the loop's `select!`: no
//! task and no channel between a frame and the pipeline, one thread wake-up per frame at most); every further
//! transport has a task of its own that forwards its frames, tagged with the bus index, into one channel.
//! The pipeline consumes frames in arrival order, so with a single input bus the order is exactly the bus's. Time
//! is what the transports stamp on frames; shutdown is a future the caller passes in (a signal in the
//! binary, a test's trigger in tests). Nothing here reads a clock but the tick's, given in [`Options`].
//!
//! With [`Options::live`] (`navd run`) the loop also, at every tick, sums up what was dropped at the inputs
//! into NAV_STATUS (`INPUT_FAULTS`, `SAVE_FAILING`; see docs/output-frames.md) and logs one `health` line
//! with every counter as a field every [`LiveStatus::health_every`].

use std::future::Future;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::{Duration, Instant};

use tokio::sync::mpsc;
use transport::nmea::{Chunk, Endpoint, NmeaStream};
use transport::{LinkCounters, LinkStats, Received, Transport};

use crate::Error;
use crate::config::inputs::NmeaSource;
use crate::output::ServiceStatus;
use crate::persist::{self, PersistedState};
use crate::pipeline::{Epoch, Pipeline};

/// Why [`run`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    /// The shutdown future completed.
    Shutdown,
    /// Every input transport ended (replays, closed in-memory buses).
    InputsEnded,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunReport {
    /// Why it stopped.
    pub stopped: Stopped,
    /// Output frames sent.
    pub frames_sent: u64,
    /// Output frames the output transport refused (counted, the service goes on).
    pub send_errors: u64,
    /// Input transport errors (each ends that transport's task; the others go on).
    pub input_errors: u64,
}

/// What only the live service knows, shared between its parts: the state saver sets the save flags, the
/// service loop reads them into NAV_STATUS and the health line.
#[derive(Debug, Clone)]
pub struct LiveStatus {
    /// Set while the latest state save failed (cleared by the next one that works).
    pub save_failing: Arc<AtomicBool>,
    /// State saves that failed since start.
    pub save_failures: Arc<AtomicU64>,
    /// Period of the `health` log line (on the tick clock); zero logs none.
    pub health_every: std::time::Duration,
}

impl Default for LiveStatus {
    fn default() -> Self {
        Self { save_failing: Arc::default(), save_failures: Arc::default(), health_every: std::time::Duration::from_secs(10) }
    }
}

/// Live-service options.
#[derive(Debug, Clone)]
pub struct Options {
    /// When set, every period the pipeline gets a [`Pipeline::tick`] at `clock()`: output goes on (with
    /// the inputs reported stopped) while no frames arrive. `None` for replays and tests that must stay
    /// deterministic.
    pub tick: Option<(std::time::Duration, fn() -> i64)>,
    /// After an input transport error, wait this long before reading it again (a bus that is down).
    pub retry: std::time::Duration,
    /// The live service's status (needs `tick`): NAV_STATUS's input-fault and save summary and the
    /// periodic health log line. `None` (replays, tests comparing with the offline pipeline): the summary
    /// signals stay 0, so the frames equal the offline replay's.
    pub live: Option<LiveStatus>,
    /// Busy polling of the first input bus: after each frame the loop keeps asking that bus for the next
    /// one for up to this long before it parks its thread (zero: park at once, the default). A frame that
    /// arrives within it is taken without the thread's wake-up (the eventfd write, then the scheduler:
    /// 50-60 us of the 58 us median latency on this project's VM), at the price of a core kept busy for up
    /// to this long after every frame. While it spins the loop polls nothing else, so the tick and the
    /// shutdown can be late by up to this long. The idea is Linux's `net.core.busy_poll` (in us as well).
    pub busy_poll: std::time::Duration,
}

impl Default for Options {
    fn default() -> Self {
        Self { tick: None, retry: std::time::Duration::from_millis(100), live: None, busy_poll: Duration::ZERO }
    }
}

/// Runs until `shutdown` completes or every input ends. `inputs` are `(bus index, transport)`;
/// `on_epoch` sees every output epoch (for logs, persistence, the NMEA and VSS outputs) right after its
/// frames were handed to `output`, so nothing it does delays the frames (the state saver's hand-over wakes
/// a thread: 1.1 us at the median, up to 40 us, measured by the service bench's stages).
/// An input transport error is reported to `on_error` and the transport is read again after
/// `opts.retry`: a bus that goes down and comes back is read again without a restart.
pub async fn run<I, O, S>(
    pipeline: &mut Pipeline,
    inputs: Vec<(usize, I)>,
    output: Option<O>,
    shutdown: S,
    on_epoch: impl FnMut(&Epoch),
    opts: Options,
    on_error: impl FnMut(usize, &Error),
) -> Result<RunReport, Error>
where
    I: Transport + Send + 'static,
    O: Transport,
    S: Future<Output = ()>,
{
    run_with_nmea(pipeline, inputs, None, output, shutdown, on_epoch, opts, on_error).await
}

/// The NMEA stream `[inputs.nmea] source` names, as the transport opens it.
pub fn nmea_endpoint(source: &NmeaSource) -> Endpoint {
    match source {
        NmeaSource::Tcp { addr } => Endpoint::Tcp(*addr),
        NmeaSource::Tty { path, baud } => Endpoint::Tty { path: path.clone(), baud: *baud },
    }
}

/// The bus index [`run_with_nmea`] gives `on_error` for errors of the NMEA source.
pub const NMEA_SOURCE: usize = usize::MAX;

/// As [`run`], with a GNSS receiver speaking NMEA 0183 as one more input: its byte chunks go to
/// [`Pipeline::on_nmea`] in arrival order, interleaved with the buses' frames. Its errors reach `on_error`
/// as bus [`NMEA_SOURCE`]; it is read again after `opts.retry` (it reopens itself when `reconnect` is set).
#[allow(clippy::too_many_arguments)]
pub async fn run_with_nmea<I, O, S>(
    pipeline: &mut Pipeline,
    inputs: Vec<(usize, I)>,
    nmea: Option<NmeaStream>,
    mut output: Option<O>,
    shutdown: S,
    mut on_epoch: impl FnMut(&Epoch),
    opts: Options,
    mut on_error: impl FnMut(usize, &Error),
) -> Result<RunReport, Error>
where
    I: Transport + Send + 'static,
    O: Transport,
    S: Future<Output = ()>,
{
    let (mut nrx, nmea_task) = match nmea {
        Some(n) => {
            let (rx, task) = spawn_nmea(n, opts.retry);
            (Some(rx), Some(task))
        }
        None => (None, None),
    };
    let links: Vec<Arc<LinkStats>> = inputs.iter().filter_map(|(_, t)| t.link_stats()).collect();
    // The first bus is read by the loop itself (no task, no channel between it and the pipeline: one hop
    // fewer per frame); every further bus by a task of its own that forwards into one channel.
    let mut inputs = inputs.into_iter();
    let mut direct = Direct { bus: inputs.next(), retry: opts.retry, retry_at: None, busy_poll: opts.busy_poll };
    let (mut rx, tasks) = spawn_forwarders(inputs, opts.retry);
    let mut frames_open = true;
    let mut report = RunReport { stopped: Stopped::InputsEnded, frames_sent: 0, send_errors: 0, input_errors: 0 };
    let mut epochs: Vec<Epoch> = Vec::with_capacity(4);
    tokio::pin!(shutdown);
    let mut last_health_ns: Option<i64> = None;
    let mut ticker = opts.tick.map(|(period, clock)| {
        let mut i = tokio::time::interval(period);
        i.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        (i, clock)
    });
    loop {
        let tick = async {
            match &mut ticker {
                Some((i, clock)) => {
                    i.tick().await;
                    clock()
                }
                None => std::future::pending().await,
            }
        };
        if !frames_open && nrx.is_none() && direct.bus.is_none() {
            break;
        }
        let retry_at = direct.retry_at;
        let item = tokio::select! {
            biased;
            () = &mut shutdown => { report.stopped = Stopped::Shutdown; break; }
            r = direct.recv(), if direct.ready() => match r {
                Some(item) => item,
                None => continue,
            },
            () = sleep_until(retry_at), if retry_at.is_some() => { direct.retry_at = None; continue; }
            item = rx.recv(), if frames_open => match item {
                Some(item) => item,
                None => { frames_open = false; continue; }
            },
            chunk = recv_nmea(&mut nrx), if nrx.is_some() => {
                match chunk {
                    None => nrx = None,
                    Some(Err(e)) => {
                        report.input_errors += 1;
                        on_error(NMEA_SOURCE, &e);
                    }
                    Some(Ok(c)) => {
                        epochs.clear();
                        pipeline.on_nmea(c.t_ns, c.data(), &mut |e: &Epoch| epochs.push(*e));
                        send_epochs(&epochs, &mut output, &mut on_epoch, &mut report).await;
                    }
                }
                continue;
            }
            now = tick => {
                if let Some(live) = &opts.live {
                    let link = link_counters(&links);
                    let save_failing = live.save_failing.load(Ordering::Relaxed);
                    pipeline.set_service_status(ServiceStatus { save_failing, input_faults: input_faults(pipeline, &link) });
                    let every = i64::try_from(live.health_every.as_nanos()).unwrap_or(i64::MAX);
                    if every > 0 && last_health_ns.is_none_or(|t| now.saturating_sub(t) >= every) {
                        last_health_ns = Some(now);
                        log_health(pipeline, &link, live, &report, now);
                    }
                }
                epochs.clear();
                pipeline.tick(now, &mut |e: &Epoch| epochs.push(*e));
                send_epochs(&epochs, &mut output, &mut on_epoch, &mut report).await;
                continue;
            }
        };
        let (bus, rcv) = match item {
            Ok(x) => x,
            Err((bus, e)) => {
                report.input_errors += 1;
                on_error(bus, &e);
                continue;
            }
        };
        epochs.clear();
        pipeline.on_frame(bus, rcv.t_ns, &rcv.frame, &mut |e: &Epoch| epochs.push(*e));
        send_epochs(&epochs, &mut output, &mut on_epoch, &mut report).await;
    }
    for t in tasks.into_iter().chain(nmea_task) {
        t.abort();
    }
    if let (Some(live), Some((_, clock))) = (&opts.live, opts.tick) {
        // The last health line, with the counts at the stop.
        log_health(pipeline, &link_counters(&links), live, &report, clock());
    }
    Ok(report)
}

/// What a bus's reader hands the loop: a frame of bus `usize`, or that bus's error.
type Item = Result<(usize, Received), (usize, Error)>;

/// The input bus the service loop reads itself. Its `recv` runs inside the loop's `select!`, so it is
/// dropped whenever another branch wins: [`Transport::recv`] must be cancel-safe (every transport's is).
struct Direct<I> {
    bus: Option<(usize, I)>,
    retry: Duration,
    /// After an error the bus is read again from this instant (as a forwarding task sleeps `retry`).
    retry_at: Option<tokio::time::Instant>,
    /// [`Options::busy_poll`].
    busy_poll: Duration,
}

impl<I: Transport> Direct<I> {
    fn ready(&self) -> bool {
        self.bus.is_some() && self.retry_at.is_none()
    }

    /// The next item; `None` when the bus has ended (it is then dropped) or failed (read again after
    /// `retry`, the error returned as the item).
    async fn recv(&mut self) -> Option<Item> {
        let (bus, t) = self.bus.as_mut()?;
        let bus = *bus;
        let r = {
            let mut read = std::pin::pin!(t.recv());
            match spin(read.as_mut(), self.busy_poll) {
                Some(r) => r,
                None => read.await,
            }
        };
        match r {
            Ok(Some(rcv)) => Some(Ok((bus, rcv))),
            Ok(None) => {
                self.bus = None;
                None
            }
            Err(e) => {
                self.retry_at = Some(tokio::time::Instant::now() + self.retry);
                Some(Err((bus, e.into())))
            }
        }
    }
}

/// Polls `read` without a waker until it is ready or `budget` has passed ([`Options::busy_poll`]); `None`
/// when it is still pending, and the caller then awaits it (that poll registers the real waker: a frame
/// that arrived in between is found by it, as tokio's channels and sockets look before they register).
/// Public for the service bench, whose reader spins the same way (`Duration::MAX`: until ready).
pub fn spin<F: Future>(mut read: std::pin::Pin<&mut F>, budget: Duration) -> Option<F::Output> {
    if budget.is_zero() {
        return None;
    }
    let mut cx = std::task::Context::from_waker(std::task::Waker::noop());
    let start = Instant::now();
    loop {
        if let std::task::Poll::Ready(r) = read.as_mut().poll(&mut cx) {
            return Some(r);
        }
        if start.elapsed() >= budget {
            return None;
        }
        std::hint::spin_loop();
    }
}

async fn sleep_until(at: Option<tokio::time::Instant>) {
    match at {
        Some(t) => tokio::time::sleep_until(t).await,
        None => std::future::pending().await,
    }
}

async fn recv_nmea(rx: &mut Option<mpsc::Receiver<Result<Chunk, Error>>>) -> Option<Result<Chunk, Error>> {
    match rx {
        Some(rx) => rx.recv().await,
        None => std::future::pending().await,
    }
}

/// The NMEA source's reader task and the channel it forwards chunks (and errors) into.
fn spawn_nmea(mut n: NmeaStream, retry: Duration) -> (mpsc::Receiver<Result<Chunk, Error>>, tokio::task::JoinHandle<()>) {
    let (ntx, nrx) = mpsc::channel::<Result<Chunk, Error>>(64);
    let task = tokio::spawn(async move {
        loop {
            let (msg, is_err) = match n.read().await {
                Ok(Some(c)) => (Ok(c), false),
                Ok(None) => break,
                Err(e) => (Err(e.into()), true),
            };
            if ntx.send(msg).await.is_err() {
                break;
            }
            if is_err {
                tokio::time::sleep(retry).await;
            }
        }
    });
    (nrx, task)
}

/// One forwarding task per bus of `inputs`, all into one channel (closed at once when there are none).
fn spawn_forwarders<I>(inputs: impl Iterator<Item = (usize, I)>, retry: Duration) -> (mpsc::Receiver<Item>, Vec<tokio::task::JoinHandle<()>>)
where
    I: Transport + Send + 'static,
{
    let (tx, rx) = mpsc::channel::<Item>(4096);
    let tasks = inputs
        .map(|(bus, mut t)| {
            let tx = tx.clone();
            tokio::spawn(async move {
                loop {
                    let (msg, is_err) = match t.recv().await {
                        Ok(Some(rcv)) => (Ok((bus, rcv)), false),
                        Ok(None) => break,
                        Err(e) => (Err((bus, e.into())), true),
                    };
                    if tx.send(msg).await.is_err() {
                        break;
                    }
                    if is_err {
                        tokio::time::sleep(retry).await;
                    }
                }
            })
        })
        .collect();
    (rx, tasks)
}

/// The link counters of every input transport that keeps them, summed.
fn link_counters(links: &[Arc<LinkStats>]) -> LinkCounters {
    links.iter().map(|l| l.snapshot()).fold(LinkCounters::default(), |a, b| LinkCounters {
        datagrams: a.datagrams + b.datagrams,
        bad_datagrams: a.bad_datagrams + b.bad_datagrams,
        seq_gaps: a.seq_gaps + b.seq_gaps,
        foreign_datagrams: a.foreign_datagrams + b.foreign_datagrams,
    })
}

/// Everything dropped or found faulty at the inputs since start: frames (decode errors, remote and error
/// frames, short frames, rolling-counter jumps and repeats), NMEA bytes and sentences, datagrams (bad,
/// foreign, sequence gaps). Unknown ids are not faults (other ECUs' traffic on a shared bus); samples the
/// estimator rejected are NAV_STATUS's `REJECTED`.
pub fn input_faults(p: &Pipeline, link: &LinkCounters) -> u64 {
    let c = &p.counters;
    c.decode_errors + c.not_data + c.short_frames + c.counter_jumps + c.counter_repeats + p.nmea_counters().dropped() + link.dropped()
}

/// The periodic `health` line: every rejection counter as a field.
fn log_health(p: &Pipeline, link: &LinkCounters, live: &LiveStatus, report: &RunReport, now_ns: i64) {
    let c = &p.counters;
    let r = &c.rejected;
    let (m, n) = (p.map_counters(), p.nmea_counters());
    let health = p.health(now_ns);
    let h = |s: ecu::sample::Stream| crate::output::health_word(health[s as usize]);
    // Where the calibration in use comes from (NAV_CALIB's SOURCE; "none": the estimator learns none) and
    // how many restored calibrations were dropped since start.
    let calibration = p.estimator().calibration_status();
    tracing::info!(
        frames = c.frames,
        unknown_id = c.unknown_id,
        decode_errors = c.decode_errors,
        not_data = c.not_data,
        short_frames = c.short_frames,
        counter_jumps = c.counter_jumps,
        counter_lost = c.counter_lost,
        counter_repeats = c.counter_repeats,
        stale_samples = c.stale_samples,
        imu_unpaired = m.imu_unpaired,
        gnss_incomplete = m.gnss_incomplete,
        rejected_non_finite = r[0],
        rejected_out_of_range = r[1],
        rejected_duplicate = r[2],
        rejected_out_of_order = r[3],
        rejected_time_gap = r[4],
        rejected_no_fix = r[5],
        rejected_numerical = r[6],
        nmea_samples = n.samples,
        nmea_dropped = n.dropped(),
        udp_datagrams = link.datagrams,
        udp_bad_datagrams = link.bad_datagrams,
        udp_seq_gaps = link.seq_gaps,
        udp_foreign_datagrams = link.foreign_datagrams,
        input_faults = input_faults(p, link),
        input_errors = report.input_errors,
        frames_sent = report.frames_sent,
        send_errors = report.send_errors,
        save_failing = live.save_failing.load(Ordering::Relaxed),
        save_failures = live.save_failures.load(Ordering::Relaxed),
        estimates = c.estimates,
        imu = h(ecu::sample::Stream::Imu),
        gnss = h(ecu::sample::Stream::Gnss),
        wheels = h(ecu::sample::Stream::WheelSpeed),
        yaw_rate = h(ecu::sample::Stream::YawRate),
        vehicle_speed = h(ecu::sample::Stream::VehicleSpeed),
        mag = h(ecu::sample::Stream::Mag),
        calibration_source = calibration.map_or("none", |c| c.source.word()),
        calibration_relearns = calibration.map_or(0, |c| c.relearns),
        "health"
    );
    if n.framer.bytes > 0 {
        // The NMEA source's counts by reason (nmea_dropped above sums half sentences, overlong, bad chars,
        // bad checksums, malformed, implausible, invalid fixes, incomplete, repeated and superseded).
        let f = &n.framer;
        tracing::info!(
            bytes = f.bytes,
            noise_bytes = f.noise_bytes,
            half_sentences = f.half,
            overlong = f.overlong,
            bad_chars = f.bad_chars,
            sentences = n.sentences,
            bad_checksum = n.bad_checksum,
            malformed = n.malformed,
            unsupported = n.unsupported,
            implausible = n.implausible,
            invalid_fix = n.invalid_fix,
            incomplete = n.incomplete,
            repeated = n.repeated,
            superseded = n.superseded,
            samples = n.samples,
            "health of the NMEA source"
        );
    }
}

/// How often a save that keeps failing is logged again.
const SAVE_LOG_EVERY: Duration = Duration::from_secs(60);

#[derive(Debug, Default)]
struct Slot {
    /// The newest state not yet saved (a newer one replaces it).
    pending: Option<PersistedState>,
    stop: bool,
}

/// The state saver of the live service: a thread that writes ([`persist::save`]: write, fsync, rename,
/// fsync of the directory) the newest state handed to it, one save at a time, so the event loop never waits
/// for the disk. A state handed over while a save is in flight waits; a newer one replaces it. A failing
/// save sets [`LiveStatus::save_failing`], is logged once, then at most once a minute while it keeps
/// failing, and once more when a save works again.
#[derive(Debug)]
pub struct StateSaver {
    slot: Arc<(Mutex<Slot>, Condvar)>,
    thread: Option<std::thread::JoinHandle<Option<(PersistedState, bool)>>>,
}

impl StateSaver {
    /// Starts the thread that saves to `path`, reporting into `status`.
    pub fn start(path: PathBuf, status: LiveStatus) -> Result<Self, Error> {
        let slot: Arc<(Mutex<Slot>, Condvar)> = Arc::default();
        let s = Arc::clone(&slot);
        let thread = std::thread::Builder::new()
            .name("navd-save".into())
            .spawn(move || save_loop(&path, &s, &status))
            .map_err(|source| Error::Io { what: "starting the state-saving thread".into(), source })?;
        Ok(Self { slot, thread: Some(thread) })
    }

    /// Hands `state` over (replacing one not yet saved) and returns at once.
    pub fn save(&self, state: PersistedState) {
        let (m, cv) = &*self.slot;
        m.lock().unwrap_or_else(PoisonError::into_inner).pending = Some(state);
        cv.notify_one();
    }

    /// Saves `last` (if any) after what is in flight, stops the thread and returns the last save's state
    /// and whether it worked.
    pub fn finish(mut self, last: Option<PersistedState>) -> Option<(PersistedState, bool)> {
        {
            let (m, cv) = &*self.slot;
            let mut g = m.lock().unwrap_or_else(PoisonError::into_inner);
            if last.is_some() {
                g.pending = last;
            }
            g.stop = true;
            cv.notify_one();
        }
        self.thread.take().and_then(|t| t.join().ok().flatten())
    }
}

impl Drop for StateSaver {
    /// Without [`StateSaver::finish`]: what is pending is still saved, then the thread stops.
    fn drop(&mut self) {
        if let Some(t) = self.thread.take() {
            let (m, cv) = &*self.slot;
            m.lock().unwrap_or_else(PoisonError::into_inner).stop = true;
            cv.notify_one();
            let _ = t.join();
        }
    }
}

fn save_loop(path: &Path, slot: &(Mutex<Slot>, Condvar), status: &LiveStatus) -> Option<(PersistedState, bool)> {
    let (m, cv) = slot;
    let (mut failing_since, mut failures, mut last_log) = (None::<Instant>, 0u64, None::<Instant>);
    let mut last = None;
    loop {
        let state = {
            let mut g = m.lock().unwrap_or_else(PoisonError::into_inner);
            while g.pending.is_none() && !g.stop {
                g = cv.wait(g).unwrap_or_else(PoisonError::into_inner);
            }
            match g.pending.take() {
                Some(s) => s,
                None => return last,
            }
        };
        match persist::save(path, &state) {
            Ok(()) => {
                if failures > 0 {
                    tracing::info!(path = %path.display(), failures, failing_for_s = failing_since.map_or(0.0, |t| t.elapsed().as_secs_f64()), "saving state works again");
                }
                (failing_since, failures, last_log) = (None, 0, None);
                status.save_failing.store(false, Ordering::Relaxed);
                last = Some((state, true));
            }
            Err(err) => {
                failures += 1;
                status.save_failures.fetch_add(1, Ordering::Relaxed);
                status.save_failing.store(true, Ordering::Relaxed);
                let since = *failing_since.get_or_insert_with(Instant::now);
                if last_log.is_none_or(|t| t.elapsed() >= SAVE_LOG_EVERY) {
                    last_log = Some(Instant::now());
                    if failures == 1 {
                        tracing::error!(path = %path.display(), error = %err, "saving state failed (logged again at most once a minute while it fails)");
                    } else {
                        tracing::error!(path = %path.display(), error = %err, failures, failing_for_s = since.elapsed().as_secs_f64(), "saving state still failing");
                    }
                }
                last = Some((state, false));
            }
        }
    }
}

async fn send_epochs<O: Transport>(epochs: &[Epoch], output: &mut Option<O>, on_epoch: &mut impl FnMut(&Epoch), report: &mut RunReport) {
    for e in epochs {
        // The frames first: on_epoch and the event log lines run after they are handed over.
        if let Some(out) = output {
            // in `Epoch::all_frames`'s order, one batch each: the six, the event records' (an empty Vec
            // without events allocates nothing), NAV_CALIB when due
            let events = e.events.frames();
            for batch in [&e.frames[..], &events[..], e.calibration_frame.as_slice()] {
                if batch.is_empty() {
                    continue;
                }
                let (sent, refused) = out.send_all(batch).await;
                report.frames_sent += sent;
                report.send_errors += refused;
            }
        }
        on_epoch(e);
        for (ev, _) in e.events.iter() {
            crate::events::log(ev);
        }
    }
}
