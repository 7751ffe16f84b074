//! The binary's IO around the sans-IO library: SocketCAN listeners with kernel timestamps, stop
//! conditions, default file locations.

pub mod bridge;
pub mod busload;
pub mod latency;
pub mod record;

use std::path::PathBuf;
use std::time::Duration;

use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use transport::socketcan::SocketCan;
use transport::{Received, Transport};

/// A DBC of the project: the installed copy (/usr/share/navd/dbc, the Debian package) when present, else
/// the repository's dbc/data.
pub fn default_dbc(name: &str) -> PathBuf {
    let installed = PathBuf::from("/usr/share/navd/dbc").join(name);
    if installed.exists() { installed } else { PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../dbc/data")).join(name) }
}

/// Completes after `duration_s` (when given) or at SIGINT/SIGTERM, whichever is first.
pub async fn stop_signal(duration_s: Option<f64>) {
    use tokio::signal::unix::{SignalKind, signal};
    let timer = async {
        match duration_s {
            Some(s) => tokio::time::sleep(Duration::from_secs_f64(s.max(0.0))).await,
            None => std::future::pending().await,
        }
    };
    let (term, int) = (signal(SignalKind::terminate()), signal(SignalKind::interrupt()));
    match (term, int) {
        (Ok(mut t), Ok(mut i)) => {
            tokio::select! {
                () = timer => {}
                _ = t.recv() => {}
                _ = i.recv() => {}
            }
        }
        _ => timer.await,
    }
}

/// Opens `iface` for reading, with kernel receive timestamps (navd's SocketCAN transport).
pub fn open(iface: &str) -> anyhow::Result<SocketCan> {
    SocketCan::open(iface).map_err(|e| anyhow::anyhow!("{e} (is {iface} up? `ip link show {iface}`)"))
}

/// Spawns a listener on `sock` that forwards `(tag, frame)` until `stop` turns true; returns its read
/// error count. Read errors (an interface going down) are reported and the socket is read again.
pub fn listen(
    mut sock: SocketCan,
    tag: usize,
    tx: mpsc::UnboundedSender<(usize, Received)>,
    mut stop: watch::Receiver<bool>,
) -> JoinHandle<u64> {
    tokio::spawn(async move {
        let mut errors = 0u64;
        loop {
            tokio::select! {
                _ = stop.changed() => break,
                r = sock.recv() => match r {
                    Ok(Some(r)) => { if tx.send((tag, r)).is_err() { break; } }
                    Ok(None) => break,
                    Err(e) => {
                        errors += 1;
                        eprintln!("hil: {} read error: {e}", sock.iface());
                        tokio::time::sleep(Duration::from_millis(100)).await;
                    }
                },
            }
        }
        errors
    })
}

/// Writes `text` to `path`, naming the file on failure.
pub fn write_file(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))
}
