//! The VSS provider's link on its own, on navd's kind of runtime (one thread): an absent broker never holds
//! up the epochs and is reported as down; a signal the server refuses is counted while the others are
//! published (`scripts/vss_stub_broker.py` with VSS 6.0's catalogue, navd configured for 4.0, so
//! TraveledDistance goes as a float in km where the catalogue has a uint32 in m).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::time::Duration;

use ecu::estimate::{Estimate, EstimateStd, Mode};
use navd::vss::{EpochView, LinkState, VssConfig, VssOut};

fn estimate(t_ns: i64) -> Estimate {
    Estimate {
        t_ns,
        mode: Mode::GnssAided,
        lat_lon_alt: Some(ecu::geodesy::Geodetic { lat_rad: 0.9, lon_rad: 0.4, alt_m: 30.0 }),
        speed_mps: 12.0,
        heading_rad: 1.0,
        std: EstimateStd { heading_rad: Some(0.01), pos_ned_m: Some([1.0, 1.0, 2.0]), ..EstimateStd::default() },
        accel_frd_mps2: Some([0.5, -0.2, 0.0]),
        ..Estimate::default()
    }
}

fn feed(out: &mut VssOut, from_ns: i64, n: i64) {
    for k in 0..n {
        let e = estimate(from_ns + k * 100_000_000);
        out.on_view(&EpochView { t_ns: e.t_ns, utc_ns: e.t_ns, estimate: &e, yaw_rate_radps: Some(0.05), rate_frd_radps: Some([0.0, 0.0, 0.05]), gnss_fix: Some(ecu::sample::GnssFix::Fix3d), total_distance_m: 1234.0 });
    }
}

const T0: i64 = 1_800_000_000_000_000_000;

#[tokio::test]
async fn an_absent_broker_is_reported_down_and_never_holds_the_epochs() {
    // A port nobody listens on: bound, read, closed.
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let cfg: VssConfig = toml::from_str(&format!("broker = \"http://127.0.0.1:{port}\"\nrelease = \"6.0\"\nrate_hz = 10.0")).unwrap();
    let mut out = VssOut::open(Some(&cfg), 10.0).unwrap();
    // 10 000 epochs (1000 s of 10 Hz) with the task given no chance to run: they all go into the slot.
    feed(&mut out, T0, 10_000);
    let c = out.counters();
    assert_eq!(c.epochs, 10_000);
    let n = navd::vss::map::N as u64;
    assert_eq!(c.overwritten, c.queued - n, "one entry per signal: all but the newest {n} were replaced");
    // Let the task try: connection refused, link down, nothing published; the epochs go on meanwhile.
    let mut k = 0;
    while k < 40 && (k < 10 || out.link() != Some(LinkState::Down)) {
        tokio::time::sleep(Duration::from_millis(50)).await;
        feed(&mut out, T0 + (10_000 + k) * 100_000_000, 1);
        k += 1;
    }
    assert_eq!(out.link(), Some(LinkState::Down));
    let c = out.counters();
    assert_eq!((c.published, c.connects), (0, 0));
    assert_eq!(c.epochs, 10_000 + k as u64);
}

#[tokio::test]
async fn a_refused_signal_is_counted_and_the_others_are_published() {
    let here = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let Some(vss) = shared_data::path("VSS 6.0 of the Kuksa databroker", "vendor/kuksa-databroker/data/vss-core/vss_release_6.0.json") else { return };
    let ok = Command::new("python3").args(["-c", "import kuksa.val.v2.val_pb2_grpc"]).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    assert!(ok || !shared_data::required(), "python3 cannot import kuksa-client (pip install kuksa-client==0.6.0)");
    if !ok {
        eprintln!("SKIPPED: vss_link: python3 has no kuksa-client");
        return;
    }
    let mut stub = Command::new("python3").arg(here.join("scripts/vss_stub_broker.py")).arg(&vss).stdout(Stdio::piped()).spawn().unwrap();
    let mut line = String::new();
    std::io::BufReader::new(stub.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let port: u16 = line.trim().rsplit(':').next().unwrap().parse().unwrap();
    let cfg: VssConfig = toml::from_str(&format!("broker = \"http://127.0.0.1:{port}\"\nrelease = \"4.0\"\nrate_hz = 10.0")).unwrap();
    let mut out = VssOut::open(Some(&cfg), 10.0).unwrap();
    let mut k = 0;
    while out.counters().published < 30 && k < 100 {
        feed(&mut out, T0 + k * 100_000_000, 1);
        tokio::time::sleep(Duration::from_millis(100)).await;
        k += 1;
    }
    let c = out.counters();
    let read = Command::new("python3").arg(here.join("scripts/vss_read.py")).arg(port.to_string()).args(["Vehicle.Speed", "Vehicle.TraveledDistance"]).output().unwrap();
    let _ = stub.kill();
    let _ = stub.wait();
    assert_eq!(out.link(), Some(LinkState::Up));
    assert!(c.published >= 30, "{c:?}");
    assert!(c.refused >= 1, "TraveledDistance as a float must be refused by a uint32 catalogue: {c:?}");
    let v: serde_json::Value = serde_json::from_slice(&read.stdout).unwrap();
    assert!((v["values"]["Vehicle.Speed"]["value"].as_f64().unwrap() - 43.2).abs() < 1e-4, "{v}");
    assert!(v["values"]["Vehicle.TraveledDistance"].is_null(), "{v}");
}
