//! Runs a plant FMU in lockstep with the ECU estimators and prints the outage benchmark table.
//!
//! `cargo run --release -p fmi-import --bin fmi-cosim -- --fmu DIR/navecu_plant.fmu \
//!    --config cosim/fmi/import/config/plant_200s.toml --md bench.md --plant-csv plant.csv`

use anyhow::Context;
use clap::Parser;
use fmi_import::master::{MasterConfig, benchmark, noisy_drive, run_plant, through_dbc, write_csv};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Parser)]
struct Args {
    #[arg(long)]
    fmu: PathBuf,
    #[arg(long)]
    config: PathBuf,
    /// Sensor DBC used to encode the frames.
    #[arg(long, default_value = "dbc/data/navecu_sensors.dbc")]
    dbc: PathBuf,
    /// Estimators: default | all | comma-separated names.
    #[arg(long, default_value = "default")]
    estimator: String,
    #[arg(long)]
    md: Option<PathBuf>,
    #[arg(long)]
    plant_csv: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let cfg = MasterConfig::from_file(&a.config)?;
    let fmu = fmi_import::Fmu::load(&a.fmu)?;
    let t0 = Instant::now();
    let table = run_plant(&fmu, &cfg)?;
    let dt = t0.elapsed().as_secs_f64();
    let steps = table.t_s.len() - 1;
    eprintln!("plant FMU: {steps} steps in {dt:.3} s = {:.0} steps/s", steps as f64 / dt);
    if let Some(p) = &a.plant_csv {
        write_csv(&table, p)?;
    }
    let drive = noisy_drive(&table, &cfg);
    let dir = tempfile::tempdir()?;
    let drive = through_dbc(&drive, &a.dbc, dir.path()).context("encoding the drive through the DBC")?;
    eprintln!(
        "through {}: {} IMU, {} GNSS, {} wheel samples decoded",
        a.dbc.display(),
        drive.imu.len(),
        drive.gnss.len(),
        drive.wheels.len()
    );
    let reports = benchmark(&drive, &a.estimator)?;
    let md = cosim::bench::report::markdown(&reports);
    println!("{md}");
    if let Some(p) = &a.md {
        std::fs::write(p, &md)?;
    }
    Ok(())
}
