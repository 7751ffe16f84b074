//! `hil bridge`: a CAN interface bridged over UDP in the cannelloni format, for where the `cannelloni`
//! tool is not at hand (Debian 12 does not package it). One SocketCAN socket reads and writes the
//! interface (a socket does not receive its own frames, so nothing echoes back); navd's cannelloni
//! transport carries the datagrams (one frame per datagram; only the peer's address is accepted).

use anyhow::{Context, Result};
use transport::Transport;
use transport::udp::Cannelloni;

use super::{open, stop_signal};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The CAN interface.
    #[arg(long)]
    iface: String,
    /// Local UDP address.
    #[arg(long)]
    bind: std::net::SocketAddr,
    /// The peer's UDP address.
    #[arg(long)]
    peer: std::net::SocketAddr,
    /// Run this long, s (default: until SIGINT/SIGTERM).
    #[arg(long)]
    duration_s: Option<f64>,
}

pub async fn run(a: Args) -> Result<()> {
    let mut can = open(&a.iface)?;
    let mut udp = Cannelloni::bind(a.bind, a.peer).await.with_context(|| format!("binding {}", a.bind))?;
    eprintln!("hil bridge: {} <-> udp {} -> {}", a.iface, a.bind, a.peer);
    let (mut to_udp, mut to_can, mut errors) = (0u64, 0u64, 0u64);
    let stop = stop_signal(a.duration_s);
    tokio::pin!(stop);
    loop {
        tokio::select! {
            () = &mut stop => break,
            r = can.recv() => match r {
                Ok(Some(r)) if !matches!(r.frame.kind, dbc::FrameKind::Error) => match udp.send(&r.frame).await {
                    Ok(()) => to_udp += 1,
                    Err(_) => errors += 1,
                },
                Ok(_) => {}
                Err(e) => { errors += 1; eprintln!("hil bridge: {e}"); tokio::time::sleep(std::time::Duration::from_millis(100)).await; }
            },
            r = udp.recv() => match r {
                Ok(Some(r)) => match can.send(&r.frame).await {
                    Ok(()) => to_can += 1,
                    Err(_) => errors += 1,
                },
                Ok(None) => break,
                Err(e) => { errors += 1; eprintln!("hil bridge: {e}"); }
            },
        }
    }
    println!(
        "hil bridge: {to_udp} frames {} -> udp, {to_can} frames udp -> {}, {errors} errors, {} bad datagrams, {} sequence gaps",
        a.iface, a.iface, udp.counters().bad_datagrams, udp.counters().seq_gaps
    );
    Ok(())
}
