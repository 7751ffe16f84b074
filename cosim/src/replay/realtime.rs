//! Real-time replay: a player sends the log's frames on real transports at their recorded pace (scaled by
//! `speed`), navd's own service loop (`navd::service::run`) reads them from its transports, runs the
//! pipeline and sends the output frames on its output transport, where a receiver collects them.
//!
//! - UDP: cannelloni over loopback, one player socket and one navd socket per drive bus, and a pair for the
//!   output; ports are chosen by the OS.
//! - SocketCAN: one interface per drive bus (`--iface vcan0[,vcan1]`); navd's output goes onto the first
//!   one, where navd's own input socket also sees it (counted as unknown ids) and the receiver collects
//!   the output messages. Needs the interfaces to exist (`ip link add dev vcan0 type vcan`).
//!
//! Receive times are the host's clock, so a real-time run is not bit-identical to the virtual one; the
//! frames navd received can be replayed offline to check it.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use dbc::Frame;
use frames::pipeline::Epoch;
use navd::service::{Options, run};
use transport::Transport;
use transport::socketcan::SocketCan;
use transport::udp::Cannelloni;

use super::output::{OutputDecoder, is_calib};
use super::{EpochSink, Prepared, ReplayResult, bus_err, pipeline, result};
use crate::error::{CosimError, Result};

/// Which real transport.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RealTransport {
    /// cannelloni over loopback UDP.
    Udp,
    /// SocketCAN interfaces, one per drive bus.
    SocketCan(Vec<String>),
}

/// Replays `p` in real time (`speed` = 1) or `speed` times faster through `t`.
pub fn run_realtime(p: &Prepared, t: &RealTransport, speed: f64) -> Result<ReplayResult> {
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(CosimError::Invalid("speed must be positive".into()));
    }
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(|e| CosimError::io("tokio runtime", e))?;
    rt.block_on(async {
        let nb = p.cfg.bus.len();
        match t {
            RealTransport::Udp => {
                let lo: SocketAddr = SocketAddr::from(([127, 0, 0, 1], 0));
                let mut players = Vec::new();
                let mut inputs = Vec::new();
                for b in 0..nb {
                    let navd_in = Cannelloni::bind(lo, lo).await.map_err(bus_err)?;
                    players.push(Cannelloni::bind(lo, navd_in.local_addr().map_err(bus_err)?).await.map_err(bus_err)?);
                    inputs.push((b, navd_in));
                }
                let rx = Cannelloni::bind(lo, lo).await.map_err(bus_err)?;
                let out = Cannelloni::bind(lo, rx.local_addr().map_err(bus_err)?).await.map_err(bus_err)?;
                realtime(p, players, inputs, out, rx, speed).await
            }
            RealTransport::SocketCan(ifaces) => {
                if ifaces.len() != nb {
                    return Err(CosimError::Invalid(format!("the drive has {nb} bus(es): give {nb} interface(s) to --iface")));
                }
                let open = |i: &str| SocketCan::open(i).map_err(bus_err);
                let players = ifaces.iter().map(|i| open(i)).collect::<Result<Vec<_>>>()?;
                let inputs = ifaces.iter().enumerate().map(|(b, i)| Ok((b, open(i)?))).collect::<Result<Vec<_>>>()?;
                let out = open(&ifaces[0])?;
                let rx = open(&ifaces[0])?;
                realtime(p, players, inputs, out, rx, speed).await
            }
        }
    })
}

/// The generic real-time run: `players[b]` sends bus `b`'s frames, navd reads `inputs` and writes `out`,
/// `collector` receives navd's output frames.
pub async fn realtime<T: Transport + Send + 'static>(
    p: &Prepared,
    mut players: Vec<T>,
    inputs: Vec<(usize, T)>,
    out: T,
    mut collector: T,
    speed: f64,
) -> Result<ReplayResult> {
    let t0 = Instant::now();
    let frames: Vec<(i64, usize, Frame)> = p.log.frames.iter().map(|f| (f.t_ns, f.bus, f.frame)).collect();
    let (done_tx, done_rx) = tokio::sync::oneshot::channel::<Result<()>>();
    let player = tokio::spawn(async move {
        let r = async {
            let start = tokio::time::Instant::now();
            let first = frames.first().map_or(0, |f| f.0);
            for (t, b, f) in &frames {
                let due = Duration::from_secs_f64((ecu::time::ns_to_s(t - first) / speed).max(0.0));
                tokio::time::sleep_until(start + due).await;
                if let Some(pl) = players.get_mut(*b) {
                    pl.send(f).await.map_err(bus_err)?;
                }
            }
            Ok(())
        }
        .await;
        let _ = done_tx.send(r);
    });
    let dec = OutputDecoder::new()?;
    let events = frames::events::EventDecoder::new().map_err(|e| CosimError::Invalid(format!("event frames: {e}")))?;
    let (stop_tx, mut stop_rx) = tokio::sync::oneshot::channel::<()>();
    let collect = tokio::spawn(async move {
        let mut got = Vec::new();
        loop {
            tokio::select! {
                _ = &mut stop_rx => break,
                r = collector.recv() => match r {
                    Ok(Some(r)) if dec.is_output(&r.frame) || events.is_event(&r.frame) || is_calib(&r.frame) => got.push((r.t_ns, r.frame)),
                    Ok(Some(_)) => {}
                    Ok(None) | Err(_) => break,
                }
            }
        }
        got
    });
    let mut pipe = pipeline(p)?;
    let mut sink = EpochSink::default();
    let mut player_result: Result<()> = Ok(());
    let shutdown = async {
        player_result = done_rx.await.unwrap_or(Ok(()));
        // Let the last frames arrive and the last epoch go out.
        tokio::time::sleep(Duration::from_millis(300)).await;
    };
    let mut input_errors = 0u64;
    run(&mut pipe, inputs, Some(out), shutdown, |e: &Epoch| sink.on(e), Options::default(), |_, _| input_errors += 1)
        .await
        .map_err(bus_err)?;
    player.await.map_err(|e| CosimError::Invalid(format!("player task: {e}")))?;
    player_result?;
    tokio::time::sleep(Duration::from_millis(100)).await;
    let _ = stop_tx.send(());
    let outputs = collect.await.map_err(|e| CosimError::Invalid(format!("collector task: {e}")))?;
    if input_errors > 0 {
        return Err(CosimError::Invalid(format!("{input_errors} input transport error(s)")));
    }
    result(&pipe, &sink, outputs, p, t0.elapsed().as_secs_f64())
}
