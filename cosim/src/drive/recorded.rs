//! The recorded-drive format: one `candump -L` log `sensors.log` of everything the ECU sees on its buses,
//! `truth.csv` (the generic CSV drive's truth columns) and `drive.toml` (the generic drive.toml keys plus
//! the buses and their DBC references). canplayer replays `sensors.log` as it is.
//!
//! Buses:
//! - the sensor bus (`bus`, `can0`; `can1` when there is a vehicle bus), frames encoded with the project's
//!   sensor DBC (`dbc`, normally `project:navecu_sensors.dbc`, see [`super::dbc_ref`]);
//! - optionally the vehicle's own bus (`[vehicle]`, `can0`), frames exactly as recorded in the car,
//!   decoded with the car's DBC (e.g. `opendbc:toyota_2017.dbc`) by the signal mapping in `[vehicle]`.
//!
//! Sensor-bus frames per sample:
//! - IMU: `IMU_ACCEL` + `IMU_GYRO` (sensor frame, shared rolling `COUNTER`);
//! - GNSS: `GNSS_TIME` (sent first: GPS week, time of week at 1 ms, leap seconds 18: the epoch's own GPS
//!   time when the source has one, e.g. comma2k19's UTC + 18 s, else the drive clock plus
//!   `gps_time_offset_s`, else the drive clock itself), `GNSS_LAT_LON`,
//!   `GNSS_ALT_QUALITY` (`FIX_TYPE` as the generic fix code, an unknown fix written as 1 single;
//!   `H_ACC`/`V_ACC` 0 = unknown), and `GNSS_VEL_NED` when the epoch has a velocity (`VEL_VALID` = 1);
//! - wheels: `WHEEL_SPEEDS` for a sample with the four wheels (only without a vehicle bus);
//! - yaw rate: `VEHICLE_MOTION` at each yaw-rate sample, its `SPEED` the latest vehicle speed before it
//!   (only without a vehicle bus);
//! - magnetometer: `MAGNETOMETER` (uT, sensor frame).
//!
//! Resolution (the DBC's factors): accel 1e-4 m/s^2, gyro 1e-5 rad/s, lat/lon 1e-7 deg, altitude 1 cm,
//! velocity 1 mm/s, wheels 2 mm/s, yaw rate 1e-4 rad/s, field 0.01 uT; times 1 us (candump), truncated.

use std::path::Path;

use super::frames::{FrameLog, TimedFrame};
use super::{Drive, dbc_ref};
use crate::error::{CosimError, Result};

/// `drive.toml` of a recorded drive and its `[vehicle]`: one definition, shared with hil (frames layer).
pub use ::frames::drive_toml::{RecordedToml, SignalRef, VehicleBus, WheelsRef};

/// The vehicle's own frames to put into a recorded drive, as recorded (bus index ignored).
#[derive(Debug, Clone)]
pub struct VehicleFrames {
    pub bus: VehicleBus,
    pub frames: Vec<(i64, dbc::Frame)>,
}

/// How to write a recorded drive.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// The sensor DBC reference (written into drive.toml as it is).
    pub dbc: String,
    /// The car's own bus and frames.
    pub vehicle: Option<VehicleFrames>,
    /// GPS time minus drive clock, s.
    pub gps_time_offset_s: Option<f64>,
    /// Each GNSS epoch's own GPS time, s since the GPS epoch (same length as the drive's GNSS epochs);
    /// when absent, the drive clock plus `gps_time_offset_s`.
    pub gnss_gps_time_s: Option<Vec<f64>>,
}

fn dbc_err(e: impl std::fmt::Display) -> CosimError {
    CosimError::Invalid(format!("sensor DBC: {e}"))
}

struct Enc<'a> {
    db: &'a dbc::Database,
}

impl Enc<'_> {
    fn frame(&self, msg: &str, pairs: &[(&str, f64)]) -> Result<dbc::Frame> {
        let m = self.db.message_by_name(msg).ok_or_else(|| dbc_err(format!("no message {msg}")))?;
        let opts = dbc::EncodeOptions { out_of_range: dbc::OutOfRange::Clamp, ..Default::default() };
        m.encode_named(pairs, opts).map_err(dbc_err)
    }
}

/// Seconds per GPS week.
const WEEK_S: f64 = 604_800.0;

/// The sensor-bus frames of `d` (bus index 0), sorted by time; the wheel and yaw-rate frames are left out
/// when `with_vehicle_signals` is false (the car's own frames carry them).
pub fn encode_sensor_frames(
    d: &Drive,
    db: &dbc::Database,
    with_vehicle_signals: bool,
    gps_time_offset_s: Option<f64>,
    gnss_gps_time_s: Option<&[f64]>,
) -> Result<Vec<TimedFrame>> {
    let enc = Enc { db };
    let mut frames: Vec<(i64, u8, dbc::Frame)> = Vec::new();
    for (k, s) in d.imu.iter().enumerate() {
        let c = (k % 16) as f64;
        let [ax, ay, az] = s.accel_mps2;
        let [gx, gy, gz] = s.gyro_radps;
        frames.push((s.t_ns, 0, enc.frame("IMU_ACCEL", &[("ACCEL_X", ax), ("ACCEL_Y", ay), ("ACCEL_Z", az), ("COUNTER", c)])?));
        frames.push((s.t_ns, 1, enc.frame("IMU_GYRO", &[("GYRO_X", gx), ("GYRO_Y", gy), ("GYRO_Z", gz), ("COUNTER", c)])?));
    }
    for (k, g) in d.gnss.iter().enumerate() {
        let c = (k % 16) as f64;
        let gps_s = match gnss_gps_time_s.and_then(|v| v.get(k)) {
            Some(t) => *t,
            None => ecu::time::ns_to_s(g.t_ns) + gps_time_offset_s.unwrap_or(0.0),
        }
        .max(0.0);
        let week = (gps_s / WEEK_S).floor();
        let tow = ((gps_s - week * WEEK_S) * 1000.0).floor() / 1000.0;
        frames.push((g.t_ns, 2, enc.frame("GNSS_TIME", &[("GPS_TOW", tow), ("GPS_WEEK", week), ("LEAP_SECONDS", 18.0), ("COUNTER", c)])?));
        frames.push((g.t_ns, 3, enc.frame("GNSS_LAT_LON", &[("LATITUDE", g.lat_deg), ("LONGITUDE", g.lon_deg)])?));
        frames.push((
            g.t_ns,
            4,
            enc.frame(
                "GNSS_ALT_QUALITY",
                &[
                    ("ALTITUDE", g.alt_m),
                    ("FIX_TYPE", f64::from(g.fix.unwrap_or(1))),
                    ("VEL_VALID", if g.vel_ned_mps.is_some() { 1.0 } else { 0.0 }),
                    ("H_ACC", g.h_acc_m.unwrap_or(0.0)),
                    ("V_ACC", g.v_acc_m.unwrap_or(0.0)),
                ],
            )?,
        ));
        if let Some([n, e, dn]) = g.vel_ned_mps {
            frames.push((g.t_ns, 5, enc.frame("GNSS_VEL_NED", &[("VEL_N", n), ("VEL_E", e), ("VEL_D", dn), ("COUNTER", c)])?));
        }
    }
    if with_vehicle_signals {
        // VEHICLE_MOTION's rolling counter steps once per message, whichever loop writes it
        let mut motion = 0usize;
        for w in &d.wheels {
            if let Some([fl, fr, rl, rr]) = w.wheels_mps {
                frames.push((w.t_ns, 6, enc.frame("WHEEL_SPEEDS", &[("WHEEL_FL", fl), ("WHEEL_FR", fr), ("WHEEL_RL", rl), ("WHEEL_RR", rr)])?));
            } else if let Some(v) = w.speed_mps
                && d.yaw_rate.is_empty()
            {
                let c = (motion % 16) as f64;
                motion += 1;
                frames.push((w.t_ns, 7, enc.frame("VEHICLE_MOTION", &[("SPEED", v), ("YAW_RATE", 0.0), ("COUNTER", c)])?));
            }
        }
        for (k, y) in d.yaw_rate.iter().enumerate() {
            let i = d.wheels.partition_point(|w| w.t_ns <= y.t_ns);
            let v = i.checked_sub(1).and_then(|i| d.wheels[i].speed_mps).unwrap_or(0.0);
            let c = ((motion + k) % 16) as f64;
            frames.push((y.t_ns, 7, enc.frame("VEHICLE_MOTION", &[("SPEED", v), ("YAW_RATE", y.yaw_rate_radps), ("COUNTER", c)])?));
        }
    }
    for (k, m) in d.mag.iter().enumerate() {
        let [x, y, z] = m.mag_ut;
        frames.push((m.t_ns, 8, enc.frame("MAGNETOMETER", &[("MAG_X", x), ("MAG_Y", y), ("MAG_Z", z), ("COUNTER", (k % 16) as f64)])?));
    }
    frames.sort_by_key(|(t, o, _)| (*t, *o));
    Ok(frames.into_iter().map(|(t_ns, _, frame)| TimedFrame { t_ns, bus: 0, frame }).collect())
}

/// Writes `d` as a recorded drive into `dir`, encoding with the DBC file at `dbc_path` (stored in
/// drive.toml as a portable reference, see [`dbc_ref::portable_ref`]).
pub fn write_recorded(d: &Drive, dir: &Path, dbc_path: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| CosimError::io(dir, e))?;
    let dbc = dbc_ref::portable_ref(&dbc_path.to_string_lossy(), dir)?;
    write_recorded_with(d, dir, &RecordOptions { dbc, vehicle: None, gps_time_offset_s: None, gnss_gps_time_s: None })
}

/// Writes `d` as a recorded drive into `dir` with the options `o`.
pub fn write_recorded_with(d: &Drive, dir: &Path, o: &RecordOptions) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| CosimError::io(dir, e))?;
    let db = dbc_ref::load(&o.dbc, dir)?;
    let sensor_bus = if o.vehicle.is_some() { "can1" } else { "can0" };
    let mut log = FrameLog { ifaces: vec![sensor_bus.to_string()], frames: encode_sensor_frames(d, &db, o.vehicle.is_none(), o.gps_time_offset_s, o.gnss_gps_time_s.as_deref())? };
    if let Some(v) = &o.vehicle {
        if v.bus.bus == sensor_bus {
            return Err(CosimError::Invalid(format!("the vehicle bus may not be {sensor_bus}, the sensor bus")));
        }
        dbc_ref::load(&v.bus.dbc, dir)?;
        log.ifaces.push(v.bus.bus.clone());
        log.frames.extend(v.frames.iter().map(|(t_ns, frame)| TimedFrame { t_ns: *t_ns, bus: 1, frame: *frame }));
        log.sort();
    }
    log.write(&dir.join("sensors.log"))?;
    super::csv_io::write_truth(&d.truth, &dir.join("truth.csv"))?;
    let meta = RecordedToml {
        name: d.meta.name.clone(),
        dbc: o.dbc.clone(),
        bus: sensor_bus.into(),
        gps_time_offset_s: o.gps_time_offset_s,
        vehicle: o.vehicle.as_ref().map(|v| v.bus.clone()),
        imu: d.meta.imu.clone(),
        gnss: d.meta.gnss.clone(),
        notes: d.meta.notes.clone(),
    };
    let p = dir.join("drive.toml");
    let text = toml::to_string(&meta).map_err(|e| CosimError::Toml { path: p.clone(), msg: e.to_string() })?;
    std::fs::write(&p, text).map_err(|e| CosimError::io(&p, e))
}

/// A recorded drive opened: its header, databases (index = bus), frames and truth. navd's configuration
/// for it names bus 0 `sensor` and bus 1 `vehicle` ([`crate::replay::navcfg`]).
#[derive(Debug, Clone)]
pub struct Recorded {
    pub meta: RecordedToml,
    /// Bus 0 = sensor bus, bus 1 = vehicle bus (when there is one).
    pub dbs: Vec<dbc::Database>,
    pub log: FrameLog,
    pub truth: Vec<super::TruthSample>,
}

/// Opens the recorded drive in `dir`.
pub fn open_recorded(dir: &Path) -> Result<Recorded> {
    let p = dir.join("drive.toml");
    let text = std::fs::read_to_string(&p).map_err(|e| CosimError::io(&p, e))?;
    let meta: RecordedToml = toml::from_str(&text).map_err(|e| CosimError::Toml { path: p, msg: e.to_string() })?;
    let mut dbs = vec![dbc_ref::load(&meta.dbc, dir)?];
    let mut ifaces = vec![meta.bus.clone()];
    if let Some(v) = &meta.vehicle {
        dbs.push(dbc_ref::load(&v.dbc, dir)?);
        ifaces.push(v.bus.clone());
    }
    let log = FrameLog::read(&dir.join("sensors.log"), &ifaces)?;
    let tp = dir.join("truth.csv");
    let truth = if tp.exists() { super::csv_io::read_truth_file(&tp)? } else { Vec::new() };
    Ok(Recorded { meta, dbs, log, truth })
}

/// Reads a recorded drive back into a [`Drive`] (sensor frame): every frame through navd's input mapper
/// and rolling-counter check, see [`super::navd_path::drive_view`].
pub fn read_recorded(dir: &Path) -> Result<Drive> {
    let r = open_recorded(dir)?;
    Ok(super::navd_path::drive_view(&r, &r.log.frames)?.0)
}

impl Recorded {
    /// Any drive as a recorded drive in memory (sensor bus only, encoded with the project's sensor DBC).
    pub fn from_drive(d: &Drive) -> Result<Self> {
        let db = dbc_ref::load(dbc_ref::SENSOR_REF, Path::new("."))?;
        let frames = encode_sensor_frames(d, &db, true, None, None)?;
        let meta = RecordedToml {
            name: d.meta.name.clone(),
            dbc: dbc_ref::SENSOR_REF.into(),
            bus: "can0".into(),
            gps_time_offset_s: None,
            vehicle: None,
            imu: d.meta.imu.clone(),
            gnss: d.meta.gnss.clone(),
            notes: d.meta.notes.clone(),
        };
        Ok(Self { meta, dbs: vec![db], log: FrameLog { ifaces: vec!["can0".into()], frames }, truth: d.truth.clone() })
    }
}
