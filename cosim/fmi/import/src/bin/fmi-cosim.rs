//! Runs a plant FMU in lockstep with the ECU estimators and prints the outage benchmark table; with
//! `--filter`, the filter FMU's own outage metrics on the same drive as extra rows.
//!
//! `cargo run --release -p fmi-import --bin fmi-cosim -- --fmu DIR/navecu_plant.fmu \
//!    [--filter DIR/navecu_filter.fmu] [--config FILE] [--md bench.md] [--plant-csv plant.csv]`

use anyhow::Context;
use clap::Parser;
use fmi_import::master::{MasterConfig, benchmark, noisy_drive, run_plant, through_dbc, through_project_dbc, write_csv};
use std::path::PathBuf;
use std::time::Instant;

/// Steps a plant FMU (FMI 2.0 or 3.0 co-simulation) over a scenario, adds the sensor noise models, sends
/// the sensor samples through CAN frames of the sensor DBC and back, and prints cosim's outage benchmark
/// table (Markdown) of the ECU estimators against the plant's truth. Lockstep, not feedback: the plant
/// runs to the end first, the estimates never act on it.
#[derive(Debug, Parser)]
#[command(version, after_help = "Exit status: 0 = table printed; 1 = an error (message on stderr).")]
struct Args {
    /// The plant FMU (.fmu archive, FMI 2.0 or 3.0 co-simulation, a binary for this platform), e.g. the
    /// project's navecu_plant.fmu from `build-fmu --out DIR`.
    #[arg(long, value_name = "FILE")]
    fmu: PathBuf,
    /// Master configuration (TOML): communication step `step_s` (s), `duration_s` (s), noise `seed`,
    /// `wheel_every` (steps), `[parameters]` of the FMU and the `[map]` of its output names to the sensor
    /// signals (docs/fmi.md). Default: the built-in copy of cosim/fmi/import/config/plant_200s.toml (the
    /// project's plant, 200 s urban scenario, 0.01 s step).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Sensor DBC used to encode and decode the CAN frames. Default: the built-in copy of the project's
    /// dbc/data/navecu_sensors.dbc.
    #[arg(long, value_name = "FILE")]
    dbc: Option<PathBuf>,
    #[arg(long, default_value = "default", value_name = "LIST", long_help = estimator_help())]
    estimator: String,
    /// The filter FMU (navecu_filter.fmu from `build-filter-fmu`): adds its outage metrics on the same
    /// drive and truth as a row `NAME (filter FMU)` (same protocol and metric code as the other rows).
    #[arg(long, value_name = "FILE")]
    filter: Option<PathBuf>,
    /// The estimator inside the filter FMU (its `estimator` parameter), with --filter: one of lkf, kgca,
    /// ikf, ekf, aekf, ukf, pf, dr-hold, fusion-ekf; comma-separated for several rows.
    #[arg(long, default_value = "fusion-ekf", value_name = "NAMES", requires = "filter")]
    filter_estimator: String,
    /// Also write the Markdown table to this file.
    #[arg(long, value_name = "FILE")]
    md: Option<PathBuf>,
    /// Write the plant outputs at every communication point as CSV (`time` in s, then the mapped and extra
    /// output names, in their FMU units); `-` = stdout (the table then goes to stderr).
    #[arg(long, value_name = "FILE")]
    plant_csv: Option<PathBuf>,
}

fn estimator_help() -> String {
    let names = cosim::bench::estimators::by_names("all")
        .map(|v| v.iter().map(|f| f.name().to_string()).collect::<Vec<_>>().join(", "))
        .unwrap_or_default();
    format!(
        "ECU estimators run in-process on the decoded drive: `default` (all but the slow particle filter pf), \
         `all`, or comma-separated names: {names} (docs/cosim.md says what each is)"
    )
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let cfg = MasterConfig::from_file_or_default(a.config.as_deref())?;
    let kinds: Vec<ecu::EstimatorKind> = match &a.filter {
        None => Vec::new(),
        Some(_) => a
            .filter_estimator
            .split(',')
            .map(|n| n.trim().parse().map_err(|e| anyhow::anyhow!("--filter-estimator {n}: {e}")))
            .collect::<anyhow::Result<_>>()?,
    };
    let filter = a.filter.as_deref().map(fmi_import::Fmu::load).transpose()?;
    let fmu = fmi_import::Fmu::load(&a.fmu)?;
    let t0 = Instant::now();
    let table = run_plant(&fmu, &cfg)?;
    let dt = t0.elapsed().as_secs_f64();
    let steps = table.t_s.len() - 1;
    eprintln!("plant FMU: {steps} steps in {dt:.3} s = {:.0} steps/s", steps as f64 / dt);
    let to_stdout = a.plant_csv.as_deref() == Some(std::path::Path::new("-"));
    match &a.plant_csv {
        Some(_) if to_stdout => print!("{}", fmi_import::master::csv_text(&table)),
        Some(p) => write_csv(&table, p)?,
        None => {}
    }
    let drive = noisy_drive(&table, &cfg);
    let dir = tempfile::tempdir()?;
    let (drive, dbc_name) = match &a.dbc {
        Some(p) => (through_dbc(&drive, p, dir.path()), p.display().to_string()),
        None => (through_project_dbc(&drive, dir.path()), "the built-in navecu_sensors.dbc".into()),
    };
    let drive = drive.context("encoding the drive through the DBC")?;
    eprintln!(
        "through {dbc_name}: {} IMU, {} GNSS, {} wheel samples decoded",
        drive.imu.len(),
        drive.gnss.len(),
        drive.wheels.len()
    );
    let mut reports = benchmark(&drive, &a.estimator)?;
    if let Some(f) = &filter {
        for k in kinds {
            reports.push(fmi_import::accuracy::filter_fmu_report(f, k, &drive)?);
        }
    }
    let md = cosim::bench::report::markdown(&reports);
    if to_stdout {
        eprintln!("{md}");
    } else {
        println!("{md}");
    }
    if let Some(p) = &a.md {
        std::fs::write(p, &md).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
