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

use serde::{Deserialize, Serialize};

use super::frames::{FrameLog, TimedFrame};
use super::{Drive, DriveToml, GnssMeta, GnssSample, ImuMeta, ImuSample, MagSample, NotesMeta, WheelDirection, WheelSample, YawRateSample, dbc_ref};
use crate::error::{CosimError, Result};

/// `drive.toml` of a recorded drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedToml {
    pub name: String,
    /// The sensor DBC reference ([`dbc_ref`]: `project:NAME`, `opendbc:NAME`, or a path relative to the
    /// drive folder).
    pub dbc: String,
    /// Interface name of the sensor bus in sensors.log.
    pub bus: String,
    /// GPS time minus drive clock, s (for `GNSS_TIME`); absent: the drive clock is taken as GPS time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gps_time_offset_s: Option<f64>,
    /// The vehicle's own bus, when the log has its frames.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleBus>,
    pub imu: ImuMeta,
    #[serde(default)]
    pub gnss: GnssMeta,
    #[serde(default)]
    pub notes: NotesMeta,
}

/// One scalar signal of the car's DBC: `si = value * unit_factor(unit) * scale` (units as navd's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalRef {
    pub message: String,
    pub signal: String,
    pub unit: String,
    #[serde(default = "one")]
    pub scale: f64,
}

/// The four wheel speeds (FL, FR, RL, RR) of one message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelsRef {
    pub message: String,
    pub signals: [String; 4],
    pub unit: String,
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

/// `[vehicle]`: the car's bus and which of its signals are wheel speeds, vehicle speed and yaw rate (FRD z:
/// a car whose yaw rate is positive to the left has `scale = -1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleBus {
    /// Interface name in sensors.log.
    pub bus: String,
    /// The car's DBC reference.
    pub dbc: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheels: Option<WheelsRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<SignalRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rate: Option<SignalRef>,
}

impl VehicleBus {
    /// The Toyota RAV4 (TSS-P, opendbc toyota_2017.dbc) powertrain bus `can0`, as navd's config/rav4.toml.
    pub fn toyota_rav4() -> Self {
        let s = |m: &str, g: &str, u: &str, k: f64| SignalRef { message: m.into(), signal: g.into(), unit: u.into(), scale: k };
        Self {
            bus: "can0".into(),
            dbc: "opendbc:toyota_2017.dbc".into(),
            wheels: Some(WheelsRef {
                message: "WHEEL_SPEEDS".into(),
                signals: ["WHEEL_SPEED_FL", "WHEEL_SPEED_FR", "WHEEL_SPEED_RL", "WHEEL_SPEED_RR"].map(String::from),
                unit: "km/h".into(),
                scale: 1.0,
            }),
            speed: Some(s("SPEED", "SPEED", "km/h", 1.0)),
            yaw_rate: Some(s("KINEMATICS", "YAW_RATE", "deg/s", -1.0)),
        }
    }
}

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
            None => g.t_ns as f64 * 1e-9 + gps_time_offset_s.unwrap_or(0.0),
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
        for w in &d.wheels {
            if let Some([fl, fr, rl, rr]) = w.wheels_mps {
                frames.push((w.t_ns, 6, enc.frame("WHEEL_SPEEDS", &[("WHEEL_FL", fl), ("WHEEL_FR", fr), ("WHEEL_RL", rl), ("WHEEL_RR", rr)])?));
            } else if let Some(v) = w.speed_mps
                && d.yaw_rate.is_empty()
            {
                frames.push((w.t_ns, 7, enc.frame("VEHICLE_MOTION", &[("SPEED", v), ("YAW_RATE", 0.0)])?));
            }
        }
        for (k, y) in d.yaw_rate.iter().enumerate() {
            let i = d.wheels.partition_point(|w| w.t_ns <= y.t_ns);
            let v = i.checked_sub(1).and_then(|i| d.wheels[i].speed_mps).unwrap_or(0.0);
            let c = (k % 16) as f64;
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

/// A recorded drive opened: its header, databases (index = bus), frames and truth.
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

/// Reads a recorded drive back into a [`Drive`] (decoding every frame with its bus's DBC).
pub fn read_recorded(dir: &Path) -> Result<Drive> {
    let r = open_recorded(dir)?;
    Ok(decode(&r, &r.log.frames).0)
}

/// What [`decode`] could not use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeCounters {
    /// Frames whose id no DBC of their bus defines.
    pub unknown_id: u64,
    /// Frames that did not decode (wrong length, ...).
    pub decode_errors: u64,
}

fn unit_si(q: navd::units::Quantity, unit: &str, scale: f64) -> Result<f64> {
    navd::units::si_factor(q, unit).map(|f| f * scale).ok_or_else(|| CosimError::Invalid(format!("unit {unit:?} in [vehicle]")))
}

/// The vehicle-bus signal mapping resolved against the car's DBC.
struct VehMap {
    wheels: Option<(usize, [usize; 4], f64)>,
    speed: Option<(usize, usize, f64)>,
    yaw: Option<(usize, usize, f64)>,
}

fn veh_map(v: &VehicleBus, db: &dbc::Database) -> Result<VehMap> {
    use navd::units::Quantity;
    let bad = |what: &str| CosimError::Invalid(format!("[vehicle]: {what} not in {}", v.dbc));
    let msg = |m: &str| db.message_index(m).ok_or_else(|| bad(m));
    let sig = |m: usize, s: &str| db.messages[m].signal_index(s).ok_or_else(|| bad(s));
    let scalar = |r: &Option<SignalRef>, q| -> Result<Option<(usize, usize, f64)>> {
        r.as_ref()
            .map(|r| {
                let m = msg(&r.message)?;
                Ok((m, sig(m, &r.signal)?, unit_si(q, &r.unit, r.scale)?))
            })
            .transpose()
    };
    let wheels = match &v.wheels {
        None => None,
        Some(w) => {
            let m = msg(&w.message)?;
            let mut s = [0; 4];
            for (k, n) in w.signals.iter().enumerate() {
                s[k] = sig(m, n)?;
            }
            Some((m, s, unit_si(Quantity::Speed, &w.unit, w.scale)?))
        }
    };
    Ok(VehMap { wheels, speed: scalar(&v.speed, Quantity::Speed)?, yaw: scalar(&v.yaw_rate, Quantity::AngularRate)? })
}

/// Decodes `frames` (of the drive `r`: its buses and DBCs) into a [`Drive`] with `r`'s header and truth.
/// Frames that do not decode are counted and skipped (corrupted frames of a fault injection).
pub fn decode(r: &Recorded, frames: &[TimedFrame]) -> (Drive, DecodeCounters) {
    let meta = &r.meta;
    let mut d = Drive::empty(&meta.name);
    d.meta = DriveToml { name: meta.name.clone(), imu: meta.imu.clone(), gnss: meta.gnss.clone(), notes: meta.notes.clone() };
    d.truth = r.truth.clone();
    let mut counters = DecodeCounters::default();
    let db = &r.dbs[0];
    let idx = |m: &str| db.message_index(m).unwrap_or(usize::MAX);
    let (m_acc, m_gyr, m_ll, m_alt, m_vel, m_whl, m_veh, m_mag) = (
        idx("IMU_ACCEL"),
        idx("IMU_GYRO"),
        idx("GNSS_LAT_LON"),
        idx("GNSS_ALT_QUALITY"),
        idx("GNSS_VEL_NED"),
        idx("WHEEL_SPEEDS"),
        idx("VEHICLE_MOTION"),
        idx("MAGNETOMETER"),
    );
    let vmap = match (&meta.vehicle, r.dbs.get(1)) {
        (Some(v), Some(vdb)) => veh_map(v, vdb).ok(),
        _ => None,
    };
    let n = r.dbs.iter().map(dbc::Database::max_signals).max().unwrap_or(0);
    let mut buf = dbc::DecodeBuf::with_capacity(n);
    let mut pending_acc: Option<(i64, [f64; 3])> = None;
    let mut has_wheels = false;
    for tf in frames {
        let Some(bdb) = r.dbs.get(tf.bus) else { continue };
        let t = tf.t_ns;
        let mi = match bdb.decode(&tf.frame, &mut buf) {
            None => {
                counters.unknown_id += 1;
                continue;
            }
            Some(Err(_)) => {
                counters.decode_errors += 1;
                continue;
            }
            Some(Ok(mi)) => mi,
        };
        let v = |k: usize| buf.value(k).unwrap_or(0.0);
        if tf.bus == 1 {
            if let Some(vm) = &vmap {
                if let Some((m, s, f)) = vm.wheels.filter(|w| w.0 == mi) {
                    let _ = m;
                    d.wheels.push(WheelSample { t_ns: t, wheels_mps: Some(s.map(|k| v(k) * f)), speed_mps: None, direction: WheelDirection::Unknown });
                }
                if let Some((_, s, f)) = vm.speed.filter(|x| x.0 == mi) {
                    d.wheels.push(WheelSample { t_ns: t, wheels_mps: None, speed_mps: Some(v(s) * f), direction: WheelDirection::Unknown });
                }
                if let Some((_, s, f)) = vm.yaw.filter(|x| x.0 == mi) {
                    d.yaw_rate.push(YawRateSample { t_ns: t, yaw_rate_radps: v(s) * f });
                }
            }
            continue;
        }
        match mi {
            i if i == m_acc => pending_acc = Some((t, [v(0), v(1), v(2)])),
            i if i == m_gyr => {
                if let Some((ta, a)) = pending_acc.take()
                    && ta == t
                {
                    d.imu.push(ImuSample { t_ns: t, accel_mps2: a, gyro_radps: [v(0), v(1), v(2)] });
                }
            }
            i if i == m_ll => d.gnss.push(GnssSample {
                t_ns: t,
                lat_deg: v(0),
                lon_deg: v(1),
                alt_m: 0.0,
                vel_ned_mps: None,
                h_acc_m: None,
                v_acc_m: None,
                fix: None,
            }),
            i if i == m_alt => {
                if let Some(g) = d.gnss.last_mut().filter(|g| g.t_ns == t) {
                    g.alt_m = v(0);
                    g.fix = Some(v(1) as u8);
                    g.h_acc_m = Some(v(4)).filter(|x| *x > 0.0);
                    g.v_acc_m = Some(v(5)).filter(|x| *x > 0.0);
                }
            }
            i if i == m_vel => {
                if let Some(g) = d.gnss.last_mut().filter(|g| g.t_ns == t) {
                    g.vel_ned_mps = Some([v(0), v(1), v(2)]);
                }
            }
            i if i == m_whl => {
                has_wheels = true;
                d.wheels.push(WheelSample { t_ns: t, wheels_mps: Some([v(0), v(1), v(2), v(3)]), speed_mps: None, direction: WheelDirection::Unknown });
            }
            i if i == m_veh => {
                d.yaw_rate.push(YawRateSample { t_ns: t, yaw_rate_radps: v(1) });
                if !has_wheels {
                    d.wheels.push(WheelSample { t_ns: t, wheels_mps: None, speed_mps: Some(v(0)), direction: WheelDirection::Unknown });
                }
            }
            i if i == m_mag => d.mag.push(MagSample { t_ns: t, mag_ut: [v(0), v(1), v(2)] }),
            _ => {}
        }
    }
    (d, counters)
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
