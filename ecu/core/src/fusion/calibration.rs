//! The fusion filter's learned calibration out and in ([`crate::calibration::Calibration`]): the nominal
//! biases, odometer scale error, mounting residuals and yaw-rate offset, each with its 1-sigma.
//!
//! Out: the nominal values and the square roots of the marginal variances of the error-state covariance
//! (once aligned; before that, the sigma of a restored calibration, else none).
//!
//! In (before the first sample): the nominal values at once, and the sigmas at alignment, when the prior
//! covariance is built. The rule for each value's restored sigma is
//! `min(prior, max(stored, floor))`: never less confident than the stored sigma (grown for the time off
//! by [`Calibration::aged`]), never more confident than the floor (for the biases the larger of their
//! Gauss-Markov in-run sigma `imu.*_bias_gm_std_*` and their power-cycle repeatability
//! `imu.*_bias_repeatability_std_*`: a new power cycle moves a MEMS bias at least that much), and never less
//! confident than the cold-start prior (the ceiling). A calibration without sigmas (state file version 2)
//! keeps the prior sigmas. A standstill before alignment then measures the biases again
//! ([`super::turn_on`]): with a restored calibration that measurement is fused with it (a Kalman update
//! of the restored mean and covariance: the whole gyro vector, the accelerometer along gravity) instead
//! of replacing it, so the restored horizontal accelerometer bias is kept. The measurement's noise is the
//! white noise averaged over the standstill only; the in-run Gauss-Markov variance is added to the
//! result (as the cold start's sigma has it), not to the measurement: counted as measurement noise it
//! kept half of a restored bias that the new power cycle had moved by several of its sigmas.
//!
//! The mounting is restored only when the filter estimates it (`mounting.estimate`); otherwise the
//! configured mounting is authoritative. The squat gain likewise only when it is learned
//! (`nhc.pitch_per_accel_std_deg_per_mps2` > 0), its sigma by the same rule with the load floor
//! [`crate::calibration::SQUAT_LOAD_STD_RAD_PER_MPS2`]; a drive with it off passes the stored one through.
//!
//! The learned aiding terms ([`crate::calibration::LearnedAiding`]) go out with the rest: the noise
//! learner's densities and count, the GNSS floors in use, the latency once its online estimate was
//! applied. In: the noise learner is rebuilt from its density and count and the process noise re-derived
//! at once ([`super::selfcal`], "Restore"), the floors start at the stored values with fresh NIS means
//! ([`super::floor`]), the stored latency is kept and, with `gnss.restore_latency` (off by default), in
//! use and in place of the uniform prior in the uncompensated-latency term ([`super::latency`]). What the configuration says wins, each documented
//! where it is applied: `imu.learn_noise = false` (the configured noise stays in use),
//! `integrity.learn_gnss_floor = false` (nothing restored, the configured floors stay), a configured
//! non-zero `gnss.latency_s` (it stays in use, no latency term). A term whose learner is off is passed
//! through to the next save unchanged, so switching a learner off for a drive does not lose it.
//!
//! A re-learn (the misfit path: "another car", [`FusionEkf::relearn_calibration`]) drops the restored
//! latency (back to the prior; the latency in use back to the configured one, unless this drive's own
//! online estimate is applied already) but keeps the noise learner and the floors as they are: they
//! describe the sensors' noise, which the misfit test says nothing about, and they already hold what this
//! drive's own still periods and innovations taught them (the sums do not say which differences are
//! whose, so dropping the restored part would drop this drive's too: measured, a re-learn that reset
//! them ended the simulated "another car" drive at 0.082 m/s velocity RMS against 0.059 keeping them and
//! 0.061 for a cold start; both learners keep adapting, with forgetting, from the next sample).

use super::FusionEkf;
use super::earth;
use super::state::{BA, BG, LEV, MNT, Mn, ODO, SQUAT, Vn, YRB};
use crate::calibration::{Calibration, CalibrationSigma, LearnedAiding, LearnedSquat, SQUAT_LOAD_STD_RAD_PER_MPS2};
use nalgebra::{Matrix3, Vector3};

impl FusionEkf {
    /// The learned calibration now.
    pub fn learned_calibration(&self) -> Calibration {
        let n = &self.nom;
        Calibration {
            accel_bias_mps2: n.accel_bias.into(),
            gyro_bias_radps: n.gyro_bias.into(),
            odometer_scale_error: n.odo_scale,
            mount_pitch_rad: n.mount_pitch_rad,
            mount_yaw_rad: n.mount_yaw_rad,
            yaw_rate_offset_radps: n.yaw_rate_offset_radps,
            sigma: if self.aligned { Some(sigma_of(&self.p)) } else { self.restored_sigma },
            aiding: Some(self.learned_aiding()),
            squat: self.squat_to_persist(),
        }
    }

    /// The squat gain as the state file keeps it: learned (aligned, the state on), else the restored one
    /// passed through (a drive with the state off does not lose it), else none.
    fn squat_to_persist(&self) -> Option<LearnedSquat> {
        match self.learned_squat() {
            Some((k, s)) if self.aligned => Some(LearnedSquat { rad_per_mps2: k, std_rad_per_mps2: s }),
            _ => self.restored.and_then(|c| c.squat),
        }
    }

    /// The learned aiding terms now (module doc; a term whose learner is off is the restored one).
    fn learned_aiding(&self) -> LearnedAiding {
        let restored = self.restored.and_then(|c| c.aiding);
        let (pos, vel) = match restored {
            Some(a) if !self.cfg.integrity.learn_gnss_floor => (a.gnss_pos_std_floor_m, a.gnss_vel_std_floor_mps),
            _ => self.floors_to_persist(),
        };
        LearnedAiding {
            imu_noise: self.noise_to_persist(),
            gnss_pos_std_floor_m: pos,
            gnss_vel_std_floor_mps: vel,
            gnss_latency: self.latency_to_persist(),
        }
    }

    /// Starts from `c` (before the first sample); `false` (and nothing changed) when it is implausible.
    pub fn restore_learned_calibration(&mut self, c: &Calibration) -> bool {
        if !c.is_plausible() {
            return false;
        }
        self.nom.accel_bias = Vector3::from(c.accel_bias_mps2);
        self.nom.gyro_bias = Vector3::from(c.gyro_bias_radps);
        self.nom.odo_scale = c.odometer_scale_error;
        self.nom.yaw_rate_offset_radps = c.yaw_rate_offset_radps;
        if self.cfg.mounting.estimate {
            self.nom.mount_pitch_rad = c.mount_pitch_rad;
            self.nom.mount_yaw_rad = c.mount_yaw_rad;
        }
        self.restored_sigma = c.sigma;
        if let Some(sq) = c.squat.filter(|_| self.cfg.nhc.learns_squat()) {
            self.nom.squat_rad_per_mps2 = sq.rad_per_mps2;
        }
        if let Some(a) = c.aiding {
            if let Some(n) = a.imu_noise {
                self.restore_noise(&n);
            }
            self.restore_floors(a.gnss_pos_std_floor_m, a.gnss_vel_std_floor_mps);
        }
        self.restored = Some(*c);
        self.restore_latency();
        true
    }

    /// The prior variances `d` (diagonal) with a restored calibration's sigmas in (module doc's rule).
    pub(super) fn apply_restored_sigma(&self, d: &mut Vn) {
        let Some(s) = self.restored_sigma else { return };
        let i = self.cfg.imu;
        let mut set = |k: usize, stored: f64, floor: f64| {
            let prior = d[k].sqrt();
            d[k] = stored.max(floor).min(prior).powi(2);
        };
        for k in 0..3 {
            set(BA + k, s.accel_bias_mps2[k], i.accel_bias_gm_std_mps2.max(i.accel_bias_repeatability_std_mps2));
            set(BG + k, s.gyro_bias_radps[k], i.gyro_bias_gm_std_radps.max(i.gyro_bias_repeatability_std_radps));
        }
        set(ODO, s.odometer_scale_error, 0.0);
        set(YRB, s.yaw_rate_offset_radps, 0.0);
        if self.cfg.mounting.estimate {
            set(MNT, s.mount_pitch_rad, 0.0);
            set(MNT + 1, s.mount_yaw_rad, 0.0);
        }
        if let Some(sq) = self.restored.and_then(|c| c.squat).filter(|_| self.cfg.nhc.learns_squat()) {
            set(SQUAT, sq.std_rad_per_mps2, SQUAT_LOAD_STD_RAD_PER_MPS2);
        }
    }

    /// A tested update's NIS for the misfit test of a restored calibration ([`super::misfit`]); on a
    /// misfit the calibration is re-learned.
    pub(super) fn note_calibration_nis(&mut self, kind: super::aiding::MeasKind, m: usize, nis: f64) {
        if self.restored.is_none() || !self.aligned {
            return;
        }
        if self.misfit.push(kind, m, nis, self.t_ns) {
            self.relearn_calibration();
        }
    }

    /// Drops the restored calibration ([`super::misfit`] module doc): cold-start values for the odometer
    /// scale, yaw-rate offset, mounting and squat gain, the biases kept; every calibration state's covariance back to
    /// the cold-start prior with no cross terms; the restored latency dropped, the noise and floors kept
    /// (module doc). Counted.
    pub fn relearn_calibration(&mut self) {
        self.restored_sigma = None;
        self.restored = None;
        let cold = self.initial_covariance(1.0, 1.0, 0.1);
        self.nom.odo_scale = 0.0;
        self.nom.yaw_rate_offset_radps = 0.0;
        self.nom.squat_rad_per_mps2 = 0.0;
        if self.cfg.mounting.estimate {
            self.nom.mount_pitch_rad = self.cfg.mounting.pitch_deg.to_radians();
            self.nom.mount_yaw_rad = self.cfg.mounting.yaw_deg.to_radians();
        }
        for k in (BA..=YRB).chain([SQUAT]) {
            for j in 0..super::state::N {
                self.p[(k, j)] = 0.0;
                self.p[(j, k)] = 0.0;
            }
            self.p[(k, k)] = cold[(k, k)];
        }
        self.cold_start_latency();
        self.stats.calibration_relearns += 1;
    }

    /// The GNSS antenna lever arm in use (IMU frame FRD, m) and its 1-sigma per axis, when the filter
    /// learns it (`gnss.lever_arm_std_m` > 0); None when it is taken as configured.
    pub fn learned_lever_arm(&self) -> Option<([f64; 3], [f64; 3])> {
        if self.cfg.gnss.lever_arm_std_m <= 0.0 {
            return None;
        }
        let s = |k: usize| self.p[(LEV + k, LEV + k)].max(0.0).sqrt();
        Some((self.nom.lever_arm_m.into(), [s(0), s(1), s(2)]))
    }

    /// The body's pitch per longitudinal acceleration in use (squat and dive, rad per m/s^2) and its
    /// 1-sigma, when the filter learns it (`nhc.pitch_per_accel_std_deg_per_mps2` > 0); None otherwise.
    pub fn learned_squat(&self) -> Option<(f64, f64)> {
        if !self.cfg.nhc.learns_squat() {
            return None;
        }
        Some((self.nom.squat_rad_per_mps2, self.p[(SQUAT, SQUAT)].max(0.0).sqrt()))
    }

    /// The misfit test's state (windows tested, inconsistent windows, last ratio).
    pub fn calibration_misfit_monitor(&self) -> &super::misfit::MisfitMonitor {
        &self.misfit
    }

    /// At alignment: the standstill's bias measurement ([`super::turn_on`]) replaces the prior on a cold
    /// start and is fused with a restored calibration (module doc).
    pub(super) fn init_biases_at_alignment(&mut self) {
        if self.restored.is_none() {
            self.init_biases_from_still();
            return;
        }
        let t = self.still_used.s;
        let i = self.cfg.imu;
        if t < i.still_bias_min_s {
            return;
        }
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        // gyro: the whole vector measured now, noise N_g / sqrt(T) per axis (the white noise averaged over
        // the standstill); the in-run variation from then on, sigma_GM, is added to the posterior, as the
        // cold start's hypot(N_g / sqrt(T), sigma_GM) does: it is not an error of this measurement
        let z_g = self.still_used.gyr / t - c_nb.transpose() * earth::omega_ie_ned(self.nom.lat_rad);
        let sg = i.gyro_arw_z_radps_per_sqrt_hz.unwrap_or(0.0).max(i.gyro_arw_radps_per_sqrt_hz) / t.sqrt();
        let p_g: Matrix3<f64> = self.p.fixed_view::<3, 3>(BG, BG).into();
        if let Some(inv) = (p_g + Matrix3::identity() * (sg * sg)).try_inverse() {
            let k = p_g * inv;
            self.nom.gyro_bias += k * (z_g - self.nom.gyro_bias);
            let pg = (Matrix3::identity() - k) * p_g + Matrix3::identity() * i.gyro_bias_gm_std_radps.powi(2);
            self.p.fixed_view_mut::<3, 3>(BG, BG).copy_from(&(0.5 * (pg + pg.transpose())));
        }
        // accelerometer: only along the mean specific force, b . u = |f| - g
        let f_mean = self.still_used.acc / t;
        let g = earth::gravity_mps2(self.nom.lat_rad, self.nom.alt_m);
        let n = f_mean.norm();
        if n > 0.5 * g {
            let u = f_mean / n;
            let sa = i.accel_vrw_mps2_per_sqrt_hz / t.sqrt();
            let p_a: Matrix3<f64> = self.p.fixed_view::<3, 3>(BA, BA).into();
            let s = (u.transpose() * p_a * u)[(0, 0)] + sa * sa;
            let k = p_a * u / s;
            self.nom.accel_bias += k * ((n - g) - u.dot(&self.nom.accel_bias));
            // the in-run variation along gravity from then on, as for the gyro
            let pa = (Matrix3::identity() - k * u.transpose()) * p_a + u * u.transpose() * i.accel_bias_gm_std_mps2.powi(2);
            self.p.fixed_view_mut::<3, 3>(BA, BA).copy_from(&(0.5 * (pa + pa.transpose())));
        }
        self.stats.still_bias_inits += 1;
    }
}

/// The 1-sigma of each calibration state from the error-state covariance.
fn sigma_of(p: &Mn) -> CalibrationSigma {
    let d = |k: usize| p[(k, k)].max(0.0).sqrt();
    CalibrationSigma {
        accel_bias_mps2: [d(BA), d(BA + 1), d(BA + 2)],
        gyro_bias_radps: [d(BG), d(BG + 1), d(BG + 2)],
        odometer_scale_error: d(ODO),
        mount_pitch_rad: d(MNT),
        mount_yaw_rad: d(MNT + 1),
        yaw_rate_offset_radps: d(YRB),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::estimator::Estimator;
    use crate::estimators::CommonConfig;
    use crate::fusion::FusionConfig;

    fn sample_cal() -> Calibration {
        Calibration {
            accel_bias_mps2: [0.05, -0.03, 0.12],
            gyro_bias_radps: [1e-3, -2e-3, 5e-4],
            odometer_scale_error: 0.021,
            mount_pitch_rad: 0.01,
            mount_yaw_rad: -0.02,
            yaw_rate_offset_radps: 3e-3,
            sigma: Some(CalibrationSigma {
                accel_bias_mps2: [0.02, 0.02, 1e-4],
                gyro_bias_radps: [1e-6, 2e-4, 1.0e-2],
                odometer_scale_error: 1e-3,
                mount_pitch_rad: 2e-3,
                mount_yaw_rad: 0.3,
                yaw_rate_offset_radps: 1e-4,
            }),
            aiding: Some(sample_aiding()),
            squat: None,
        }
    }

    fn sample_aiding() -> LearnedAiding {
        use crate::calibration::{LearnedGnssLatency, LearnedImuNoise};
        LearnedAiding {
            imu_noise: Some(LearnedImuNoise { gyro_arw_radps_per_sqrt_hz: [2e-3, 1e-3, 1.5e-3], accel_vrw_mps2_per_sqrt_hz: [0.02, 0.01, 0.03], allan_differences: 40.0 }),
            gnss_pos_std_floor_m: 0.4,
            gnss_vel_std_floor_mps: 0.08,
            gnss_latency: Some(LearnedGnssLatency { latency_s: 0.15, latency_std_s: 0.01 }),
        }
    }

    /// The restored noise, floors and latency are in use before the first sample; each switch of the
    /// configuration wins over its term; a re-learn drops the latency and keeps the noise and floors.
    #[test]
    fn restored_aiding_is_in_use_and_the_configuration_wins() {
        let c = sample_cal();
        let mut on = FusionConfig::default();
        on.gnss.restore_latency = true;
        let mut f = FusionEkf::new(on, CommonConfig::default());
        let cold = FusionEkf::new(FusionConfig::default(), CommonConfig::default());
        assert!(f.restore_learned_calibration(&c));
        let i = f.imu_noise_in_use();
        assert_eq!((i.gyro_arw_radps_per_sqrt_hz, i.gyro_arw_z_radps_per_sqrt_hz, i.accel_vrw_mps2_per_sqrt_hz), (2e-3, Some(1.5e-3), 0.03));
        assert!(f.learned_noise().unwrap().applied);
        let fl = f.learned_gnss_floor();
        assert_eq!((fl.pos_std_floor_m, fl.vel_std_floor_mps), (0.4, 0.08));
        assert_eq!(f.gnss_latency_in_use_s(), 0.15);
        let (noise, floor) = (*f.imu_noise_in_use(), f.learned_gnss_floor());
        f.relearn_calibration();
        assert_eq!(*f.imu_noise_in_use(), noise, "the sensors' noise is kept");
        assert_eq!(f.learned_gnss_floor(), floor, "the floors are kept");
        assert_ne!(f.imu_noise_in_use(), cold.imu_noise_in_use());
        assert_eq!(f.gnss_latency_in_use_s(), 0.0, "the restored latency is dropped");
        // learning off: the configured values stay in use, the restored ones are passed through
        let mut cfg = FusionConfig::default();
        cfg.imu.learn_noise = false;
        cfg.integrity.learn_gnss_floor = false;
        let mut g = FusionEkf::new(cfg, CommonConfig::default());
        assert!(g.restore_learned_calibration(&c));
        assert_eq!(*g.imu_noise_in_use(), cfg.imu);
        assert!(!g.learned_noise().unwrap().applied);
        let gl = g.learned_gnss_floor();
        assert_eq!((gl.pos_std_floor_m, gl.vel_std_floor_mps), (cfg.gnss.pos_std_floor_m, super::super::floor::VEL_FLOOR_MPS));
        assert_eq!(g.learned_calibration().aiding, c.aiding);
        // floors out of range are clamped to configured..cap
        let mut low = sample_aiding();
        low.gnss_pos_std_floor_m = 0.01;
        let mut h = FusionEkf::new(FusionConfig::default(), CommonConfig::default());
        assert!(h.restore_learned_calibration(&Calibration { aiding: Some(low), ..c }));
        assert_eq!(h.learned_gnss_floor().pos_std_floor_m, FusionConfig::default().gnss.pos_std_floor_m);
        // a version-3 calibration (no aiding block) leaves the learners at their cold start
        let mut v3 = FusionEkf::new(FusionConfig::default(), CommonConfig::default());
        assert!(v3.restore_learned_calibration(&Calibration { aiding: None, ..c }));
        assert_eq!((v3.imu_noise_in_use(), v3.learned_gnss_floor(), v3.gnss_latency_in_use_s()), (cold.imu_noise_in_use(), cold.learned_gnss_floor(), 0.0));
    }

    #[test]
    fn restore_then_read_back_and_refuse_implausible() {
        let mut cfg = FusionConfig::default();
        cfg.mounting.estimate = true;
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        let c = sample_cal();
        assert!(f.restore_calibration(&c));
        assert_eq!(f.calibration(), Some(c), "before alignment the restored sigmas are read back");
        assert_eq!(f.estimate().gyro_bias_frd_radps, c.gyro_bias_radps);
        let bad = Calibration { odometer_scale_error: f64::INFINITY, ..c };
        assert!(!f.restore_calibration(&bad));
        assert_eq!(f.calibration(), Some(c), "a refused calibration changes nothing");
    }

    /// The prior at alignment takes each stored sigma, raised to the biases' floor (repeatability or
    /// Gauss-Markov sigma, the larger) and
    /// capped at the cold-start prior; a calibration without sigmas leaves the prior as it is.
    #[test]
    fn restored_sigma_is_floored_and_capped() {
        let mut cfg = FusionConfig::default();
        cfg.mounting.estimate = true;
        let cold = FusionEkf::new(cfg, CommonConfig::default()).initial_covariance(1.0, 1.0, 0.1);
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        let c = sample_cal();
        f.restore_learned_calibration(&c);
        let p = f.initial_covariance(1.0, 1.0, 0.1);
        let sd = |m: &Mn, k: usize| m[(k, k)].sqrt();
        let s = c.sigma.unwrap();
        let i = cfg.imu;
        let (fa, fg) = (i.accel_bias_gm_std_mps2.max(i.accel_bias_repeatability_std_mps2), i.gyro_bias_gm_std_radps.max(i.gyro_bias_repeatability_std_radps));
        assert_eq!((fa, fg), (0.05, 0.003), "the default floors are the repeatabilities");
        assert!((sd(&p, BA) - s.accel_bias_mps2[0].max(fa)).abs() < 1e-12);
        assert!((sd(&p, BA + 2) - fa).abs() < 1e-12, "floor");
        assert!((sd(&p, BG) - fg).abs() < 1e-12, "floor");
        assert!(sd(&p, BG + 2) <= sd(&cold, BG + 2) + 1e-15, "ceiling");
        assert!((sd(&p, ODO) - 1e-3).abs() < 1e-12);
        assert!((sd(&p, MNT) - 2e-3).abs() < 1e-12);
        assert!((sd(&p, MNT + 1) - sd(&cold, MNT + 1)).abs() < 1e-12, "0.3 rad stored: the prior is the ceiling");
        assert!((sd(&p, YRB) - 1e-4).abs() < 1e-12);
        let mut g = FusionEkf::new(cfg, CommonConfig::default());
        g.restore_learned_calibration(&Calibration { sigma: None, ..c });
        assert_eq!(g.initial_covariance(1.0, 1.0, 0.1), cold);
    }

    /// A restored calibration and a 10 s standstill: the gyro bias moves to the standstill's measurement
    /// (its sigma is far below the restored one), the restored horizontal accelerometer bias is kept.
    /// A stored squat gain starts the filter at its value with its sigma floored by the load term and
    /// capped by the prior; it passes through a save before alignment, is ignored (and passed through)
    /// with the state off, and a re-learn drops it.
    #[test]
    fn restored_squat_is_in_use_floored_and_dropped_on_a_relearn() {
        use crate::calibration::{LearnedSquat, SQUAT_LOAD_STD_RAD_PER_MPS2};
        use super::super::state::SQUAT;
        let cfg = FusionConfig::default();
        let prior = cfg.nhc.pitch_per_accel_std_deg_per_mps2.to_radians();
        for (stored_std, want) in [(1e-5, SQUAT_LOAD_STD_RAD_PER_MPS2), (2e-3, 2e-3), (0.05, prior)] {
            let sq = LearnedSquat { rad_per_mps2: 5.8e-3, std_rad_per_mps2: stored_std };
            let c = Calibration { squat: Some(sq), ..sample_cal() };
            let mut f = FusionEkf::new(cfg, CommonConfig::default());
            assert!(f.restore_learned_calibration(&c));
            assert_eq!(f.nominal().squat_rad_per_mps2, 5.8e-3);
            let p = f.initial_covariance(1.0, 1.0, 0.1);
            assert!((p[(SQUAT, SQUAT)].sqrt() - want).abs() < 1e-15, "stored {stored_std}: {} vs {want}", p[(SQUAT, SQUAT)].sqrt());
            assert_eq!(f.learned_calibration().squat, Some(sq), "not aligned: passed through");
            f.relearn_calibration();
            assert_eq!(f.nominal().squat_rad_per_mps2, 0.0);
            assert!((f.p[(SQUAT, SQUAT)].sqrt() - prior).abs() < 1e-15);
            assert_eq!(f.learned_calibration().squat, None);
        }
        let mut off = cfg;
        off.nhc.pitch_per_accel_std_deg_per_mps2 = 0.0;
        let sq = LearnedSquat { rad_per_mps2: 5.8e-3, std_rad_per_mps2: 2e-3 };
        let mut f = FusionEkf::new(off, CommonConfig::default());
        assert!(f.restore_learned_calibration(&Calibration { squat: Some(sq), ..sample_cal() }));
        assert_eq!(f.nominal().squat_rad_per_mps2, 0.0, "the state off: a rigid body");
        assert_eq!(f.learned_calibration().squat, Some(sq), "and the stored gain kept for the next save");
    }

    #[test]
    fn standstill_is_fused_with_a_restored_calibration() {
        let cfg = FusionConfig::default();
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        let c = sample_cal();
        f.restore_learned_calibration(&Calibration { sigma: None, ..c });
        f.p = f.initial_covariance(1.0, 1.0, 0.1);
        let g = earth::gravity_mps2(0.0, 0.0);
        let b_true = Vector3::new(2e-3, -1e-3, 4e-3);
        f.still_used.s = 10.0;
        f.still_used.gyr = (b_true + earth::omega_ie_ned(0.0)) * 10.0;
        f.still_used.acc = Vector3::new(0.0, 0.0, -(g + 0.2)) * 10.0;
        f.init_biases_at_alignment();
        assert!((f.nom.gyro_bias - b_true).norm() < 1e-4, "{:?}", f.nom.gyro_bias);
        assert_eq!(f.nom.accel_bias.x, c.accel_bias_mps2[0]);
        assert_eq!(f.nom.accel_bias.y, c.accel_bias_mps2[1]);
        // along gravity (down, u = -z): b . u = |f| - g = 0.2, so b_z moves towards -0.2
        assert!(f.nom.accel_bias.z < -0.15, "{}", f.nom.accel_bias.z);
        assert_eq!(f.stats.still_bias_inits, 1);
    }

    /// A restored gyro bias held at its floor (3 mrad/s) that the new power cycle moved by 5 of those
    /// sigmas: a 60 s standstill measures the new bias to N_g / sqrt(60) = 2.6e-5 rad/s, and the fused
    /// bias is that measurement to 2e-6 rad/s (the in-run sigma_GM of 1 mrad/s counted as measurement noise had kept
    /// 10 % of the old value, 1.5 mrad/s off). The posterior sigma is the cold start's,
    /// hypot(N_g / sqrt(T), sigma_GM), to within the small weight of the prior.
    #[test]
    fn a_moved_bias_is_measured_anew_at_a_standstill() {
        let cfg = FusionConfig::default();
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        // the default white noise (a restored learned noise would change N_g)
        let mut c = Calibration { aiding: None, ..sample_cal() };
        c.gyro_bias_radps = [0.0; 3];
        if let Some(s) = c.sigma.as_mut() {
            s.gyro_bias_radps = [1e-4; 3];
        }
        assert!(f.restore_learned_calibration(&c));
        f.p = f.initial_covariance(1.0, 1.0, 0.1);
        assert!((f.p[(BG, BG)].sqrt() - 0.003).abs() < 1e-12, "restored at the repeatability floor");
        let b_new = Vector3::new(0.015, -0.015, 0.015);
        f.still_used.s = 60.0;
        f.still_used.gyr = (b_new + earth::omega_ie_ned(0.0)) * 60.0;
        f.still_used.acc = Vector3::new(0.0, 0.0, -earth::gravity_mps2(0.0, 0.0)) * 60.0;
        f.init_biases_at_alignment();
        assert!((f.nom.gyro_bias - b_new).norm() < 1e-5, "{:?}", f.nom.gyro_bias);
        let i = cfg.imu;
        let cold = (i.gyro_arw_radps_per_sqrt_hz / 60f64.sqrt()).hypot(i.gyro_bias_gm_std_radps);
        assert!((f.p[(BG, BG)].sqrt() - cold).abs() < 1e-5, "{} vs {cold}", f.p[(BG, BG)].sqrt());
    }
}
