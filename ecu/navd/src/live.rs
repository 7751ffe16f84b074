//! `navd run`: opens the configured transports and runs the service until a terminating signal.
//!
//! - Time: frames, NMEA bytes and the service's tick are stamped on the host's monotonic clock
//!   (`transport::clock`); the wall clock only labels the persisted state. A wall-clock step (NTP, a
//!   GNSS time correction) therefore never reaches the filter.
//! - Signals: SIGHUP is ignored (logged: navd has no reload; restart it to apply a new configuration).
//!   SIGTERM and SIGINT stop navd (exit 0); every other signal whose default action ends the process and
//!   that can be caught (SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGXCPU, SIGXFSZ, SIGIO,
//!   SIGPWR, SIGSTKFLT and the real-time signals) stops it too, saving the state first, with exit code 128 +
//!   the signal number. SIGPIPE stays ignored (Rust's default). SIGKILL cannot be caught: the state is then
//!   the last periodic save.
//! - Persistence: saves run on their own thread, one at a time, the newest state winning (the event loop
//!   only hands the state over); a failing save is logged once, then at most once a minute, and shows in
//!   NAV_STATUS `SAVE_FAILING`.

use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use navd::config::{Config, TransportConfig};
use navd::persist::{self, PersistedState, Restored};
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{LiveStatus, NMEA_SOURCE, Options, RunReport, StateSaver, run_with_nmea};
use tokio::signal::unix::{SignalKind, signal};
use transport::any::AnyTransport;
use transport::clock;
use transport::nmea::NmeaStream;
use transport::socketcan::SocketCan;
use transport::udp::Cannelloni;

async fn open(t: &TransportConfig) -> Result<AnyTransport> {
    Ok(match t {
        TransportConfig::Socketcan { iface } => AnyTransport::SocketCan(SocketCan::open(iface)?),
        TransportConfig::Cannelloni { bind, peer, allow_remote } => {
            if !bind.ip().is_loopback() {
                // The configuration refuses this without allow_remote; say it loudly when allowed.
                tracing::warn!(bind = %bind, peer = %peer, allow_remote, "cannelloni input reachable from other hosts: only datagrams from the peer's address and port are read");
            }
            AnyTransport::Cannelloni(Cannelloni::bind(*bind, *peer).await?)
        }
        TransportConfig::Replay { .. } => bail!("a replay transport only works with `navd replay`"),
    })
}

/// Signals whose default action ends the process and that navd catches to stop cleanly (saving its state):
/// name and Linux signal number. SIGTERM and SIGINT are the ordinary stops.
const STOP_SIGNALS: [(&str, i32); 13] = [
    ("SIGTERM", 15),
    ("SIGINT", 2),
    ("SIGQUIT", 3),
    ("SIGUSR1", 10),
    ("SIGUSR2", 12),
    ("SIGALRM", 14),
    ("SIGSTKFLT", 16),
    ("SIGXCPU", 24),
    ("SIGXFSZ", 25),
    ("SIGVTALRM", 26),
    ("SIGPROF", 27),
    ("SIGIO", 29),
    ("SIGPWR", 30),
];
/// glibc's real-time signals (SIGRTMIN is 34 there: 32 and 33 belong to the thread library).
const REALTIME: std::ops::RangeInclusive<i32> = 34..=64;

/// The exit code for a stop by `signo`: 0 for SIGTERM and SIGINT (asked to stop), else 128 + the number,
/// as a shell reports a process ended by that signal (systemd sees a failure and can restart).
pub fn exit_code(signo: i32) -> u8 {
    if signo == 15 || signo == 2 { 0 } else { u8::try_from(128 + signo).unwrap_or(255) }
}

/// Installs the handlers; the returned future completes with the first stop signal's number. SIGHUP is
/// logged and ignored.
fn stop_signals() -> Result<impl std::future::Future<Output = i32>> {
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<i32>();
    let named = STOP_SIGNALS.iter().copied().chain(REALTIME.map(|n| ("a real-time signal", n)));
    for (name, n) in named {
        let mut s = signal(SignalKind::from_raw(n)).with_context(|| format!("installing a handler for signal {n} ({name})"))?;
        let tx = tx.clone();
        tokio::spawn(async move {
            while s.recv().await.is_some() {
                let _ = tx.send(n);
            }
        });
    }
    let mut hup = signal(SignalKind::hangup()).context("installing a handler for SIGHUP")?;
    tokio::spawn(async move {
        while hup.recv().await.is_some() {
            tracing::warn!(signal = "SIGHUP", "ignored: navd does not reload its configuration; restart it to apply a new one");
        }
    });
    Ok(async move {
        let n = rx.recv().await.unwrap_or(15);
        let name = STOP_SIGNALS.iter().find(|(_, k)| *k == n).map_or_else(|| format!("SIGRTMIN+{}", n - 34), |(s, _)| (*s).to_owned());
        tracing::info!(signal = %name, number = n, exit_code = exit_code(n), "stopping: saving the state first");
        n
    })
}

/// Runs until a stop signal; returns the process exit code (see the module doc).
pub async fn run(config: &Path) -> Result<u8> {
    let cfg = Config::load(config)?;
    let rate = cfg.output.as_ref().map_or(10.0, |o| o.rate_hz);
    let mut pipe = Pipeline::new(&cfg, rate)?;
    // Restore the lifetime distance and the learned calibration; a missing file is a first start, a
    // corrupt one is reported and the service starts from defaults (the bad file is kept aside).
    if let Some(p) = &cfg.persist {
        match persist::restore_at(&p.path, &mut pipe, Some(clock::wall_ns())) {
            Restored::Fresh => tracing::info!(path = %p.path.display(), "no saved state: starting from defaults"),
            Restored::State { state, calibration_taken } => tracing::info!(
                path = %p.path.display(),
                version = state.version,
                total_distance_m = state.total_distance_m,
                calibration = ?state.calibration,
                calibration_taken,
                "state restored"
            ),
            Restored::Unusable { error, moved_to } => tracing::error!(
                error = %error,
                moved_to = %moved_to.as_deref().map_or("(not moved)".into(), |m| m.display().to_string()),
                "saved state unusable: starting from defaults"
            ),
        }
    }
    let mut inputs = Vec::with_capacity(cfg.bus.len());
    let mut output = None;
    for (i, b) in cfg.bus.iter().enumerate() {
        let t = open(&b.transport).await.with_context(|| format!("bus {:?}", b.name))?;
        if cfg.output.as_ref().is_some_and(|o| o.bus == b.name) {
            // Separate handles for reading and writing the same bus.
            output = Some(match &t {
                AnyTransport::Cannelloni(c) => AnyTransport::Cannelloni(c.sender()),
                _ => open(&b.transport).await?,
            });
        }
        tracing::info!(bus = %b.name, index = i, transport = ?b.transport, "bus open");
        inputs.push((i, t));
    }
    let nmea = match &cfg.inputs.nmea {
        Some(n) => {
            let mut s = NmeaStream::open(&navd::service::nmea_endpoint(&n.source)).await.context("inputs.nmea.source")?;
            s.reconnect = true;
            tracing::info!(source = %s.endpoint(), trigger = ?n.trigger, "NMEA GNSS open");
            Some(s)
        }
        None => None,
    };
    let mut nmea_out = navd::nmea_out::NmeaOut::open(cfg.outputs.nmea.as_ref()).await.context("outputs.nmea")?;
    let mut vss = navd::vss::VssOut::open(cfg.vss.as_ref(), rate).context("vss")?;
    tracing::info!(estimator = pipe.estimator().name(), output_hz = rate, config = %config.display(), "navd running");
    let notifier = std::sync::Arc::new(navd::notify::Notifier::from_env());
    notifier.notify(&format!("READY=1\nSTATUS=running, estimator {}", pipe.estimator().name()));
    vss.report_status(notifier.clone(), format!("running, estimator {}", pipe.estimator().name()));
    // The watchdog is fed from the runtime: a stalled event loop stops feeding it and systemd restarts us.
    let watchdog = navd::notify::Notifier::watchdog_interval().map(|period| {
        let n = notifier.clone();
        tokio::spawn(async move {
            let mut i = tokio::time::interval(period);
            loop {
                i.tick().await;
                n.notify("WATCHDOG=1");
            }
        })
    });
    let mut last_mode = None;
    let live = LiveStatus::default();
    let saver = cfg.persist.as_ref().map(|p| StateSaver::start(p.path.clone(), live.clone())).transpose()?;
    let interval_ns = cfg.persist.as_ref().map_or(i64::MAX, |p| ecu::time::s_to_ns_trunc(p.interval_s));
    let mut last_save_ns: Option<i64> = None;
    let mut last_state: Option<PersistedState> = None;
    let on_epoch = |e: &Epoch| {
        // the sentences' UTC is the wall clock's label of this monotonic-clock epoch: its time plus the
        // clocks' offset, not the wall clock when it is published (that would add the processing delay)
        let label = clock::wall_at(e.t_ns);
        nmea_out.on_epoch_at(e, label);
        vss.on_epoch_at(e, label);
        // Saved at the epoch's time on the monotonic clock; labelled with the wall clock. A calibration
        // outside its plausible bounds (a filter that has not converged or has diverged) is not saved: the
        // distance still is, and the restore would refuse it anyway.
        let calibration = e.calibration.filter(ecu::calibration::Calibration::is_plausible);
        let state = PersistedState { version: persist::VERSION, total_distance_m: e.total_distance_m, calibration, saved_at_ns: clock::wall_ns() };
        if let Some(s) = &saver {
            if last_save_ns.is_none_or(|t| e.t_ns - t >= interval_ns) {
                s.save(state);
                last_save_ns = Some(e.t_ns);
            }
        }
        last_state = Some(state);
        for (k, changed) in e.health_changed.iter().enumerate() {
            if *changed {
                tracing::warn!(input = ecu::sample::Stream::NAMES[k], health = ?e.health[k], t_ns = e.t_ns, "input health changed");
            }
        }
        let mode = std::mem::discriminant(&e.estimate.mode);
        if last_mode != Some(mode) {
            tracing::info!(mode = ?e.estimate.mode, t_ns = e.t_ns, "navigation mode");
            last_mode = Some(mode);
        }
    };
    let names: Vec<String> = cfg.bus.iter().map(|b| b.name.clone()).collect();
    let on_error = |bus: usize, e: &navd::Error| {
        let bus = if bus == NMEA_SOURCE { "nmea" } else { names.get(bus).map_or("?", String::as_str) };
        tracing::error!(bus = %bus, error = %e, "input transport error; reading again");
    };
    // Output keeps going while inputs are silent, judged on the monotonic clock that stamps the frames.
    let opts = Options { tick: Some((Duration::from_secs_f64(1.0 / rate), clock::monotonic_ns)), live: Some(live.clone()), busy_poll: Duration::from_micros(cfg.service.busy_poll_us), ..Options::default() };
    let stop = stop_signals()?;
    let mut signo = 15;
    let shutdown = async { signo = stop.await };
    let report: RunReport = run_with_nmea(&mut pipe, inputs, nmea, output, shutdown, on_epoch, opts, on_error).await?;
    notifier.notify("STOPPING=1");
    nmea_out.log_summary();
    vss.log_summary();
    if let Some(w) = watchdog {
        w.abort();
    }
    if let (Some(p), Some(s)) = (&cfg.persist, saver) {
        match s.finish(last_state) {
            Some((st, true)) => tracing::info!(path = %p.path.display(), total_distance_m = st.total_distance_m, "state saved"),
            Some((st, false)) => tracing::error!(path = %p.path.display(), total_distance_m = st.total_distance_m, "saving state at shutdown failed"),
            None => tracing::info!(path = %p.path.display(), "no epoch yet: state not saved"),
        }
    }
    let c = pipe.counters;
    tracing::info!(
        stopped = ?report.stopped,
        frames = c.frames,
        unknown_id = c.unknown_id,
        decode_errors = c.decode_errors,
        not_data = c.not_data,
        short_frames = c.short_frames,
        counter_jumps = c.counter_jumps,
        rejected = c.rejected.iter().sum::<u64>(),
        nmea_samples = pipe.nmea_counters().samples,
        nmea_dropped = pipe.nmea_counters().dropped(),
        frames_sent = report.frames_sent,
        send_errors = report.send_errors,
        input_errors = report.input_errors,
        save_failures = live.save_failures.load(Ordering::Relaxed),
        "navd stopped"
    );
    Ok(exit_code(signo))
}
