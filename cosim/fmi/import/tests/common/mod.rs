//! Builds the project's plant FMU into a temporary folder for the tests (from the fmi-plant cdylib that
//! cargo builds with the dev-dependency, and its generated modelDescription.xml).
#![allow(clippy::unwrap_used, clippy::expect_used, dead_code)]

use std::path::{Path, PathBuf};

pub fn plant_so() -> PathBuf {
    fmi_export::package::sibling_cdylib("fmi_plant").expect("libfmi_plant.so not found near the test binary")
}

/// The filter FMU (FMI 2.0) from the fmi-filter cdylib cargo builds with this crate.
pub fn build_filter_fmu(dir: &Path) -> PathBuf {
    let fmu = dir.join("navecu_filter.fmu");
    let so = fmi_export::package::sibling_cdylib("fmi_filter").expect("libfmi_filter.so not found near the test binary");
    let id = fmi_filter::vars::MODEL_IDENTIFIER;
    fmi_export::package::pack_fmu(&fmu, fmi_export::package::PLATFORM_FMI2, id, &fmi_filter::xml::model_description(), &so)
        .unwrap();
    fmu
}

pub fn build_plant_fmu(dir: &Path) -> PathBuf {
    let fmu = dir.join("navecu_plant.fmu");
    let id = fmi_plant::vars::MODEL_IDENTIFIER;
    fmi_plant::package::pack_fmu(&fmu, fmi_plant::package::PLATFORM_FMI2, id, &fmi_plant::xml::model_description(), &plant_so())
        .unwrap();
    fmu
}

pub fn build_plant_fmu3(dir: &Path) -> PathBuf {
    let fmu = dir.join("navecu_plant_fmi3.fmu");
    let id = fmi_plant::vars::MODEL_IDENTIFIER;
    let xml = fmi_plant::xml::model_description_fmi3();
    fmi_plant::package::pack_fmu(&fmu, fmi_plant::package::PLATFORM_FMI3, id, &xml, &plant_so()).unwrap();
    fmu
}

pub fn config() -> fmi_import::master::MasterConfig {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/plant_200s.toml");
    fmi_import::master::MasterConfig::from_file(&p).unwrap()
}
