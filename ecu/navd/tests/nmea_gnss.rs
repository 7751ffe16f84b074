//! GNSS as NMEA 0183 through the running service: a TCP stream and a pseudo-terminal carry a generated
//! drive (RMC, VTG, GGA, GSA, GST per epoch, correct checksums) mixed with garbage (bad checksums, half
//! sentences, binary noise). Every good epoch reaches the filter as a GNSS sample, every piece of garbage is
//! counted by reason, and no output is ever NaN.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::path::PathBuf;

use navd::config::Config;
use navd::nmea::{NmeaCounters, sentence};
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{Options, Stopped, nmea_endpoint, run_with_nmea};
use transport::memory::MemoryBus;
use transport::nmea::NmeaStream;

const EPOCHS: usize = 20;
const LAT0_DEG: f64 = 56.95;
const LON0_DEG: f64 = 24.1;
const SPEED_MPS: f64 = 10.0;

fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `ddmm.mmmmmm` / `dddmm.mmmmmm` and the hemisphere letter.
fn nmea_angle(deg: f64, lon: bool) -> (String, char) {
    let a = deg.abs();
    let d = a.trunc();
    let m = (a - d) * 60.0;
    let s = if lon { format!("{:03}{:09.6}", d as u32, m) } else { format!("{:02}{:09.6}", d as u32, m) };
    (s, match (lon, deg >= 0.0) {
        (false, true) => 'N',
        (false, false) => 'S',
        (true, true) => 'E',
        (true, false) => 'W',
    })
}

/// Longitude of epoch `k`: driving east at SPEED_MPS, 10 Hz (spherical Earth is enough for a generator).
fn lon_deg(k: usize) -> f64 {
    LON0_DEG + (SPEED_MPS * 0.1 * k as f64 / (6_371_000.0 * LAT0_DEG.to_radians().cos())).to_degrees()
}

/// Epoch `k` as a receiver sends it, followed by garbage of kind `k % 4` (none, bad checksum, half sentence,
/// binary noise).
fn epoch(k: usize) -> Vec<u8> {
    let time = format!("1030{:02}.{:02}", k / 10, (k % 10) * 10);
    let (lat, ns) = nmea_angle(LAT0_DEG, false);
    let (lon, ew) = nmea_angle(lon_deg(k), true);
    let sog_kn = SPEED_MPS * 3600.0 / 1852.0;
    let mut out = String::new();
    out += &sentence(&format!("GPRMC,{time},A,{lat},{ns},{lon},{ew},{sog_kn:.3},90.00,131226,,,D"));
    out += &sentence(&format!("GPVTG,90.00,T,,M,{sog_kn:.3},N,{:.3},K,D", SPEED_MPS * 3.6));
    out += &sentence(&format!("GPGGA,{time},{lat},{ns},{lon},{ew},2,10,0.8,15.0,M,22.0,M,1.0,0000"));
    out += &sentence("GPGSA,A,3,01,02,03,04,05,06,07,08,09,10,,,1.4,0.8,1.1");
    out += &sentence(&format!("GPGST,{time},0.9,1.1,0.7,88.0,0.9,1.2,2.0"));
    let mut b = out.into_bytes();
    match k % 4 {
        1 => {
            let mut s = sentence(&format!("GPGGA,{time},{lat},{ns},{lon},{ew},2,10,0.8,15.0,M,22.0,M,1.0,0000"));
            s.replace_range(s.len() - 4..s.len() - 2, if s.ends_with("00\r\n") { "11" } else { "00" });
            b.extend_from_slice(s.as_bytes());
        }
        2 => b.extend_from_slice(b"$GPGGA,103000.00,5657.00"),
        3 => b.extend_from_slice(&[0xB5, 0x62, 0x01, 0x07, 0x00, 0x5C, 0x0D, 0x0A]),
        _ => {}
    }
    b
}

/// What the garbage above must have been counted as.
fn check_counters(c: &NmeaCounters) {
    // Every epoch is a sample, unless the reader stalled and got it in one read with a newer one, which
    // supersedes it (slow hosts and emulators do; the newest is the one whose receive time is right).
    assert_eq!(c.samples + c.superseded, EPOCHS as u64, "{c:?}");
    assert!(c.superseded <= EPOCHS as u64 / 2, "most epochs are read on their own: {c:?}");
    assert_eq!(c.bad_checksum, (1..EPOCHS).filter(|k| k % 4 == 1).count() as u64, "{c:?}");
    // A half sentence is ended by the next `$` (or the end of the stream, which is not counted).
    assert_eq!(c.framer.half, (1..EPOCHS - 1).filter(|k| k % 4 == 2).count() as u64, "{c:?}");
    // Noise: 6 bytes outside sentences (the CR LF are line ends).
    assert_eq!(c.framer.noise_bytes, 6 * (1..EPOCHS).filter(|k| k % 4 == 3).count() as u64, "{c:?}");
    assert_eq!(c.unsupported, EPOCHS as u64, "one GSA per epoch");
    assert_eq!((c.malformed, c.invalid_fix, c.incomplete, c.repeated, c.implausible), (0, 0, 0, 0, 0), "{c:?}");
}

fn config(source: &str) -> Config {
    let sensors = here().join("../../dbc/data/navecu_sensors.dbc");
    let text = format!(
        "estimator = \"lkf\"\n[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\ntransport = {{ kind = \"replay\", log_iface = \"can1\" }}\n\n\
         [inputs.nmea]\nsource = {source}\ntrigger = \"gst\"\nlatency_ms = 5.0\n"
    );
    Config::from_toml(&text, &here()).unwrap()
}

fn check_epoch(e: &Epoch) {
    let est = &e.estimate;
    for v in [est.speed_mps, est.distance_m, est.heading_rad, est.vel_ned_mps[0], est.vel_ned_mps[1], e.total_distance_m] {
        assert!(v.is_finite(), "non-finite output {est:?}");
    }
    if let Some(p) = est.lat_lon_alt {
        assert!([p.lat_rad, p.lon_rad, p.alt_m].iter().all(|x| x.is_finite()), "{p:?}");
    }
    for f in &e.frames {
        assert!(navd::output::check_crc(f));
    }
}

/// Runs the service on `nmea` (no CAN input) until the stream ends, and checks what reached the filter.
async fn run_and_check(cfg: &Config, nmea: NmeaStream) {
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
    let mut epochs = 0;
    let no_buses: Vec<(usize, MemoryBus)> = Vec::new();
    let report = run_with_nmea(&mut pipe, no_buses, Some(nmea), None::<MemoryBus>, std::future::pending(), |e| {
        check_epoch(e);
        epochs += 1;
    }, Options::default(), |_, e| panic!("{e}"))
    .await
    .unwrap();
    assert_eq!(report.stopped, Stopped::InputsEnded);
    let n = pipe.nmea_counters();
    check_counters(&n);
    let c = pipe.counters;
    assert_eq!(c.samples[3], n.samples, "every NMEA sample reached the filter as a GNSS sample");
    assert_eq!(c.rejected.iter().sum::<u64>(), 0, "and the filter took them all: {c:?}");
    assert!(epochs >= 5, "output epochs at 10 Hz over the 1 s stream: {epochs}");
    // The filter follows the fixes: its position is the last fix's to within a metre.
    let e = pipe.estimator().estimate();
    let p = e.lat_lon_alt.expect("a position after 20 fixes");
    let north_m = (p.lat_rad.to_degrees() - LAT0_DEG).to_radians() * 6_371_000.0;
    let east_m = (p.lon_rad.to_degrees() - lon_deg(EPOCHS - 1)).to_radians() * 6_371_000.0 * LAT0_DEG.to_radians().cos();
    assert!(north_m.abs() < 1.0 && east_m.abs() < 3.0, "estimate {north_m:.2} m N, {east_m:.2} m E of the last fix");
}

#[tokio::test]
async fn nmea_over_tcp_reaches_the_filter_and_garbage_is_counted() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let cfg = config(&format!("{{ kind = \"tcp\", addr = \"{addr}\" }}"));
    let server = tokio::spawn(async move {
        use tokio::io::AsyncWriteExt;
        let (mut sock, _) = listener.accept().await.unwrap();
        for k in 0..EPOCHS {
            sock.write_all(&epoch(k)).await.unwrap();
            tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        }
        // Dropping the socket ends the stream: the service sees the end and stops.
    });
    let nmea = NmeaStream::open(&nmea_endpoint(&cfg.inputs.nmea.as_ref().unwrap().source)).await.unwrap();
    run_and_check(&cfg, nmea).await;
    server.await.unwrap();
}

#[tokio::test]
async fn nmea_over_a_pseudo_terminal_reaches_the_filter_and_garbage_is_counted() {
    use nix::fcntl::OFlag;
    use nix::pty::{grantpt, posix_openpt, ptsname_r, unlockpt};
    let mut master = posix_openpt(OFlag::O_RDWR | OFlag::O_NOCTTY).unwrap();
    grantpt(&master).unwrap();
    unlockpt(&master).unwrap();
    let slave = ptsname_r(&master).unwrap();
    let cfg = config(&format!("{{ kind = \"tty\", path = {slave:?}, baud = 115200 }}"));
    // navd opens the slave in raw mode before the writer starts.
    let nmea = NmeaStream::open(&nmea_endpoint(&cfg.inputs.nmea.as_ref().unwrap().source)).await.unwrap();
    let writer = std::thread::spawn(move || {
        for k in 0..EPOCHS {
            master.write_all(&epoch(k)).unwrap();
            master.flush().unwrap();
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
        // Closing the master hangs the line up: the slave reads EIO, the end of the stream.
        drop(master);
    });
    run_and_check(&cfg, nmea).await;
    writer.join().unwrap();
}

#[test]
fn nmea_config_errors_name_the_key() {
    let sensors = here().join("../../dbc/data/navecu_sensors.dbc");
    let base = format!("[[bus]]\nname = \"sensor\"\ndbc = [{sensors:?}]\ntransport = {{ kind = \"replay\", log_iface = \"can1\" }}\n");
    let err = |extra: &str| match Config::from_toml(&format!("{base}{extra}"), &here()) {
        Err(navd::Error::Config { key, reason }) => format!("{key}: {reason}"),
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted: {extra}"),
    };
    assert!(err("[inputs.nmea]\nsource = { kind = \"tty\", path = \"/dev/ttyUSB0\", baud = 12345 }\n").starts_with("inputs.nmea.source.baud"));
    assert!(err("[inputs.nmea]\nsource = { kind = \"tcp\", addr = \"127.0.0.1:1\" }\nlatency_ms = -1.0\n").starts_with("inputs.nmea.latency_ms"));
    assert!(err("[inputs.nmea]\nsource = { kind = \"tcp\", addr = \"127.0.0.1:1\" }\nepoch_window_ms = 0.0\n").starts_with("inputs.nmea.epoch_window_ms"));
    assert!(err("[inputs.nmea]\nsource = { kind = \"tcp\", addr = \"127.0.0.1:1\" }\ntimeout_ms = 1e9\n").starts_with("inputs.nmea.timeout_ms"));
    assert!(err("[inputs.nmea]\nsource = { kind = \"tcp\", addr = \"127.0.0.1:1\" }\nbogus = 1\n").contains("bogus"));
    assert!(err("[inputs.nmea]\nsource = { kind = \"tcp\", addr = \"127.0.0.1:1\" }\ntrigger = \"gsv\"\n").contains("gsv"));
    let both = "[inputs.nmea]\nsource = { kind = \"tcp\", addr = \"127.0.0.1:1\" }\n[inputs.gnss]\nbus = \"sensor\"\ntrigger = \"GNSS_VEL_NED\"\n\
                lat = { message = \"GNSS_LAT_LON\", signal = \"LATITUDE\", unit = \"deg\" }\nlon = { message = \"GNSS_LAT_LON\", signal = \"LONGITUDE\", unit = \"deg\" }\n\
                alt = { message = \"GNSS_ALT_QUALITY\", signal = \"ALTITUDE\", unit = \"m\" }\n";
    assert!(err(both).starts_with("inputs.nmea: only one GNSS input"));
}
