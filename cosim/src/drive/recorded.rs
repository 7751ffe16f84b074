//! The recorded-drive format (first version): one `candump -L` log `sensors.log` of the IMU, GNSS,
//! wheel/vehicle and magnetometer module frames encoded with the project's sensor DBC
//! (dbc/data/navecu_sensors.dbc), `truth.csv` (the generic CSV drive's truth columns) and `drive.toml`
//! (the generic drive.toml keys plus `dbc`, the DBC path relative to the drive folder or absolute, and
//! `bus`, the interface name in the log). canplayer replays `sensors.log` as it is.
//!
//! Frames per sample (all on one bus):
//! - IMU: `IMU_ACCEL` + `IMU_GYRO` (sensor frame, shared rolling `COUNTER`);
//! - GNSS: `GNSS_LAT_LON`, `GNSS_ALT_QUALITY` (`FIX_TYPE` as the generic fix code, an unknown fix written
//!   as 1 single; `H_ACC`/`V_ACC` 0 = unknown), and `GNSS_VEL_NED` when the epoch has a velocity
//!   (`VEL_VALID` = 1);
//! - wheels: `WHEEL_SPEEDS` for a sample with the four wheels;
//! - yaw rate: `VEHICLE_MOTION` at each yaw-rate sample, its `SPEED` the latest vehicle speed before it
//!   (informative; decoding restores the yaw rate, and the vehicle speed only where a drive has no wheels);
//! - magnetometer: `MAGNETOMETER` (uT, sensor frame).
//!
//! Resolution (the DBC's factors): accel 1e-4 m/s^2, gyro 1e-5 rad/s, lat/lon 1e-7 deg, altitude 1 cm,
//! velocity 1 mm/s, wheels 2 mm/s, yaw rate 1e-4 rad/s, field 0.01 uT; times 1 us (candump), truncated.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{Drive, DriveToml, GnssMeta, GnssSample, ImuMeta, ImuSample, MagSample, NotesMeta, WheelSample, YawRateSample};
use crate::error::{CosimError, Result};

/// `drive.toml` of a recorded drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedToml {
    pub name: String,
    /// The sensor DBC (relative to the drive folder, or absolute).
    pub dbc: String,
    /// Interface name of the frames in sensors.log.
    pub bus: String,
    pub imu: ImuMeta,
    #[serde(default)]
    pub gnss: GnssMeta,
    #[serde(default)]
    pub notes: NotesMeta,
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

/// Writes `d` as a recorded drive into `dir`, encoding with the DBC at `dbc_path`.
pub fn write_recorded(d: &Drive, dir: &Path, dbc_path: &Path) -> Result<()> {
    let db = dbc::load_file(dbc_path).map_err(dbc_err)?;
    let enc = Enc { db: &db };
    std::fs::create_dir_all(dir).map_err(|e| CosimError::io(dir, e))?;
    let bus = "can0";
    let mut frames: Vec<(i64, u8, dbc::Frame)> = Vec::new();
    for (k, s) in d.imu.iter().enumerate() {
        let c = (k % 16) as f64;
        let [ax, ay, az] = s.accel_mps2;
        let [gx, gy, gz] = s.gyro_radps;
        frames.push((s.t_ns, 0, enc.frame("IMU_ACCEL", &[("ACCEL_X", ax), ("ACCEL_Y", ay), ("ACCEL_Z", az), ("COUNTER", c)])?));
        frames.push((s.t_ns, 1, enc.frame("IMU_GYRO", &[("GYRO_X", gx), ("GYRO_Y", gy), ("GYRO_Z", gz), ("COUNTER", c)])?));
    }
    for (k, g) in d.gnss.iter().enumerate() {
        frames.push((g.t_ns, 2, enc.frame("GNSS_LAT_LON", &[("LATITUDE", g.lat_deg), ("LONGITUDE", g.lon_deg)])?));
        frames.push((
            g.t_ns,
            3,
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
            let c = (k % 16) as f64;
            frames.push((g.t_ns, 4, enc.frame("GNSS_VEL_NED", &[("VEL_N", n), ("VEL_E", e), ("VEL_D", dn), ("COUNTER", c)])?));
        }
    }
    for w in &d.wheels {
        if let Some([fl, fr, rl, rr]) = w.wheels_mps {
            frames.push((w.t_ns, 5, enc.frame("WHEEL_SPEEDS", &[("WHEEL_FL", fl), ("WHEEL_FR", fr), ("WHEEL_RL", rl), ("WHEEL_RR", rr)])?));
        } else if let Some(v) = w.speed_mps
            && d.yaw_rate.is_empty()
        {
            frames.push((w.t_ns, 6, enc.frame("VEHICLE_MOTION", &[("SPEED", v), ("YAW_RATE", 0.0)])?));
        }
    }
    for (k, y) in d.yaw_rate.iter().enumerate() {
        let i = d.wheels.partition_point(|w| w.t_ns <= y.t_ns);
        let v = i.checked_sub(1).and_then(|i| d.wheels[i].speed_mps).unwrap_or(0.0);
        let c = (k % 16) as f64;
        frames.push((y.t_ns, 6, enc.frame("VEHICLE_MOTION", &[("SPEED", v), ("YAW_RATE", y.yaw_rate_radps), ("COUNTER", c)])?));
    }
    for (k, m) in d.mag.iter().enumerate() {
        let [x, y, z] = m.mag_ut;
        frames.push((m.t_ns, 7, enc.frame("MAGNETOMETER", &[("MAG_X", x), ("MAG_Y", y), ("MAG_Z", z), ("COUNTER", (k % 16) as f64)])?));
    }
    frames.sort_by_key(|(t, o, _)| (*t, *o));
    let log = dir.join("sensors.log");
    let f = std::fs::File::create(&log).map_err(|e| CosimError::io(&log, e))?;
    let mut w = BufWriter::new(f);
    for (t, _, fr) in &frames {
        dbc::candump::write_record(&mut w, *t, bus, fr).map_err(|e| CosimError::io(&log, e))?;
    }
    w.flush().map_err(|e| CosimError::io(&log, e))?;
    let mut truth_only = Drive::empty(&d.meta.name);
    truth_only.truth = d.truth.clone();
    super::csv_io::write_truth(&truth_only.truth, &dir.join("truth.csv"))?;
    let meta = RecordedToml {
        name: d.meta.name.clone(),
        dbc: dbc_path.to_string_lossy().into_owned(),
        bus: bus.into(),
        imu: d.meta.imu.clone(),
        gnss: d.meta.gnss.clone(),
        notes: d.meta.notes.clone(),
    };
    let p = dir.join("drive.toml");
    let text = toml::to_string(&meta).map_err(|e| CosimError::Toml { path: p.clone(), msg: e.to_string() })?;
    std::fs::write(&p, text).map_err(|e| CosimError::io(&p, e))
}

/// Reads a recorded drive back into a [`Drive`] (decoding every frame of `bus` with the DBC).
pub fn read_recorded(dir: &Path) -> Result<Drive> {
    let p = dir.join("drive.toml");
    let text = std::fs::read_to_string(&p).map_err(|e| CosimError::io(&p, e))?;
    let meta: RecordedToml = toml::from_str(&text).map_err(|e| CosimError::Toml { path: p, msg: e.to_string() })?;
    let dbc_path = {
        let q = PathBuf::from(&meta.dbc);
        if q.is_absolute() { q } else { dir.join(q) }
    };
    let db = dbc::load_file(&dbc_path).map_err(dbc_err)?;
    let mut d = Drive::empty(&meta.name);
    d.meta = DriveToml { name: meta.name.clone(), imu: meta.imu.clone(), gnss: meta.gnss.clone(), notes: meta.notes.clone() };
    let idx = |m: &str| db.message_index(m).ok_or_else(|| dbc_err(format!("no message {m}")));
    let (m_acc, m_gyr, m_ll, m_alt, m_vel, m_whl, m_veh, m_mag) = (
        idx("IMU_ACCEL")?,
        idx("IMU_GYRO")?,
        idx("GNSS_LAT_LON")?,
        idx("GNSS_ALT_QUALITY")?,
        idx("GNSS_VEL_NED")?,
        idx("WHEEL_SPEEDS")?,
        idx("VEHICLE_MOTION")?,
        idx("MAGNETOMETER")?,
    );
    let mut buf = dbc::DecodeBuf::with_capacity(db.max_signals());
    let log = dir.join("sensors.log");
    let f = std::fs::File::open(&log).map_err(|e| CosimError::io(&log, e))?;
    let mut rdr = dbc::candump::Reader::new(std::io::BufReader::new(f), &log);
    let mut pending_acc: Option<(i64, [f64; 3])> = None;
    let mut has_wheels = false;
    while let Some(rec) = rdr.next_record() {
        let rec = rec.map_err(dbc_err)?;
        if rec.iface != meta.bus {
            continue;
        }
        let t = rec.t_ns;
        let Some(r) = db.decode(&rec.frame, &mut buf) else { continue };
        let mi = r.map_err(dbc_err)?;
        let v = |k: usize| buf.value(k).unwrap_or(0.0);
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
                d.wheels.push(WheelSample { t_ns: t, wheels_mps: Some([v(0), v(1), v(2), v(3)]), speed_mps: None });
            }
            i if i == m_veh => {
                d.yaw_rate.push(YawRateSample { t_ns: t, yaw_rate_radps: v(1) });
                if !has_wheels {
                    d.wheels.push(WheelSample { t_ns: t, wheels_mps: None, speed_mps: Some(v(0)) });
                }
            }
            i if i == m_mag => d.mag.push(MagSample { t_ns: t, mag_ut: [v(0), v(1), v(2)] }),
            _ => {}
        }
    }
    let tp = dir.join("truth.csv");
    if tp.exists() {
        d.truth = super::csv_io::read_truth_file(&tp)?;
    }
    Ok(d)
}
