//! The running service end to end: frames in through a transport, output frames out through another, equal
//! to the offline replay of the same inputs, frame for frame: the demo drive, and the real RAV4 CAN log with
//! the drive's IMU and GNSS as sensor frames (from ../shared).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};

mod common;

use common::{demo_frames, here, read_log};
use dbc::Frame;
use navd::config::Config;
use navd::pipeline::Pipeline;
use navd::service::{Options, Stopped, run};
use navd::transport::memory::MemoryBus;
use navd::transport::udp::Cannelloni;
use navd::transport::{Received, Transport};

fn demo() -> (Config, Vec<(i64, Frame)>) {
    (Config::load(&here().join("config/demo.toml")).unwrap(), demo_frames())
}

/// The offline replay: the pipeline fed directly, every output frame in order (an epoch's six frames, then
/// its vehicle event frames, as the service sends them).
fn offline(cfg: &Config, input: &[(i64, Frame)]) -> Vec<Frame> {
    let mut p = Pipeline::new(cfg, 10.0).unwrap();
    let mut out = Vec::new();
    for (t, f) in input {
        p.on_frame(0, *t, f, &mut |e| {
            out.extend_from_slice(&e.frames);
            out.extend(e.events.frames());
        });
    }
    out
}

#[tokio::test]
async fn in_memory_bus_output_equals_offline_replay() {
    let (cfg, input) = demo();
    let expected = offline(&cfg, &input);
    assert_eq!(expected.len(), 600, "10 Hz x 10 s x 6 frames");

    let (got, report, epochs) = through_memory_bus(&cfg, input).await;
    assert_eq!((report.frames_sent, report.send_errors, epochs), (600, 0, 100));
    assert_eq!(got, expected);
}

/// Runs the service with `input` fed through an in-memory bus until it ends; its output frames (from the
/// output in-memory bus), its report and the number of epochs.
async fn through_memory_bus(cfg: &Config, input: Vec<(i64, Frame)>) -> (Vec<Frame>, navd::service::RunReport, u64) {
    let (mut feeder, navd_in) = MemoryBus::pair(64);
    let (navd_out, mut sink) = MemoryBus::pair(64);
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
    let collector = tokio::spawn(async move {
        let mut got = Vec::new();
        while let Some(r) = sink.recv().await.unwrap() {
            got.push(r.frame);
        }
        got
    });
    let feed = tokio::spawn(async move {
        for (t, f) in input {
            feeder.send_at(t, &f).await.unwrap();
        }
    });
    let mut epochs = 0;
    let report = run(&mut pipe, vec![(0, navd_in)], Some(navd_out), std::future::pending(), |_| epochs += 1, Options::default(), |_, _| {}).await.unwrap();
    feed.await.unwrap();
    assert_eq!(report.stopped, Stopped::InputsEnded);
    drop(pipe);
    (collector.await.unwrap(), report, epochs)
}

/// Wraps a transport and records every frame it delivers, with its receive time.
struct Tap<T> {
    inner: T,
    seen: Arc<Mutex<Vec<(i64, Frame)>>>,
}

impl<T: Transport + Send> Transport for Tap<T> {
    async fn recv(&mut self) -> Result<Option<Received>, navd::Error> {
        let r = self.inner.recv().await?;
        if let Some(x) = &r {
            self.seen.lock().unwrap().push((x.t_ns, x.frame));
        }
        Ok(r)
    }
    async fn send(&mut self, frame: &Frame) -> Result<(), navd::Error> {
        self.inner.send(frame).await
    }
}

#[tokio::test]
async fn cannelloni_udp_output_equals_offline_replay_of_what_arrived() {
    let (cfg, input) = demo();
    udp_output_equals_offline(&cfg, input).await;
}

/// Sends `input` from a rig over cannelloni UDP to the service, collects its output frames over UDP, and
/// checks they equal the offline replay of exactly what arrived (with the receive times navd stamped).
async fn udp_output_equals_offline(cfg: &Config, input: Vec<(i64, Frame)>) {
    let lo: SocketAddr = "127.0.0.1:0".parse().unwrap();
    // Rig -> navd on one UDP pair, navd -> rig on another.
    let mut navd_in = Cannelloni::bind(lo, lo).await.unwrap();
    let mut rig_tx = Cannelloni::bind(lo, navd_in.local_addr().unwrap()).await.unwrap();
    // navd reads only the rig's socket: its address and port.
    navd_in.set_peer(rig_tx.local_addr().unwrap());
    let mut rig_rx = Cannelloni::bind(lo, lo).await.unwrap();
    let navd_out = Cannelloni::bind(lo, rig_rx.local_addr().unwrap()).await.unwrap();
    let seen = Arc::new(Mutex::new(Vec::new()));
    let tap = Tap { inner: navd_in, seen: seen.clone() };
    let n_in = input.len();
    let feed = tokio::spawn(async move {
        for (i, (_, f)) in input.iter().enumerate() {
            rig_tx.send(f).await.unwrap();
            // Pace the rig a little so loopback buffers never overflow.
            if i % 64 == 0 {
                tokio::task::yield_now().await;
                tokio::time::sleep(std::time::Duration::from_millis(1)).await;
            }
        }
    });
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let seen2 = seen.clone();
    let watcher = tokio::spawn(async move {
        // Stop once every frame has arrived (or after 60 s).
        for _ in 0..6000 {
            if seen2.lock().unwrap().len() >= n_in {
                break;
            }
            tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        let _ = stop_tx.send(());
    });
    let collector = tokio::spawn(async move {
        let mut got = Vec::new();
        while let Ok(Ok(Some(r))) = tokio::time::timeout(std::time::Duration::from_secs(2), rig_rx.recv()).await {
            got.push(r.frame);
        }
        got
    });
    let report = run(&mut pipe, vec![(0, tap)], Some(navd_out), async { let _ = stop_rx.await; }, |_| {}, Options::default(), |_, _| {}).await.unwrap();
    feed.await.unwrap();
    watcher.await.unwrap();
    assert_eq!(report.stopped, Stopped::Shutdown);
    let arrived = seen.lock().unwrap().clone();
    assert_eq!(arrived.len(), n_in, "every frame crossed UDP");
    let expected = offline(cfg, &arrived);
    let got = collector.await.unwrap();
    assert!(!expected.is_empty());
    assert_eq!(got.len() as u64, report.frames_sent);
    assert_eq!(got, expected);
}

/// The RAV4 drive (comma2k19, segment 40): the car's real CAN log (can0: wheel speeds, speed, yaw rate,
/// decoded with the Toyota DBC) plus the drive's own IMU and u-blox GNSS, encoded into the project's sensor
/// frames (`navecu_sensors.dbc`) on the same bus, merged in time order. `None` when ../shared is absent.
fn rav4() -> Option<(Config, Vec<(i64, Frame)>)> {
    let shared = here().join("../../../shared");
    let drive = shared.join("drives/comma2k19-rav4-seg40");
    let toyota = shared.join("dbc/opendbc/toyota_2017.dbc");
    if !drive.exists() || !toyota.exists() {
        eprintln!("SKIPPED: {} not found (../shared is absent): the RAV4 end-to-end test did not run", drive.display());
        return None;
    }
    let sensors = here().join("../../dbc/data/navecu_sensors.dbc");
    // Sensor DBC first: on a name clash (WHEEL_SPEEDS) the later file, the car's, wins.
    let text = format!(
        "[[bus]]\nname = \"car\"\ndbc = [{sensors:?}, {toyota:?}]\ntransport = {{ kind = \"replay\", log_iface = \"can0\" }}\n\n\
         [inputs.wheels]\nbus = \"car\"\nmessage = \"WHEEL_SPEEDS\"\nsignals = [\"WHEEL_SPEED_FL\", \"WHEEL_SPEED_FR\", \"WHEEL_SPEED_RL\", \"WHEEL_SPEED_RR\"]\nunit = \"km/h\"\n\
         [inputs.vehicle_speed]\nbus = \"car\"\nsignal = {{ message = \"SPEED\", signal = \"SPEED\", unit = \"km/h\" }}\n\
         [inputs.yaw_rate]\nbus = \"car\"\nsignal = {{ message = \"KINEMATICS\", signal = \"YAW_RATE\", unit = \"deg/s\", scale = -1.0 }}\n\
         [inputs.imu]\nbus = \"car\"\naccel = {{ message = \"IMU_ACCEL\", signals = [\"ACCEL_X\", \"ACCEL_Y\", \"ACCEL_Z\"], unit = \"m/s^2\" }}\n\
         gyro = {{ message = \"IMU_GYRO\", signals = [\"GYRO_X\", \"GYRO_Y\", \"GYRO_Z\"], unit = \"rad/s\" }}\n\
         [inputs.gnss]\nbus = \"car\"\ntrigger = \"GNSS_VEL_NED\"\n\
         lat = {{ message = \"GNSS_LAT_LON\", signal = \"LATITUDE\", unit = \"deg\" }}\nlon = {{ message = \"GNSS_LAT_LON\", signal = \"LONGITUDE\", unit = \"deg\" }}\n\
         alt = {{ message = \"GNSS_ALT_QUALITY\", signal = \"ALTITUDE\", unit = \"m\" }}\n\
         vel_ned = {{ message = \"GNSS_VEL_NED\", signals = [\"VEL_N\", \"VEL_E\", \"VEL_D\"], unit = \"m/s\" }}\n\
         vel_valid = {{ message = \"GNSS_ALT_QUALITY\", signal = \"VEL_VALID\" }}\n\
         fix = {{ message = \"GNSS_ALT_QUALITY\", signal = \"FIX_TYPE\", map = {{ \"1\" = \"fix3d\" }} }}\n"
    );
    let cfg = Config::from_toml(&text, &here()).unwrap();
    let db = cfg.load_databases().unwrap().remove(0);
    let mut v = read_log(&drive.join("vehicle_can.log"), Some("can0"));
    let csv = |name: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(drive.join(name)).unwrap().lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect()
    };
    let ns = |t_s: f64| (t_s * 1e9).round() as i64;
    let opts = dbc::codec::EncodeOptions { out_of_range: dbc::codec::OutOfRange::Clamp, missing: dbc::codec::Missing::RawZero };
    let enc = |name: &str, vals: &[(&str, f64)]| -> Frame {
        let m = db.message_by_name(name).unwrap();
        let mut x = vec![None; m.signals.len()];
        for (s, val) in vals {
            x[m.signal_index(s).unwrap()] = Some(*val);
        }
        m.encode(&x, opts).unwrap()
    };
    for (k, (a, g)) in csv("imu_accel.csv").iter().zip(csv("imu_gyro.csv")).enumerate() {
        let c = (k % 16) as f64;
        v.push((ns(a[0]), enc("IMU_ACCEL", &[("ACCEL_X", a[1]), ("ACCEL_Y", a[2]), ("ACCEL_Z", a[3]), ("COUNTER", c)])));
        v.push((ns(g[0]) + 1_000, enc("IMU_GYRO", &[("GYRO_X", g[1]), ("GYRO_Y", g[2]), ("GYRO_Z", g[3]), ("COUNTER", c)])));
    }
    for (k, f) in csv("gnss_ublox_fix.csv").iter().enumerate() {
        // t_boot_s, lat_deg, lon_deg, speed_mps, utc_ms, alt_m, bearing_deg
        let (t, b) = (ns(f[0]), f[6].to_radians());
        v.push((t, enc("GNSS_LAT_LON", &[("LATITUDE", f[1]), ("LONGITUDE", f[2])])));
        v.push((t + 1_000, enc("GNSS_ALT_QUALITY", &[("ALTITUDE", f[5]), ("FIX_TYPE", 1.0), ("NUM_SATS", 12.0), ("VEL_VALID", 1.0)])));
        let c = (k % 16) as f64;
        v.push((t + 2_000, enc("GNSS_VEL_NED", &[("VEL_N", f[3] * b.cos()), ("VEL_E", f[3] * b.sin()), ("VEL_D", 0.0), ("COUNTER", c)])));
    }
    v.sort_by_key(|(t, _)| *t);
    Some((cfg, v))
}

#[tokio::test]
async fn rav4_can_log_with_imu_and_gnss_through_memory_and_udp_equals_offline_replay() {
    let Some((cfg, input)) = rav4() else { return };
    // Offline: every input reaches the filter, every output frame decodes with the output DBC.
    let mut p = Pipeline::new(&cfg, 10.0).unwrap();
    let mut expected = Vec::new();
    for (t, f) in &input {
        p.on_frame(0, *t, f, &mut |e| {
            expected.extend_from_slice(&e.frames);
            expected.extend(e.events.frames());
        });
    }
    let c = p.counters;
    for (k, name) in navd::pipeline::SAMPLE_NAMES.iter().enumerate() {
        if *name != "mag" {
            assert!(c.samples[k] > 100, "{name}: {} samples", c.samples[k]);
        }
    }
    assert_eq!((c.decode_errors, c.counter_jumps, c.counter_repeats), (0, 0, 0), "{c:?}");
    let out_db = dbc::load::load_str(navd::output::OUTPUT_DBC, "out").unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(out_db.max_signals());
    for f in &expected {
        assert!(navd::output::check_crc(f));
        assert!(matches!(out_db.decode(f, &mut buf), Some(Ok(_))));
    }
    assert!(expected.len() > 6 * 500, "{} output frames", expected.len());
    eprintln!("RAV4: {} input frames, {} output frames, counters {c:?}", input.len(), expected.len());

    // In-memory bus: exactly the offline frames.
    let (got, report, _) = through_memory_bus(&cfg, input.clone()).await;
    assert_eq!(report.send_errors, 0);
    assert_eq!(got, expected);

    // cannelloni UDP: the first 20 s (the loopback rig is paced), equal to the offline replay of what arrived.
    let t0 = input[0].0;
    let head: Vec<(i64, Frame)> = input.into_iter().take_while(|(t, _)| t - t0 < 20_000_000_000).collect();
    udp_output_equals_offline(&cfg, head).await;
}
