//! `cosim eval`: the outage benchmark of estimators on drives. Arguments and output paths are checked
//! before the run (a bad path fails at once, not after minutes of replays); every drive passes the drive
//! check first; one progress line per finished drive x estimator on stderr.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rayon::prelude::*;

use cosim::bench::{self, BenchReport, NavFactory, estimators, report};
use cosim::drive::{Drive, navd_path, recorded};
use cosim::replay::navcfg::Mounting;
use cosim::plot;

use crate::cli_check::load_checked;

#[derive(clap::Args, Debug, Default)]
pub struct EvalArgs {
    /// A generic CSV drive folder, a recorded drive folder (with sensors.log), or `sim:thesis[:SEED]` / `sim:default[:SEED]` simulated in memory
    /// (repeatable; default: the embedded default drive `sim:default:1`).
    #[arg(long)]
    pub drive: Vec<String>,
    /// Estimator names, comma separated; `all`; or `default` = all but the slow particle filter `pf`.
    /// Names: odo-gyro-dr (cosim baseline); lkf, kgca, ikf, ekf, aekf, ukf, pf, dr-hold (hold the last
    /// GNSS velocity), fusion-ekf (ecu estimators); fusion-ukf, fusion-ekf/vehicle, fusion-ukf/vehicle (fusion filter
    /// variants); ukf-tr-rot, fusion-ekf/still-align, fusion-ukf/still-align (thesis-table variants, by
    /// name only). docs/cosim.md says what each is.
    #[arg(long, default_value = "default", verbatim_doc_comment)]
    pub estimator: String,
    /// Write the JSON (one object, or an array when several drives/estimators); `-` = stdout (the
    /// Markdown table then goes to stderr).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the Markdown tables; `-` = stdout.
    #[arg(long)]
    pub md: Option<PathBuf>,
    /// Write the plots (PNG and SVG) into this folder.
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Estimators shown in the plots, comma separated (default: the first); each must be one that runs.
    #[arg(long, requires = "plots")]
    pub plot_estimator: Option<String>,
    /// Error plots of which outage windows: `default` (the first 60 s window, else the first), `all`, or
    /// comma-separated LENGTH:START in s from the start of the drive (as in the file names, e.g. 60:122).
    #[arg(long, requires = "plots", value_name = "WHICH")]
    pub plot_windows: Option<plot::WindowChoice>,
    /// Treat the drive check's warnings as errors.
    #[arg(long)]
    pub strict: bool,
    /// Also list each drive's vehicle events (docs/events.md) as the fusion filter's event detector finds
    /// them with the default `[events]` thresholds, in words and units (on stderr).
    #[arg(long)]
    pub events: bool,
    #[command(flatten)]
    pub faults: crate::cli_replay::FaultArgs,
}

/// Where an output goes, opened before the run.
pub(crate) enum Out {
    Stdout,
    File(PathBuf, std::fs::File),
}

impl Out {
    pub(crate) fn open(p: &Path, flag: &str) -> Result<Self> {
        if p == Path::new("-") {
            return Ok(Self::Stdout);
        }
        let f = std::fs::File::create(p).with_context(|| format!("{flag} {}: cannot create the file", p.display()))?;
        Ok(Self::File(p.to_path_buf(), f))
    }
    pub(crate) fn write(self, text: &str) -> Result<()> {
        match self {
            Self::Stdout => {
                let mut o = std::io::stdout().lock();
                o.write_all(text.as_bytes()).and_then(|()| o.flush()).context("writing stdout")
            }
            Self::File(p, mut f) => f.write_all(text.as_bytes()).with_context(|| format!("writing {}", p.display())),
        }
    }
}

/// A drive ready for the benchmark: the drive (header, truth; its samples for the check, the plots and
/// `--events`) and the estimators' input stream.
pub(crate) struct Loaded {
    pub(crate) drive: Drive,
    pub(crate) stream: Vec<bench::Sample>,
}

/// Reads and checks a drive and makes its input stream. A generic CSV or simulated drive without faults
/// gives its samples to the core directly. A recorded drive, and any drive with faults (a non-recorded
/// one encoded with the sensor DBC first), goes frame by frame through navd's input mapper and
/// rolling-counter check ([`cosim::drive::navd_path`]), faults injected into the frames first; with
/// faults, navd's whole pipeline (`fusion-ekf`) also replays the frames and its counters are reported:
/// decode errors, counter jumps and repeats, samples by kind, rejections under navd's reasons, input
/// health. The drive is checked before the faults: faults are deliberate.
pub(crate) fn load(spec: &str, f: &cosim::replay::faults::Faults, strict: bool) -> Result<Loaded> {
    let d = load_checked(spec, strict)?;
    let p = Path::new(spec);
    let is_recorded = p.join("sensors.log").exists();
    if !is_recorded && f.is_empty() {
        let stream = bench::input_stream(&d);
        return Ok(Loaded { drive: d, stream });
    }
    let rec = if is_recorded {
        recorded::open_recorded(p).with_context(|| format!("opening recorded drive {spec}"))?
    } else {
        recorded::Recorded::from_drive(&d)?
    };
    // the frames as they go onto the buses: IMU clock shifted by drive.toml's time offset, then the faults
    let opts = cosim::replay::ReplayOptions { estimator: ecu::EstimatorKind::FusionEkf.as_str().into(), output_hz: 10.0, faults: f.clone() };
    let prep = cosim::replay::prepare(&rec, &opts)?;
    let ns = navd_path::recorded_samples(&rec, &prep.log.frames, Mounting::Drive)?;
    if !f.is_empty() {
        let res = cosim::replay::run_offline(&prep)?;
        eprintln!("{spec}: faults injected; navd's pipeline on the faulted frames:\n{}", cosim::replay::summary(&prep, &res, "navd's pipeline"));
        let c = &res.counters;
        eprintln!(
            "{spec}: rolling counters: {} jumps ({} messages lost), {} repeats, {} stale samples not used",
            c.counter_jumps, c.counter_lost, c.counter_repeats, c.stale_samples
        );
    }
    Ok(Loaded { drive: d, stream: bench::stream_of(ns.samples, 0.0) })
}

/// The estimators to plot: each must be one that runs.
fn plot_names(a: &EvalArgs, factories: &[Box<dyn NavFactory>]) -> Result<Vec<String>> {
    let run: Vec<&str> = factories.iter().map(|f| f.name()).collect();
    let names: Vec<String> = match &a.plot_estimator {
        Some(l) => l.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect(),
        None => run.first().map(|s| s.to_string()).into_iter().collect(),
    };
    if let Some(n) = names.iter().find(|n| !run.contains(&n.as_str())) {
        bail!("--plot-estimator {n}: not among the estimators that run ({}); add it to --estimator", run.join(", "));
    }
    Ok(names)
}

pub fn eval(a: &EvalArgs) -> Result<()> {
    let t0 = Instant::now();
    let specs = if a.drive.is_empty() { vec!["sim:default:1".to_string()] } else { a.drive.clone() };
    let faults = a.faults.faults()?;
    let factories: Vec<Box<dyn NavFactory>> = estimators::by_names(&a.estimator)?;
    let plot_names = plot_names(a, &factories)?;
    if a.json.as_deref() == Some(Path::new("-")) && a.md.as_deref() == Some(Path::new("-")) {
        bail!("--json - and --md - both ask for stdout: give one of them a file");
    }
    let json_out = a.json.as_deref().map(|p| Out::open(p, "--json")).transpose()?;
    let md_out = a.md.as_deref().map(|p| Out::open(p, "--md")).transpose()?;
    if let Some(dir) = &a.plots {
        std::fs::create_dir_all(dir).with_context(|| format!("--plots {}: cannot create the folder", dir.display()))?;
    }
    if a.estimator.trim() == "default" {
        eprintln!("note: the default set leaves out {} (slow); `--estimator all` includes it", estimators::SLOW.join(", "));
    }
    let loaded: Vec<Loaded> = specs
        .iter()
        .map(|s| {
            eprintln!("{s}: reading and checking");
            load(s, &faults, a.strict)
        })
        .collect::<Result<_>>()?;
    let (drives, streams): (Vec<Drive>, Vec<Vec<bench::Sample>>) = loaded.into_iter().map(|l| (l.drive, l.stream)).unzip();
    let jobs: Vec<(usize, usize)> = (0..drives.len()).flat_map(|d| (0..factories.len()).map(move |f| (d, f))).collect();
    let replays: usize = jobs.iter().map(|&(d, _)| bench::replay_count(&drives[d], &streams[d])).sum();
    let bar = indicatif::ProgressBar::new(replays as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} replays (drives x estimators x windows) {elapsed} eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<(usize, usize, BenchReport, Option<bench::Tracks>)> = jobs
        .par_iter()
        .map(|&(d, f)| {
            let t = Instant::now();
            let (r, tracks) = bench::run_with_progress(&drives[d], &streams[d], factories[f].as_ref(), &|| bar.inc(1))?;
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            bar.suspend(|| {
                eprintln!("[{k}/{}] {} x {}: done in {:.1} s", jobs.len(), specs[d], factories[f].name(), t.elapsed().as_secs_f64());
            });
            let keep = a.plots.is_some() && plot_names.iter().any(|n| n == factories[f].name());
            Ok((d, f, r, keep.then_some(tracks)))
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let reports: Vec<BenchReport> = results.iter().map(|(_, _, r, _)| r.clone()).collect();
    let md = report::markdown(&reports);
    // stdout gets the compact table with its legend whether it is a terminal, a pipe or a file (the full
    // table is 27 columns wide with the default estimators): the full Markdown goes only where --md
    // says (`--md -` = stdout); when --json - takes stdout, the compact table goes to stderr
    let compact = report::terminal(&reports);
    match (&json_out, &md_out) {
        (_, Some(Out::Stdout)) => {}
        (Some(Out::Stdout), _) => eprintln!("{compact}"),
        _ => println!("{compact}"),
    }
    if md_out.is_none() {
        eprintln!("the full table (max values, speed, heading, distance): --md FILE");
    }
    eprintln!("{} drive(s) x {} estimator(s) in {:.1} s", drives.len(), factories.len(), t0.elapsed().as_secs_f64());
    if let Some(o) = json_out {
        let text = if reports.len() == 1 { serde_json::to_string_pretty(&reports[0])? } else { serde_json::to_string_pretty(&reports)? };
        o.write(&(text + "\n"))?;
    }
    if let Some(o) = md_out {
        o.write(&md)?;
    }
    if a.events {
        for (d, spec) in drives.iter().zip(&specs) {
            list_events(d, spec)?;
        }
    }
    if let Some(dir) = &a.plots {
        for (d, f, _, tracks) in &results {
            if let Some(t) = tracks {
                let which = a.plot_windows.clone().unwrap_or_default();
                for file in plot::plot_windows(&drives[*d], factories[*f].name(), t, dir, &which)? {
                    eprintln!("wrote {}", file.display());
                }
            }
        }
    }
    Ok(())
}

/// The drive's vehicle events, in start order: the table `navd replay` and `cosim replay` print.
fn list_events(d: &Drive, spec: &str) -> Result<()> {
    let samples = cosim::events_eval::drive_samples(d);
    let run = cosim::events_eval::run_detector(&samples, ecu::events::EventsConfig::default())?;
    let mut list = navd::events::EventList::default();
    for e in &run.events {
        list.push(e);
    }
    eprintln!("{spec}: {} vehicle event records (fusion-ekf, default thresholds)\n{}", run.events.len(), list.table(Some(&run.stats)));
    Ok(())
}
