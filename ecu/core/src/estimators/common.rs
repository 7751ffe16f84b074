//! Pieces shared by the estimators: the GNSS front end (NED conversion, velocity from positions, the
//! distance increment of Eq. 5.3), the planar heading/position track used by the 1-D filters, the
//! Joseph-form Kalman update and a covariance repair for Cholesky.

use crate::estimate::{Mode, wrap_2pi, wrap_pi};
use crate::geodesy::{Geodetic, LocalNed, geodetic_to_ecef};
use crate::sample::{GnssFix, GnssSample};
use nalgebra::{Cholesky, Const, SMatrix, SVector, Vector3};

/// One usable GNSS observation, in the local NED frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GnssObs {
    /// Time, ns.
    pub t_ns: i64,
    /// Position NED, m.
    pub pos_ned_m: Vector3<f64>,
    /// Velocity NED, m/s: the receiver's if given, else (pos - previous pos) / dt, else zero on the first fix.
    pub vel_ned_mps: Vector3<f64>,
    /// True when `vel_ned_mps` is from the receiver (or from a position difference).
    pub has_vel: bool,
    /// Eq. 5.3 increment S_{i,i-1}: the ECEF distance between this and the previous fix, m (0 on the first).
    pub dist_increment_m: f64,
    /// Time since the previous usable fix, s (`f64::INFINITY` on the first fix).
    pub dt_since_prev_s: f64,
    /// Receiver speed accuracy (1 sigma), m/s, if reported.
    pub speed_acc_mps: Option<f64>,
}

impl GnssObs {
    /// Horizontal ground speed, m/s.
    pub fn speed_mps(&self) -> f64 {
        self.vel_ned_mps.x.hypot(self.vel_ned_mps.y)
    }
    /// Course over ground, rad in [0, 2 pi).
    pub fn course_rad(&self) -> f64 {
        wrap_2pi(self.vel_ned_mps.y.atan2(self.vel_ned_mps.x))
    }
}

/// GNSS front end: picks the NED reference (first usable fix), converts fixes, derives velocity.
#[derive(Debug, Clone, Default)]
pub struct GnssFrontEnd {
    ned: Option<LocalNed>,
    prev: Option<(i64, Vector3<f64>, Vector3<f64>)>, // t, ecef, ned
}

impl GnssFrontEnd {
    /// The NED frame, once the first fix is in.
    pub fn ned(&self) -> Option<&LocalNed> {
        self.ned.as_ref()
    }

    /// Convert a fix. `None` when the sample has no fix (the caller counts `NoFix`).
    pub fn observe(&mut self, g: &GnssSample) -> Option<GnssObs> {
        if g.fix == GnssFix::None {
            return None;
        }
        let geo = Geodetic { lat_rad: g.lat_rad, lon_rad: g.lon_rad, alt_m: g.alt_m };
        let ned = *self.ned.get_or_insert_with(|| LocalNed::new(geo));
        let ecef = geodetic_to_ecef(&geo);
        let pos = ned.ecef_to_ned(&ecef);
        let (dist, dt, derived) = match self.prev {
            Some((tp, ep, np)) => {
                let dt = crate::time::ns_to_s(g.t_ns - tp);
                let v = if dt > 0.0 { (pos - np) / dt } else { Vector3::zeros() };
                ((ecef - ep).norm(), dt, Some(v))
            }
            None => (0.0, f64::INFINITY, None),
        };
        self.prev = Some((g.t_ns, ecef, pos));
        let (vel, has_vel) = match (g.vel_ned_mps, derived) {
            (Some(v), _) => (Vector3::from(v), true),
            (None, Some(v)) => (v, true),
            (None, None) => (Vector3::zeros(), false),
        };
        Some(GnssObs {
            t_ns: g.t_ns,
            pos_ned_m: pos,
            vel_ned_mps: vel,
            has_vel,
            dist_increment_m: dist,
            dt_since_prev_s: dt,
            speed_acc_mps: g.speed_acc_mps,
        })
    }
}

/// Heading and horizontal position for the 1-D (along-track) filters, which estimate only distance,
/// speed and biases: heading integrates the FRD z gyro (positive = clockwise from above, so it adds to a
/// clockwise-from-north heading) and is reset to the GNSS course above `course_min_speed_mps`; position
/// is reset to the GNSS fix and integrated from speed and heading in between.
#[derive(Debug, Clone)]
pub struct PlanarTrack {
    /// Heading, rad (unwrapped).
    pub heading_rad: f64,
    /// Heading variance, rad^2.
    pub heading_var: f64,
    /// Position NED, m.
    pub pos_ned_m: Vector3<f64>,
    /// Horizontal position variance, m^2 (same on N and E).
    pub pos_var: f64,
    /// True once a fix was seen.
    pub has_pos: bool,
    /// True once heading was set from a GNSS course (or config).
    pub heading_ok: bool,
    gyro_psd: f64,
    course_min_speed_mps: f64,
}

impl PlanarTrack {
    /// New track. `gyro_noise` is the z-gyro angle random walk, rad/s/sqrt(Hz).
    pub fn new(gyro_noise: f64, course_min_speed_mps: f64, initial_heading_rad: Option<f64>) -> Self {
        Self {
            heading_rad: initial_heading_rad.unwrap_or(0.0),
            heading_var: if initial_heading_rad.is_some() { 0.01 } else { 10.0 },
            pos_ned_m: Vector3::zeros(),
            pos_var: 1e6,
            has_pos: false,
            heading_ok: initial_heading_rad.is_some(),
            gyro_psd: gyro_noise * gyro_noise,
            course_min_speed_mps,
        }
    }
    /// Propagate over `dt` with yaw rate (FRD z, rad/s) and along-track speed.
    pub fn propagate(&mut self, dt: f64, yaw_rate_radps: f64, speed_mps: f64, speed_var: f64) {
        self.heading_rad += yaw_rate_radps * dt;
        self.heading_var += self.gyro_psd * dt;
        let (s, c) = self.heading_rad.sin_cos();
        self.pos_ned_m.x += speed_mps * c * dt;
        self.pos_ned_m.y += speed_mps * s * dt;
        self.pos_var += (speed_var + speed_mps * speed_mps * self.heading_var) * dt * dt;
    }
    /// Along-track speed measurement of the 1-D filters, m/s: the GNSS velocity projected on the track
    /// heading. Unlike the magnitude |v_NE| (Rayleigh-biased: ~1.25 sigma when still) it is zero-mean when
    /// the vehicle stands, whatever the heading. Before the heading is known (no GNSS course yet), a fix
    /// at `still_speed_mps` or more uses the magnitude instead (the projection on an unknown heading could
    /// even be negative), a slower one the projection (zero-mean noise).
    pub fn along_track_mps(&self, obs: &GnssObs, still_speed_mps: f64) -> f64 {
        let sp = obs.speed_mps();
        if !self.heading_ok && sp >= still_speed_mps {
            return sp;
        }
        let (s, c) = self.heading_rad.sin_cos();
        obs.vel_ned_mps.x * c + obs.vel_ned_mps.y * s
    }

    /// GNSS reset of position (and heading when fast enough).
    pub fn gnss(&mut self, obs: &GnssObs, pos_var: f64) {
        self.pos_ned_m = obs.pos_ned_m;
        self.pos_var = pos_var;
        self.has_pos = true;
        let v = obs.speed_mps();
        if obs.has_vel && v > self.course_min_speed_mps {
            let c = obs.course_rad();
            self.heading_rad += wrap_pi(c - self.heading_rad);
            let s = obs.speed_acc_mps.unwrap_or(0.3);
            self.heading_var = (s / v).powi(2);
            self.heading_ok = true;
        }
    }

    /// The tracked position as local NED (m) and on WGS-84, once a GNSS fix has set it; `ned` is the GNSS
    /// front end's reference frame.
    pub fn position(&self, ned: Option<&LocalNed>) -> (Option<[f64; 3]>, Option<Geodetic>) {
        if !self.has_pos {
            return (None, None);
        }
        let p = self.pos_ned_m;
        (Some([p.x, p.y, p.z]), ned.map(|n| n.ned_to_geodetic(&p)))
    }
}

/// Mode from the last GNSS update time and the current time.
pub fn mode_for(initialised: bool, last_update_ns: Option<i64>, now_ns: i64, outage_s: f64, degraded: bool) -> Mode {
    match last_update_ns {
        _ if !initialised => Mode::Aligning,
        None => Mode::Aligning,
        Some(_) if degraded => Mode::Degraded,
        Some(t) if crate::time::ns_to_s(now_ns - t) > outage_s => Mode::DeadReckoning { since_ns: t },
        Some(_) => Mode::GnssAided,
    }
}

/// Joseph-form update x += K y; P = (I - K H) P (I - K H)^T + K R K^T (valid for any gain, so also for the
/// KGCA-corrected gain of Eq. 5.1). Symmetrises P afterwards.
pub fn joseph_update<const N: usize, const M: usize>(
    x: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    k: &SMatrix<f64, N, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    y: &SVector<f64, M>,
) {
    *x += k * y;
    let ikh = SMatrix::<f64, N, N>::identity() - k * h;
    *p = ikh * *p * ikh.transpose() + k * r * k.transpose();
}

/// Symmetrise a covariance in place.
pub fn symmetrise<const N: usize>(p: &mut SMatrix<f64, N, N>) {
    *p = (*p + p.transpose()) * 0.5;
}

/// Cholesky with a clear failure path: try as is; on failure symmetrise and add growing jitter
/// (1e-12 .. 1e-6 times the mean diagonal) up to 4 times. Returns the factor and whether a repair was needed,
/// or `None` when even that fails (the caller rejects the step with `NumericalFailure`).
pub fn cholesky_repair<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<(Cholesky<f64, Const<N>>, bool)> {
    if let Some(c) = Cholesky::new(*m) {
        return Some((c, false));
    }
    let mut s = (*m + m.transpose()) * 0.5;
    let scale = (s.trace() / N as f64).abs().max(1e-300);
    if !scale.is_finite() {
        return None;
    }
    for e in [1e-12, 1e-10, 1e-8, 1e-6] {
        for i in 0..N {
            s[(i, i)] += e * scale;
        }
        if let Some(c) = Cholesky::new(s) {
            return Some((c, true));
        }
    }
    None
}

/// True when all entries are finite.
pub fn all_finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|v| v.is_finite())
}
