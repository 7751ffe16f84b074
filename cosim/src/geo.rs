//! WGS-84 geodesy in f64: geodetic <-> ECEF, the NED frame, radii of curvature, normal gravity, Earth rate.
//!
//! Conventions (shared/notes/conventions.md): latitude/longitude in radians inside (degrees only at the
//! CSV edge), ellipsoidal height in m, NED = north, east, down. `c_ne` is the rotation with
//! `v_ned = c_ne * v_ecef`.

use nalgebra::{Matrix3, Vector3};

/// WGS-84 semi-major axis (m).
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// Earth rotation rate (rad/s), WGS-84.
pub const OMEGA_IE: f64 = 7.292_115e-5;

/// Geodetic position: latitude and longitude in rad, ellipsoidal height in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lla {
    pub lat_rad: f64,
    pub lon_rad: f64,
    pub alt_m: f64,
}

impl Lla {
    /// From degrees (the CSV edge).
    pub fn from_deg(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Self {
        Self { lat_rad: lat_deg.to_radians(), lon_rad: lon_deg.to_radians(), alt_m }
    }
}

/// Meridian (north-south) and transverse (prime vertical) radii of curvature (m) at latitude `lat_rad`.
pub fn radii(lat_rad: f64) -> (f64, f64) {
    let s2 = lat_rad.sin().powi(2);
    let d = 1.0 - WGS84_E2 * s2;
    let r_n = WGS84_A / d.sqrt();
    let r_m = WGS84_A * (1.0 - WGS84_E2) / (d * d.sqrt());
    (r_m, r_n)
}

/// Geodetic -> ECEF (m).
pub fn lla_to_ecef(p: &Lla) -> Vector3<f64> {
    let (_, r_n) = radii(p.lat_rad);
    let (sl, cl) = p.lat_rad.sin_cos();
    let (so, co) = p.lon_rad.sin_cos();
    Vector3::new(
        (r_n + p.alt_m) * cl * co,
        (r_n + p.alt_m) * cl * so,
        (r_n * (1.0 - WGS84_E2) + p.alt_m) * sl,
    )
}

/// ECEF -> geodetic, by fixed-point iteration on latitude (converges to < 1e-12 rad in a few steps for
/// terrestrial points).
pub fn ecef_to_lla(x: &Vector3<f64>) -> Lla {
    let p = (x.x * x.x + x.y * x.y).sqrt();
    let lon = x.y.atan2(x.x);
    let mut lat = x.z.atan2(p * (1.0 - WGS84_E2));
    let mut h = 0.0;
    for _ in 0..8 {
        let (_, r_n) = radii(lat);
        let (sl, cl) = lat.sin_cos();
        h = if cl.abs() > 1e-9 { p / cl - r_n } else { x.z.abs() - r_n * (1.0 - WGS84_E2) };
        lat = x.z.atan2(p * (1.0 - WGS84_E2 * r_n / (r_n + h)));
        let _ = sl;
    }
    Lla { lat_rad: lat, lon_rad: lon, alt_m: h }
}

/// Rotation ECEF -> NED at (lat, lon): `v_ned = c_ne * v_ecef`.
pub fn c_ne(lat_rad: f64, lon_rad: f64) -> Matrix3<f64> {
    let (sl, cl) = lat_rad.sin_cos();
    let (so, co) = lon_rad.sin_cos();
    Matrix3::new(
        -sl * co, -sl * so, cl, //
        -so, co, 0.0, //
        -cl * co, -cl * so, -sl,
    )
}

/// Normal gravity magnitude (m/s^2) on WGS-84 (Somigliana, with the free-air height correction), i.e.
/// gravitation plus the centrifugal term of Earth rotation, pointing along +down of NED.
pub fn normal_gravity(lat_rad: f64, alt_m: f64) -> f64 {
    let s2 = lat_rad.sin().powi(2);
    let g0 = 9.780_325_335_9 * (1.0 + 0.001_931_852_652_41 * s2) / (1.0 - WGS84_E2 * s2).sqrt();
    g0 * (1.0 - 2.0 / WGS84_A * (1.0 + WGS84_F + 0.003_449_786_506_84 - 2.0 * WGS84_F * s2) * alt_m
        + 3.0 / (WGS84_A * WGS84_A) * alt_m * alt_m)
}

/// Earth rotation rate resolved in NED (rad/s).
pub fn omega_ie_ned(lat_rad: f64) -> Vector3<f64> {
    Vector3::new(OMEGA_IE * lat_rad.cos(), 0.0, -OMEGA_IE * lat_rad.sin())
}

/// Transport rate (rotation of NED w.r.t. ECEF) for velocity `vel_ned` (rad/s, resolved in NED).
pub fn omega_en_ned(p: &Lla, vel_ned: &Vector3<f64>) -> Vector3<f64> {
    let (r_m, r_n) = radii(p.lat_rad);
    Vector3::new(
        vel_ned.y / (r_n + p.alt_m),
        -vel_ned.x / (r_m + p.alt_m),
        -vel_ned.y * p.lat_rad.tan() / (r_n + p.alt_m),
    )
}

/// A local level (tangent plane) frame fixed at a reference point: positions as NED offsets from the
/// reference, vectors resolved in the reference NED axes. The benchmark measures horizontal errors here.
#[derive(Debug, Clone, Copy)]
pub struct LocalLevel {
    origin_ecef: Vector3<f64>,
    c_ne0: Matrix3<f64>,
}

impl LocalLevel {
    /// Frame at `origin`.
    pub fn new(origin: &Lla) -> Self {
        Self { origin_ecef: lla_to_ecef(origin), c_ne0: c_ne(origin.lat_rad, origin.lon_rad) }
    }
    /// NED offset (m) of `p` from the origin, in the origin's axes.
    pub fn ned(&self, p: &Lla) -> Vector3<f64> {
        self.c_ne0 * (lla_to_ecef(p) - self.origin_ecef)
    }
    /// Inverse of [`Self::ned`].
    pub fn lla(&self, ned: &Vector3<f64>) -> Lla {
        ecef_to_lla(&(self.origin_ecef + self.c_ne0.transpose() * ned))
    }
    /// A velocity resolved in the local NED at `p`, re-resolved in the origin's NED axes.
    pub fn vel(&self, p: &Lla, vel_ned: &Vector3<f64>) -> Vector3<f64> {
        self.c_ne0 * c_ne(p.lat_rad, p.lon_rad).transpose() * vel_ned
    }
}

/// Moves `p` by a small NED displacement `d_ned` (m) using the local radii of curvature (first order; used
/// by dead-reckoning estimators over one step).
pub fn displace(p: &Lla, d_ned: &Vector3<f64>) -> Lla {
    let (r_m, r_n) = radii(p.lat_rad);
    Lla {
        lat_rad: p.lat_rad + d_ned.x / (r_m + p.alt_m),
        lon_rad: p.lon_rad + d_ned.y / ((r_n + p.alt_m) * p.lat_rad.cos()),
        alt_m: p.alt_m - d_ned.z,
    }
}

/// Rotation body -> NED from aerospace ZYX Euler angles (roll, pitch, yaw in rad): `v_ned = c_nb * v_body`.
pub fn c_nb_from_euler(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cp * cy, sr * sp * cy - cr * sy, cr * sp * cy + sr * sy, //
        cp * sy, sr * sp * sy + cr * cy, cr * sp * sy - sr * cy, //
        -sp, sr * cp, cr * cp,
    )
}

/// ZYX Euler angles (roll, pitch, yaw in rad) of a body -> NED rotation; yaw in (-pi, pi].
pub fn euler_from_c_nb(c: &Matrix3<f64>) -> (f64, f64, f64) {
    let pitch = (-c[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = c[(2, 1)].atan2(c[(2, 2)]);
    let yaw = c[(1, 0)].atan2(c[(0, 0)]);
    (roll, pitch, yaw)
}

/// Wraps an angle in degrees to [-180, 180).
pub fn wrap_deg_180(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

/// Wraps an angle in degrees to [0, 360).
pub fn wrap_deg_360(a: f64) -> f64 {
    a.rem_euclid(360.0)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn ecef_round_trip() {
        for &(lat, lon, h) in &[(56.95, 24.1, 10.0), (-33.9, 151.2, 1200.0), (89.9, -10.0, -50.0), (0.0, 0.0, 0.0)] {
            let p = Lla::from_deg(lat, lon, h);
            let q = ecef_to_lla(&lla_to_ecef(&p));
            assert!((p.lat_rad - q.lat_rad).abs() < 1e-11);
            assert!((p.lon_rad - q.lon_rad).abs() < 1e-11);
            assert!((p.alt_m - q.alt_m).abs() < 1e-5);
        }
    }

    #[test]
    fn euler_round_trip_and_gravity() {
        let c = c_nb_from_euler(0.1, -0.2, 2.5);
        let (r, p, y) = euler_from_c_nb(&c);
        assert!((r - 0.1).abs() < 1e-12 && (p + 0.2).abs() < 1e-12 && (y - 2.5).abs() < 1e-12);
        assert!((c * c.transpose() - Matrix3::identity()).norm() < 1e-12);
        assert!((normal_gravity(0.0, 0.0) - 9.7803253359).abs() < 1e-9);
        assert!((normal_gravity(std::f64::consts::FRAC_PI_2, 0.0) - 9.8321849378).abs() < 1e-6);
    }
}
