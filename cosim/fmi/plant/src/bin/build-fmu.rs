//! Builds `navecu_plant.fmu`: `cargo run -p fmi-plant --bin build-fmu -- --out DIR`.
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
        None => fmi_plant::package::sibling_cdylib("fmi_plant")
            .context("libfmi_plant.so not found next to build-fmu; pass --lib")?,
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let id = fmi_plant::vars::MODEL_IDENTIFIER;
    let fmu = a.out.join(format!("{id}.fmu"));
    let xml = fmi_plant::xml::model_description();
    std::fs::write(a.out.join("modelDescription.xml"), &xml)?;
    fmi_plant::package::pack_fmu(&fmu, id, &xml, &so)?;
    println!("{}", fmu.display());
    Ok(())
}
