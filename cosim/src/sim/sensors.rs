//! Wheel speed, GNSS and magnetometer models, driven by the true trajectory.

use nalgebra::{Matrix3, Vector3};
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::imu::uniform;
use super::trajectory::TruthState;
use crate::drive::{GnssSample, MagSample, WheelDirection, WheelSample};
use crate::geo::{self, Lla};

fn gauss(rng: &mut ChaCha20Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// Wheel speed sensors (four wheels, m/s at the edge).
///
/// The speed of a wheel at lateral offset `y` (FRD, right positive) of a car turning at yaw rate `r`
/// (positive right) is `v - r y` (the outer wheel runs faster). Each wheel reads
/// `(1 + s_common + s_wheel) (v_wheel) (1 + k_slip a / g) + noise`, quantised to `lsb_mps`; `a` is the
/// along-track acceleration: driven wheels spin faster when accelerating and all lock a little when
/// braking (longitudinal slip proportional to the traction force).
///
/// Reversing (`v < 0`), every wheel reads the magnitude `|v - r y|`, as the wheel-speed sensors of most
/// cars do; with `direction_signal` the car also has a gear or direction signal and the sample carries
/// the signed speeds (a signed source: `direction` Unknown, as the generic drive writes one),
/// without it the speeds stay magnitudes and the direction is unknown to the filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelConfig {
    pub rate_hz: f64,
    /// Common scale error (fraction): tyre radius error, the odometer scale to estimate (e.g. -0.009).
    pub scale_common: f64,
    /// Per-wheel scale sigma (fraction): each run draws the four wheels' own scale errors from it, so
    /// two seeds are two cars with different tyres.
    pub scale_wheel_sigma: f64,
    /// The four wheels' own scale errors (fraction, added to `scale_common`; front left, front right,
    /// rear left, rear right) of one car, the same on every run: two drives of the same car. `None`: drawn
    /// per run from `scale_wheel_sigma` (the random stream is the same either way).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_per_wheel: Option<[f64; 4]>,
    /// Slip per g of longitudinal acceleration (fraction per g).
    pub slip_per_g: f64,
    /// White noise sigma per sample (m/s).
    pub noise_mps: f64,
    /// Quantisation step (m/s); Toyota's 0.01 km/h is 0.002778 m/s.
    pub lsb_mps: f64,
    /// Half track width (m).
    pub half_track_m: f64,
    /// The car has a gear or direction signal (reversing speeds are signed), else magnitudes only.
    #[serde(default = "yes")]
    pub direction_signal: bool,
}

fn yes() -> bool {
    true
}

impl Default for WheelConfig {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            scale_common: -0.009,
            scale_wheel_sigma: 0.002,
            scale_per_wheel: None,
            slip_per_g: 0.02,
            noise_mps: 0.02,
            lsb_mps: 0.01 / 3.6,
            half_track_m: 0.8,
            direction_signal: true,
        }
    }
}

/// Stateful wheel speed model.
#[derive(Debug, Clone)]
pub struct WheelModel {
    cfg: WheelConfig,
    scales: [f64; 4],
}

impl WheelModel {
    pub fn new(cfg: &WheelConfig, rng: &mut ChaCha20Rng) -> Self {
        let mut scales = [0.0; 4];
        for (i, s) in scales.iter_mut().enumerate() {
            let drawn = gauss(rng) * cfg.scale_wheel_sigma;
            *s = 1.0 + cfg.scale_common + cfg.scale_per_wheel.map_or(drawn, |w| w[i]);
        }
        Self { cfg: *cfg, scales }
    }

    /// One sample at truth state `s`; `speed_mps` is the quantised mean of the four wheels.
    pub fn measure(&self, s: &TruthState, rng: &mut ChaCha20Rng) -> WheelSample {
        let g = ecu::sample::STANDARD_GRAVITY_MPS2;
        // direction of travel: the magnitudes below are of d times the signed speeds
        let d = if s.speed_mps < 0.0 { -1.0 } else { 1.0 };
        let slip = 1.0 + self.cfg.slip_per_g * d * s.accel_long_mps2 / g;
        let r = s.yaw_rate_radps;
        let y = [-self.cfg.half_track_m, self.cfg.half_track_m, -self.cfg.half_track_m, self.cfg.half_track_m];
        let mut w = [0.0; 4];
        for i in 0..4 {
            let v_w = (d * (s.speed_mps - r * y[i])).max(0.0);
            let mut m = self.scales[i] * v_w * slip;
            if s.speed_mps != 0.0 {
                m += gauss(rng) * self.cfg.noise_mps;
            }
            m = m.max(0.0);
            if self.cfg.lsb_mps > 0.0 {
                m = (m / self.cfg.lsb_mps).round() * self.cfg.lsb_mps;
            }
            w[i] = if d < 0.0 && self.cfg.direction_signal { -m } else { m };
        }
        let mean = w.iter().sum::<f64>() / 4.0;
        WheelSample { t_ns: s.t_ns, wheels_mps: Some(w), speed_mps: Some(mean), direction: WheelDirection::Unknown }
    }
}

/// A time window [start, end) in seconds from the start of the drive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    pub start_s: f64,
    pub end_s: f64,
}

/// GNSS receiver model.
///
/// Measurement epochs are at whole multiples of `1/rate_hz` of the drive clock; each epoch is delivered
/// (stamped) `latency_s` later but carries the position at the measurement epoch, as a receiver without a
/// time tag appears. Position error = white noise (`sigma_h_m`, `sigma_v_m`) + a first-order Gauss-Markov
/// bias (`bias_sigma_m`, `bias_tau_s`, the slowly wandering multipath/atmosphere error); velocity error =
/// white `sigma_vel_mps`. With probability `glitch_prob` per epoch a horizontal jump of `glitch_m` in a
/// random direction (a multipath glitch, with no change of the reported accuracy). No epoch inside an
/// outage window. The antenna sits at `lever_arm_m` from the IMU (vehicle FRD, m; default 0, the antenna at
/// the IMU): its position is `p + C_nv l` and its velocity `v + C_nv (w x l)` (w = the vehicle's angular
/// rate, FRD).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GnssConfig {
    pub rate_hz: f64,
    pub latency_s: f64,
    pub sigma_h_m: f64,
    pub sigma_v_m: f64,
    pub bias_sigma_m: f64,
    pub bias_tau_s: f64,
    pub sigma_vel_mps: f64,
    pub glitch_prob: f64,
    pub glitch_m: f64,
    pub outages: Vec<Window>,
    #[serde(default)]
    pub lever_arm_m: [f64; 3],
}

impl Default for GnssConfig {
    fn default() -> Self {
        Self {
            rate_hz: 5.0,
            latency_s: 0.0,
            sigma_h_m: 0.8,
            sigma_v_m: 1.5,
            bias_sigma_m: 0.7,
            bias_tau_s: 60.0,
            sigma_vel_mps: 0.05,
            glitch_prob: 0.0,
            glitch_m: 15.0,
            outages: Vec::new(),
            lever_arm_m: [0.0; 3],
        }
    }
}

/// Generates the GNSS epochs for the truth sequence (truth must be at a rate that is a multiple of the
/// GNSS rate; the nearest truth sample to each epoch is used).
pub fn gnss_samples(truth: &[TruthState], cfg: &GnssConfig, rng: &mut ChaCha20Rng) -> Vec<GnssSample> {
    let (Some(first), Some(last)) = (truth.first(), truth.last()) else { return Vec::new() };
    let dt_truth_ns = truth.get(1).map_or(1, |s| s.t_ns - first.t_ns).max(1);
    let step_ns = ecu::time::period_ns(cfg.rate_hz);
    let latency_ns = ecu::time::s_to_ns(cfg.latency_s);
    let mut out = Vec::new();
    let mut bias = Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * cfg.bias_sigma_m;
    let phi = (-1.0 / cfg.rate_hz / cfg.bias_tau_s.max(1e-9)).exp();
    let mut t = first.t_ns;
    while t <= last.t_ns {
        let idx = (((t - first.t_ns) + dt_truth_ns / 2) / dt_truth_ns) as usize;
        let Some(s) = truth.get(idx) else { break };
        for i in 0..3 {
            bias[i] = phi * bias[i] + gauss(rng) * cfg.bias_sigma_m * (1.0 - phi * phi).sqrt();
        }
        let ts = ecu::time::ns_to_s(t - first.t_ns);
        let out_now = cfg.outages.iter().any(|w| ts >= w.start_s && ts < w.end_s);
        if !out_now {
            let mut d = Vector3::new(
                bias.x + gauss(rng) * cfg.sigma_h_m,
                bias.y + gauss(rng) * cfg.sigma_h_m,
                bias.z + gauss(rng) * cfg.sigma_v_m,
            );
            if uniform(rng) < cfg.glitch_prob {
                let a = uniform(rng) * std::f64::consts::TAU;
                d.x += cfg.glitch_m * a.cos();
                d.y += cfg.glitch_m * a.sin();
            }
            let lever = Vector3::from(cfg.lever_arm_m);
            let c_nv = geo::c_nb_from_euler(s.roll_rad, s.pitch_rad, s.yaw_rad);
            let p = geo::displace(&s.pos, &(d + c_nv * lever));
            let v = s.vel_ned_mps + c_nv * s.gyro_frd_radps.cross(&lever) + Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * cfg.sigma_vel_mps;
            let h_acc = (2.0 * (cfg.sigma_h_m.powi(2) + cfg.bias_sigma_m.powi(2))).sqrt();
            let v_acc = (cfg.sigma_v_m.powi(2) + cfg.bias_sigma_m.powi(2)).sqrt();
            out.push(GnssSample {
                t_ns: t + latency_ns,
                lat_deg: p.lat_rad.to_degrees(),
                lon_deg: p.lon_rad.to_degrees(),
                alt_m: p.alt_m,
                vel_ned_mps: Some([v.x, v.y, v.z]),
                h_acc_m: Some(h_acc),
                v_acc_m: Some(v_acc),
                fix: Some(1),
            });
        }
        t += step_ns;
    }
    out
}

/// Magnetometer model.
///
/// Earth field in NED from total intensity F, inclination I (down positive) and declination D (east
/// positive): `m_n = F [cos I cos D, cos I sin D, sin I]`. The sensor (mounted with the IMU, same
/// `to_vehicle`) reads `m_s = A (M^T C_bn^T m_n) + h + noise`, A = I + soft iron, h = hard iron (uT).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagConfig {
    pub rate_hz: f64,
    pub field_ut: f64,
    pub inclination_deg: f64,
    pub declination_deg: f64,
    pub hard_iron_ut: [f64; 3],
    /// Rows of the soft-iron matrix A (identity = none).
    pub soft_iron: [[f64; 3]; 3],
    pub noise_ut: f64,
}

impl Default for MagConfig {
    /// Riga, WMM-class values (F 51.5 uT, I 72.5 deg, D 8.5 deg E), a car's typical hard and soft iron.
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            field_ut: 51.5,
            inclination_deg: 72.5,
            declination_deg: 8.5,
            hard_iron_ut: [12.0, -7.0, 20.0],
            soft_iron: [[1.05, 0.02, 0.0], [0.02, 0.97, 0.01], [0.0, 0.01, 1.01]],
            noise_ut: 0.3,
        }
    }
}

/// One magnetometer sample (sensor frame) at truth state `s`.
pub fn mag_sample(cfg: &MagConfig, to_vehicle: &Matrix3<f64>, s: &TruthState, rng: &mut ChaCha20Rng) -> MagSample {
    let (i, d) = (cfg.inclination_deg.to_radians(), cfg.declination_deg.to_radians());
    let m_n = cfg.field_ut * Vector3::new(i.cos() * d.cos(), i.cos() * d.sin(), i.sin());
    let c_nb = geo::c_nb_from_euler(s.roll_rad, s.pitch_rad, s.yaw_rad);
    let r = &cfg.soft_iron;
    let a = Matrix3::new(r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2]);
    let m_s = a * (to_vehicle.transpose() * c_nb.transpose() * m_n) + Vector3::from(cfg.hard_iron_ut);
    let n = Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * cfg.noise_ut;
    let m = m_s + n;
    MagSample { t_ns: s.t_ns, mag_ut: [m.x, m.y, m.z] }
}

/// Truth position of a state as [`Lla`] degrees (helper for writers).
pub fn lla_deg(p: &Lla) -> (f64, f64, f64) {
    (p.lat_rad.to_degrees(), p.lon_rad.to_degrees(), p.alt_m)
}
