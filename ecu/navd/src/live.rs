//! `navd run`: opens the configured transports and runs the service until SIGTERM or SIGINT.

use std::path::Path;

use anyhow::{Context, Result, bail};
use navd::config::{Config, TransportConfig};
use navd::persist::{self, PersistedState, Restored};
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{NMEA_SOURCE, Options, RunReport, run_with_nmea};
use navd::transport::nmea::NmeaStream;
use navd::transport::any::AnyTransport;
use navd::transport::socketcan::SocketCan;
use navd::transport::udp::Cannelloni;
use tokio::signal::unix::{SignalKind, signal};

async fn open(t: &TransportConfig) -> Result<AnyTransport> {
    Ok(match t {
        TransportConfig::Socketcan { iface } => AnyTransport::SocketCan(SocketCan::open(iface)?),
        TransportConfig::Cannelloni { bind, peer } => AnyTransport::Cannelloni(Cannelloni::bind(*bind, *peer).await?),
        TransportConfig::Replay { .. } => bail!("a replay transport only works with `navd replay`"),
    })
}

fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

/// The shutdown future: SIGTERM (systemd stop) or SIGINT (Ctrl-C).
async fn shutdown_signal() {
    let term = signal(SignalKind::terminate());
    let int = signal(SignalKind::interrupt());
    match (term, int) {
        (Ok(mut t), Ok(mut i)) => {
            tokio::select! {
                _ = t.recv() => tracing::info!(signal = "SIGTERM", "shutting down"),
                _ = i.recv() => tracing::info!(signal = "SIGINT", "shutting down"),
            }
        }
        _ => {
            tracing::error!("cannot install signal handlers; stop with SIGKILL");
            std::future::pending::<()>().await;
        }
    }
}

pub async fn run(config: &Path) -> Result<()> {
    let cfg = Config::load(config)?;
    let rate = cfg.output.as_ref().map_or(10.0, |o| o.rate_hz);
    let mut pipe = Pipeline::new(&cfg, rate)?;
    // Restore the lifetime distance and the learned calibration; a missing file is a first start, a
    // corrupt one is reported and the service starts from defaults (the bad file is kept aside).
    if let Some(p) = &cfg.persist {
        match persist::restore(&p.path, &mut pipe) {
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
            let mut s = NmeaStream::open(&n.source).await.context("inputs.nmea.source")?;
            s.reconnect = true;
            tracing::info!(source = ?n.source, trigger = ?n.trigger, "NMEA GNSS open");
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
    let persist_cfg = cfg.persist.clone();
    let mut last_save_ns: Option<i64> = None;
    let mut last_state: Option<PersistedState> = None;
    let on_epoch = |e: &Epoch| {
        nmea_out.on_epoch(e);
        vss.on_epoch(e);
        let state = PersistedState { version: persist::VERSION, total_distance_m: e.total_distance_m, calibration: e.calibration, saved_at_ns: e.t_ns };
        if let Some(p) = &persist_cfg {
            let due = last_save_ns.is_none_or(|t| e.t_ns - t >= (p.interval_s * 1e9) as i64);
            if due {
                match persist::save(&p.path, &state) {
                    Ok(()) => last_save_ns = Some(e.t_ns),
                    Err(err) => tracing::error!(path = %p.path.display(), error = %err, "saving state failed"),
                }
            }
        }
        last_state = Some(state);
        for (k, changed) in e.health_changed.iter().enumerate() {
            if *changed {
                tracing::warn!(input = navd::health::INPUT_NAMES[k], health = ?e.health[k], t_ns = e.t_ns, "input health changed");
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
    // Output keeps going while inputs are silent, judged on the host's clock (the frames' clock live).
    let opts = Options { tick: Some((std::time::Duration::from_secs_f64(1.0 / rate), now_ns)), ..Options::default() };
    let report: RunReport = run_with_nmea(&mut pipe, inputs, nmea, output, shutdown_signal(), on_epoch, opts, on_error).await?;
    notifier.notify("STOPPING=1");
    nmea_out.log_summary();
    vss.log_summary();
    if let Some(w) = watchdog {
        w.abort();
    }
    if let (Some(p), Some(s)) = (&cfg.persist, last_state) {
        match persist::save(&p.path, &s) {
            Ok(()) => tracing::info!(path = %p.path.display(), total_distance_m = s.total_distance_m, "state saved"),
            Err(err) => tracing::error!(path = %p.path.display(), error = %err, "saving state at shutdown failed"),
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
        "navd stopped"
    );
    Ok(())
}
