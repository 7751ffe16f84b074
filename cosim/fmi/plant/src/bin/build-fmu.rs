//! Builds `navecu_plant.fmu` (FMI 2.0) and `navecu_plant_fmi3.fmu` (FMI 3.0, the same library):
//! `cargo run -p fmi-plant --bin build-fmu -- --out DIR`.
//! Cargo builds the crate's cdylib together with this binary, in the same target directory.

use anyhow::Context;
use clap::Parser;
use fmi_plant::package::{PLATFORM_FMI2, PLATFORM_FMI3, pack_fmu};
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
        None => fmi_plant::package::sibling_cdylib("fmi_plant")
            .context("libfmi_plant.so not found next to build-fmu; pass --lib")?,
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let id = fmi_plant::vars::MODEL_IDENTIFIER;
    let xml = fmi_plant::xml::model_description();
    std::fs::write(a.out.join("modelDescription.xml"), &xml)?;
    let fmu = a.out.join(format!("{id}.fmu"));
    pack_fmu(&fmu, PLATFORM_FMI2, id, &xml, &so)?;
    println!("{}", fmu.display());
    let fmu3 = a.out.join(format!("{id}_fmi3.fmu"));
    pack_fmu(&fmu3, PLATFORM_FMI3, id, &fmi_plant::xml::model_description_fmi3(), &so)?;
    println!("{}", fmu3.display());
    Ok(())
}
