//! Writes the filter FMU's input CSV for a drive (for `fmpy simulate --input-file`):
//! `cargo run -p fmi-import --bin filter-inputs -- --drive sim:default:1 --out inputs.csv`
//! (`sim:default:SEED` = the simulator's default drive, `comma:DIR` = a comma2k19 drive folder such as
//! ../shared/drives/comma2k19-rav4-seg40, else a drive folder in the project's CSV format).

use anyhow::{Context, bail};
use clap::Parser;
use fmi_import::filter_io::{filter_stream, write_input_csv};
use std::path::PathBuf;

#[derive(Debug, Parser)]
struct Args {
    /// sim:default:SEED, comma:DIR or a drive folder.
    #[arg(long, default_value = "sim:default:1")]
    drive: String,
    #[arg(long)]
    out: PathBuf,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let d = fmi_import::filter_io::load_drive(&a.drive)?;
    let stream = filter_stream(&d);
    if stream.is_empty() {
        bail!("{}: no samples", a.drive);
    }
    write_input_csv(&stream, &a.out).with_context(|| format!("writing {}", a.out.display()))?;
    let last = stream.last().map_or(0, |s| s.t_ns());
    println!("{}: {} samples over {:.3} s", a.out.display(), stream.len(), last as f64 * 1e-9);
    Ok(())
}
