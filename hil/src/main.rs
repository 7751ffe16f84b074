//! `hil`: tools for CAN benches and CI rigs around a running `navd` (see hil/README.md).
//!
//! - `hil latency --iface can0`: injects IMU frames at a rate and measures frame-in to frame-out latency
//!   of navd's output (histogram, p50/p99/max; JSON and SVG);
//! - `hil busload --iface can0 --bitrate 500000`: bus load from observed frames, per identifier;
//! - `hil record --iface can0 --out DIR`: a recorded drive (candump -L `sensors.log` + `drive.toml`);
//! - `hil replay --drive DIR --iface can0`: real-time replay of a drive, like canplayer;
//! - `hil bridge --iface vcan0 --bind ADDR --peer ADDR`: a CAN interface bridged over UDP (cannelloni).

use anyhow::Result;
use clap::{Parser, Subcommand};

mod cmd;

#[derive(Parser, Debug)]
#[command(name = "hil", version, about = "Hardware-in-the-loop tools for navd: latency, bus load, record, replay, bridge")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Inject IMU frames into a running navd's bus and measure frame-in to frame-out latency.
    Latency(cmd::latency::Args),
    /// Bus load from the frames observed on an interface.
    Busload(cmd::busload::Args),
    /// Record a drive from one or more interfaces (candump -L sensors.log + drive.toml).
    Record(cmd::record::RecordArgs),
    /// Replay a recorded drive in real time onto an interface.
    Replay(cmd::record::ReplayArgs),
    /// Bridge a CAN interface over UDP in the cannelloni format.
    Bridge(cmd::bridge::Args),
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
    rt.block_on(async move {
        match cli.cmd {
            Cmd::Latency(a) => cmd::latency::run(a).await,
            Cmd::Busload(a) => cmd::busload::run(a).await,
            Cmd::Record(a) => cmd::record::record(a).await,
            Cmd::Replay(a) => cmd::record::replay(a).await,
            Cmd::Bridge(a) => cmd::bridge::run(a).await,
        }
    })
}

