//! `navd run` under a (fake) service manager: READY=1 once running, WATCHDOG=1 at half of $WATCHDOG_USEC,
//! STOPPING=1 on SIGTERM, and a clean exit.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::os::unix::net::UnixDatagram;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn ready_watchdog_and_stopping_reach_the_service_manager() {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("navd-notify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sock_path = dir.join("notify.sock");
    let _ = std::fs::remove_file(&sock_path);
    let sm = UnixDatagram::bind(&sock_path).unwrap();
    sm.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
    let demo = std::fs::read_to_string(here.join("config/demo.toml")).unwrap();
    let body = &demo[demo.find("[inputs.imu]").unwrap()..];
    let sensors = here.join("../../dbc/data/navecu_sensors.dbc");
    let cfg = format!(
        "[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\ntransport = {{ kind = \"cannelloni\", bind = \"127.0.0.1:0\", peer = \"127.0.0.1:9\" }}\n\n{body}"
    );
    std::fs::write(dir.join("navd.toml"), cfg).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_navd"))
        .args(["run", "--config"])
        .arg(dir.join("navd.toml"))
        .env("NOTIFY_SOCKET", &sock_path)
        .env("WATCHDOG_USEC", "200000")
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut msgs = Vec::new();
    let mut buf = [0u8; 512];
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(2) {
        if let Ok(n) = sm.recv(&mut buf) {
            msgs.push(String::from_utf8_lossy(&buf[..n]).into_owned());
        }
    }
    Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    let st = child.wait().unwrap();
    while let Ok(n) = sm.recv(&mut buf) {
        msgs.push(String::from_utf8_lossy(&buf[..n]).into_owned());
    }
    assert!(st.success(), "exit {st}");
    assert!(msgs.first().is_some_and(|m| m.starts_with("READY=1")), "{msgs:?}");
    let dogs = msgs.iter().filter(|m| *m == "WATCHDOG=1").count();
    // 2 s at one per 100 ms (half of 200 ms), minus start-up.
    assert!((10..=25).contains(&dogs), "{dogs} watchdog pings: {msgs:?}");
    assert_eq!(msgs.last().map(String::as_str), Some("STOPPING=1"), "{msgs:?}");
}
