//! `cosim replay` and the fault flags shared with `cosim eval`.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};

use cosim::drive::recorded;
use cosim::replay::faults::{self, Faults};
use cosim::replay::output::OutputDecoder;
use cosim::replay::realtime::{RealTransport, run_realtime};
use cosim::replay::{ReplayOptions, prepare_owned, run_virtual, summary};

/// Fault injection (seeded, deterministic); times are seconds from the first frame of the log.
#[derive(clap::Args, Debug, Default, Clone)]
pub struct FaultArgs {
    /// A fault file (TOML: seed, [[drop]], [[gnss_outage]], [[corrupt]], [[clock]]); flags add to it.
    #[arg(long)]
    pub faults: Option<PathBuf>,
    /// Seed of the fault draws (overrides the file's).
    #[arg(long)]
    pub fault_seed: Option<u64>,
    /// Drop a stream in a window: STREAM:START:END (imu, gnss, wheels, yaw-rate, speed, mag, vehicle-bus, all).
    #[arg(long, value_parser = faults::parse_drop)]
    pub drop: Vec<faults::Drop>,
    /// No GNSS frame in START:END.
    #[arg(long, value_parser = faults::parse_outage)]
    pub gnss_outage: Vec<faults::Drop>,
    /// Corrupt frames of a stream: STREAM:KIND:RATE (KIND bit-flip, wrong-dlc, garbage; RATE per frame).
    #[arg(long, value_parser = faults::parse_corrupt)]
    pub corrupt: Vec<faults::Corrupt>,
    /// Shift a stream's clock: STREAM:OFFSET_S[:DRIFT_PPM].
    #[arg(long, value_parser = faults::parse_clock)]
    pub clock: Vec<faults::Clock>,
}

impl FaultArgs {
    /// The file's faults plus the flags'.
    pub fn faults(&self) -> Result<Faults> {
        let mut f = match &self.faults {
            Some(p) => Faults::load(p)?,
            None => Faults::default(),
        };
        if let Some(s) = self.fault_seed {
            f.seed = s;
        }
        f.drop.extend(self.drop.iter().cloned());
        f.gnss_outage.extend(self.gnss_outage.iter().cloned());
        f.corrupt.extend(self.corrupt.iter().cloned());
        f.clock.extend(self.clock.iter().cloned());
        f.validate()?;
        Ok(f)
    }
}

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// A recorded drive folder (drive.toml, sensors.log, truth.csv), or a generic CSV folder / `sim:...`
    /// (encoded with the sensor DBC in memory first).
    #[arg(long)]
    pub drive: String,
    /// navd estimator (the core's registry: every name is listed below).
    #[arg(long, default_value = "ekf", value_parser = clap::builder::PossibleValuesParser::new(ecu::EstimatorKind::ALL.map(|k| k.as_str())))]
    pub estimator: String,
    /// Output epochs per second.
    #[arg(long, default_value_t = 10.0)]
    pub output_hz: f64,
    /// `memory` (virtual time, as fast as possible), `udp` (cannelloni over loopback, real time) or
    /// `socketcan` (real time on --iface).
    #[arg(long, default_value = "memory")]
    pub transport: String,
    /// SocketCAN interfaces, one per drive bus, comma separated (e.g. vcan0 or vcan0,vcan1).
    #[arg(long)]
    pub iface: Option<String>,
    /// Real-time runs: play this many times faster than recorded.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Write the decoded output frames (one row per epoch) as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the vehicle event records decoded from NAV_EVENT/NAV_EVENT_DETAIL (one row per record) as
    /// CSV here.
    #[arg(long)]
    pub events_csv: Option<PathBuf>,
    #[command(flatten)]
    pub faults: FaultArgs,
}

pub fn replay(a: &ReplayArgs, load_drive: impl Fn(&str) -> Result<cosim::drive::Drive>) -> Result<()> {
    let path = std::path::Path::new(&a.drive);
    let rec = if path.join("sensors.log").exists() {
        recorded::open_recorded(path).with_context(|| format!("opening recorded drive {}", a.drive))?
    } else {
        recorded::Recorded::from_drive(&load_drive(&a.drive)?)?
    };
    let opts = ReplayOptions { estimator: a.estimator.clone(), output_hz: a.output_hz, faults: a.faults.faults()? };
    let p = prepare_owned(rec, &opts)?;
    let (r, how) = match a.transport.as_str() {
        "memory" => (run_virtual(&p)?, "navd's in-memory bus (virtual time)".to_string()),
        "udp" => {
            eprintln!("replaying {:.1} s of log in real time / {} over cannelloni UDP (loopback)", p.log.duration_s(), a.speed);
            (run_realtime(&p, &RealTransport::Udp, a.speed)?, "cannelloni UDP (real time)".to_string())
        }
        "socketcan" => {
            let Some(i) = &a.iface else { bail!("--transport socketcan needs --iface (e.g. vcan0)") };
            let ifaces: Vec<String> = i.split(',').map(|s| s.trim().to_string()).collect();
            eprintln!("replaying {:.1} s of log in real time / {} on SocketCAN {ifaces:?}", p.log.duration_s(), a.speed);
            (run_realtime(&p, &RealTransport::SocketCan(ifaces.clone()), a.speed)?, format!("SocketCAN {}", ifaces.join(",")))
        }
        other => bail!("unknown transport {other:?} (memory, udp, socketcan)"),
    };
    println!("{}", summary(&p, &r, &how));
    let dec = OutputDecoder::new()?;
    let rows = dec.decode(&r.outputs);
    let bad = rows.iter().filter(|r| !r.crc_ok).count();
    println!("decoded {} output epochs ({} with a bad CRC) with navecu_output.dbc", rows.len(), bad);
    if let Some(p) = &a.csv {
        dec.write_csv(&rows, p)?;
        eprintln!("wrote {}", p.display());
    }
    if let Some(p) = &a.events_csv {
        r.events.write_csv(p)?;
        eprintln!("wrote {} ({} event records)", p.display(), r.events.records.len());
    }
    Ok(())
}
