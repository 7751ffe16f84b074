//! Every import failure is a clear error naming the file and, where relevant, the variable.
#![allow(clippy::unwrap_used, clippy::expect_used)]
mod common;

use fmi_import::{FmiError, Fmu};
use fmi_import::master::run_plant;
use std::io::Write;

fn zip_with(path: &std::path::Path, entries: &[(&str, &[u8])]) {
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, data) in entries {
        z.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
        z.write_all(data).unwrap();
    }
    z.finish().unwrap();
}

#[test]
fn missing_fmu() {
    let e = Fmu::load(std::path::Path::new("/nonexistent/plant.fmu")).unwrap_err();
    assert!(matches!(e, FmiError::MissingFile { .. }));
    assert!(e.to_string().contains("/nonexistent/plant.fmu"), "{e}");
}

#[test]
fn corrupt_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("garbage.fmu");
    std::fs::write(&p, b"this is not a zip").unwrap();
    let e = Fmu::load(&p).unwrap_err();
    assert!(matches!(e, FmiError::Corrupt { .. }), "{e}");
    assert!(e.to_string().contains("garbage.fmu") && e.to_string().contains("not a zip"), "{e}");

    let p = dir.path().join("noxml.fmu");
    zip_with(&p, &[("readme.txt", b"x")]);
    let e = Fmu::load(&p).unwrap_err();
    assert!(e.to_string().contains("noxml.fmu") && e.to_string().contains("modelDescription.xml"), "{e}");

    let p = dir.path().join("badxml.fmu");
    zip_with(&p, &[("modelDescription.xml", b"<fmiModelDescription fmiVersion=\"2.0\">")]);
    let e = Fmu::load(&p).unwrap_err();
    assert!(e.to_string().contains("badxml.fmu") && e.to_string().contains("guid"), "{e}");
}

#[test]
fn absent_platform_binary() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nobin.fmu");
    let xml = fmi_plant::xml::model_description();
    zip_with(&p, &[("modelDescription.xml", xml.as_bytes()), ("binaries/win64/navecu_plant.dll", b"MZ")]);
    let e = Fmu::load(&p).unwrap_err();
    assert!(matches!(e, FmiError::MissingBinary { .. }), "{e}");
    let s = e.to_string();
    assert!(s.contains("nobin.fmu") && s.contains("binaries/linux64/navecu_plant.so"), "{s}");

    // a platform binary that is not a loadable library
    let p = dir.path().join("badbin.fmu");
    zip_with(&p, &[("modelDescription.xml", xml.as_bytes()), ("binaries/linux64/navecu_plant.so", b"nope")]);
    let e = Fmu::load(&p).unwrap_err();
    assert!(matches!(e, FmiError::Library { .. }), "{e}");
    assert!(e.to_string().contains("badbin.fmu"), "{e}");
}

#[test]
fn missing_variable() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::load(&common::build_plant_fmu(dir.path())).unwrap();
    let mut cfg = common::config();
    cfg.map.yaw_rate_radps = "yaw_rate_typo".into();
    let e = run_plant(&fmu, &cfg).unwrap_err();
    assert!(matches!(e, FmiError::MissingVariable { .. }), "{e}");
    let s = e.to_string();
    assert!(s.contains("navecu_plant.fmu") && s.contains("`yaw_rate_typo`"), "{s}");
    // a parameter of the wrong type
    let mut cfg = common::config();
    cfg.parameters.insert("profile".into(), toml::Value::Float(1.0));
    let e = run_plant(&fmu, &cfg).unwrap_err();
    assert!(matches!(e, FmiError::WrongType { .. }) && e.to_string().contains("`profile`"), "{e}");
}

fn fault(kind: i64) -> FmiError {
    fault_in(kind, false)
}

fn fault_in(kind: i64, fmi3: bool) -> FmiError {
    let dir = tempfile::tempdir().unwrap();
    let path = if fmi3 { common::build_plant_fmu3(dir.path()) } else { common::build_plant_fmu(dir.path()) };
    let fmu = Fmu::load(&path).unwrap();
    let mut cfg = common::config();
    cfg.duration_s = 10.0;
    cfg.parameters.insert("fault_kind".into(), toml::Value::Integer(kind));
    cfg.parameters.insert("fault_time_s".into(), toml::Value::Float(5.0));
    run_plant(&fmu, &cfg).unwrap_err()
}

#[test]
fn fmu_returns_discard_and_error() {
    for (kind, status) in [(1, "fmi2Discard"), (2, "fmi2Error")] {
        let e = fault(kind);
        let s = e.to_string();
        eprintln!("{s}");
        assert!(matches!(e, FmiError::Status { function: "fmi2DoStep", .. }), "{s}");
        assert!(s.contains("navecu_plant.fmu") && s.contains(status) && s.contains("fault injected"), "{s}");
        assert!(s.contains("at t = 5 s"), "{s}");
    }
}

#[test]
fn invalid_parameter_is_reported_with_the_fmu_log() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::load(&common::build_plant_fmu(dir.path())).unwrap();
    let mut cfg = common::config();
    cfg.parameters.insert("profile".into(), toml::Value::Integer(7));
    let e = run_plant(&fmu, &cfg).unwrap_err();
    let s = e.to_string();
    assert!(s.contains("fmi2ExitInitializationMode") && s.contains("fmi2Error") && s.contains("profile = 7"), "{s}");
}

#[test]
fn fmi3_fmu_returns_discard_and_error() {
    for (kind, status) in [(1, "fmi3Discard"), (2, "fmi3Error")] {
        let e = fault_in(kind, true);
        let s = e.to_string();
        eprintln!("{s}");
        assert!(matches!(e, FmiError::Status { function: "fmi3DoStep", .. }), "{s}");
        assert!(s.contains("navecu_plant_fmi3.fmu") && s.contains(status) && s.contains("fault injected"), "{s}");
        assert!(s.contains("at t = 5 s"), "{s}");
    }
}

/// A panic inside the FMU (the plant's test hook fault_kind = 3) is caught at the C boundary: the call
/// returns Error and the panic message arrives through the logger, for both FMI versions.
#[test]
fn panic_in_the_fmu_is_an_error_with_the_message() {
    for (fmi3, status) in [(false, "fmi2Error"), (true, "fmi3Error")] {
        let e = fault_in(3, fmi3);
        let s = e.to_string();
        eprintln!("{s}");
        assert!(matches!(e, FmiError::Status { .. }), "{s}");
        assert!(s.contains(status) && s.contains("panic caught at the FMI boundary") && s.contains("fault injected"), "{s}");
    }
}

#[test]
fn fmi3_absent_platform_binary_and_missing_variable() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nobin3.fmu");
    let xml = fmi_plant::xml::model_description_fmi3();
    // an FMI 2.0 platform folder does not serve an FMI 3.0 FMU
    zip_with(&p, &[("modelDescription.xml", xml.as_bytes()), ("binaries/linux64/navecu_plant.so", b"x")]);
    let e = Fmu::load(&p).unwrap_err();
    assert!(matches!(e, FmiError::MissingBinary { .. }), "{e}");
    let s = e.to_string();
    assert!(s.contains("nobin3.fmu") && s.contains("binaries/x86_64-linux/navecu_plant.so"), "{s}");

    let fmu = Fmu::load(&common::build_plant_fmu3(dir.path())).unwrap();
    let mut cfg = common::config();
    cfg.map.speed_mps = "speed_typo".into();
    let e = run_plant(&fmu, &cfg).unwrap_err();
    assert!(matches!(e, FmiError::MissingVariable { .. }), "{e}");
    assert!(e.to_string().contains("navecu_plant_fmi3.fmu") && e.to_string().contains("`speed_typo`"), "{e}");
}

#[test]
fn unsupported_fmi_version_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("v1.fmu");
    let xml = fmi_plant::xml::model_description().replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    zip_with(&p, &[("modelDescription.xml", xml.as_bytes())]);
    let e = Fmu::load(&p).unwrap_err();
    assert!(matches!(e, FmiError::Corrupt { .. }) && e.to_string().contains("fmiVersion 1.0"), "{e}");
}

/// The filter FMU refuses what its variable table forbids, and the error names the file, the call, the
/// variable and carries the FMU's own message.
#[test]
fn filter_fmu_refusals_name_the_variable() {
    use fmi_import::model_description::BaseType;
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::load(&common::build_filter_fmu(dir.path())).unwrap();
    // an output cannot be set
    let mut i = fmu.instantiate("t").unwrap();
    i.setup(0.0, None).unwrap();
    i.enter_initialization().unwrap();
    let vr = fmu.vr("speed_mps", BaseType::Real).unwrap();
    let e = i.set_real(vr, 1.0, "speed_mps").unwrap_err();
    let s = e.to_string();
    assert!(s.contains("navecu_filter.fmu") && s.contains("fmi2SetReal") && s.contains("fmi2Error"), "{s}");
    assert!(s.contains("variables: speed_mps") && s.contains("`speed_mps` is an output"), "{s}");
    drop(i);
    // an unknown estimator index fails the initialisation with the parameter named
    let mut i = fmu.instantiate("t").unwrap();
    i.setup(0.0, None).unwrap();
    i.enter_initialization().unwrap();
    i.set_integer(fmu.vr("estimator", BaseType::Integer).unwrap(), 42, "estimator").unwrap();
    let s = i.exit_initialization().unwrap_err().to_string();
    assert!(s.contains("fmi2ExitInitializationMode") && s.contains("estimator = 42 unknown"), "{s}");
    drop(i);
    // a parameter is fixed after initialisation
    let mut i = fmu.instantiate("t").unwrap();
    i.setup(0.0, None).unwrap();
    i.enter_initialization().unwrap();
    i.exit_initialization().unwrap();
    let s = i.set_integer(fmu.vr("estimator", BaseType::Integer).unwrap(), 3, "estimator").unwrap_err().to_string();
    assert!(s.contains("variables: estimator") && s.contains("fixed after initialization"), "{s}");
    // a wrong base type is caught by the importer before any call
    let e = fmu.vr("estimator", BaseType::Real).unwrap_err();
    assert!(matches!(e, FmiError::WrongType { .. }) && e.to_string().contains("`estimator`"), "{e}");
}
