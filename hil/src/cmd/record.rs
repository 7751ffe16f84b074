//! `hil record` and `hil replay`: drives in the project's recorded-drive format ([`hil::drive`]).

use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use dbc::candump::Reader;
use hil::drive::{DriveMeta, due_ns, log_path, read_meta, write_meta};
use tokio::sync::{mpsc, watch};
use transport::Transport;

use super::{default_dbc, listen, open, stop_signal};

#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    /// Interfaces to record (repeat for several); the first is the drive's sensor bus.
    #[arg(long, required = true)]
    iface: Vec<String>,
    /// The drive folder to create.
    #[arg(long)]
    out: PathBuf,
    /// Record this long, s (default: until SIGINT/SIGTERM).
    #[arg(long)]
    duration_s: Option<f64>,
    /// The navd configuration in use: copied into the folder as navd.toml.
    #[arg(long)]
    config: Option<PathBuf>,
    /// The sensor DBC to name in drive.toml (default: installed or the repository's navecu_sensors.dbc).
    #[arg(long)]
    dbc: Option<PathBuf>,
    /// A note for drive.toml (what happened, where).
    #[arg(long, default_value = "")]
    notes: String,
    /// Stop after this many frames.
    #[arg(long)]
    max_frames: Option<u64>,
}

/// Frames written and the time they span.
#[derive(Debug, Default)]
struct Span {
    frames: u64,
    first: Option<i64>,
    last: i64,
}

impl Span {
    fn put(&mut self, w: &mut impl Write, iface: &str, r: &transport::Received) -> Result<()> {
        dbc::candump::write_record(w, r.t_ns, iface, &r.frame)?;
        self.frames += 1;
        self.first.get_or_insert(r.t_ns);
        self.last = r.t_ns;
        Ok(())
    }
}

pub async fn record(a: RecordArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let log = log_path(&a.out);
    let file = std::fs::File::create(&log).with_context(|| format!("creating {}", log.display()))?;
    let mut w = BufWriter::new(file);
    let (tx, mut rx) = mpsc::unbounded_channel();
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut listeners = Vec::new();
    for (i, iface) in a.iface.iter().enumerate() {
        listeners.push(listen(open(iface)?, i, tx.clone(), stop_rx.clone()));
    }
    drop(tx);
    eprintln!("hil record: recording {} into {}", a.iface.join(", "), a.out.display());
    let mut span = Span::default();
    let stop = stop_signal(a.duration_s);
    tokio::pin!(stop);
    loop {
        tokio::select! {
            () = &mut stop => break,
            r = rx.recv() => match r {
                Some((tag, r)) => span.put(&mut w, &a.iface[tag], &r)?,
                None => break,
            },
        }
        if a.max_frames.is_some_and(|m| span.frames >= m) {
            break;
        }
    }
    let _ = stop_tx.send(true);
    for l in listeners {
        let _ = l.await;
    }
    while let Ok((tag, r)) = rx.try_recv() {
        if a.max_frames.is_some_and(|m| span.frames >= m) {
            break;
        }
        span.put(&mut w, &a.iface[tag], &r)?;
    }
    w.flush()?;
    let dbc = a.dbc.clone().unwrap_or_else(|| default_dbc("navecu_sensors.dbc"));
    let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap_or_default();
    let notes = format!(
        "{}{}recorded by hil {} on {} (kernel {}), interfaces {}",
        a.notes,
        if a.notes.is_empty() { "" } else { "; " },
        env!("CARGO_PKG_VERSION"),
        std::fs::read_to_string("/etc/hostname").unwrap_or_default().trim(),
        kernel.trim(),
        a.iface.join(",")
    );
    let name = a.out.file_name().map_or_else(|| "bench".into(), |n| n.to_string_lossy().into_owned());
    write_meta(&DriveMeta::bench(&name, &dbc.to_string_lossy(), &a.iface[0], notes), &a.out)?;
    if let Some(c) = &a.config {
        std::fs::copy(c, a.out.join("navd.toml")).with_context(|| format!("copying {}", c.display()))?;
    }
    let secs = span.first.map_or(0.0, |f| ecu::time::ns_to_s(span.last - f));
    println!("hil record: {} frames over {secs:.3} s into {}", span.frames, log.display());
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The drive folder (sensors.log + drive.toml).
    #[arg(long)]
    drive: PathBuf,
    /// The interface to send on.
    #[arg(long)]
    iface: String,
    /// Replay speed (1.0 = as recorded).
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// Send the frames of every interface in the log, not only the drive's sensor bus.
    #[arg(long)]
    all: bool,
}

pub async fn replay(a: ReplayArgs) -> Result<()> {
    if !(a.speed > 0.0) {
        bail!("--speed must be positive");
    }
    let meta = read_meta(&a.drive)?;
    let log = log_path(&a.drive);
    let file = std::fs::File::open(&log).with_context(|| format!("opening {}", log.display()))?;
    let mut reader = Reader::new(std::io::BufReader::new(file), &log);
    let mut frames = Vec::new();
    while let Some(r) = reader.next_record() {
        let r = r?;
        if a.all || r.iface == meta.bus {
            frames.push((r.t_ns, r.frame));
        }
    }
    let Some(&(t_first, _)) = frames.first() else { bail!("{}: no frames of bus {}", log.display(), meta.bus) };
    let mut sock = open(&a.iface)?;
    let start = tokio::time::Instant::now();
    let (mut sent, mut errors, mut late_max_ns) = (0u64, 0u64, 0i64);
    let stop = stop_signal(None);
    tokio::pin!(stop);
    for (t, f) in &frames {
        let due = start + Duration::from_nanos(due_ns(t_first, *t, a.speed) as u64);
        tokio::select! {
            () = tokio::time::sleep_until(due) => {}
            () = &mut stop => break,
        }
        let late = tokio::time::Instant::now().saturating_duration_since(due);
        late_max_ns = late_max_ns.max(i64::try_from(late.as_nanos()).unwrap_or(i64::MAX));
        match sock.send(f).await {
            Ok(()) => sent += 1,
            Err(_) => errors += 1,
        }
    }
    println!(
        "hil replay: {sent} frames of {} sent on {} in {:.3} s ({errors} refused), at most {:.3} ms behind schedule",
        frames.len(),
        a.iface,
        start.elapsed().as_secs_f64(),
        late_max_ns as f64 * 1e-6
    );
    if errors > 0 {
        bail!("{errors} frames could not be sent");
    }
    Ok(())
}
