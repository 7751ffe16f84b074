//! `cosim`: simulate drives, import real drives into the generic CSV drive format, and run the outage
//! benchmark of any estimators on any drives. `cosim` or `cosim eval` with no arguments simulates the
//! embedded default drive in memory, runs every estimator and prints the table.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};

use cosim::bench::{self, estimators};
use cosim::drive::{csv_io, import_comma, import_rtk, recorded};
use cosim::sim::{Profile, SimConfig, Window, simulate};

mod cli_ablation;
mod cli_check;
mod cli_eval;
mod cli_replay;

use cli_eval::EvalArgs;

#[derive(Parser, Debug)]
#[command(name = "cosim", version, about = "Drives, sensor simulator and the GNSS-outage benchmark")]
struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum ProfileName {
    Thesis,
    Default,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum Source {
    Comma2k19,
    Rtklibexplorer,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
enum CommaGyro {
    Cal,
    Uncal,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Simulate a motion profile into a generic CSV drive (with truth.csv).
    Simulate {
        #[arg(long, value_enum, default_value = "thesis")]
        profile: ProfileName,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
        /// GNSS outage to simulate in the data itself, START:END in s (repeatable).
        #[arg(long, value_parser = parse_window)]
        outage: Vec<Window>,
    },
    /// Import a real drive into a generic CSV drive folder (the drive check runs before it is written).
    Import {
        #[arg(long, value_enum)]
        from: Source,
        #[arg(long)]
        src: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Treat the drive check's warnings as errors.
        #[arg(long)]
        strict: bool,
        /// comma2k19 only: the gyro file, `cal` = imu_gyro.csv (bias removed by the phone), `uncal` =
        /// imu_gyro_uncal.csv (raw, with its turn-on biases).
        #[arg(long, value_enum, default_value = "cal")]
        comma_gyro: CommaGyro,
    },
    /// Run the outage benchmark (every drive passes the drive check first).
    Eval(EvalArgs),
    /// The fusion filter's ablation on the outage benchmark with each drive's per-vehicle configuration
    /// (docs/fusion/benchmark.md): one feature off per row, the thesis filters and dr-hold, NIS per aiding kind.
    Ablation(cli_ablation::AblationArgs),
    /// Check a drive: unknown columns, units, ranges, clocks, time order, positions, `to_vehicle`. Exit
    /// status 0 passed (warnings allowed), 1 failed (errors, or warnings with --strict), 2 usage error,
    /// 3 the drive cannot be read.
    Check(cli_check::CheckArgs),
    /// Write a drive (generic CSV folder, recorded drive or `sim:...`) as a recorded drive: candump -L log
    /// encoded with the sensor DBC, truth.csv, drive.toml.
    Record {
        #[arg(long)]
        drive: String,
        /// The sensor DBC: `project:navecu_sensors.dbc` (embedded), `opendbc:NAME`, or a file (stored in
        /// drive.toml relative to the drive folder).
        #[arg(long, default_value = "project:navecu_sensors.dbc")]
        dbc: String,
        #[arg(long)]
        out: PathBuf,
        /// The comma2k19 source folder of the drive: its car's own CAN frames (vehicle_can.log, `can0`, the
        /// powertrain bus) go into the log as recorded, decoded with opendbc's toyota_2017.dbc, and GNSS_TIME
        /// gets the GPS time from the u-blox fixes' UTC.
        #[arg(long)]
        comma2k19_src: Option<PathBuf>,
    },
    /// Replay a recorded drive through navd (bus transport -> pipeline -> estimator -> output frames).
    Replay(cli_replay::ReplayArgs),
    /// The thesis's Tables 6.2/6.3 on the simulated thesis profile, every estimator (docs/thesis-table.md).
    ThesisTable(ThesisTableArgs),
}

#[derive(clap::Args, Debug)]
struct ThesisTableArgs {
    /// First seed of the simulated thesis drive.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of seeds (the table shows medians over them).
    #[arg(long, default_value_t = 5)]
    seeds: usize,
    /// Seeds for the slow particle filter `pf` (the first ones of the seeds).
    #[arg(long, default_value_t = 5)]
    pf_seeds: usize,
    /// Estimator names, comma separated, or `all` (= every estimator plus the `ukf-tr-rot` variant).
    #[arg(long, default_value = "all")]
    estimator: String,
    #[arg(long)]
    md: Option<PathBuf>,
    #[arg(long)]
    json: Option<PathBuf>,
}

fn thesis_table(a: &ThesisTableArgs) -> Result<()> {
    let t0 = Instant::now();
    let cfg = bench::thesis::TableConfig {
        first_seed: a.seed,
        seeds: a.seeds,
        slow_seeds: a.pf_seeds,
        slow: estimators::SLOW.iter().map(|s| s.to_string()).collect(),
        windows: bench::thesis::WINDOWS.to_vec(),
        estimators: {
            let mut v = estimators::by_names(&a.estimator)?;
            if a.estimator.trim() == "all" {
                v.retain(|f| !bench::thesis::NOT_IN_TABLE.contains(&f.name()));
                v.extend(bench::thesis::variants()?);
            }
            v
        },
    };
    let t = bench::thesis::run(&cfg)?;
    let md = bench::thesis::markdown(&t);
    println!("{md}");
    eprintln!("thesis table: {} seed(s) in {:.1} s", a.seeds, t0.elapsed().as_secs_f64());
    if let Some(p) = &a.md {
        std::fs::write(p, &md).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.json {
        std::fs::write(p, serde_json::to_string_pretty(&t)? + "\n").with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

fn parse_window(s: &str) -> std::result::Result<Window, String> {
    let (a, b) = s.split_once(':').ok_or("expected START:END")?;
    let start_s: f64 = a.parse().map_err(|_| "bad START")?;
    let end_s: f64 = b.parse().map_err(|_| "bad END")?;
    if end_s <= start_s {
        return Err("END must be after START".into());
    }
    Ok(Window { start_s, end_s })
}

fn profile(p: ProfileName) -> Profile {
    match p {
        ProfileName::Thesis => Profile::thesis(),
        ProfileName::Default => Profile::default_drive(),
    }
}

/// A spinner for a long step without a count (import, record); drawn only on a terminal.
fn spinner(msg: &str) -> indicatif::ProgressBar {
    let b = indicatif::ProgressBar::new_spinner();
    b.set_style(indicatif::ProgressStyle::with_template("{spinner} {msg} {elapsed}").unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()));
    b.set_message(msg.to_string());
    b.enable_steady_tick(std::time::Duration::from_millis(120));
    b
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.cmd {
        None => cli_eval::eval(&EvalArgs { estimator: "default".into(), ..EvalArgs::default() }),
        Some(Cmd::Eval(a)) => cli_eval::eval(&a),
        Some(Cmd::Ablation(a)) => cli_ablation::run(&a),
        Some(Cmd::Check(a)) => std::process::exit(i32::from(cli_check::run(&a))),
        Some(Cmd::ThesisTable(a)) => thesis_table(&a),
        Some(Cmd::Simulate { profile: p, seed, out, outage }) => {
            let mut cfg = SimConfig::default();
            cfg.gnss.outages = outage;
            let d = simulate(&profile(p), &cfg, seed);
            csv_io::write_drive(&d, &out)?;
            eprintln!("wrote {} ({} IMU, {} GNSS, {} truth samples)", out.display(), d.imu.len(), d.gnss.len(), d.truth.len());
            Ok(())
        }
        Some(Cmd::Record { drive, dbc, out, comma2k19_src }) => {
            let bar = spinner(&format!("reading {drive}"));
            let d = cli_check::load_checked(&drive, false)?;
            bar.set_message(format!("encoding and writing {}", out.display()));
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let dbc = cosim::drive::dbc_ref::portable_ref(&dbc, &out)?;
            let (vehicle, gps, gnss_gps) = match &comma2k19_src {
                Some(src) => {
                    let vs = import_comma::vehicle_source(src)?;
                    let bus = recorded::VehicleBus::toyota_rav4();
                    (Some(recorded::VehicleFrames { bus, frames: vs.frames }), vs.gps_time_offset_s, Some(vs.gnss_gps_time_s))
                }
                None => (None, None, None),
            };
            let n_vehicle = vehicle.as_ref().map_or(0, |v| v.frames.len());
            recorded::write_recorded_with(&d, &out, &recorded::RecordOptions { dbc, vehicle, gps_time_offset_s: gps, gnss_gps_time_s: gnss_gps })?;
            bar.finish_and_clear();
            eprintln!("wrote recorded drive {} ({n_vehicle} vehicle frames as recorded)", out.display());
            Ok(())
        }
        Some(Cmd::Replay(a)) => cli_replay::replay(&a, |s| cli_check::load_checked(s, false)),
        Some(Cmd::Import { from, src, out, strict, comma_gyro }) => {
            let bar = spinner(&format!("importing {}", src.display()));
            let gyro = if comma_gyro == CommaGyro::Uncal { import_comma::GyroFile::Uncalibrated } else { import_comma::GyroFile::Calibrated };
            let mut d = match from {
                Source::Comma2k19 => import_comma::import_with(&src, gyro)?,
                Source::Rtklibexplorer => import_rtk::import(&src)?,
            };
            bar.suspend(|| cli_check::check_in_memory(&format!("import of {}", src.display()), &mut d, strict))?;
            bar.set_message(format!("writing {}", out.display()));
            csv_io::write_drive(&d, &out)?;
            bar.finish_and_clear();
            eprintln!("wrote {} ({} IMU, {} GNSS, {} truth samples)", out.display(), d.imu.len(), d.gnss.len(), d.truth.len());
            Ok(())
        }
    }
}
