//! The variable table: the single source of both the FFI getters/setters (by value reference) and
//! `modelDescription.xml` (see `xml.rs`).

use crate::model::{Outputs, PROFILE_NAMES, Params};

pub use fmi_export::vars::{Causality, Kind, Value, Var, Variability};
use fmi_export::ModelInfo;

const fn param(name: &'static str, vr: u32, kind: Kind, start: f64, unit: &'static str, d: &'static str) -> Var {
    Var::param(name, vr, kind, start, unit, d)
}
const fn out(name: &'static str, vr: u32, unit: &'static str, d: &'static str) -> Var {
    Var::output(name, vr, Kind::Real, Variability::Continuous, unit, d)
}
/// A discrete output of a non-Real kind (they change only at communication points for an importer).
const fn out_of(name: &'static str, vr: u32, kind: Kind, unit: &'static str, d: &'static str) -> Var {
    Var::output(name, vr, kind, Variability::Discrete, unit, d)
}

pub const MODEL_NAME: &str = "navecu_plant";
pub const MODEL_IDENTIFIER: &str = "navecu_plant";
/// Changed whenever the table changes.
pub const GUID: &str = "{6e1a0c52-8f0b-4b7e-9d3e-5c1a7b2e0003}";

/// What modelDescription.xml says besides the variables.
pub const INFO: ModelInfo = ModelInfo {
    model_name: MODEL_NAME,
    model_identifier: MODEL_IDENTIFIER,
    guid: GUID,
    description: "Kinematic bicycle vehicle plant with ideal IMU (FRD), wheel and GNSS outputs",
    generation_tool: "navecu fmi-plant",
    stop_time_s: 200.0,
    step_size_s: 0.01,
};

/// Every variable. Value references are unique across all variables (FMI 3.0).
pub const VARS: &[Var] = &[
    param("wheelbase_m", 0, Kind::Real, 2.7, "m", "Wheelbase L"),
    param("track_m", 1, Kind::Real, 1.6, "m", "Track width W"),
    param("lat0_deg", 2, Kind::Real, 56.95, "deg", "Start latitude"),
    param("lon0_deg", 3, Kind::Real, 24.1, "deg", "Start longitude"),
    param("alt0_m", 4, Kind::Real, 10.0, "m", "Ellipsoidal height (constant)"),
    param("fault_time_s", 5, Kind::Real, -1.0, "s", "Test hook: fault_kind is raised by the first doStep ending after this time (negative = never)"),
    param("profile", 6, Kind::Integer, 0.0, "", "Profile: 0 urban200, 1 circle"),
    param("fault_kind", 7, Kind::Integer, 0.0, "", "Test hook: 0 none, 1 doStep returns Discard, 2 doStep returns Error, 3 doStep panics (caught: Error)"),
    out("north_m", 10, "m", "True position north of the start"),
    out("east_m", 11, "m", "True position east of the start"),
    out("alt_m", 12, "m", "True ellipsoidal height"),
    out("lat_deg", 13, "deg", "True latitude (WGS-84) = ideal GNSS latitude"),
    out("lon_deg", 14, "deg", "True longitude (WGS-84) = ideal GNSS longitude"),
    out("vel_n_mps", 15, "m/s", "True velocity north"),
    out("vel_e_mps", 16, "m/s", "True velocity east"),
    out("speed_mps", 17, "m/s", "True speed of the rear-axle centre"),
    out("heading_rad", 18, "rad", "True heading, clockwise from north, [0, 2 pi)"),
    out("yaw_rate_radps", 19, "rad/s", "True yaw rate, FRD z (right turn positive)"),
    out("steer_rad", 20, "rad", "Steering angle (right positive)"),
    out("accel_x_frd_mps2", 21, "m/s2", "Ideal IMU specific force, FRD x"),
    out("accel_y_frd_mps2", 22, "m/s2", "Ideal IMU specific force, FRD y"),
    out("accel_z_frd_mps2", 23, "m/s2", "Ideal IMU specific force, FRD z"),
    out("gyro_x_frd_radps", 24, "rad/s", "Ideal IMU angular rate, FRD x"),
    out("gyro_y_frd_radps", 25, "rad/s", "Ideal IMU angular rate, FRD y"),
    out("gyro_z_frd_radps", 26, "rad/s", "Ideal IMU angular rate, FRD z"),
    out("wheel_fl_mps", 27, "m/s", "Ideal wheel speed front left"),
    out("wheel_fr_mps", 28, "m/s", "Ideal wheel speed front right"),
    out("wheel_rl_mps", 29, "m/s", "Ideal wheel speed rear left"),
    out("wheel_rr_mps", 30, "m/s", "Ideal wheel speed rear right"),
    out("gnss_lat_deg", 31, "deg", "Ideal GNSS latitude"),
    out("gnss_lon_deg", 32, "deg", "Ideal GNSS longitude"),
    // Boolean and String (FMI 2.0 and 3.0)
    param("mirror_steer", 8, Kind::Boolean, 0.0, "", "Mirror the steering profile: left turns where it turns right"),
    Var::param_text("profile_name", 9, "", "Profile by name (urban200, circle); empty = by the Integer `profile`, else it takes precedence"),
    out_of("standstill", 33, Kind::Boolean, "", "True while the speed is below 0.01 m/s"),
    out_of("active_profile", 34, Kind::String, "", "Name of the profile being driven"),
    // FMI 3.0 only: the other widths, as dashboard and CAN-style signals
    param("speed_scale", 40, Kind::Float32, 1.0, "1", "Factor on the profile's speed and acceleration"),
    out_of("speed_kph", 41, Kind::Float32, "km/h", "Speed in km/h, single precision"),
    out_of("turn_direction", 42, Kind::Int8, "", "Steering direction: -1 left, 0 straight (|steer| < 1 mrad), 1 right"),
    out_of("speed_display_kph", 43, Kind::UInt8, "", "Speedometer display: speed rounded to whole km/h (at most 255)"),
    out_of("yaw_rate_cdegps", 44, Kind::Int16, "", "Yaw rate in 0.01 deg/s, rounded (CAN-style signed 16-bit)"),
    out_of("heading_cdeg", 45, Kind::UInt16, "", "Heading in 0.01 deg, rounded, [0, 36000) (CAN-style unsigned 16-bit)"),
    out_of("time_ms", 46, Kind::UInt32, "", "Plant time in whole milliseconds, rounded"),
    out_of("time_ns", 47, Kind::Int64, "", "Plant time in integer nanoseconds, rounded (the project's timestamp unit)"),
    out_of("steps_done", 48, Kind::UInt64, "", "Communication steps completed since initialisation"),
];

/// A Boolean, String or FMI 3.0-only output by value reference (`t_s` the plant time, `steps` the
/// completed doSteps).
pub fn value_output(o: &Outputs, p: &Params, t_s: f64, steps: u64, vr: u32) -> Option<Value<'static>> {
    let sat = |x: f64, lo: f64, hi: f64| x.round().clamp(lo, hi);
    Some(match vr {
        33 => Value::Bool(o.speed_mps < 0.01),
        34 => Value::Text(PROFILE_NAMES.get(usize::try_from(p.profile).ok()?)?),
        41 => Value::Float32((o.speed_mps * 3.6) as f32),
        42 => Value::Int(if o.steer_rad > 1e-3 { 1 } else if o.steer_rad < -1e-3 { -1 } else { 0 }),
        43 => Value::UInt(sat(o.speed_mps * 3.6, 0.0, 255.0) as u64),
        44 => Value::Int(sat(o.yaw_rate_radps.to_degrees() * 100.0, -32768.0, 32767.0) as i64),
        45 => Value::UInt((o.heading_rad.to_degrees() * 100.0).round().rem_euclid(36000.0) as u64),
        46 => Value::UInt(sat(t_s * 1e3, 0.0, f64::from(u32::MAX)) as u64),
        47 => Value::Int((t_s * 1e9).round() as i64),
        48 => Value::UInt(steps),
        _ => return None,
    })
}

/// A Real output by value reference.
pub fn real_output(o: &Outputs, vr: u32) -> Option<f64> {
    Some(match vr {
        10 => o.north_m,
        11 => o.east_m,
        12 => o.alt_m,
        13 | 31 => o.lat_deg,
        14 | 32 => o.lon_deg,
        15 => o.vel_n_mps,
        16 => o.vel_e_mps,
        17 => o.speed_mps,
        18 => o.heading_rad,
        19 => o.yaw_rate_radps,
        20 => o.steer_rad,
        21..=23 => o.accel_frd_mps2[(vr - 21) as usize],
        24..=26 => o.gyro_frd_radps[(vr - 24) as usize],
        27..=30 => o.wheels_mps[(vr - 27) as usize],
        _ => return None,
    })
}

/// A Real parameter by value reference.
pub fn real_param(p: &Params, vr: u32) -> Option<f64> {
    Some(match vr {
        0 => p.wheelbase_m,
        1 => p.track_m,
        2 => p.lat0_deg,
        3 => p.lon0_deg,
        4 => p.alt0_m,
        5 => p.fault_time_s,
        _ => return None,
    })
}

/// Sets a Real parameter; false when `vr` is not a Real parameter.
pub fn set_real_param(p: &mut Params, vr: u32, v: f64) -> bool {
    match vr {
        0 => p.wheelbase_m = v,
        1 => p.track_m = v,
        2 => p.lat0_deg = v,
        3 => p.lon0_deg = v,
        4 => p.alt0_m = v,
        5 => p.fault_time_s = v,
        _ => return false,
    }
    true
}

/// An Integer parameter by value reference.
pub fn integer_param(p: &Params, vr: u32) -> Option<i32> {
    match vr {
        6 => Some(p.profile),
        7 => Some(p.fault_kind),
        _ => None,
    }
}

/// Sets an Integer parameter; false when `vr` is not an Integer parameter.
pub fn set_integer_param(p: &mut Params, vr: u32, v: i32) -> bool {
    match vr {
        6 => p.profile = v,
        7 => p.fault_kind = v,
        _ => return false,
    }
    true
}

/// A Boolean or Float32 parameter by value reference (the String one lives in the slave).
pub fn value_param(p: &Params, vr: u32) -> Option<Value<'static>> {
    match vr {
        8 => Some(Value::Bool(p.mirror_steer)),
        40 => Some(Value::Float32(p.speed_scale)),
        _ => None,
    }
}

/// Sets a Boolean or Float32 parameter; false when `vr` is not one of them or the value of another type.
pub fn set_value_param(p: &mut Params, vr: u32, v: Value<'_>) -> bool {
    match (vr, v) {
        (8, Value::Bool(b)) => p.mirror_steer = b,
        (40, Value::Float32(x)) => p.speed_scale = x,
        _ => return false,
    }
    true
}

/// Parameters with the table's start values.
pub fn default_params() -> Params {
    let mut p = Params::default();
    for v in VARS.iter().filter(|v| v.causality == Causality::Parameter) {
        if let Some(s) = v.start {
            match v.kind {
                Kind::Real => {
                    set_real_param(&mut p, v.vr, s);
                }
                Kind::Integer => {
                    set_integer_param(&mut p, v.vr, s as i32);
                }
                Kind::Boolean => {
                    set_value_param(&mut p, v.vr, Value::Bool(s != 0.0));
                }
                Kind::Float32 => {
                    set_value_param(&mut p, v.vr, Value::Float32(s as f32));
                }
                _ => {}
            }
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Plant;

    #[test]
    fn table_and_accessors_agree() {
        let p = default_params();
        assert_eq!(p, Params::default());
        let o = Plant::new(p, 0.0).outputs();
        for v in VARS {
            match (v.causality, v.kind) {
                (Causality::Output, Kind::Real) => assert!(real_output(&o, v.vr).is_some(), "{}", v.name),
                (Causality::Output, _) => assert!(value_output(&o, &p, 0.0, 0, v.vr).is_some(), "{}", v.name),
                (Causality::Parameter, Kind::String) => assert_eq!((v.vr, v.text_start), (9, ""), "{}", v.name),
                (Causality::Parameter, Kind::Boolean | Kind::Float32) => {
                    let got = value_param(&p, v.vr);
                    let want = v.start.map(|s| if v.kind == Kind::Boolean { Value::Bool(s != 0.0) } else { Value::Float32(s as f32) });
                    assert_eq!(got, want, "{}", v.name)
                }
                (Causality::Parameter, Kind::Real) => {
                    assert_eq!(real_param(&p, v.vr), v.start, "{}", v.name)
                }
                (Causality::Parameter, Kind::Integer) => {
                    assert_eq!(integer_param(&p, v.vr).map(f64::from), v.start, "{}", v.name)
                }
                (Causality::Parameter, k) => panic!("{}: no parameter of kind {k:?}", v.name),
                (Causality::Input, _) => panic!("no inputs"),
            }
        }
        assert_eq!(fmi_export::vars::check_table(VARS), Ok(()));
    }
}
