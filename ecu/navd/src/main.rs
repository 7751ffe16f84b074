//! `navd`: the navigation ECU service.
//!
//! - `navd replay` replays a candump log through the same pipeline the service runs (codec -> samples ->
//!   estimator -> estimates) as fast as possible on the log's own clock and prints a summary; with no
//!   arguments it replays the project's embedded demo drive.
//! - `navd check-config --config FILE` loads and validates a configuration and its DBC files.

use std::io::BufRead;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use dbc::candump::Reader;
use ecu::estimate::Estimate;
use ecu::estimator::Rejection;
use frames::dbc_text::{DEMO_LOG, SENSOR_DBC as DEMO_DBC};
use navd::config::{Config, TransportConfig};
use navd::pipeline::{Pipeline, SAMPLE_NAMES};

/// The estimator names `--estimator` takes (from the core's registry, so `--help` lists them all).
fn estimator_names() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(ecu::EstimatorKind::ALL.iter().map(|k| clap::builder::PossibleValue::new(k.as_str())))
}

mod live;
mod replay_summary;

const DEMO_CONFIG: &str = include_str!("../config/demo.toml");

#[derive(Parser, Debug)]
#[command(name = "navd", version, about = "Navigation ECU service: IMU + wheels + GNSS + magnetometer from CAN")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Replay a candump -L log through the pipeline and print a summary (no arguments: the embedded demo).
    Replay {
        /// The candump -L log (default: the embedded demo drive).
        #[arg(long)]
        drive: Option<PathBuf>,
        /// The configuration (default: the embedded demo configuration).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Override the configured estimator.
        #[arg(long, value_parser = estimator_names())]
        estimator: Option<String>,
        /// Estimate output rate, Hz.
        #[arg(long, default_value_t = 10.0)]
        output_hz: f64,
        /// Write every emitted estimate as CSV here.
        #[arg(long)]
        estimates_csv: Option<PathBuf>,
        /// Write the output frames (navecu_output.dbc) as a candump -L log here, on interface can2.
        #[arg(long)]
        frames_out: Option<PathBuf>,
        /// Look every DBC of the configuration up by its file name in DIR (e.g. dbc/data of the source
        /// tree) instead of its configured folder, such as /usr/share/navd/dbc of the installed package.
        #[arg(long, value_name = "DIR")]
        dbc_dir: Option<PathBuf>,
    },
    /// Run the service: read the configured buses, write the output frames, until SIGTERM or SIGINT (exit
    /// 0) or another stop signal (state saved, exit 128 + its number); SIGHUP is ignored.
    Run {
        /// The configuration file.
        #[arg(long)]
        config: PathBuf,
        /// Log as JSON lines (for a log shipper) instead of text.
        #[arg(long, conflicts_with = "log_journald")]
        log_json: bool,
        /// Log to journald natively (every field a journal field, NAVD_ prefixed); falls back to stderr
        /// when the journal socket is not there.
        #[arg(long)]
        log_journald: bool,
    },
    /// Load and validate a configuration and its DBC files.
    CheckConfig {
        /// The configuration file.
        #[arg(long)]
        config: PathBuf,
        /// Check before installing: look every DBC up by its file name in DIR (e.g. dbc/data of the source
        /// tree) instead of its configured folder (/usr/share/navd/dbc once installed), and do not require
        /// the [persist] state directory, which the package creates (a line says it was not checked).
        #[arg(long, value_name = "DIR")]
        dbc_dir: Option<PathBuf>,
    },
}

fn main() -> Result<std::process::ExitCode> {
    // `navd replay | head` closes the pipe early: that is not an error (as in dbc's CLI).
    match run(Cli::parse()) {
        Err(e) if e.chain().any(|c| c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)) => {
            Ok(std::process::ExitCode::SUCCESS)
        }
        r => r,
    }
}

fn run(cli: Cli) -> Result<std::process::ExitCode> {
    match cli.cmd {
        Cmd::Run { config, log_json, log_journald } => {
            init_logging(log_json, log_journald);
            let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
            // 0 after SIGTERM or SIGINT, 128 + the signal number after any other stop signal.
            rt.block_on(live::run(&config)).map(std::process::ExitCode::from)
        }
        Cmd::CheckConfig { config, dbc_dir } => {
            let cfg = match &dbc_dir {
                None => Config::load(&config)?,
                Some(dir) => {
                    let mut cfg = Config::load_without_state(&config)?;
                    cfg.use_dbc_dir(dir)?;
                    cfg
                }
            };
            let dbs = cfg.load_databases()?;
            Pipeline::with_databases(&cfg, dbs, 10.0)?;
            let buses = if cfg.bus.len() == 1 { "1 bus".to_string() } else { format!("{} buses", cfg.bus.len()) };
            println!("{}: ok ({buses}, estimator {})", config.display(), cfg.estimator);
            if let Some(n) = &cfg.outputs.nmea {
                println!("{}", n.describe());
            }
            if let Some(v) = &cfg.vss {
                v.check_token()?;
                println!("{}", v.describe());
            }
            if let (Some(dir), Some(p)) = (&dbc_dir, &cfg.persist) {
                println!("DBC files taken from {}; state file {} not checked (before installing)", dir.display(), p.path.display());
            }
            Ok(std::process::ExitCode::SUCCESS)
        }
        Cmd::Replay { drive, config, estimator, output_hz, estimates_csv, frames_out, dbc_dir } => {
            let (mut cfg, dbs) = match &config {
                Some(p) => {
                    // replay never reads or writes the state file: its directory need not exist here
                    let mut cfg = Config::load_without_state(p)?;
                    if let Some(dir) = &dbc_dir {
                        cfg.use_dbc_dir(dir)?;
                    }
                    let dbs = cfg.load_databases()?;
                    (cfg, dbs)
                }
                None => {
                    let cfg = Config::from_toml(DEMO_CONFIG, std::path::Path::new("."))?;
                    let db = dbc::load::load_str(DEMO_DBC, "navecu_sensors.dbc (embedded)")?;
                    (cfg, vec![db])
                }
            };
            if let Some(name) = estimator {
                cfg.estimator = name.parse().map_err(|e| anyhow::anyhow!("--estimator {name}: {e}"))?;
            }
            let reader: Box<dyn BufRead> = match &drive {
                Some(p) => Box::new(std::io::BufReader::new(
                    std::fs::File::open(p).with_context(|| format!("opening {}", p.display()))?,
                )),
                None => Box::new(DEMO_LOG.as_bytes()),
            };
            let name = drive.as_ref().map_or("embedded demo drive".to_owned(), |p| p.display().to_string());
            replay(&cfg, dbs, reader, &name, output_hz, estimates_csv, frames_out).map(|()| std::process::ExitCode::SUCCESS)
        }
    }
}

/// Tracing to journald (native protocol, fields kept), or to stderr as text or JSON lines.
fn init_logging(json: bool, journald: bool) {
    use tracing_subscriber::prelude::*;
    let filter = || tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into());
    if journald {
        match tracing_journald::layer() {
            Ok(j) => {
                let j = j.with_syslog_identifier("navd".into()).with_field_prefix(Some("NAVD".into()));
                tracing_subscriber::registry().with(filter()).with(j).init();
                return;
            }
            Err(e) => eprintln!("navd: journald is not reachable ({e}); logging to stderr"),
        }
    }
    use std::io::IsTerminal;
    // Colours only on a terminal: journald (via stderr) and log files get plain text.
    let b = tracing_subscriber::fmt().with_env_filter(filter()).with_writer(std::io::stderr).with_ansi(std::io::stderr().is_terminal());
    if json { b.json().init() } else { b.init() }
}

fn replay(
    cfg: &Config,
    dbs: Vec<dbc::model::Database>,
    input: Box<dyn BufRead>,
    name: &str,
    output_hz: f64,
    csv: Option<PathBuf>,
    frames: Option<PathBuf>,
) -> Result<()> {
    let ifaces: Vec<Option<String>> = cfg
        .bus
        .iter()
        .map(|b| match &b.transport {
            TransportConfig::Replay { log_iface } => Some(log_iface.clone()),
            // a recording made on the ECU (hil record, candump -L) names the frames by its interfaces
            TransportConfig::Socketcan { iface } => Some(iface.clone()),
            TransportConfig::Cannelloni { .. } => None,
        })
        .collect();
    if ifaces.iter().all(Option::is_none) {
        bail!("no bus reads a log interface (transport = {{ kind = \"replay\", log_iface = \"can0\" }}, or a socketcan bus's iface)");
    }
    let mut pipe = Pipeline::with_databases(cfg, dbs, output_hz)?;
    let mut reader = Reader::new(input, name).skip_bad_lines(true);
    let mut csv_out = match &csv {
        Some(p) => {
            let mut f = std::io::BufWriter::new(std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?);
            use std::io::Write;
            writeln!(f, "t_s,mode,lat_deg,lon_deg,vn_mps,ve_mps,speed_mps,heading_deg,distance_m,speed_std_mps")?;
            Some(f)
        }
        None => None,
    };
    let (mut other_iface, mut first_t, mut last_t) = (0u64, None, 0i64);
    let mut last: Option<Estimate> = None;
    let mut last_health = None;
    let mut modes = replay_summary::ModeTimes::default();
    let mut events = replay_summary::EventList::default();
    let mut frames_out = match &frames {
        Some(p) => Some(std::io::BufWriter::new(std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?)),
        None => None,
    };
    let mut io_err = None;
    // Output frames by message group: NAV_CALIB (1 Hz and on change) and the event records' frames.
    let (mut calib_frames, mut event_frames) = (0u64, 0u64);
    while let Some(rec) = reader.next_record() {
        let rec = rec?;
        let Some(bus) = ifaces.iter().position(|i| i.as_deref() == Some(rec.iface)) else {
            other_iface += 1;
            continue;
        };
        first_t.get_or_insert(rec.t_ns);
        last_t = rec.t_ns;
        pipe.on_frame(bus, rec.t_ns, &rec.frame, &mut |ep: &navd::pipeline::Epoch| {
            let e = &ep.estimate;
            if replay_summary::has_state(e) {
                modes.push(ep.t_ns, &e.mode);
            }
            for (ev, _) in ep.events.iter() {
                events.push(ev);
            }
            calib_frames += u64::from(ep.calibration_frame.is_some());
            event_frames += 2 * ep.events.len() as u64;
            if let Some(w) = &mut frames_out {
                for f in ep.all_frames() {
                    if let Err(err) = dbc::candump::write_record(w, ep.t_ns, "can2", f) {
                        io_err.get_or_insert(err);
                    }
                }
            }
            if let Some(f) = csv_out.as_mut().filter(|_| replay_summary::has_state(e)) {
                use std::io::Write;
                let (lat, lon) = e.lat_lon_alt.map_or((f64::NAN, f64::NAN), |p| (p.lat_rad.to_degrees(), p.lon_rad.to_degrees()));
                let r = writeln!(
                    f,
                    "{:.6},{},{lat:.9},{lon:.9},{:.4},{:.4},{:.4},{:.3},{:.3},{:.4}",
                    ecu::time::ns_to_s(e.t_ns),
                    e.mode.name(),
                    e.vel_ned_mps[0],
                    e.vel_ned_mps[1],
                    e.speed_mps,
                    e.heading_rad.to_degrees(),
                    e.distance_m,
                    e.std.speed_mps
                );
                if let Err(err) = r {
                    io_err.get_or_insert(err);
                }
            }
            last = Some(*e);
            last_health = Some(ep.health);
        });
    }
    if let Some(e) = io_err {
        return Err(e).context("writing the estimates CSV");
    }
    if let Some(mut f) = frames_out {
        use std::io::Write;
        f.flush()?;
    }
    if let Some(mut f) = csv_out {
        use std::io::Write;
        f.flush()?;
    }
    let c = pipe.counters;
    let dur = first_t.map_or(0.0, |t| ecu::time::ns_to_s(last_t - t));
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    writeln!(out, "navd replay: {name}, estimator {}, {dur:.1} s of log", pipe.estimator().name())?;
    writeln!(out)?;
    writeln!(out, "| frames | on other interfaces | unknown id | decode errors | bad lines | estimates |")?;
    writeln!(out, "|---|---|---|---|---|---|")?;
    writeln!(out, "| {} | {other_iface} | {} | {} | {} | {} |", c.frames, c.unknown_id, c.decode_errors, reader.bad_lines(), c.estimates)?;
    writeln!(out)?;
    writeln!(out, "| input | samples | ")?;
    writeln!(out, "|---|---|")?;
    for (n, k) in SAMPLE_NAMES.iter().zip(c.samples) {
        writeln!(out, "| {n} | {k} |")?;
    }
    let m = pipe.map_counters();
    writeln!(out, "| (imu halves unpaired) | {} |", m.imu_unpaired)?;
    writeln!(out, "| (gnss epochs incomplete) | {} |", m.gnss_incomplete)?;
    writeln!(out)?;
    writeln!(out, "| rejected because | samples |")?;
    writeln!(out, "|---|---|")?;
    for (r, k) in Rejection::ALL.iter().zip(c.rejected) {
        writeln!(out, "| {r} | {k} |")?;
    }
    if let Some(h) = last_health {
        writeln!(out)?;
        writeln!(out, "| input health at the end | state | went bad |")?;
        writeln!(out, "|---|---|---|")?;
        let tr = pipe.health_transitions();
        for s in ecu::sample::Stream::ALL {
            let k = s as usize;
            writeln!(out, "| {s} | {} | {} times |", navd::output::health_word(h[k]), tr[k])?;
        }
    }
    writeln!(out)?;
    write!(out, "{}", replay_summary::output_table(c.estimates, calib_frames, event_frames, pipe.estimator().calibration_status()))?;
    if modes.total_s() > 0.0 {
        writeln!(out)?;
        write!(out, "{}", modes.table())?;
    }
    let event_table = events.table(pipe.event_stats().as_ref());
    if !event_table.is_empty() {
        writeln!(out)?;
        write!(out, "{event_table}")?;
    }
    let to_vehicle = cfg.inputs.imu.as_ref().map(|i| i.to_vehicle);
    let warnings = replay_summary::warnings(pipe.estimator().still_force_anomaly(), to_vehicle, &modes);
    if !warnings.is_empty() {
        writeln!(out)?;
        for w in &warnings {
            writeln!(out, "warning: {w}")?;
        }
    }
    if let Some(e) = last {
        writeln!(out)?;
        writeln!(out, "| final estimate | value |")?;
        writeln!(out, "|---|---|")?;
        writeln!(out, "| time | {:.3} s |", ecu::time::ns_to_s(e.t_ns))?;
        writeln!(out, "| mode | {} |", e.mode.name())?;
        if let Some(p) = e.lat_lon_alt {
            writeln!(out, "| position | {:.7} deg, {:.7} deg, {:.2} m |", p.lat_rad.to_degrees(), p.lon_rad.to_degrees(), p.alt_m)?;
        }
        writeln!(out, "| velocity N, E | {:.3}, {:.3} m/s |", e.vel_ned_mps[0], e.vel_ned_mps[1])?;
        writeln!(out, "| speed | {:.3} m/s ({:.2} km/h) +- {:.3} m/s |", e.speed_mps, e.speed_mps * 3.6, e.std.speed_mps)?;
        writeln!(out, "| heading | {:.2} deg |", e.heading_rad.to_degrees())?;
        writeln!(out, "| distance | {:.2} m +- {:.2} m |", e.distance_m, e.std.distance_m)?;
    }
    Ok(())
}
