//! The plant: a kinematic bicycle model (reference point = rear-axle centre) driven by built-in speed and
//! steering profiles. Sans-IO: parameters and time in, outputs out.
//!
//! Frames and signs (docs/contracts/conventions.md): local NED at the start point, body FRD, heading `psi`
//! clockwise from North, yaw rate `r = d psi/dt` positive when turning right (z down), steering angle
//! `delta` positive to the right.
//!
//! Equations (kinematic bicycle, no side slip at the rear axle):
//! - `r = v tan(delta) / L` (L = wheelbase)
//! - `dN/dt = v cos psi`, `dE/dt = v sin psi`
//! - `dlat/dt = v_N / (R_M(lat) + h)`, `dlon/dt = v_E / ((R_N(lat) + h) cos lat)` (WGS-84 radii)
//! - ideal IMU at the reference point, flat non-rotating Earth (no Earth rate, no transport rate):
//!   specific force `f_frd = (dv/dt, v r, -g)`, angular rate `w_frd = (0, 0, r)`.
//! - wheel speeds (track width W): rear left/right `v +- r W/2`; front wheel `i` at lateral offset `y_i`:
//!   `sqrt((v - r y_i)^2 + (r L)^2)` with `y = -W/2` left, `+W/2` right.
//!
//! Integration: classic RK4 on (N, E, psi, lat, lon) with an internal step of at most `MAX_SUBSTEP_S`;
//! speed and steering are closed-form functions of time, so the result depends only on the
//! communication points (identical for any importer that uses the same points).

/// Standard gravity (m/s^2).
pub const G_MPS2: f64 = 9.80665;
/// Largest internal integration step (s).
pub const MAX_SUBSTEP_S: f64 = 0.001;
const WGS84_A: f64 = 6_378_137.0;
const WGS84_E2: f64 = 6.694_379_990_141_316e-3;

/// Model parameters (all SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    pub wheelbase_m: f64,
    pub track_m: f64,
    /// 0 = `urban200` (200 s: still, accelerate, corners, cruise, stop), 1 = `circle` (constant speed
    /// and steering after a ramp).
    pub profile: i32,
    pub lat0_deg: f64,
    pub lon0_deg: f64,
    pub alt0_m: f64,
    /// Test hook for importers: `fault_kind` (1 discard, 2 error) is raised by the first step that ends
    /// after `fault_time_s` (negative = never). Not part of the physics.
    pub fault_time_s: f64,
    pub fault_kind: i32,
    /// Mirror the steering profile (left turns where the profile turns right).
    pub mirror_steer: bool,
    /// Factor on the profile's speed and acceleration (a single-precision parameter, FMI 3.0 only).
    pub speed_scale: f32,
}

impl Default for Params {
    fn default() -> Self {
        Self { wheelbase_m: 2.7, track_m: 1.6, profile: 0, lat0_deg: 56.95, lon0_deg: 24.1, alt0_m: 10.0, fault_time_s: -1.0, fault_kind: 0, mirror_steer: false, speed_scale: 1.0 }
    }
}

/// Number of built-in profiles.
pub const N_PROFILES: i32 = 2;
/// The profiles' names, indexed by `Params::profile`.
pub const PROFILE_NAMES: [&str; N_PROFILES as usize] = ["urban200", "circle"];

/// Raised-cosine step from 0 to 1 over [t0, t0 + dur]: value and time derivative.
fn smooth_step(t: f64, t0: f64, dur: f64) -> (f64, f64) {
    if t <= t0 {
        (0.0, 0.0)
    } else if t >= t0 + dur {
        (1.0, 0.0)
    } else {
        let x = (t - t0) / dur;
        let pi = std::f64::consts::PI;
        (0.5 - 0.5 * (pi * x).cos(), 0.5 * pi * (pi * x).sin() / dur)
    }
}

/// (start s, duration s, change) segments; the signal is the sum of the smooth steps.
type Segments = &'static [(f64, f64, f64)];

fn eval(segs: Segments, t: f64) -> (f64, f64) {
    segs.iter().fold((0.0, 0.0), |(v, dv), &(t0, dur, delta)| {
        let (s, ds) = smooth_step(t, t0, dur);
        (v + delta * s, dv + delta * ds)
    })
}

/// urban200: speed (m/s).
const URBAN_SPEED: Segments = &[
    (20.0, 10.0, 10.0),  // 0 -> 10 m/s
    (60.0, 6.0, 5.0),    // -> 15 m/s
    (95.0, 5.0, -7.0),   // -> 8 m/s before a corner
    (125.0, 8.0, 8.0),   // -> 16 m/s
    (170.0, 12.0, -16.0), // stop at 182 s
];
/// urban200: steering (rad), right positive.
const URBAN_STEER: Segments = &[
    (40.0, 3.0, 0.04),
    (48.0, 3.0, -0.04), // gentle right bend
    (100.0, 2.0, -0.25),
    (108.0, 2.0, 0.25), // left corner at 8 m/s
    (140.0, 4.0, 0.03),
    (150.0, 4.0, -0.06),
    (160.0, 4.0, 0.03), // S-curve
];
const CIRCLE_SPEED: Segments = &[(5.0, 10.0, 10.0)];
const CIRCLE_STEER: Segments = &[(5.0, 5.0, 0.1)];

/// Speed (m/s), its derivative (m/s^2), steering (rad) at time `t_s`.
pub fn profile_inputs(profile: i32, t_s: f64) -> (f64, f64, f64) {
    let (sp, st) = match profile {
        1 => (CIRCLE_SPEED, CIRCLE_STEER),
        _ => (URBAN_SPEED, URBAN_STEER),
    };
    let (v, a) = eval(sp, t_s);
    let (delta, _) = eval(st, t_s);
    (v.max(0.0), a, delta)
}

/// Integrated state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    pub t_s: f64,
    pub north_m: f64,
    pub east_m: f64,
    pub heading_rad: f64,
    pub lat_rad: f64,
    pub lon_rad: f64,
}

/// Every output of the plant at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Outputs {
    pub north_m: f64,
    pub east_m: f64,
    pub alt_m: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub vel_n_mps: f64,
    pub vel_e_mps: f64,
    pub speed_mps: f64,
    pub heading_rad: f64,
    pub yaw_rate_radps: f64,
    pub steer_rad: f64,
    pub accel_frd_mps2: [f64; 3],
    pub gyro_frd_radps: [f64; 3],
    /// FL, FR, RL, RR (m/s).
    pub wheels_mps: [f64; 4],
}

/// The plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    pub params: Params,
    pub state: State,
}

impl Plant {
    /// A plant at rest at the origin, heading North, at time `t0_s`.
    pub fn new(params: Params, t0_s: f64) -> Self {
        let state = State {
            t_s: t0_s,
            north_m: 0.0,
            east_m: 0.0,
            heading_rad: 0.0,
            lat_rad: params.lat0_deg.to_radians(),
            lon_rad: params.lon0_deg.to_radians(),
        };
        Self { params, state }
    }

    /// The profile's speed (m/s), acceleration (m/s^2) and steering (rad) at `t_s`, scaled by
    /// `speed_scale` and mirrored by `mirror_steer` (both neutral by default: the same numbers).
    pub fn inputs(&self, t_s: f64) -> (f64, f64, f64) {
        let (v, a, delta) = profile_inputs(self.params.profile, t_s);
        let k = f64::from(self.params.speed_scale);
        (v * k, a * k, if self.params.mirror_steer { -delta } else { delta })
    }

    fn deriv(&self, t: f64, x: &[f64; 5]) -> [f64; 5] {
        let (v, _, delta) = self.inputs(t);
        let r = v * delta.tan() / self.params.wheelbase_m;
        let (vn, ve) = (v * x[2].cos(), v * x[2].sin());
        let lat = x[3];
        let s = lat.sin();
        let w = (1.0 - WGS84_E2 * s * s).sqrt();
        let rn = WGS84_A / w;
        let rm = WGS84_A * (1.0 - WGS84_E2) / (w * w * w);
        let h = self.params.alt0_m;
        [vn, ve, r, vn / (rm + h), ve / ((rn + h) * lat.cos())]
    }

    fn rk4(&mut self, dt: f64) {
        let s = &self.state;
        let t = s.t_s;
        let x = [s.north_m, s.east_m, s.heading_rad, s.lat_rad, s.lon_rad];
        let add = |a: &[f64; 5], k: &[f64; 5], h: f64| std::array::from_fn::<f64, 5, _>(|i| a[i] + h * k[i]);
        let k1 = self.deriv(t, &x);
        let k2 = self.deriv(t + 0.5 * dt, &add(&x, &k1, 0.5 * dt));
        let k3 = self.deriv(t + 0.5 * dt, &add(&x, &k2, 0.5 * dt));
        let k4 = self.deriv(t + dt, &add(&x, &k3, dt));
        let n: [f64; 5] = std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.state = State {
            t_s: t + dt,
            north_m: n[0],
            east_m: n[1],
            heading_rad: n[2],
            lat_rad: n[3],
            lon_rad: n[4],
        };
    }

    /// Advance by `h_s` seconds (sub-stepped at `MAX_SUBSTEP_S`).
    pub fn step(&mut self, h_s: f64) {
        if h_s.is_nan() || h_s <= 0.0 {
            return;
        }
        let n = (h_s / MAX_SUBSTEP_S).ceil().max(1.0) as usize;
        let t_end = self.state.t_s + h_s;
        let dt = h_s / n as f64;
        for _ in 0..n {
            self.rk4(dt);
        }
        self.state.t_s = t_end;
    }

    /// Outputs at the current state.
    pub fn outputs(&self) -> Outputs {
        let p = &self.params;
        let s = &self.state;
        let (v, a, delta) = self.inputs(s.t_s);
        let r = v * delta.tan() / p.wheelbase_m;
        let half = 0.5 * p.track_m;
        let front = |y: f64| ((v - r * y).powi(2) + (r * p.wheelbase_m).powi(2)).sqrt();
        let heading = s.heading_rad.rem_euclid(std::f64::consts::TAU);
        Outputs {
            north_m: s.north_m,
            east_m: s.east_m,
            alt_m: p.alt0_m,
            lat_deg: s.lat_rad.to_degrees(),
            lon_deg: s.lon_rad.to_degrees(),
            vel_n_mps: v * s.heading_rad.cos(),
            vel_e_mps: v * s.heading_rad.sin(),
            speed_mps: v,
            heading_rad: heading,
            yaw_rate_radps: r,
            steer_rad: delta,
            accel_frd_mps2: [a, v * r, -G_MPS2],
            gyro_frd_radps: [0.0, 0.0, r],
            wheels_mps: [front(-half), front(half), v + r * half, v - r * half],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_radius_matches_bicycle_geometry() {
        let mut p = Plant::new(Params { profile: 1, ..Params::default() }, 0.0);
        p.step(60.0);
        let o = p.outputs();
        // steady state: v = 10, delta = 0.1 -> R = L / tan(delta)
        let radius = 2.7 / 0.1f64.tan();
        assert!((o.yaw_rate_radps - 10.0 / radius).abs() < 1e-12);
        assert!((o.accel_frd_mps2[1] - 100.0 / radius).abs() < 1e-9);
        // rear-left (outer in a right turn) faster than rear-right
        assert!(o.wheels_mps[2] > o.wheels_mps[3]);
        assert!((0.5 * (o.wheels_mps[2] + o.wheels_mps[3]) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn still_at_start_and_step_split_invariant() {
        let mut a = Plant::new(Params::default(), 0.0);
        let o = a.outputs();
        assert_eq!(o.speed_mps, 0.0);
        assert_eq!(o.accel_frd_mps2, [0.0, 0.0, -G_MPS2]);
        let mut b = a.clone();
        a.step(0.1);
        for _ in 0..10 {
            b.step(0.01);
        }
        let (oa, ob) = (a.outputs(), b.outputs());
        assert!((oa.north_m - ob.north_m).abs() < 1e-9);
        // distance travelled equals the integral of the speed profile (0 -> 10 m/s over 10 s: 50 m)
        let mut c = Plant::new(Params::default(), 0.0);
        c.step(30.0);
        let oc = c.outputs();
        assert!((oc.north_m - 50.0).abs() < 1e-6, "{}", oc.north_m);
        assert!(oc.east_m.abs() < 1e-9);
    }
}
