//! Builds `navecu_filter.fmu` (FMI 2.0) and `navecu_filter_fmi3.fmu` (FMI 3.0, the same library):
//! `cargo run -p fmi-filter --bin build-fmu -- --out DIR`.

use anyhow::Context;
use clap::Parser;
use fmi_export::package::{PLATFORM_FMI2, PLATFORM_FMI3, pack_fmu, sibling_cdylib};
use std::path::PathBuf;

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
        None => sibling_cdylib("fmi_filter").context("libfmi_filter.so not found next to build-fmu; pass --lib")?,
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let id = fmi_filter::vars::MODEL_IDENTIFIER;
    let fmu = a.out.join(format!("{id}.fmu"));
    pack_fmu(&fmu, PLATFORM_FMI2, id, &fmi_filter::xml::model_description(), &so)?;
    println!("{}", fmu.display());
    let fmu3 = a.out.join(format!("{id}_fmi3.fmu"));
    pack_fmu(&fmu3, PLATFORM_FMI3, id, &fmi_filter::xml::model_description_fmi3(), &so)?;
    println!("{}", fmu3.display());
    Ok(())
}
