//! Builds `navecu_filter.fmu` (FMI 2.0) and `navecu_filter_fmi3.fmu` (FMI 3.0, the same library):
//! `cargo run -p fmi-filter --bin build-filter-fmu -- --out DIR [--lib SO]`.

fn main() -> anyhow::Result<()> {
    for f in fmi_export::package::build_command("fmi_filter", &fmi_filter::vars::INFO, fmi_filter::vars::VARS)? {
        println!("{}", f.display());
    }
    Ok(())
}
