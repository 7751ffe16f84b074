//! The sensor simulator: a motion profile on WGS-84 -> the true trajectory -> seeded, deterministic IMU,
//! wheel speed, yaw rate, GNSS and magnetometer samples, gathered into a [`Drive`] with its truth.
//!
//! Determinism: one `ChaCha20Rng` per sensor, each seeded from the run seed and a fixed stream number, so
//! the same seed gives bit-identical drives and changing one sensor's settings does not change the noise
//! of the others.

pub mod events_model;
pub mod imu;
pub mod profile;
pub mod sensors;
pub mod trajectory;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::drive::{Drive, ImuSample, TruthSample, YawRateSample};
pub use imu::{ImuConfig, default_mounting};
pub use profile::{Profile, Segment};
pub use sensors::{GnssConfig, MagConfig, WheelConfig, Window};
pub use trajectory::{TrajConfig, TruthState};

/// Vehicle yaw-rate sensor (ESC cluster): `r_meas = r + bias + noise` at the wheel-speed rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YawRateConfig {
    pub bias_radps: f64,
    pub noise_radps: f64,
}

impl Default for YawRateConfig {
    fn default() -> Self {
        Self { bias_radps: 0.002, noise_radps: 0.003 }
    }
}

/// Everything the simulator needs besides the profile and the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    pub earth_rotation: bool,
    pub imu: ImuConfig,
    /// v_vehicle = M v_sensor (IMU and magnetometer).
    pub to_vehicle: nalgebra::Matrix3<f64>,
    pub wheels: Option<WheelConfig>,
    pub yaw_rate: Option<YawRateConfig>,
    pub gnss: GnssConfig,
    pub mag: Option<MagConfig>,
    /// Rate of the truth written to the drive (Hz, divides the IMU rate).
    pub truth_rate_hz: f64,
    /// Body pitch per along-track acceleration (suspension squat and dive), rad per m/s^2
    /// ([`TrajConfig::squat_rad_per_mps2`]; 0 = a rigid body).
    pub squat_rad_per_mps2: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            earth_rotation: true,
            imu: ImuConfig::default(),
            to_vehicle: default_mounting(),
            wheels: Some(WheelConfig::default()),
            yaw_rate: Some(YawRateConfig::default()),
            gnss: GnssConfig::default(),
            mag: Some(MagConfig::default()),
            truth_rate_hz: 20.0,
            squat_rad_per_mps2: 0.0,
        }
    }
}

fn stream(seed: u64, k: u64) -> ChaCha20Rng {
    let mut r = ChaCha20Rng::seed_from_u64(seed);
    r.set_stream(k);
    r
}

/// Converts a truth state to a truth CSV row (heading wrapped to [0, 360)).
pub fn truth_sample(s: &TruthState) -> TruthSample {
    TruthSample {
        t_ns: s.t_ns,
        lat_deg: s.pos.lat_rad.to_degrees(),
        lon_deg: s.pos.lon_rad.to_degrees(),
        alt_m: s.pos.alt_m,
        vel_ned_mps: Some([s.vel_ned_mps.x, s.vel_ned_mps.y, s.vel_ned_mps.z]),
        roll_deg: Some(s.roll_rad.to_degrees()),
        pitch_deg: Some(s.pitch_rad.to_degrees()),
        heading_deg: Some(crate::geo::wrap_deg_360(s.yaw_rad.to_degrees())),
    }
}

/// Simulates `profile` with `cfg` and `seed` into a drive (truth included).
pub fn simulate(profile: &Profile, cfg: &SimConfig, seed: u64) -> Drive {
    simulate_with_events(profile, cfg, seed, None)
}

/// [`simulate`], with the vehicle events of `events` added to the IMU's input
/// ([`events_model::BodyModel`]: engine, doors, occupants, impacts, potholes).
pub fn simulate_with_events(
    profile: &Profile,
    cfg: &SimConfig,
    seed: u64,
    events: Option<&events_model::EventScript>,
) -> Drive {
    let traj_cfg = TrajConfig { rate_hz: cfg.imu.rate_hz, earth_rotation: cfg.earth_rotation, squat_rad_per_mps2: cfg.squat_rad_per_mps2 };
    let truth = trajectory::generate(profile, &traj_cfg);
    let mut d = Drive::empty(&format!("sim-{}-seed{seed}", profile.name));
    d.meta.set_to_vehicle(&cfg.to_vehicle);
    let mean = |a: [f64; 3]| (a[0] + a[1] + a[2]) / 3.0;
    d.meta.imu.accel_noise_psd = Some(mean(cfg.imu.accel.white_psd));
    d.meta.imu.gyro_noise_psd = Some(mean(cfg.imu.gyro.white_psd));
    // the drive says where its antenna is, as a real drive's drive.toml does (the benchmark configures
    // no estimator from it: the lever arm is for the filter to learn or for a per-vehicle file)
    d.meta.gnss.lever_arm_m = cfg.gnss.lever_arm_m;
    d.meta.notes.text = format!(
        "simulated by cosim: profile `{}` ({:.0} s), seed {seed}, IMU {} Hz (MotionNode Allan terms, thesis \
         Tables 3.1/3.2), GNSS {} Hz, Earth rotation {}",
        profile.name,
        profile.duration_s(),
        cfg.imu.rate_hz,
        cfg.gnss.rate_hz,
        if cfg.earth_rotation { "included" } else { "neglected" }
    );

    let mut rng_imu = stream(seed, 1);
    let mut imu = imu::ImuModel::new(&cfg.imu, cfg.to_vehicle, &mut rng_imu);
    let mut body = events.map(|e| events_model::BodyModel::new(e, cfg.imu.rate_hz));
    d.imu = truth
        .iter()
        .map(|s| {
            let t_s = ecu::time::ns_to_s(s.t_ns);
            let (df, dw) = body.as_mut().map_or((Vector3::zeros(), Vector3::zeros()), |b| b.step(t_s));
            let (a, g) = imu.measure(&(s.accel_frd_mps2 + df), &(s.gyro_frd_radps + dw), t_s, &mut rng_imu);
            ImuSample { t_ns: s.t_ns, accel_mps2: [a.x, a.y, a.z], gyro_radps: [g.x, g.y, g.z] }
        })
        .collect();

    let decim = |rate: f64| ((cfg.imu.rate_hz / rate).round() as usize).max(1);
    if let Some(wc) = &cfg.wheels {
        let mut rng = stream(seed, 2);
        let m = sensors::WheelModel::new(wc, &mut rng);
        d.wheels = truth.iter().step_by(decim(wc.rate_hz)).map(|s| m.measure(s, &mut rng)).collect();
    }
    if let Some(yc) = &cfg.yaw_rate {
        let mut rng = stream(seed, 3);
        let rate = cfg.wheels.as_ref().map_or(50.0, |w| w.rate_hz);
        d.yaw_rate = truth
            .iter()
            .step_by(decim(rate))
            .map(|s| {
                let n: f64 = StandardNormal.sample(&mut rng);
                let r = s.gyro_frd_radps.z;
                YawRateSample { t_ns: s.t_ns, yaw_rate_radps: r + yc.bias_radps + n * yc.noise_radps }
            })
            .collect();
    }
    let mut rng_gnss = stream(seed, 4);
    d.gnss = sensors::gnss_samples(&truth, &cfg.gnss, &mut rng_gnss);
    if let Some(mc) = &cfg.mag {
        let mut rng = stream(seed, 5);
        d.mag = truth
            .iter()
            .step_by(decim(mc.rate_hz))
            .map(|s| sensors::mag_sample(mc, &cfg.to_vehicle, s, &mut rng))
            .collect();
    }
    d.truth = truth.iter().step_by(decim(cfg.truth_rate_hz)).map(truth_sample).collect();
    d
}

/// The vehicle-frame ideal specific force of a truth state (helper for tests and tools).
pub fn ideal_accel_frd(s: &TruthState) -> Vector3<f64> {
    s.accel_frd_mps2
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn deterministic_and_complete() {
        let p = Profile::thesis();
        let a = simulate(&p, &SimConfig::default(), 42);
        let b = simulate(&p, &SimConfig::default(), 42);
        let c = simulate(&p, &SimConfig::default(), 43);
        assert_eq!(a, b);
        assert_ne!(a.imu, c.imu);
        assert_eq!(a.imu.len(), 19_801);
        assert_eq!(a.truth.len(), 3_961);
        assert_eq!(a.gnss.len(), 991);
        assert_eq!(a.wheels.len(), 9_901);
        assert_eq!(a.mag.len(), 1_981);
        // GNSS error against truth at the same instants is metre-class
        let ll = crate::geo::LocalLevel::new(&crate::geo::Lla::from_deg(a.truth[0].lat_deg, a.truth[0].lon_deg, 0.0));
        let mut e2 = 0.0;
        for g in &a.gnss {
            let t = a.truth.iter().find(|t| t.t_ns == g.t_ns).unwrap();
            let d = ll.ned(&crate::geo::Lla::from_deg(g.lat_deg, g.lon_deg, g.alt_m))
                - ll.ned(&crate::geo::Lla::from_deg(t.lat_deg, t.lon_deg, t.alt_m));
            e2 += d.x * d.x + d.y * d.y;
        }
        let rms_h = (e2 / a.gnss.len() as f64).sqrt();
        assert!(rms_h > 0.5 && rms_h < 3.0, "{rms_h}");
    }

    #[test]
    fn outage_windows_remove_gnss() {
        let mut cfg = SimConfig::default();
        cfg.gnss.outages = vec![Window { start_s: 100.0, end_s: 130.0 }];
        let d = simulate(&Profile::thesis(), &cfg, 1);
        assert!(d.gnss.iter().all(|g| !(100_000_000_000..130_000_000_000).contains(&g.t_ns)));
        assert_eq!(d.gnss.len(), 991 - 150);
    }
}
