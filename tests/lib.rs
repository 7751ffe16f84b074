//! Helpers shared by the end-to-end tests in `tests/tests/`.

use std::path::PathBuf;

use cosim::drive::recorded::Recorded;
use dbc::Frame;
use ecu::sample::Stream;
use ecu::{GnssFix, GnssSample, ImuSample, MagSample, Sample, VehicleSpeedSample, WheelSpeedSample, YawRateSample};
use frames::health::HealthMonitor;
use frames::output::{Health, OutputEncoder, Status};
use frames::units::{Quantity, si_factor};

/// The `shared` folder beside the checkout (`../shared`), where the real drives and DBC files live.
/// Its data may not be copied into the repository, so tests read it from there.
pub fn shared_dir() -> PathBuf {
    shared_data::root()
}

/// `shared/<sub>` when it exists; otherwise a loud SKIPPED line and `None` (a failure in CI: the
/// `shared-data` crate's rule).
pub fn shared_or_skip(sub: &str) -> Option<PathBuf> {
    shared_data::path(sub, sub)
}

fn rotate(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

fn factor(q: Quantity, unit: &str) -> f64 {
    si_factor(q, unit).unwrap_or(f64::NAN)
}

/// The core's offline replay of a recorded drive, written independently of navd's input mapping: the
/// log's frames (in log order) decoded with the drive's DBCs by message and signal NAME, the samples of the
/// recorded-drive format built from them (IMU halves at one time stamp, a GNSS epoch completed by
/// GNSS_VEL_NED, the car's mapped wheel/speed/yaw messages), fed straight into the `ecu` estimator; after
/// every frame that decodes, the estimate of each output instant that has passed (phase from the first frame, one per
/// period) is encoded with navd's output encoder, its NAV_STATUS health from navd's health monitor with
/// the timeouts navd documents (5 x GenMsgCycleTime). Returns every output frame with its epoch time.
pub fn core_offline_replay(r: &Recorded, estimator: &str, output_hz: f64) -> Vec<(i64, Frame)> {
    let kind: ecu::EstimatorKind = estimator.parse().unwrap_or_else(|e| panic!("core_offline_replay: {e}"));
    let mut est = ecu::build(kind, &ecu::EstimatorConfig::default()).unwrap_or_else(|e| panic!("core_offline_replay: building {kind}: {e}"));
    let mut enc = OutputEncoder::new().unwrap_or_else(|e| panic!("core_offline_replay: the output encoder: {e}"));
    let m = r.meta.imu.to_vehicle;
    let sdb = &r.dbs[0];
    let present = |name: &str| {
        sdb.message_by_name(name).is_some_and(|msg| r.log.frames.iter().any(|f| f.bus == 0 && f.frame.id == msg.id))
    };
    let cyc = |name: &str| sdb.message_by_name(name).and_then(|msg| msg.cycle_time_ms).map(|c| (c as f64 * 5.0 * 1e6) as i64);
    let veh = r.meta.vehicle.as_ref();
    let vcyc = |name: Option<&str>| {
        let db = r.dbs.get(1)?;
        db.message_by_name(name?).map(|m| m.cycle_time_ms.map_or(500_000_000, |c| (c as f64 * 5.0 * 1e6) as i64))
    };
    // (imu, gnss, wheels, yaw rate, vehicle speed, mag), put into a Stream-indexed array below
    let (imu, gnss, wheels, yaw, speed, mag) = match veh {
        None => (
            cyc("IMU_ACCEL"),
            cyc("GNSS_VEL_NED"),
            if present("WHEEL_SPEEDS") { cyc("WHEEL_SPEEDS") } else { None },
            if present("VEHICLE_MOTION") { cyc("VEHICLE_MOTION") } else { None },
            if present("VEHICLE_MOTION") && !present("WHEEL_SPEEDS") { cyc("VEHICLE_MOTION") } else { None },
            if present("MAGNETOMETER") { cyc("MAGNETOMETER") } else { None },
        ),
        Some(v) => (
            cyc("IMU_ACCEL"),
            cyc("GNSS_VEL_NED"),
            vcyc(v.wheels.as_ref().map(|w| w.message.as_str())),
            vcyc(v.yaw_rate.as_ref().map(|w| w.message.as_str())),
            vcyc(v.speed.as_ref().map(|w| w.message.as_str())),
            if present("MAGNETOMETER") { cyc("MAGNETOMETER") } else { None },
        ),
    };
    let mut timeouts = [None; Stream::COUNT];
    for (s, t) in [(Stream::Imu, imu), (Stream::Gnss, gnss), (Stream::WheelSpeed, wheels), (Stream::YawRate, yaw), (Stream::VehicleSpeed, speed), (Stream::Mag, mag)] {
        timeouts[s as usize] = t;
    }
    let mut health = HealthMonitor::new(timeouts);
    let (deg, u_t) = (factor(Quantity::Angle, "deg"), factor(Quantity::MagneticField, "uT"));
    let period = (1e9 / output_hz).round() as i64;
    let mut next: Option<i64> = None;
    let mut rejected = 0u64;
    let (mut gz, mut yr) = (None::<f64>, None::<f64>);
    let mut accel: Option<(i64, [f64; 3])> = None;
    let mut gnss: Option<GnssSample> = None;
    let mut out = Vec::new();
    let n = r.dbs.iter().map(dbc::Database::max_signals).max().unwrap_or(0);
    let mut buf = dbc::DecodeBuf::with_capacity(n);
    for f in &r.log.frames {
        let mut samples: Vec<Sample> = Vec::new();
        let db = &r.dbs[f.bus];
        // Output instants are checked after frames that decode (navd documents its frame clock as the
        // times of the frames it understands: unknown ids and undecodable frames do not advance it).
        let Some(Ok(mi)) = db.decode(&f.frame, &mut buf) else { continue };
        {
            let msg = &db.messages[mi];
            let val = |name: &str| msg.signal_index(name).and_then(|k| buf.value(k)).unwrap_or(f64::NAN);
            let t = f.t_ns;
            if f.bus == 0 {
                match msg.name.as_str() {
                    "IMU_ACCEL" => accel = Some((t, [val("ACCEL_X"), val("ACCEL_Y"), val("ACCEL_Z")])),
                    "IMU_GYRO" => {
                        if let Some((_, a)) = accel.take().filter(|(ta, _)| *ta == t) {
                            let g = [val("GYRO_X"), val("GYRO_Y"), val("GYRO_Z")];
                            samples.push(Sample::Imu(ImuSample { t_ns: t, accel_frd_mps2: rotate(&m, a), gyro_frd_radps: rotate(&m, g) }));
                        }
                    }
                    "GNSS_LAT_LON" => {
                        gnss = Some(GnssSample {
                            t_ns: t,
                            lat_rad: val("LATITUDE") * deg,
                            lon_rad: val("LONGITUDE") * deg,
                            alt_m: f64::NAN,
                            vel_ned_mps: None,
                            fix: GnssFix::None,
                            num_sats: None,
                            hdop: None,
                            h_acc_m: None,
                            speed_acc_mps: None,
                        })
                    }
                    "GNSS_ALT_QUALITY" => {
                        if let Some(g) = &mut gnss {
                            g.alt_m = val("ALTITUDE");
                            g.fix = match val("FIX_TYPE") as i64 {
                                1 => GnssFix::Fix3d,
                                2 => GnssFix::Dgnss,
                                4 => GnssFix::RtkFixed,
                                _ => GnssFix::None,
                            };
                            g.vel_ned_mps = (val("VEL_VALID") != 0.0).then_some([f64::NAN; 3]);
                            // The DBC's H_ACC: 0 = unknown (the recorder writes the drive's accuracy).
                            g.h_acc_m = Some(val("H_ACC")).filter(|&h| h > 0.0);
                        }
                    }
                    "GNSS_VEL_NED" => {
                        if let Some(mut g) = gnss.take() {
                            g.vel_ned_mps = g.vel_ned_mps.map(|_| [val("VEL_N"), val("VEL_E"), val("VEL_D")]);
                            g.t_ns = t;
                            samples.push(Sample::Gnss(g));
                        }
                    }
                    "WHEEL_SPEEDS" if veh.is_none() => samples.push(Sample::WheelSpeed(WheelSpeedSample {
                        t_ns: t,
                        wheels_mps: [val("WHEEL_FL"), val("WHEEL_FR"), val("WHEEL_RL"), val("WHEEL_RR")],
                        direction: ecu::Direction::Unknown,
                    })),
                    "VEHICLE_MOTION" if veh.is_none() => {
                        samples.push(Sample::YawRate(YawRateSample { t_ns: t, yaw_rate_radps: val("YAW_RATE") }));
                        if !present("WHEEL_SPEEDS") {
                            samples.push(Sample::VehicleSpeed(VehicleSpeedSample { t_ns: t, speed_mps: val("SPEED"), direction: ecu::Direction::Unknown }));
                        }
                    }
                    "MAGNETOMETER" => {
                        let b = [val("MAG_X") * u_t, val("MAG_Y") * u_t, val("MAG_Z") * u_t];
                        samples.push(Sample::Mag(MagSample { t_ns: t, mag_frd_t: rotate(&m, b) }));
                    }
                    _ => {}
                }
            } else if let Some(v) = veh {
                if let Some(w) = v.wheels.as_ref().filter(|w| w.message == msg.name) {
                    let k = factor(Quantity::Speed, &w.unit) * w.scale;
                    samples.push(Sample::WheelSpeed(WheelSpeedSample { t_ns: t, wheels_mps: w.signals.clone().map(|s| val(&s) * k), direction: ecu::Direction::Unknown }));
                }
                if let Some(s) = v.speed.as_ref().filter(|s| s.message == msg.name) {
                    let k = factor(Quantity::Speed, &s.unit) * s.scale;
                    samples.push(Sample::VehicleSpeed(VehicleSpeedSample { t_ns: t, speed_mps: val(&s.signal) * k, direction: ecu::Direction::Unknown }));
                }
                if let Some(s) = v.yaw_rate.as_ref().filter(|s| s.message == msg.name) {
                    let k = factor(Quantity::AngularRate, &s.unit) * s.scale;
                    samples.push(Sample::YawRate(YawRateSample { t_ns: t, yaw_rate_radps: val(&s.signal) * k }));
                }
            }
        }
        for s in &samples {
            health.on_sample(s);
            match s {
                Sample::Imu(i) => gz = Some(i.gyro_frd_radps[2]),
                Sample::YawRate(y) => yr = Some(y.yaw_rate_radps),
                _ => {}
            }
            if est.process(s).is_err() {
                rejected += 1;
            }
        }
        let due = *next.get_or_insert(f.t_ns);
        if f.t_ns >= due {
            let mut e = est.estimate();
            let yaw = match (gz, yr) {
                (Some(g), _) => g - e.gyro_bias_frd_radps[2],
                (None, Some(y)) => y,
                (None, None) => 0.0,
            };
            let (h, _) = health.update(f.t_ns);
            if h[Stream::Imu as usize] != Health::Ok && h[Stream::Imu as usize] != Health::NotConfigured {
                e.mode = ecu::Mode::Degraded;
            }
            let frames = enc.encode(f.t_ns, &e, yaw, e.distance_m.max(0.0), &Status { health: h, rejected });
            out.extend(frames.iter().map(|fr| (f.t_ns, *fr)));
            next = Some(due + ((f.t_ns - due) / period + 1) * period);
        }
    }
    out
}
