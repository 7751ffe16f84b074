//! Simulates any FMI 2.0 or 3.0 co-simulation FMU to CSV, like `fmpy simulate` (fmi_import::simulate).
//!
//! `fmi-simulate DIR/navecu_plant.fmu --stop-time 20 --step-size 0.01 --set profile=1 -o -`

use anyhow::Context;
use clap::Parser;
use fmi_import::simulate::{SimulateOptions, parse_setting, simulate, times};
use std::io::Write;
use std::path::PathBuf;

/// Runs an FMI 2.0 or FMI 3.0 co-simulation FMU on a fixed communication step and writes its outputs at
/// every communication point as CSV: a header `time,NAME,...` (time in s, each variable in the unit of
/// its modelDescription.xml), one row per point, shortest round-trip decimal numbers, Boolean as
/// True/False and String in double quotes; columns in FMPy's order (grouped by type, String last).
#[derive(Debug, Parser)]
#[command(version, after_help = "Exit status: 0 = written; 1 = an error (message on stderr, naming the FMU, variable, FMI function and status).")]
struct Args {
    /// The FMU (.fmu archive with a co-simulation binary for this platform: binaries/linux64 for FMI 2.0,
    /// binaries/x86_64-linux or aarch64-linux for FMI 3.0).
    fmu: PathBuf,
    /// Start time (s). Default: the FMU's DefaultExperiment startTime, else 0.
    #[arg(long, value_name = "S")]
    start_time: Option<f64>,
    /// Stop time (s). Default: the FMU's DefaultExperiment stopTime, else start + 1 s.
    #[arg(long, value_name = "S")]
    stop_time: Option<f64>,
    /// Communication step (s; FMPy's --output-interval for co-simulation): one CSV row per step. Default:
    /// the FMU's DefaultExperiment stepSize, else (stop - start) / 500.
    #[arg(long, value_name = "S")]
    step_size: Option<f64>,
    /// Set a parameter or input before initialisation (repeatable): Real/Float64/Float32 take a number;
    /// Integer, Int8..UInt64 and Enumeration an integer in the type's range; Boolean true, false, 1 or
    /// 0; String the text after `=`. E.g. --set wheelbase_m=2.9 --set mirror_steer=true.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_setting)]
    set: Vec<(String, String)>,
    /// Variables to record, comma-separated (any type but Binary and Clock). Default: every output.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    output_variables: Option<Vec<String>>,
    /// Output CSV file; `-` = stdout. Default: <FMU name>_out.csv in the current folder.
    #[arg(short = 'o', long = "output-file", value_name = "FILE")]
    output_file: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let fmu = fmi_import::Fmu::load(&a.fmu)?;
    let opts = SimulateOptions {
        start_s: a.start_time,
        stop_s: a.stop_time,
        step_s: a.step_size,
        set: a.set,
        outputs: a.output_variables,
    };
    let t = times(&fmu, &opts)?;
    let table = simulate(&fmu, &opts)?;
    let csv = fmi_import::simulate::csv_text(&table);
    let out = a.output_file.unwrap_or_else(|| {
        let stem = a.fmu.file_stem().map_or("fmu".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from(format!("{stem}_out.csv"))
    });
    let summary = format!(
        "{}: {} points from {} s to {} s every {} s, {} variables",
        a.fmu.display(),
        table.t_s.len(),
        t.start_s,
        t.stop_s,
        t.step_s,
        table.names.len()
    );
    if out.as_os_str() == "-" {
        std::io::stdout().write_all(csv.as_bytes())?;
    } else {
        std::fs::write(&out, csv).with_context(|| format!("writing {}", out.display()))?;
    }
    eprintln!("{summary} -> {}", if out.as_os_str() == "-" { "stdout".into() } else { out.display().to_string() });
    Ok(())
}
