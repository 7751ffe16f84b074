//! Builds `navecu_plant.fmu` (FMI 2.0) and `navecu_plant_fmi3.fmu` (FMI 3.0, the same library):
//! `cargo run -p fmi-plant --bin build-fmu -- --out DIR [--lib SO]`.
//! Cargo builds the crate's cdylib together with this binary, in the same target directory.

fn main() -> anyhow::Result<()> {
    for f in fmi_export::package::build_command("fmi_plant", &fmi_plant::vars::INFO, fmi_plant::vars::VARS)? {
        println!("{}", f.display());
    }
    Ok(())
}
