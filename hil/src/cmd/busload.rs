//! `hil busload`: bus load of an interface from the frames observed on it (see [`hil::busload`]).

use std::path::PathBuf;

use anyhow::{Result, bail};
use hil::bits::Stuffing;
use hil::busload::{BusLoad, BusParams};
use tokio::sync::{mpsc, watch};

use super::{listen, open, stop_signal, write_file};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The interface to observe.
    #[arg(long)]
    iface: String,
    /// Nominal bit rate, bit/s (what `ip link set can0 type can bitrate` set).
    #[arg(long, default_value_t = 500_000)]
    bitrate: u32,
    /// CAN FD data bit rate, bit/s (default: the nominal bit rate).
    #[arg(long)]
    dbitrate: Option<u32>,
    /// Stuff bits: exact (from each frame's content), worst-case, or none.
    #[arg(long, value_enum, default_value_t = StuffingArg::Exact)]
    stuffing: StuffingArg,
    /// Observe this long, s (default: until SIGINT/SIGTERM).
    #[arg(long)]
    duration_s: Option<f64>,
    /// Identifiers to print (by load).
    #[arg(long, default_value_t = 20)]
    top: usize,
    /// Write the report as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(clap::ValueEnum, Debug, Clone, Copy)]
enum StuffingArg {
    Exact,
    WorstCase,
    None,
}

pub async fn run(a: Args) -> Result<()> {
    if a.bitrate == 0 || a.dbitrate == Some(0) {
        bail!("bit rates must be positive");
    }
    let stuffing = match a.stuffing {
        StuffingArg::Exact => Stuffing::Exact,
        StuffingArg::WorstCase => Stuffing::WorstCase,
        StuffingArg::None => Stuffing::None,
    };
    let params = BusParams { bitrate_bps: f64::from(a.bitrate), dbitrate_bps: f64::from(a.dbitrate.unwrap_or(a.bitrate)), stuffing };
    let mut load = BusLoad::new(params);
    let (tx, mut rx) = mpsc::unbounded_channel();
    let (stop_tx, stop_rx) = watch::channel(false);
    let l = listen(open(&a.iface)?, 0, tx, stop_rx);
    // Ready: scripts wait for this line before they start traffic.
    eprintln!("hil busload: listening on {}", a.iface);
    let t0 = std::time::Instant::now();
    let stop = stop_signal(a.duration_s);
    tokio::pin!(stop);
    loop {
        tokio::select! {
            () = &mut stop => break,
            r = rx.recv() => match r {
                Some((_, r)) => { load.on_frame(&r.frame); }
                None => break,
            },
        }
    }
    let window_s = t0.elapsed().as_secs_f64();
    let _ = stop_tx.send(true);
    let _ = l.await;
    while let Ok((_, r)) = rx.try_recv() {
        load.on_frame(&r.frame);
    }
    let r = load.report(window_s);
    println!(
        "hil busload {}@{} (data {}), {:?} stuffing: {:.3} s, {} frames, {} bits ({} payload), load {:.2} %, {} error frames",
        a.iface, a.bitrate, params.dbitrate_bps, stuffing, r.window_s, r.frames, r.bits, r.payload_bits, r.load_pct, r.error_frames
    );
    println!("{:>10} {:>9} {:>10} {:>10} {:>8}", "id", "frames", "rate_hz", "bits/frame", "load_%");
    for i in r.per_id.iter().take(a.top) {
        let id = if i.extended { format!("{:08X}", i.id) } else { format!("{:03X}", i.id) };
        println!("{id:>10} {:>9} {:>10.2} {:>10.1} {:>8.3}", i.frames, i.rate_hz, i.bits_per_frame, i.load_pct);
    }
    if let Some(p) = &a.json {
        write_file(p, &serde_json::to_string_pretty(&r)?)?;
    }
    Ok(())
}
