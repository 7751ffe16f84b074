//! `events_eval`: scores the vehicle event detector on drives against labels from their reference
//! trajectory (`cosim::events_eval`, docs/events.md); prints one Markdown table.
//!
//! Usage: `cargo run -p cosim --bin events_eval -- --drive /tmp/ev-rtk --drive /tmp/ev-comma`, and on
//! simulated drives with scripted engine, door, occupant, impact and pothole events
//! (`cosim::events_eval::sim`): `cargo run -p cosim --bin events_eval -- --sim 1,2,3,4,5,6` (add
//! `--cabin` for the cabin rule's features of each scripted door slam and occupant).
#![allow(clippy::print_stdout)]

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;
use cosim::drive::csv_io::read_drive;
use cosim::events_eval::{KINDS, detect, drive_samples, label, ratio, run_detector, scaled, score};
use ecu::events::EventKind;

#[derive(Parser, Debug)]
#[command(
    about = "Score the vehicle event detector on drives against labels from their reference trajectory"
)]
struct Args {
    /// A generic CSV drive folder (`cosim import` writes one); repeat for several.
    #[arg(long, required_unless_present = "sim")]
    drive: Vec<PathBuf>,
    /// Seeds of simulated drives with scripted events (comma separated: `--sim 1,2,3`): scores engine
    /// on/off, doors, occupants and impacts against the script, with the confusions (potholes or door
    /// slams reported as impacts, engine-offs while the engine runs).
    #[arg(long, value_delimiter = ',')]
    sim: Vec<u64>,
    /// Also score with the harsh thresholds scaled by this factor (0.5: half the published defaults),
    /// for drives too gentle to have a harsh event at the defaults.
    #[arg(long, default_value_t = 0.5)]
    scale: f64,
    /// Also list every record of the detector (default thresholds) on stderr, in words and units.
    #[arg(long)]
    list: bool,
    /// With --sim: also print the cabin rule's features for each scripted door slam and occupant
    /// (the residual, each judged transient's length, peak and attitude step).
    #[arg(long)]
    cabin: bool,
    /// With --sim: the cabin transient threshold, m/s^2 (default: `[events.cabin] threshold_mps2`'s
    /// default), to see what another level does on the simulated drives.
    #[arg(long)]
    cabin_threshold_mps2: Option<f64>,
    /// Turn the cabin detector's attitude-step rule off (`[events.cabin] step_rule = false`: the
    /// transient rule alone), to compare with and without it on the same drives.
    #[arg(long)]
    no_cabin_step: bool,
}

fn main() -> Result<()> {
    let args = Args::parse();
    anyhow::ensure!(
        args.scale.is_finite() && args.scale > 0.0,
        "--scale must be > 0"
    );
    let step = |mut c: ecu::events::EventsConfig| {
        c.cabin.step_rule = !args.no_cabin_step;
        c
    };
    if !args.sim.is_empty() {
        let mut cfg = step(ecu::events::EventsConfig::default());
        if let Some(t) = args.cabin_threshold_mps2 {
            cfg.cabin.threshold_mps2 = t;
        }
        let rep = cosim::events_eval::sim::evaluate(&args.sim, cfg)?;
        print!("{}", rep.markdown());
        if args.cabin {
            let rows = cosim::events_eval::cabin::cabin_features(&args.sim, cfg)?;
            print!("\n{}", cosim::events_eval::cabin::cabin_markdown(&rows, &cfg));
        }
        if args.drive.is_empty() {
            return Ok(());
        }
        println!();
    }
    println!(
        "| drive | harsh thresholds | event | labels | detections | matched | precision | recall | mean start error | mean end error |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for dir in &args.drive {
        let d = read_drive(dir).with_context(|| format!("reading the drive {}", dir.display()))?;
        let samples = drive_samples(&d);
        if args.list {
            let run = run_detector(&samples, step(scaled(1.0)))?;
            for e in &run.events {
                eprintln!("{}: {}", d.meta.name, navd::events::describe(e));
            }
            if let Some((rms, hz)) = run.stopped_vibration {
                eprintln!(
                    "{}: vibration at the last standstill {rms:.3} m/s^2 RMS at {hz:.1} Hz",
                    d.meta.name
                );
            }
        }
        let mut engine_off = 0;
        for s in [1.0, args.scale] {
            let cfg = step(scaled(s));
            let (det, off) = detect(&samples, cfg)?;
            engine_off = engine_off.max(off);
            let lab = label(&d.truth, cfg)?;
            let set = format!(
                "{:.2}/{:.2}/{:.2} m/s^2",
                cfg.harsh.acceleration_mps2, cfg.harsh.braking_mps2, cfg.harsh.cornering_mps2
            );
            for k in KINDS {
                let sc = score(k, &det, &lab);
                let m = sc.matched.max(1) as f64;
                let end = if k == EventKind::Trip || sc.matched == 0 {
                    "-".into()
                } else {
                    format!("{:.2} s", sc.end_err_s / m)
                };
                let start = if sc.matched == 0 {
                    "-".into()
                } else {
                    format!("{:.2} s", sc.start_err_s / m)
                };
                let name = if k == EventKind::Trip {
                    "trip start"
                } else {
                    k.name()
                };
                println!(
                    "| {} | {set} | {name} | {} | {} | {} | {} | {} | {start} | {end} |",
                    d.meta.name,
                    sc.labels,
                    sc.detections,
                    sc.matched,
                    ratio(sc.matched, sc.detections),
                    ratio(sc.matched, sc.labels)
                );
            }
        }
        println!(
            "| {} | - | engine off (the engine runs throughout: must be 0) | - | {engine_off} | - | - | - | - | - |",
            d.meta.name
        );
    }
    Ok(())
}
