//! The variable table: the single source of both the FFI getters/setters (by value reference) and
//! `modelDescription.xml` (see `xml.rs`).

use crate::model::{Outputs, Params};

pub use fmi_export::vars::{Causality, Kind, Var, Variability};
use fmi_export::ModelInfo;

const fn param(name: &'static str, vr: u32, kind: Kind, start: f64, unit: &'static str, d: &'static str) -> Var {
    Var::param(name, vr, kind, start, unit, d)
}
const fn out(name: &'static str, vr: u32, unit: &'static str, d: &'static str) -> Var {
    Var::output(name, vr, Kind::Real, Variability::Continuous, unit, d)
}

pub const MODEL_NAME: &str = "navecu_plant";
pub const MODEL_IDENTIFIER: &str = "navecu_plant";
/// Changed whenever the table changes.
pub const GUID: &str = "{6e1a0c52-8f0b-4b7e-9d3e-5c1a7b2e0002}";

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
];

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
                (Causality::Parameter, Kind::Real) => {
                    assert_eq!(real_param(&p, v.vr), v.start, "{}", v.name)
                }
                (Causality::Parameter, Kind::Integer) => {
                    assert_eq!(integer_param(&p, v.vr).map(f64::from), v.start, "{}", v.name)
                }
                (Causality::Output, Kind::Integer) | (Causality::Input, _) => panic!("no integer outputs, no inputs"),
            }
        }
        assert_eq!(fmi_export::vars::check_table(VARS), Ok(()));
    }
}
