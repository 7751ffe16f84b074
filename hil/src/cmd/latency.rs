//! `hil latency`: frame-in to frame-out latency of a running navd.
//!
//! One socket injects the stimulus ([`hil::stimulus`]) on `--iface`; separate listening sockets on
//! `--iface` (and `--out-iface` when navd writes its output elsewhere) see both the injected frames (the
//! kernel loops every sent frame back to the host's other sockets) and navd's output frames, each with
//! the kernel's receive timestamp. On vcan and on a real controller that timestamp is taken once per
//! frame, so navd's socket saw the stimulus at the very time recorded here: the latency is navd's own
//! (kernel -> navd -> kernel), with the host scheduler in it and no hil overhead.

use std::collections::HashSet;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use hil::histogram::{Histogram, Stats};
use hil::matching::{Event, match_events};
use hil::stimulus::ImuStimulus;
use serde::Serialize;
use tokio::sync::{mpsc, watch};
use transport::Transport;

use super::{default_dbc, listen, open, write_file};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The interface navd reads its sensors from (can0, vcan0).
    #[arg(long)]
    iface: String,
    /// The interface navd writes its output frames to (default: the same).
    #[arg(long)]
    out_iface: Option<String>,
    /// IMU samples per second (two frames each).
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// IMU_GYRO after IMU_ACCEL of the same sample, ms (keeps stimuli apart; see hil::stimulus).
    #[arg(long, default_value_t = 2.0)]
    gyro_delay_ms: f64,
    /// How long to inject, s.
    #[arg(long, default_value_t = 10.0)]
    duration_s: f64,
    /// Listening after the last stimulus, ms.
    #[arg(long, default_value_t = 300.0)]
    settle_ms: f64,
    /// The sensor DBC (default: installed or the repository's navecu_sensors.dbc).
    #[arg(long)]
    sensors_dbc: Option<PathBuf>,
    /// The output DBC whose messages count as navd's output (default: navecu_output.dbc).
    #[arg(long)]
    output_dbc: Option<PathBuf>,
    /// Only this output identifier (hex or decimal) counts as a response (default: every output message).
    #[arg(long, value_parser = parse_id)]
    response_id: Option<u32>,
    /// Log-spaced histogram bins per decade.
    #[arg(long, default_value_t = 10)]
    bins_per_decade: u32,
    /// Write the report as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write the histogram as an SVG figure here.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Where the figure comes from (kernel, emulation), for its caption and the JSON.
    #[arg(long, default_value = "")]
    label: String,
    /// Fail unless at least this many stimuli were answered.
    #[arg(long, default_value_t = 1)]
    min_answered: usize,
}

fn parse_id(s: &str) -> Result<u32, String> {
    let r = match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        Some(h) => u32::from_str_radix(h, 16),
        None => s.parse(),
    };
    r.map_err(|e| format!("{s}: {e}"))
}

/// The JSON report.
#[derive(Debug, Serialize)]
struct Report {
    label: String,
    kernel: String,
    iface: String,
    out_iface: String,
    timestamps: &'static str,
    rate_hz: f64,
    gyro_delay_ms: f64,
    duration_s: f64,
    frames_sent: u64,
    send_errors: u64,
    stimuli: u64,
    answered: usize,
    unanswered: u64,
    responses: u64,
    unsolicited: u64,
    after_end: u64,
    max_gap_share: f64,
    /// Stimuli that came while an epoch was being sent (not counted as answered).
    split_epochs: u64,
    /// Stimulus to the first output frame.
    first: Option<Stats>,
    /// Stimulus to the last output frame of the epoch.
    epoch: Option<Stats>,
    histogram_first: Histogram,
    /// Stimulus to first output frame, ns, one per answered stimulus in time order.
    latencies_first_ns: Vec<i64>,
    /// Stimulus to the epoch's last output frame, ns, in the same order.
    latencies_epoch_ns: Vec<i64>,
    /// Stimulus to the next stimulus, ns, in the same order (null after the last): a split epoch's
    /// `latencies_epoch_ns` exceeds it.
    next_stimulus_ns: Vec<Option<i64>>,
}

fn kernel() -> String {
    std::fs::read_to_string("/proc/sys/kernel/osrelease").map_or_else(|_| "unknown".into(), |s| s.trim().to_owned())
}

pub async fn run(a: Args) -> Result<()> {
    if !(a.rate_hz > 0.0 && a.rate_hz <= 5000.0) {
        bail!("--rate-hz must be in (0, 5000]");
    }
    let sensors = a.sensors_dbc.clone().unwrap_or_else(|| default_dbc("navecu_sensors.dbc"));
    let output = a.output_dbc.clone().unwrap_or_else(|| default_dbc("navecu_output.dbc"));
    let stim = ImuStimulus::new(&sensors, a.rate_hz, (a.gyro_delay_ms * 1e6) as i64)?;
    let out_db = dbc::load_file(&output).with_context(|| format!("output DBC {}", output.display()))?;
    let response_ids: HashSet<u32> = match a.response_id {
        Some(id) => [id].into(),
        None => out_db.messages.iter().map(|m| m.id).collect(),
    };
    let stim_ids = stim.ids();
    let out_iface = a.out_iface.clone().unwrap_or_else(|| a.iface.clone());

    let (tx, mut rx) = mpsc::unbounded_channel();
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut listeners = vec![listen(open(&a.iface)?, 0, tx.clone(), stop_rx.clone())];
    if out_iface != a.iface {
        listeners.push(listen(open(&out_iface)?, 1, tx.clone(), stop_rx.clone()));
    }
    drop(tx);
    let mut sender = open(&a.iface)?;
    tokio::time::sleep(Duration::from_millis(50)).await;

    let n = (a.duration_s * a.rate_hz).round() as u64;
    let start = tokio::time::Instant::now();
    let (mut sent, mut send_errors) = (0u64, 0u64);
    let stop = super::stop_signal(None);
    tokio::pin!(stop);
    'outer: for k in 0..n {
        for (off, f) in stim.sample(k)? {
            tokio::select! {
                () = tokio::time::sleep_until(start + Duration::from_nanos(off as u64)) => {}
                () = &mut stop => break 'outer,
            }
            match sender.send(&f).await {
                Ok(()) => sent += 1,
                Err(_) => send_errors += 1,
            }
        }
    }
    tokio::time::sleep(Duration::from_secs_f64(a.settle_ms / 1e3)).await;
    let _ = stop_tx.send(true);
    for l in listeners {
        let _ = l.await;
    }

    let mut events = Vec::new();
    let mut responses = Vec::new();
    while let Ok((tag, r)) = rx.try_recv() {
        let f = &r.frame;
        let is_data = matches!(f.kind, dbc::FrameKind::Classic | dbc::FrameKind::Fd { .. });
        if tag == 0 && is_data && !f.extended && stim_ids.contains(&f.id) {
            events.push(Event::Stimulus(r.t_ns));
        } else if (tag == 1 || out_iface == a.iface) && is_data && response_ids.contains(&f.id) {
            responses.push((r.t_ns, f.id));
        }
    }
    // navd sends an epoch's frames in ascending id order (NAV_POS_LAT .. NAV_STATUS): a frame whose id is
    // above the one before it continues that epoch, any other starts one.
    responses.sort_unstable();
    let mut prev_id = None;
    for (t, id) in responses {
        events.push(if prev_id.is_some_and(|p| id > p) { Event::Continuation(t) } else { Event::Response(t) });
        prev_id = Some(id);
    }
    // After the last stimulus, navd's clock tick goes on sending status-only epochs once its inputs are
    // silent: responses after the instant the next stimulus would have come are not answers.
    let last_stim = events.iter().filter_map(|e| if let Event::Stimulus(t) = e { Some(*t) } else { None }).max();
    let cutoff = last_stim.map_or(i64::MAX, |t| t + stim.period_ns - stim.gyro_delay_ns);
    let before = events.len();
    events.retain(|e| !matches!(e, Event::Response(t) | Event::Continuation(t) if *t > cutoff));
    let after_end = (before - events.len()) as u64;
    let m = match_events(&mut events);
    let first = Stats::of(&m.first_ns);
    let epoch = Stats::of(&m.last_ns);
    let hist = Histogram::log(&m.first_ns, a.bins_per_decade);
    let report = Report {
        label: a.label.clone(),
        kernel: kernel(),
        iface: a.iface.clone(),
        out_iface: out_iface.clone(),
        timestamps: "kernel receive timestamps (SO_TIMESTAMPNS, microseconds) of one listener",
        rate_hz: a.rate_hz,
        gyro_delay_ms: a.gyro_delay_ms,
        duration_s: a.duration_s,
        frames_sent: sent,
        send_errors,
        stimuli: m.stimuli,
        answered: m.first_ns.len(),
        unanswered: m.unanswered,
        responses: m.responses,
        unsolicited: m.unsolicited,
        after_end,
        max_gap_share: m.max_gap_share,
        split_epochs: m.split_epochs,
        first,
        epoch,
        histogram_first: hist.clone(),
        latencies_first_ns: m.first_ns.clone(),
        latencies_epoch_ns: m.last_ns.clone(),
        next_stimulus_ns: m.next_gap_ns.clone(),
    };
    println!(
        "hil latency on {} -> {} ({}): {} frames sent, {} stimuli seen, {} answered, {} unanswered ({} inside an epoch), {} output frames ({} before any stimulus)",
        a.iface,
        out_iface,
        report.kernel,
        sent,
        m.stimuli,
        m.first_ns.len(),
        m.unanswered,
        m.split_epochs,
        m.responses,
        m.unsolicited
    );
    if let (Some(f), Some(e)) = (first, epoch) {
        println!(
            "frame-in to first frame-out: p50 {:.1} us, p90 {:.1} us, p99 {:.1} us, max {:.1} us (min {:.1}, mean {:.1})",
            f.p50_ns as f64 / 1e3,
            f.p90_ns as f64 / 1e3,
            f.p99_ns as f64 / 1e3,
            f.max_ns as f64 / 1e3,
            f.min_ns as f64 / 1e3,
            f.mean_ns / 1e3
        );
        println!(
            "frame-in to epoch complete:  p50 {:.1} us, p99 {:.1} us, max {:.1} us",
            e.p50_ns as f64 / 1e3,
            e.p99_ns as f64 / 1e3,
            e.max_ns as f64 / 1e3
        );
        print!("{}", hist.to_text(50));
        if m.max_gap_share > 0.5 {
            println!("warning: a latency reached {:.0} % of the gap to the next stimulus; lower --rate-hz", m.max_gap_share * 100.0);
        }
    }
    if let Some(p) = &a.json {
        write_file(p, &serde_json::to_string_pretty(&report)?)?;
    }
    if let (Some(p), Some(f)) = (&a.svg, first) {
        let title = format!("navd frame-in to frame-out latency, {} -> {}", a.iface, out_iface);
        let caption = format!("{} | kernel {} | IMU {} Hz, {} epochs, kernel receive timestamps", a.label, report.kernel, a.rate_hz, f.count);
        write_file(p, &hil::svg::histogram_svg(&hist, &f, &title, &caption))?;
    }
    if m.first_ns.len() < a.min_answered {
        bail!("only {} stimuli answered (need {}): is navd running on {} with its output on {}?", m.first_ns.len(), a.min_answered, a.iface, out_iface);
    }
    Ok(())
}
