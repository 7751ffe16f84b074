//! `navd check-config` on a `[vss]` section: the line in words, and errors that name the key.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

fn check(extra: &str) -> (bool, String) {
    let here = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("navd-vss-check-{}-{}", std::process::id(), extra.len()));
    std::fs::create_dir_all(&dir).unwrap();
    let demo = std::fs::read_to_string(here.join("config/demo.toml")).unwrap();
    let dbc = here.join("../../dbc/data/navecu_sensors.dbc");
    let cfg = demo.replace("[\"../../../dbc/data/navecu_sensors.dbc\"]", &format!("[{dbc:?}]"));
    let path = dir.join("navd.toml");
    std::fs::write(&path, format!("{cfg}\n{extra}")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_navd")).args(["check-config", "--config"]).arg(&path).output().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (out.status.success(), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
}

#[test]
fn check_config_describes_the_vss_provider_and_names_bad_keys() {
    let (ok, text) = check("[vss]\nrelease = \"6.0\"\nrates = { \"Vehicle.Speed\" = 5.0 }\n");
    assert!(ok, "{text}");
    assert!(text.contains("VSS provider: 16 signals of VSS 6.0 to the Kuksa databroker at http://127.0.0.1:55555, each at most 1 Hz (Vehicle.Speed at 5 Hz); no token"), "{text}");
    let (ok, text) = check("");
    assert!(ok && !text.contains("VSS provider"), "off by default: {text}");
    let (ok, text) = check("[vss]\nrelease = \"6.0\"\nrate = 1.0\n");
    assert!(!ok && text.contains("unknown field"), "{text}");
    let (ok, text) = check("[vss]\nrelease = \"6.0\"\nbroker = \"127.0.0.1:55555\"\n");
    assert!(!ok && text.contains("vss.broker"), "{text}");
    let (ok, text) = check("[vss]\nrelease = \"6.0\"\ntoken_file = \"/nonexistent/navd-kuksa.token\"\n");
    assert!(!ok && text.contains("vss.token_file") && text.contains("/nonexistent/navd-kuksa.token"), "{text}");
}
