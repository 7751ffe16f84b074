//! `navd run`: opens the configured transports and runs the service until SIGTERM or SIGINT.

use std::path::Path;

use anyhow::{Context, Result, bail};
use navd::config::{Config, TransportConfig};
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{Options, RunReport, run as run_service};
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
    tracing::info!(estimator = pipe.estimator().name(), output_hz = rate, config = %config.display(), "navd running");
    let mut last_mode = None;
    let on_epoch = |e: &Epoch| {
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
        tracing::error!(bus = %names.get(bus).map_or("?", String::as_str), error = %e, "input transport error; reading again");
    };
    // Output keeps going while inputs are silent, judged on the host's clock (the frames' clock live).
    let opts = Options { tick: Some((std::time::Duration::from_secs_f64(1.0 / rate), now_ns)), ..Options::default() };
    let report: RunReport = run_service(&mut pipe, inputs, output, shutdown_signal(), on_epoch, opts, on_error).await?;
    let c = pipe.counters;
    tracing::info!(
        stopped = ?report.stopped,
        frames = c.frames,
        unknown_id = c.unknown_id,
        decode_errors = c.decode_errors,
        rejected = c.rejected.iter().sum::<u64>(),
        frames_sent = report.frames_sent,
        send_errors = report.send_errors,
        input_errors = report.input_errors,
        "navd stopped"
    );
    Ok(())
}
