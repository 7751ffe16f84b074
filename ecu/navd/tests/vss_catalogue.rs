//! navd's VSS table (`navd::vss::map`) against the VSS releases' own JSON, as the Kuksa databroker ships
//! them (../shared/vendor/kuksa-databroker/data/vss-core): every path exists, is a sensor, and has the
//! datatype and unit navd sends.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use navd::vss::map::DataType;
use navd::vss::{Signal, VssRelease};

fn node<'a>(tree: &'a serde_json::Value, path: &str) -> Option<&'a serde_json::Value> {
    let mut parts = path.split('.');
    let mut n = tree.get(parts.next()?)?;
    for p in parts {
        n = n.get("children")?.get(p)?;
    }
    Some(n)
}

fn vss_name(d: DataType) -> &'static str {
    match d {
        DataType::Double => "double",
        DataType::Float => "float",
        DataType::Uint32 => "uint32",
        DataType::String => "string",
    }
}

#[test]
fn every_signal_has_the_releases_datatype_and_unit() {
    let Some(dir) = shared_data::path("VSS releases of the Kuksa databroker", "vendor/kuksa-databroker/data/vss-core") else { return };
    for release in [VssRelease::V4_0, VssRelease::V5_1, VssRelease::V6_0] {
        let file = dir.join(format!("vss_release_{}.json", release.name()));
        let tree: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        for s in Signal::ALL {
            let n = node(&tree, s.path()).unwrap_or_else(|| panic!("{} is not in {}", s.path(), file.display()));
            assert_eq!(n["type"], "sensor", "{} in VSS {}", s.path(), release.name());
            assert_eq!(n["datatype"], vss_name(s.datatype(release)), "{} datatype in VSS {}", s.path(), release.name());
            assert_eq!(n.get("unit").and_then(|u| u.as_str()), s.unit(release), "{} unit in VSS {}", s.path(), release.name());
        }
        // Every fix type navd can send is one of the release's allowed words.
        let allowed = node(&tree, Signal::FixType.path()).unwrap()["allowed"].as_array().unwrap().clone();
        use ecu::sample::GnssFix;
        for f in [GnssFix::None, GnssFix::Fix2d, GnssFix::Fix3d, GnssFix::Dgnss, GnssFix::RtkFloat, GnssFix::RtkFixed] {
            let w = navd::vss::map::fix_type(f);
            assert!(allowed.iter().any(|a| a == w), "{w} is not an allowed FixType in VSS {}", release.name());
        }
        // Heading's range is what the mapping wraps into.
        let h = node(&tree, Signal::Heading.path()).unwrap();
        assert_eq!((h["min"].as_f64(), h["max"].as_f64()), (Some(0.0), Some(360.0)));
    }
    // 6.0 is the newest release shipped: no later file the table would have to follow.
    let mut names: Vec<String> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()?.file_name().into_string().ok()).filter(|n| n.starts_with("vss_release_")).collect();
    names.sort();
    assert_eq!(names.last().map(String::as_str), Some("vss_release_6.0.json"), "{names:?}");
}
