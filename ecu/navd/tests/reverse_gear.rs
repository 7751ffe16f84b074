//! The gear / direction input (`[inputs.direction]`, issue #19 item 2): frames with a reverse gear
//! replayed through navd's input stage stamp the wheel and vehicle speed samples with the direction, and
//! `navd check-config`'s loading refuses a bad mapping at its `file:line:column`.
//!
//! The gear message is the Toyota DBC's `GEAR_PACKET` (opendbc toyota_2017.dbc: id 956, `GEAR` 13|6@0+,
//! value table 0 "D" 1 "S" 8 "N" 16 "R" 32 "P"), written into a second DBC file of the demo bus.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use dbc::frame::Frame;
use ecu::Direction;
use ecu::sample::Sample;
use navd::config::Config;
use navd::inputs::{BusDb, Mapper};
use navd::pipeline::Pipeline;

const GEAR_DBC: &str = r#"VERSION "gear test"

NS_ :
	VAL_

BS_:

BU_: XXX NAVECU

BO_ 956 GEAR_PACKET: 8 XXX
 SG_ GEAR : 13|6@0+ (1,0) [0|63] "" NAVECU

VAL_ 956 GEAR 0 "D" 1 "S" 8 "N" 16 "R" 32 "P" ;
"#;

const DIRECTION: &str = r#"
[inputs.direction]
bus = "sensor"
message = "GEAR_PACKET"
signal = "GEAR"
forward = ["D", "S"]
reverse = ["R"]
timeout_ms = 500.0
"#;

fn here() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("navd-reverse-gear-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The demo configuration with absolute DBC paths, the gear DBC merged into its bus, and `direction`.
fn config_text(dir: &Path, direction: &str) -> String {
    let sensors = here().join("../../dbc/data/navecu_sensors.dbc").canonicalize().unwrap();
    let gear = dir.join("gear.dbc");
    std::fs::write(&gear, GEAR_DBC).unwrap();
    let demo = std::fs::read_to_string(here().join("config/demo.toml")).unwrap();
    let text = demo.replace("\"../../../dbc/data/navecu_sensors.dbc\"", &format!("{:?}, {:?}", sensors, gear));
    format!("{text}{direction}")
}

/// Loads `text` as `navd check-config` does (file, DBC files, pipeline).
fn load(dir: &Path, text: &str) -> Result<(Config, Pipeline), navd::Error> {
    let file = dir.join("navd.toml");
    std::fs::write(&file, text).unwrap();
    let cfg = Config::load(&file)?;
    let dbs = cfg.load_databases()?;
    let p = Pipeline::with_databases(&cfg, dbs, 10.0)?;
    Ok((cfg, p))
}

/// `WHEEL_SPEEDS` (id 304, four signed 16-bit little-endian signals of 0.002 m/s) all at `v`.
fn wheels(v: f64) -> Frame {
    let raw = ((v / 0.002).round() as i16).to_le_bytes();
    Frame::new(304, false, &[raw[0], raw[1], raw[0], raw[1], raw[0], raw[1], raw[0], raw[1]], false).unwrap()
}

/// `GEAR_PACKET` with `GEAR = code`: Motorola, start bit 13, 6 bits = bits 5..0 of byte 1.
fn gear(code: u8) -> Frame {
    Frame::new(956, false, &[0, code & 0x3f, 0, 0, 0, 0, 0, 0], false).unwrap()
}

#[test]
fn a_reverse_gear_makes_the_wheel_speeds_reversing() {
    let dir = scratch("replay");
    let (cfg, mut p) = load(&dir, &config_text(&dir, DIRECTION)).unwrap();
    let dbs = cfg.load_databases().unwrap();
    let buses: Vec<BusDb<'_>> = cfg.bus.iter().zip(&dbs).map(|(b, db)| BusDb { name: &b.name, db }).collect();
    let mut mapper = Mapper::new(&cfg.inputs, &buses).unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(dbs[0].max_signals());
    // (time s, gear code or none, wheel speed m/s): no gear yet, D, N, R, P, R then the gear stops
    let mut frames: Vec<(f64, Frame)> = Vec::new();
    for k in 0..60 {
        let t = k as f64 * 0.1;
        let code = match t {
            t if t < 1.0 => None,
            t if t < 2.0 => Some(0),  // D
            t if t < 2.5 => Some(8),  // N
            t if t < 4.0 => Some(16), // R
            t if t < 4.5 => Some(32), // P
            t if t < 5.0 => Some(16), // R, the last gear frame at 4.9 s
            _ => None,
        };
        if let Some(c) = code {
            frames.push((t, gear(c)));
        }
        frames.push((t + 0.01, wheels(1.5)));
    }
    let mut got: Vec<(f64, Direction, f64)> = Vec::new();
    for (t, f) in &frames {
        let t_ns = (t * 1e9) as i64;
        let msg = dbs[0].decode(f, &mut buf).unwrap().unwrap();
        mapper.on_decoded(0, t_ns, msg, &buf, &mut |s| {
            if let Sample::WheelSpeed(w) = s {
                got.push((w.t_ns as f64 * 1e-9, w.direction, w.wheels_mps[0]));
            }
        });
    }
    assert_eq!(got.len(), 60);
    let at = |t: f64| got.iter().find(|g| (g.0 - t).abs() < 1e-6).unwrap().1;
    assert_eq!(at(0.51), Direction::Unknown, "no gear frame yet");
    assert_eq!(at(1.51), Direction::Forward, "D");
    assert_eq!(at(2.21), Direction::Unknown, "N");
    assert_eq!(at(3.01), Direction::Reverse, "R");
    assert_eq!(at(4.21), Direction::Unknown, "P");
    assert_eq!(at(4.91), Direction::Reverse, "R");
    assert_eq!(at(5.31), Direction::Reverse, "0.41 s after the last gear frame, inside the 500 ms timeout");
    assert_eq!(at(5.51), Direction::Unknown, "0.61 s after it: timed out");
    // the speeds stay magnitudes: the direction carries the sign
    assert!(got.iter().all(|g| (g.2 - 1.5).abs() < 1e-9), "{got:?}");
    // the same frames through the whole pipeline: the filter takes them (its input guard rejects none of
    // the 60 samples; no IMU frames here, so the filter does not align and the odometer is not run: the
    // odometer on this path is ecu's `the_odometer_stays_reversing_after_the_gear_times_out`)
    for (t, f) in &frames {
        p.on_frame(0, (t * 1e9) as i64, f, &mut |_| {});
    }
    assert_eq!(p.map_counters().signals_absent, 0);
    let rej = p.estimator().rejections();
    assert_eq!(rej.total(), 0, "the filter rejected samples: {:?}", rej.by_reason);
}

/// `navd check-config` loads the file and builds the pipeline: a bad mapping is refused at the value.
#[test]
fn a_bad_direction_mapping_is_refused_at_its_place() {
    let dir = scratch("refuse");
    // (written, replaced by, where the error points within it, key, words of the reason)
    let cases: [(&str, &str, &str, &str, &[&str]); 4] = [
        ("reverse = [\"R\"]", "reverse = [\"Rev\"]", "\"Rev\"", "inputs.direction.reverse[0]", &["\"Rev\"", "D, S, N, R, P"]),
        ("reverse = [\"R\"]", "reverse = [\"S\"]", "\"S\"", "inputs.direction.reverse[0]", &["also in `forward`"]),
        ("reverse = [\"R\"]", "reverse = []", "[]", "inputs.direction.reverse", &["empty"]),
        ("signal = \"GEAR\"", "signal = \"GEARS\"", "\"GEARS\"", "inputs.direction.signal", &["no signal \"GEARS\""]),
    ];
    for (from, to, place, key, why) in cases {
        let text = config_text(&dir, &DIRECTION.replace(from, to));
        let msg = match load(&dir, &text) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {to}"),
        };
        // the value's line and column on the replaced line
        let line_start = text.find(to).unwrap();
        let line = text[..line_start].matches('\n').count() + 1;
        let col = to.find(place).unwrap() + 1;
        let want = format!("{}:{line}:{col}: config key {key}: ", dir.join("navd.toml").display());
        assert!(msg.starts_with(&want), "{msg}\nexpected it to start with {want}");
        for w in why {
            assert!(msg.contains(w), "{msg}\nexpected {w:?}");
        }
    }
}

/// The real RAV4 drive (comma2k19 segment 40, forward on a highway): its GEAR_PACKET frames (about
/// 1 Hz) decode to "D" (cantools on `000000DE0080`: GEAR 'D'), so every wheel sample after the first
/// one is forward, none reverse. SKIPPED without ../shared.
#[test]
fn the_rav4_gear_packet_says_forward_on_its_drive() {
    let name = "the_rav4_gear_packet_says_forward_on_its_drive";
    let Some(log) = shared_data::path(name, "drives/comma2k19-rav4-seg40/vehicle_can.log") else { return };
    let Some(toyota) = shared_data::path(name, "dbc/opendbc/toyota_2017.dbc") else { return };
    let dir = scratch("rav4");
    let cfg_dir = here().join("config");
    let sensors = cfg_dir.join("../../../dbc/data/navecu_sensors.dbc").canonicalize().unwrap();
    let text = std::fs::read_to_string(cfg_dir.join("rav4.toml"))
        .unwrap()
        .replace("\"../../../../shared/dbc/opendbc/toyota_2017.dbc\"", &format!("{toyota:?}"))
        .replace("\"../../../dbc/data/navecu_sensors.dbc\"", &format!("{sensors:?}"));
    let direction = "\n[inputs.direction]\nbus = \"vehicle\"\nmessage = \"GEAR_PACKET\"\nsignal = \"GEAR\"\n\
                     forward = [\"D\", \"S\"]\nreverse = [\"R\"]\ntimeout_ms = 2000.0\n";
    let (cfg, _) = load(&dir, &format!("{text}{direction}")).unwrap();
    let dbs = cfg.load_databases().unwrap();
    let buses: Vec<BusDb<'_>> = cfg.bus.iter().zip(&dbs).map(|(b, db)| BusDb { name: &b.name, db }).collect();
    let mut mapper = Mapper::new(&cfg.inputs, &buses).unwrap();
    let mut buf = dbc::codec::DecodeBuf::with_capacity(dbs.iter().map(|d| d.max_signals()).max().unwrap());
    let mut r = dbc::candump::Reader::new(std::io::BufReader::new(std::fs::File::open(&log).unwrap()), &log);
    let (mut first_gear, mut counts) = (None, [0usize; 3]);
    while let Some(rec) = r.next_record() {
        let rec = rec.unwrap();
        if rec.iface != "can0" {
            continue;
        }
        if rec.frame.id == 956 && first_gear.is_none() {
            first_gear = Some(rec.t_ns);
        }
        if let Some(Ok(msg)) = dbs[0].decode(&rec.frame, &mut buf) {
            mapper.on_decoded(0, rec.t_ns, msg, &buf, &mut |s| {
                if let Sample::WheelSpeed(w) = s
                    && first_gear.is_some_and(|t| w.t_ns > t)
                {
                    counts[w.direction as usize] += 1;
                }
            });
        }
    }
    eprintln!("RAV4 wheel samples after the first gear frame: forward {}, reverse {}, unknown {}", counts[0], counts[1], counts[2]);
    assert!(counts[0] > 4000, "{counts:?}");
    assert_eq!((counts[1], counts[2]), (0, 0), "{counts:?}");
}
