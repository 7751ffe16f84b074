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
//! scenario (20,001 communication steps); the best (smallest) wall time is reported, the least disturbed
//! by other load on a shared machine.
//!
//! Then the filter's accuracy, as `fmi-cosim --filter` reports it (the same table, from the same code,
//! `fmi_import::accuracy::in_loop_reports`): cosim's outage benchmark on the master's drive of the same
//! plant (sensor models with noise, through the sensor DBC), each estimator in-process and inside the
//! filter FMU. The throughput loop itself feeds ideal 1 Hz GNSS (it measures cost, not accuracy).

use anyhow::Context;
use clap::Parser;
use ecu::EstimatorKind;
use fmi_import::Fmu;
use fmi_import::cosim_loop::{FilterSide, run_loop};
use fmi_import::master::MasterConfig;
use std::path::PathBuf;
use std::time::Instant;

/// Co-simulation steps per second of the plant FMU with the navigation filter in the loop, as the filter
/// FMU and as the same core estimator called in-process, against the plant alone, all measured in the
/// same run (ratios, not absolute times, are what compares across machines). Prints a Markdown table.
#[derive(Debug, Parser)]
#[command(version, after_help = "Exit status: 0 = table printed; 1 = an error (message on stderr).")]
struct Args {
    /// The plant FMU (navecu_plant.fmu from `build-fmu --out DIR`, FMI 2.0 or 3.0).
    #[arg(long, value_name = "FILE")]
    plant: PathBuf,
    /// The filter FMU (navecu_filter.fmu from `build-filter-fmu --out DIR`, FMI 2.0 or 3.0).
    #[arg(long, value_name = "FILE")]
    filter: PathBuf,
    /// Master configuration (TOML, as for fmi-cosim: `step_s` s, `duration_s` s, `seed`, `wheel_every`
    /// steps, `[parameters]`, `[map]`). Default: the built-in copy of
    /// cosim/fmi/import/config/plant_200s.toml (200 s at 0.01 s = 20,001 communication points).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Runs per case, round-robin; the best (smallest) wall time of each case is reported.
    #[arg(long, default_value_t = 15, value_name = "N")]
    runs: usize,
    /// Estimators, comma-separated, each benchmarked in-process and as the filter FMU: lkf, kgca, ikf,
    /// ekf, aekf, ukf, pf, dr-hold, fusion-ekf.
    #[arg(long, default_value = "fusion-ekf,ekf", value_name = "NAMES")]
    estimators: String,
    /// Also write the accuracy table (fmi-cosim's Markdown table) to FILE.
    #[arg(long, value_name = "FILE")]
    md: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let cfg = MasterConfig::from_file_or_default(a.config.as_deref())?;
    let plant = Fmu::load(&a.plant)?;
    let filter = Fmu::load(&a.filter)?;
    let profile = if cfg!(debug_assertions) { "dev" } else { "release" };
    println!("co-simulation steps per second ({profile} profile, best of {} runs each)\n", a.runs);
    println!("| loop | steps | best s | steps/s | vs plant alone | vs plant + core |");
    println!("|---|---:|---:|---:|---:|---:|");
    // the cases, run round-robin (run r of every case, then run r + 1) so that other load on the machine
    // disturbs all of them alike; the best time of each is kept
    let mut cases: Vec<(String, FilterSide<'_>)> = vec![("plant FMU + sensor models".into(), FilterSide::None)];
    let mut kinds = Vec::new();
    for name in a.estimators.split(',').map(str::trim) {
        let kind: EstimatorKind = name.parse().with_context(|| format!("estimator {name}"))?;
        kinds.push(kind);
        let idx = EstimatorKind::ALL.iter().position(|k| *k == kind).context("kind index")? as i32;
        cases.push((format!("plant FMU + core {name} in-process"), FilterSide::Core(kind)));
        cases.push((format!("plant FMU + filter FMU {name}"), FilterSide::Fmu(&filter, idx)));
    }
    let mut best = vec![f64::INFINITY; cases.len()];
    let mut steps = 0;
    for _ in 0..a.runs.max(1) {
        for (i, (_, side)) in cases.iter().enumerate() {
            let side = match side {
                FilterSide::None => FilterSide::None,
                FilterSide::Core(k) => FilterSide::Core(*k),
                FilterSide::Fmu(f, idx) => FilterSide::Fmu(f, *idx),
            };
            let t0 = Instant::now();
            steps = run_loop(&plant, side, &cfg)?.steps;
            best[i] = best[i].min(t0.elapsed().as_secs_f64());
        }
    }
    let rate = |s: f64| steps as f64 / s;
    let base = best[0];
    for (i, (name, side)) in cases.iter().enumerate() {
        let t = best[i];
        let vs_core = match side {
            FilterSide::None => String::new(),
            FilterSide::Core(_) => "1.00".into(),
            FilterSide::Fmu(..) => format!("{:.2}", best[i - 1] / t),
        };
        println!("| {name} | {steps} | {t:.3} | {:.0} | {:.2} | {vs_core} |", rate(t), base / t);
    }
    let reports = fmi_import::accuracy::in_loop_reports(&plant, &filter, &cfg, &kinds)?;
    let md = cosim::bench::report::markdown(&reports);
    println!(
        "\nfilter accuracy in the loop (as fmi-cosim --filter: outage benchmark on the plant's drive with sensor noise, \
         through the sensor DBC; rows NAME = in-process, NAME (filter FMU) = the filter FMU)\n"
    );
    println!("{md}");
    if let Some(p) = &a.md {
        std::fs::write(p, &md).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
