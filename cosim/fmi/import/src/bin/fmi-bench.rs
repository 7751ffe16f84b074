//! Co-simulation steps per second with the plant FMU and the filter in the loop, against baselines
//! measured in the same run (a bench binary, not a timed test):
//!
//! - `plant`: the plant FMU and the sensor models alone;
//! - `plant + core <est>`: the same with the core estimator called in-process;
//! - `plant + filter FMU <est>`: the same with the filter FMU (inputs set, doStep, 38 Real outputs read
//!   at every step).
//!
//! `cargo run --release -p fmi-import --bin fmi-bench -- --plant DIR/navecu_plant.fmu --filter DIR/navecu_filter.fmu`
//! (build the FMUs in the same profile with `build-fmu` and `build-filter-fmu`). Each case runs `--runs` times over the 200 s
//! scenario (20,001 communication steps); the median wall time is reported.

use anyhow::Context;
use clap::Parser;
use ecu::EstimatorKind;
use fmi_import::Fmu;
use fmi_import::cosim_loop::{FilterSide, run_loop};
use fmi_import::master::MasterConfig;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Parser)]
struct Args {
    #[arg(long)]
    plant: PathBuf,
    #[arg(long)]
    filter: PathBuf,
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/config/plant_200s.toml"))]
    config: PathBuf,
    /// Runs per case (median reported).
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Estimators (names), each benchmarked in-process and as the FMU.
    #[arg(long, default_value = "fusion-ekf,ekf")]
    estimators: String,
}

fn time(runs: usize, mut f: impl FnMut() -> anyhow::Result<usize>) -> anyhow::Result<(usize, f64)> {
    let mut t = Vec::with_capacity(runs);
    let mut steps = 0;
    for _ in 0..runs.max(1) {
        let t0 = Instant::now();
        steps = f()?;
        t.push(t0.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    Ok((steps, t[t.len() / 2]))
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let cfg = MasterConfig::from_file(&a.config)?;
    let plant = Fmu::load(&a.plant)?;
    let filter = Fmu::load(&a.filter)?;
    let profile = if cfg!(debug_assertions) { "dev" } else { "release" };
    println!("co-simulation steps per second ({profile} profile, {} runs each, median)\n", a.runs);
    println!("| loop | steps | median s | steps/s | vs plant alone | vs plant + core |");
    println!("|---|---:|---:|---:|---:|---:|");
    let (steps, base) = time(a.runs, || Ok(run_loop(&plant, FilterSide::None, &cfg)?.steps))?;
    let rate = |s: f64| steps as f64 / s;
    println!("| plant FMU + sensor models | {steps} | {base:.3} | {:.0} | 1.00 | |", rate(base));
    for name in a.estimators.split(',').map(str::trim) {
        let kind: EstimatorKind = name.parse().with_context(|| format!("estimator {name}"))?;
        let idx = EstimatorKind::ALL.iter().position(|k| *k == kind).context("kind index")? as i32;
        let (_, core) = time(a.runs, || Ok(run_loop(&plant, FilterSide::Core(kind), &cfg)?.steps))?;
        let (_, fmu) = time(a.runs, || Ok(run_loop(&plant, FilterSide::Fmu(&filter, idx), &cfg)?.steps))?;
        println!("| plant FMU + core {name} in-process | {steps} | {core:.3} | {:.0} | {:.2} | 1.00 |", rate(core), base / core);
        println!(
            "| plant FMU + filter FMU {name} | {steps} | {fmu:.3} | {:.0} | {:.2} | {:.2} |",
            rate(fmu),
            base / fmu,
            core / fmu
        );
    }
    Ok(())
}
