//! `cosim ablation`: the fusion filter's ablation on the outage benchmark (`cosim::bench::ablation`),
//! the command that makes docs/fusion/benchmark.md and .json. Drives are read, checked and turned into the
//! estimators' input stream exactly as `cosim eval` does (`cli_eval::load`, no faults); output paths are
//! opened before the run.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};

use cosim::bench::ablation::{self, AblationRow};

use crate::cli_eval::{Out, load};

#[derive(clap::Args, Debug)]
pub struct AblationArgs {
    /// A generic CSV drive folder, a recorded drive folder (with sensors.log), or `sim:thesis[:SEED]` /
    /// `sim:default[:SEED]` (repeatable, at least one).
    #[arg(long, required = true)]
    pub drive: Vec<String>,
    /// Only these rows, comma separated. Rows: fusion-ekf, fusion-ukf, fusion-ekf/no-wheels,
    /// fusion-ekf/no-nhc, fusion-ekf/no-zupt, fusion-ekf/no-adaptive-r, fusion-ekf/no-mounting-est,
    /// fusion-ekf/no-yaw-rate, ekf, aekf, ukf, dr-hold (default: all). Every row uses the drive's
    /// per-vehicle configuration.
    #[arg(long, value_delimiter = ',', verbatim_doc_comment)]
    pub only: Option<Vec<String>>,
    /// Folder of the per-vehicle configurations `<drive name>.toml` (a navd `[filter]` table; a drive
    /// without a file gets the defaults). Default: the repository's docs/fusion/configs.
    #[arg(long, value_name = "DIR")]
    pub configs: Option<PathBuf>,
    /// Write the JSON array (one object per drive and row); `-` = stdout.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the Markdown tables; `-` = stdout.
    #[arg(long)]
    pub md: Option<PathBuf>,
    /// Treat the drive check's warnings as errors.
    #[arg(long)]
    pub strict: bool,
}

pub fn run(a: &AblationArgs) -> Result<()> {
    let t0 = Instant::now();
    if a.json.as_deref() == Some(Path::new("-")) && a.md.as_deref() == Some(Path::new("-")) {
        bail!("--json - and --md - both ask for stdout: give one of them a file");
    }
    if let Some(dir) = &a.configs
        && !dir.is_dir()
    {
        bail!("--configs {}: not a folder", dir.display());
    }
    // unknown row names fail before any drive is read
    ablation::variants(&ecu::EstimatorConfig::default(), a.only.as_deref())?;
    let json_out = a.json.as_deref().map(|p| Out::open(p, "--json")).transpose()?;
    let md_out = a.md.as_deref().map(|p| Out::open(p, "--md")).transpose()?;
    let mut rows: Vec<AblationRow> = Vec::new();
    for spec in &a.drive {
        eprintln!("{spec}: reading and checking");
        let l = load(spec, &cosim::replay::faults::Faults::default(), a.strict)?;
        let name = &l.drive.meta.name;
        let (cfg, from) = ablation::vehicle_config(a.configs.as_deref(), name).with_context(|| format!("per-vehicle configuration of {name}"))?;
        eprintln!("{spec}: drive {name}, configuration {}", from.map_or_else(|| "default (no file)".to_string(), |p| p.display().to_string()));
        let variants = ablation::variants(&cfg, a.only.as_deref())?;
        let t = Instant::now();
        let done = |n: &str| eprintln!("{spec} x {n}: done after {:.1} s", t.elapsed().as_secs_f64());
        rows.extend(ablation::run(&l.drive, &l.stream, &variants, &|| {}, &done)?);
    }
    let md = ablation::markdown(&rows);
    let stdout_taken = matches!(json_out, Some(Out::Stdout)) || matches!(md_out, Some(Out::Stdout));
    if !stdout_taken {
        println!("{md}");
    }
    eprintln!("{} drive(s) x {} row(s) in {:.1} s", a.drive.len(), rows.len() / a.drive.len().max(1), t0.elapsed().as_secs_f64());
    if let Some(o) = json_out {
        o.write(&(serde_json::to_string_pretty(&rows)? + "\n"))?;
    }
    if let Some(o) = md_out {
        o.write(&md)?;
    }
    Ok(())
}
