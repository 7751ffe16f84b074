//! Builds `navecu_plant.fmu` (FMI 2.0) and `navecu_plant_fmi3.fmu` (FMI 3.0, the same library):
//! `cargo run -p fmi-plant --bin build-fmu -- --out DIR`.
//! Cargo builds the crate's cdylib together with this binary, in the same target directory.

use anyhow::Context;
use clap::Parser;
use std::path::PathBuf;

#[derive(Debug, Parser)]
struct Args {
    /// Output directory (created).
    #[arg(long)]
    out: PathBuf,
    /// The shared library to pack (default: libfmi_plant.so next to this binary).
    #[arg(long)]
    lib: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let so = match a.lib {
        Some(p) => p,
        None => fmi_plant::package::sibling_cdylib("fmi_plant").context("libfmi_plant.so not found next to build-fmu; pass --lib")?,
    };
    for f in fmi_plant::package::write_fmus(&a.out, &so, &fmi_plant::vars::INFO, fmi_plant::vars::VARS)? {
        println!("{}", f.display());
    }
    Ok(())
}
