//! Builds `navecu_filter.fmu` (FMI 2.0) and `navecu_filter_fmi3.fmu` (FMI 3.0, the same library):
//! `cargo run -p fmi-filter --bin build-filter-fmu -- --out DIR`.

use anyhow::Context;
use clap::Parser;
use fmi_export::package::{sibling_cdylib, write_fmus};
use std::path::PathBuf;

/// Output directory and optional library path.
#[derive(Debug, Parser)]
struct Args {
    /// Output directory (created).
    #[arg(long)]
    out: PathBuf,
    /// The shared library to pack (default: libfmi_filter.so next to this binary).
    #[arg(long)]
    lib: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let so = match a.lib {
        Some(p) => p,
        None => sibling_cdylib("fmi_filter").context("libfmi_filter.so not found next to build-filter-fmu; pass --lib")?,
    };
    for f in write_fmus(&a.out, &so, &fmi_filter::vars::INFO, fmi_filter::vars::VARS)? {
        println!("{}", f.display());
    }
    Ok(())
}
