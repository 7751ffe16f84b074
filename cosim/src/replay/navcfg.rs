//! The navd configuration for a recorded drive: its buses with their databases, and the `[inputs]` mapping
//! of the project's sensor DBC (and of the car's signals from drive.toml's `[vehicle]`), built as navd's
//! own TOML so navd validates it exactly as it validates a file.
//!
//! Mounting: the IMU's and magnetometer's `to_vehicle` are drive.toml's. navd has no IMU time offset, so
//! drive.toml's `time_offset_s` is applied before the bus as a clock shift of the IMU frames (the same
//! shift the benchmark applies to the IMU samples).

use std::collections::BTreeSet;

use crate::drive::recorded::Recorded;
use crate::error::{CosimError, Result};

fn q(s: &str) -> String {
    format!("{s:?}")
}

fn matrix(m: &[[f64; 3]; 3]) -> String {
    let row = |r: &[f64; 3]| format!("[{:?}, {:?}, {:?}]", r[0], r[1], r[2]);
    format!("[{}, {}, {}]", row(&m[0]), row(&m[1]), row(&m[2]))
}

/// navd's configuration TOML for `r`, running `estimator` (a navd estimator name).
pub fn navd_toml(r: &Recorded, estimator: &str) -> String {
    let db = &r.dbs[0];
    // Which sensor-bus messages the log has: inputs whose messages never appear are not configured (their
    // health would only ever say "stopped").
    let present: BTreeSet<&str> = {
        let ids: BTreeSet<(u32, bool)> = r.log.frames.iter().filter(|f| f.bus == 0).map(|f| (f.frame.id, f.frame.extended)).collect();
        db.messages.iter().filter(|m| ids.contains(&(m.id, m.extended))).map(|m| m.name.as_str()).collect()
    };
    let has = |m: &str| present.contains(m);
    let mut t = String::new();
    t += &format!("estimator = {}\n\n", q(estimator));
    t += &format!("[[bus]]\nname = \"sensor\"\ndbc = [{}]\ntransport = {{ kind = \"replay\", log_iface = {} }}\n\n", q(&r.meta.dbc), q(&r.meta.bus));
    if let Some(v) = &r.meta.vehicle {
        t += &format!("[[bus]]\nname = \"vehicle\"\ndbc = [{}]\ntransport = {{ kind = \"replay\", log_iface = {} }}\n\n", q(&v.dbc), q(&v.bus));
    }
    let m = matrix(&r.meta.imu.to_vehicle);
    if has("IMU_ACCEL") && has("IMU_GYRO") {
        t += "[inputs.imu]\nbus = \"sensor\"\n";
        t += "accel = { message = \"IMU_ACCEL\", signals = [\"ACCEL_X\", \"ACCEL_Y\", \"ACCEL_Z\"], unit = \"m/s^2\" }\n";
        t += "gyro = { message = \"IMU_GYRO\", signals = [\"GYRO_X\", \"GYRO_Y\", \"GYRO_Z\"], unit = \"rad/s\" }\n";
        t += &format!("to_vehicle = {m}\npair_window_ms = 5.0\n\n");
    }
    if has("GNSS_LAT_LON") && has("GNSS_ALT_QUALITY") {
        // The epoch ends with GNSS_VEL_NED when the receiver sends velocity, else with GNSS_ALT_QUALITY.
        let trigger = if has("GNSS_VEL_NED") { "GNSS_VEL_NED" } else { "GNSS_ALT_QUALITY" };
        t += &format!("[inputs.gnss]\nbus = \"sensor\"\ntrigger = {}\nepoch_window_ms = 100.0\n", q(trigger));
        t += "lat = { message = \"GNSS_LAT_LON\", signal = \"LATITUDE\", unit = \"deg\" }\n";
        t += "lon = { message = \"GNSS_LAT_LON\", signal = \"LONGITUDE\", unit = \"deg\" }\n";
        t += "alt = { message = \"GNSS_ALT_QUALITY\", signal = \"ALTITUDE\", unit = \"m\" }\n";
        if has("GNSS_VEL_NED") {
            t += "vel_ned = { message = \"GNSS_VEL_NED\", signals = [\"VEL_N\", \"VEL_E\", \"VEL_D\"], unit = \"m/s\" }\n";
            t += "vel_valid = { message = \"GNSS_ALT_QUALITY\", signal = \"VEL_VALID\" }\n";
        }
        t += "fix = { message = \"GNSS_ALT_QUALITY\", signal = \"FIX_TYPE\", map = { \"1\" = \"fix3d\", \"2\" = \"dgnss\", \"4\" = \"rtk-fixed\" } }\n\n";
    }
    match &r.meta.vehicle {
        None => {
            if has("WHEEL_SPEEDS") {
                t += "[inputs.wheels]\nbus = \"sensor\"\nmessage = \"WHEEL_SPEEDS\"\n";
                t += "signals = [\"WHEEL_FL\", \"WHEEL_FR\", \"WHEEL_RL\", \"WHEEL_RR\"]\nunit = \"m/s\"\n\n";
            }
            if has("VEHICLE_MOTION") {
                t += "[inputs.yaw_rate]\nbus = \"sensor\"\nsignal = { message = \"VEHICLE_MOTION\", signal = \"YAW_RATE\", unit = \"rad/s\" }\n\n";
                // As the recorded-drive decoder: VEHICLE_MOTION's speed is the vehicle speed only without wheels.
                if !has("WHEEL_SPEEDS") {
                    t += "[inputs.vehicle_speed]\nbus = \"sensor\"\nsignal = { message = \"VEHICLE_MOTION\", signal = \"SPEED\", unit = \"m/s\" }\n\n";
                }
            }
        }
        Some(v) => {
            if let Some(w) = &v.wheels {
                let s = &w.signals;
                t += &format!(
                    "[inputs.wheels]\nbus = \"vehicle\"\nmessage = {}\nsignals = [{}, {}, {}, {}]\nunit = {}\nscale = {:?}\n\n",
                    q(&w.message),
                    q(&s[0]),
                    q(&s[1]),
                    q(&s[2]),
                    q(&s[3]),
                    q(&w.unit),
                    w.scale
                );
            }
            let sig = |s: &crate::drive::recorded::SignalRef| {
                format!("{{ message = {}, signal = {}, unit = {}, scale = {:?} }}", q(&s.message), q(&s.signal), q(&s.unit), s.scale)
            };
            if let Some(s) = &v.speed {
                t += &format!("[inputs.vehicle_speed]\nbus = \"vehicle\"\nsignal = {}\n\n", sig(s));
            }
            if let Some(s) = &v.yaw_rate {
                t += &format!("[inputs.yaw_rate]\nbus = \"vehicle\"\nsignal = {}\n\n", sig(s));
            }
        }
    }
    if has("MAGNETOMETER") {
        t += "[inputs.mag]\nbus = \"sensor\"\n";
        t += &format!("field = {{ message = \"MAGNETOMETER\", signals = [\"MAG_X\", \"MAG_Y\", \"MAG_Z\"], unit = \"uT\" }}\nto_vehicle = {m}\n\n");
    }
    t
}

/// navd's [`navd::config::Config`] for `r`, validated by navd.
pub fn navd_config(r: &Recorded, estimator: &str) -> Result<navd::config::Config> {
    let text = navd_toml(r, estimator);
    navd::config::Config::from_toml(&text, std::path::Path::new("."))
        .map_err(|e| CosimError::Invalid(format!("navd configuration for drive `{}`: {e}", r.meta.name)))
}
