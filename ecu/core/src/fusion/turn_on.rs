//! Turn-on biases: the initial bias uncertainty of a raw consumer MEMS IMU, and its initialisation at a
//! standstill before alignment.
//!
//! A MEMS gyro or accelerometer powers up with an offset that is constant for the run but unknown: the
//! datasheet zero-rate offset of consumer gyros reaches +-5 deg/s per axis and the zero-g offset of
//! consumer accelerometers +-80 mg. That is not the Gauss-Markov in-run variation (`imu.*_gm_*`, ~1e-3
//! rad/s and ~0.02 m/s^2 here); so the covariance starts from `imu.*_bias_initial_std_*` (2-sigma = the
//! datasheet bound) and the Gauss-Markov terms only drive the process noise. A filter that started
//! from the steady-state sigma would treat a 3.9 deg/s offset as a 68-sigma event and diverge.
//!
//! At a standstill of at least `imu.still_bias_min_s` before alignment, the biases are measured (the
//! newest such standstill: a shorter one after it, such as the detector's flicker as the car pulls away,
//! does not replace it):
//! - gyro: the mean rate is Earth rate plus bias, `b_g = mean(w) - C_nb^T w_ie` with the attitude of
//!   the alignment; 1-sigma `hypot(N_g / sqrt(T), sigma_GM)` (white noise averaged over T, plus the
//!   in-run variation the filter follows from then on);
//! - accelerometer: only the component along gravity is observable when still (a horizontal offset is
//!   indistinguishable from a tilt until the vehicle turns): along the unit vector `u` of the mean
//!   specific force, `b . u = |mean(f)| - g`; across it the bias keeps its turn-on uncertainty, so the
//!   block is `s_par^2 u u^T + s_0^2 (I - u u^T)` with `s_par = hypot(N_a / sqrt(T), sigma_GM)`.
//!
//! - the vehicle's (CAN) yaw-rate sensor: still, it reads its offset plus the Earth rate about the
//!   vehicle's down axis, so `offset = mean(yaw rate) - (C_vb C_nb^T w_ie)_z`; 1-sigma
//!   `yaw_rate.std_radps sqrt(max(update_period_s / T, 1 / n))` (one update's noise averaged over the
//!   standstill's `T / update_period_s` update intervals, or over its `n` samples when they are fewer).
//!   It is a Kalman update of the prior (the cold-start `yaw_rate.offset_initial_std_radps`, or a restored
//!   calibration's sigma), so a restored offset is refined, not replaced; without this the offset is
//!   observable only through the gyro z bias, itself learnt slowly in motion.
//!
//! In motion (no standstill, e.g. a drive that starts at 30 km/h), the biases are learnt from the aiding:
//! the CAN yaw rate and the GNSS course observe the z rate, the NHC vertical constraint, the odometer and
//! the GNSS velocity observe the tilt and so the x/y rates and the horizontal specific force.

use super::FusionEkf;
use super::earth;
use super::state::{ATT, BA, BG, Mn, Vn, YRB};
use nalgebra::{Matrix3, Vector3};

/// Sums over one standstill before alignment (IMU frame): specific force and rate integrated over
/// time, the time, and the vehicle's yaw rates with their count.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct StillSums {
    pub(super) acc: Vector3<f64>,
    pub(super) gyr: Vector3<f64>,
    pub(super) s: f64,
    pub(super) yaw_rate_sum_radps: f64,
    pub(super) yaw_rates: u32,
}

impl FusionEkf {
    /// The standstill in progress becomes the one the alignment uses once it is at least
    /// `imu.still_bias_min_s` long; until then the last such standstill stays in use.
    pub(super) fn publish_still(&mut self) {
        if self.still_cur.s >= self.cfg.imu.still_bias_min_s {
            self.still_used = self.still_cur;
        }
    }

    /// At alignment, after the biases: the CAN yaw-rate offset from the standstill's mean yaw rate (module
    /// doc), when the standstill was at least `imu.still_bias_min_s` long and yaw rates arrived in it.
    /// Counted in `stats().still_yaw_rate_offset_inits`.
    pub(super) fn init_yaw_rate_offset_from_still(&mut self) {
        let (t, n) = (self.still_used.s, self.still_used.yaw_rates);
        let c = self.cfg.yaw_rate;
        if !c.enabled || n == 0 || t < self.cfg.imu.still_bias_min_s {
            return;
        }
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        let earth_z = (self.nom.c_bv().transpose() * c_nb.transpose() * earth::omega_ie_ned(self.nom.lat_rad)).z;
        let z = self.still_used.yaw_rate_sum_radps / f64::from(n) - earth_z;
        let r = c.std_radps * c.std_radps * (c.update_period_s / t).max(1.0 / f64::from(n));
        // H = e_YRB: K = P e / (P_yy + R), x += K y, P -= P e e^T P / (P_yy + R)
        let col: Vn = self.p.column(YRB).into_owned();
        let s = col[YRB] + r;
        if !(s > 0.0 && s.is_finite()) {
            return;
        }
        self.nom.inject(&(col * ((z - self.nom.yaw_rate_offset_radps) / s)));
        self.p -= col * col.transpose() / s;
        self.p = 0.5 * (self.p + self.p.transpose());
        self.stats.still_yaw_rate_offset_inits += 1;
    }

    /// At alignment (the attitude is set, the covariance is the prior): when the filter was still for
    /// `imu.still_bias_min_s` or longer before, initialise the biases and their covariance from that
    /// standstill's means (see the module doc). Counted in `stats().still_bias_inits`.
    pub(super) fn init_biases_from_still(&mut self) {
        let t = self.still_used.s;
        let i = self.cfg.imu;
        if t < i.still_bias_min_s {
            return;
        }
        let w_mean = self.still_used.gyr / t;
        let f_mean = self.still_used.acc / t;
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        self.nom.gyro_bias = w_mean - c_nb.transpose() * earth::omega_ie_ned(self.nom.lat_rad);
        let sg = (i.gyro_arw_z_radps_per_sqrt_hz.unwrap_or(0.0).max(i.gyro_arw_radps_per_sqrt_hz) / t.sqrt()).hypot(i.gyro_bias_gm_std_radps);
        let g = earth::gravity_mps2(self.nom.lat_rad, self.nom.alt_m);
        let n = f_mean.norm();
        let u = if n > 0.5 * g { f_mean / n } else { Vector3::new(0.0, 0.0, -1.0) };
        let b_par = if n > 0.5 * g { n - g } else { 0.0 };
        self.nom.accel_bias = u * b_par;
        let sa = (i.accel_vrw_mps2_per_sqrt_hz / t.sqrt()).hypot(i.accel_bias_gm_std_mps2);
        let s0 = i.accel_bias_initial_std_mps2;
        let uu = u * u.transpose();
        let pa = uu * (sa * sa) + (Matrix3::identity() - uu) * (s0 * s0);
        for r in 0..3 {
            for c in 0..3 {
                self.p[(BG + r, BG + c)] = if r == c { sg * sg } else { 0.0 };
                self.p[(BA + r, BA + c)] = pa[(r, c)];
            }
        }
        self.stats.still_bias_inits += 1;
    }

    /// At alignment, after the biases: the levelled tilt carries the horizontal accelerometer bias error.
    /// Levelling solves `C_nb_hat (f - b_hat) = -g_n`; with the true bias `b_hat + db`, the attitude error
    /// `phi` (`C_nb = (I + [phi x]) C_nb_hat`) satisfies `phi x g_n = -C_nb_hat db` to first order, i.e.
    /// `phi_N = (C db)_E / g`, `phi_E = -(C db)_N / g` (the velocity error dynamics
    /// `d(dv)/dt = -[f^n x] phi - C db` vanish for that combination at rest: it is the one a standstill
    /// cannot see; Groves, *Principles of GNSS, Inertial, and Multisensor Integrated Navigation Systems*,
    /// 2nd ed., chapter 5, attitude initialisation: the levelling error is the accelerometer bias over g).
    /// So the tilt error is `T db + n_l` (`n_l` the levelling's own error, `align.tilt_std_deg`), and the
    /// covariance gets `x <- A x` with `A = I + T` in the (tilt, accelerometer bias) block:
    /// `P_tt += T P_bb T^T`, `P_tb = T P_bb`. Without it an 80 mg turn-on offset (4.6 deg of tilt) sat
    /// behind a 2 deg tilt prior, and the first ZUPTs shrank both the tilt and the bias sigma to a third
    /// of their errors (turn-on bias sweep, magnetometer corner cases: a 4.3 deg tilt error moved the
    /// magnetometer heading 15 deg).
    pub(super) fn couple_tilt_to_accel_bias(&mut self) {
        let g = earth::gravity_mps2(self.nom.lat_rad, self.nom.alt_m);
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        let s = Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let t = s * c_nb / g;
        let mut a = Mn::identity();
        a.fixed_view_mut::<3, 3>(ATT, BA).copy_from(&t);
        let p = a * self.p * a.transpose();
        self.p = 0.5 * (p + p.transpose());
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::estimators::CommonConfig;
    use crate::fusion::FusionConfig;

    /// A level, north-facing IMU still for 10 s with a gyro bias and an accelerometer bias: the gyro bias
    /// is recovered exactly (Earth rate removed), the accelerometer bias only along gravity, and the
    /// covariance is the averaged-noise sigma there and the turn-on sigma across.
    #[test]
    fn still_means_give_gyro_bias_and_accel_bias_along_gravity() {
        let cfg = FusionConfig::default();
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        f.nom.lat_rad = 0.9;
        f.p = f.initial_covariance(1.0, 1.0, 0.1);
        let g = earth::gravity_mps2(0.9, 0.0);
        let b_g = Vector3::new(0.01, -0.035, 0.068);
        let b_a = Vector3::new(0.3, -0.2, 0.5);
        let t = 10.0;
        let w_ie_b = earth::omega_ie_ned(0.9); // level and facing north: body = NED
        f.still_used.gyr = (w_ie_b + b_g) * t;
        f.still_used.acc = (Vector3::new(0.0, 0.0, -g) + b_a) * t;
        f.still_used.s = t;
        f.init_biases_from_still();
        assert_eq!(f.stats.still_bias_inits, 1);
        assert!((f.nom.gyro_bias - b_g).norm() < 1e-12, "{:?}", f.nom.gyro_bias);
        // along gravity (z up-down): |f| - g ~ -b_z for a bias 0.5 m/s^2 along +z (down), horizontal 0
        let fm = Vector3::new(0.0, 0.0, -g) + b_a;
        let want = fm / fm.norm() * (fm.norm() - g);
        assert!((f.nom.accel_bias - want).norm() < 1e-12);
        assert!((f.nom.accel_bias.z - b_a.z).abs() < 0.02, "{:?}", f.nom.accel_bias);
        let sg = (cfg.imu.gyro_arw_radps_per_sqrt_hz / t.sqrt()).hypot(cfg.imu.gyro_bias_gm_std_radps);
        assert!((f.p[(BG + 2, BG + 2)].sqrt() - sg).abs() < 1e-12);
        assert!(f.p[(BA + 2, BA + 2)].sqrt() < 0.03, "along gravity measured");
        assert!((f.p[(BA, BA)].sqrt() - cfg.imu.accel_bias_initial_std_mps2).abs() < 0.02, "across it the turn-on sigma");
    }

    /// 10 s still with a CAN yaw-rate offset of 3 mrad/s, then the detector flickers as the car pulls away
    /// (0.3 s moving, 0.4 s "still", moving): the 10 s standstill is the one kept, not the 0.4 s flicker,
    /// and at alignment its mean yaw rate gives the offset (Earth rate about the vehicle's down axis
    /// removed) with the averaged-noise sigma.
    #[test]
    fn the_stop_survives_the_flicker_and_measures_the_yaw_rate_offset() {
        use crate::estimator::Estimator;
        use crate::sample::{ImuSample, Sample, WheelSpeedSample, YawRateSample};
        let cfg = FusionConfig::default();
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        let g = earth::gravity_mps2(0.0, 0.0);
        let offset = 3e-3;
        let moving = |t: f64| (10.0..10.3).contains(&t) || t >= 10.7;
        for k in 0..1200 {
            let t = f64::from(k) * 0.01;
            let t_ns = crate::time::s_to_ns(t);
            let w = earth::omega_ie_ned(0.0); // level, facing north, at the equator: body = NED
            let imu = ImuSample { t_ns, accel_frd_mps2: [0.0, 0.0, -g], gyro_frd_radps: [w.x, w.y, w.z] };
            f.process(&Sample::Imu(imu)).unwrap();
            if k % 2 == 0 {
                let v = if moving(t) { 1.0 } else { 0.0 };
                f.process(&Sample::WheelSpeed(WheelSpeedSample { t_ns, wheels_mps: [v; 4], direction: Default::default() })).unwrap();
                f.process(&Sample::YawRate(YawRateSample { t_ns, yaw_rate_radps: offset + w.z })).unwrap();
            }
        }
        // the detector declares still once its variance has settled, some 3 s into the stop
        assert!(f.still_used.s > 5.0, "the 10 s stop was replaced: {} s", f.still_used.s);
        assert!(f.still_cur.s > 0.0 && f.still_cur.s < 1.0, "the flicker is the standstill in progress: {} s", f.still_cur.s);
        f.p = f.initial_covariance(1.0, 1.0, 0.1);
        f.init_yaw_rate_offset_from_still();
        assert_eq!(f.stats.still_yaw_rate_offset_inits, 1);
        // a Kalman update of the cold prior (0.02 rad/s) keeps 1e-3 of its zero mean
        assert!((f.nom.yaw_rate_offset_radps - offset).abs() < 1e-5, "{}", f.nom.yaw_rate_offset_radps);
        let c = cfg.yaw_rate;
        let want = c.std_radps * (c.update_period_s / f.still_used.s).sqrt();
        assert!((f.p[(YRB, YRB)].sqrt() - want).abs() < 0.01 * want, "{} vs {want}", f.p[(YRB, YRB)].sqrt());
    }

    #[test]
    fn a_short_standstill_changes_nothing() {
        let mut f = FusionEkf::new(FusionConfig::default(), CommonConfig::default());
        f.p = f.initial_covariance(1.0, 1.0, 0.1);
        f.still_used.gyr = Vector3::new(0.05, 0.0, 0.0) * 0.5;
        f.still_used.acc = Vector3::new(0.0, 0.0, -9.8) * 0.5;
        f.still_used.s = 0.5;
        let p0 = f.p;
        f.init_biases_from_still();
        assert_eq!(f.stats.still_bias_inits, 0);
        assert_eq!(f.nom.gyro_bias, Vector3::zeros());
        assert_eq!(f.p, p0);
        assert!((p0[(BG, BG)].sqrt() - 0.0436).abs() < 1e-12, "the turn-on prior, not the GM steady state");
    }

    /// A start at 30 m/s, straight north and level, with a 5 deg/s turn-on offset on the gyro z: the
    /// first fix has no course rate, so the levelling's centripetal term would be 30 m/s x the raw gyro
    /// (2.6 m/s^2, 15 deg of roll). The alignment waits for the second fix, whose course rate (0 here)
    /// is bias-free, and levels within 0.1 deg (before this: 15 deg).
    #[test]
    fn a_moving_start_levels_with_the_course_rate_not_the_biased_gyro() {
        use crate::estimator::Estimator;
        use crate::sample::{GnssFix, GnssSample, ImuSample, Sample};
        let mut f = FusionEkf::new(FusionConfig::default(), CommonConfig::default());
        let g = earth::gravity_mps2(0.0, 0.0);
        let (v, b_gz) = (30.0, 5.0_f64.to_radians());
        let lat_at = |t: f64| v * t / 6_378_137.0;
        for k in 0..250 {
            let t = f64::from(k) * 0.01;
            let t_ns = crate::time::s_to_ns(t);
            f.process(&Sample::Imu(ImuSample { t_ns, accel_frd_mps2: [0.0, 0.0, -g], gyro_frd_radps: [0.0, 0.0, b_gz] })).unwrap();
            if k == 50 || k == 150 {
                let fix = GnssSample { vel_ned_mps: Some([v, 0.0, 0.0]), fix: GnssFix::Fix3d, ..GnssSample::position(t_ns, lat_at(t), 0.0, 0.0) };
                f.process(&Sample::Gnss(fix)).unwrap();
                assert_eq!(f.is_aligned(), k == 150, "fix at {t} s: aligned only with a course rate");
                if f.is_aligned() {
                    let (roll, pitch, _) = f.nom.q_nb.euler_angles();
                    assert!(roll.to_degrees().abs() < 0.1 && pitch.to_degrees().abs() < 0.1, "levelled to roll {} pitch {} deg", roll.to_degrees(), pitch.to_degrees());
                }
            }
        }
        assert!(f.is_aligned());
    }

    /// A level IMU facing north, still for 40 s with an 80 mg accelerometer offset on x (the consumer
    /// datasheet bound) and the magnetometer on: levelling takes the offset for a 4.6 deg pitch, and the
    /// tilt-compensated magnetometer heading inherits it times ~tan(inclination) (12 deg here). Both
    /// are unobservable at rest, so what the filter reports must cover them: the pitch, the x bias and
    /// the heading errors each within 3 of their reported sigmas (before the tilt-bias coupling and the
    /// magnetometer's tilt Jacobian: heading 12 deg off with a 5 deg sigma, bias sigma shrunk to a third
    /// of its error).
    #[test]
    fn a_still_alignment_reports_the_tilt_and_heading_an_accelerometer_offset_hides() {
        use crate::estimator::Estimator;
        use crate::sample::{GnssFix, GnssSample, ImuSample, MagSample, Sample};
        let mut cfg = FusionConfig::default();
        cfg.mag.enabled = true;
        let mut f = FusionEkf::new(cfg, CommonConfig::default());
        let lat = 0.99_f64; // 56.7 deg
        let g = earth::gravity_mps2(lat, 0.0);
        let b_x = 0.080 * crate::sample::STANDARD_GRAVITY_MPS2;
        // field of inclination 72.5 deg, 50 uT, level and facing north: FRD = NED
        let (bh, bz) = (50e-6 * 72.5_f64.to_radians().cos(), 50e-6 * 72.5_f64.to_radians().sin());
        let w_ie = earth::omega_ie_ned(lat);
        for k in 0..4000 {
            let t_ns = crate::time::s_to_ns(f64::from(k) * 0.01);
            let imu = ImuSample { t_ns, accel_frd_mps2: [b_x, 0.0, -g], gyro_frd_radps: [w_ie.x, w_ie.y, w_ie.z] };
            f.process(&Sample::Imu(imu)).unwrap();
            if k % 10 == 0 {
                f.process(&Sample::Mag(MagSample { t_ns, mag_frd_t: [bh, 0.0, bz] })).unwrap();
            }
            if k % 100 == 50 {
                let fix = GnssSample { vel_ned_mps: Some([0.0, 0.0, 0.0]), fix: GnssFix::Fix3d, ..GnssSample::position(t_ns, lat, 0.0, 0.0) };
                f.process(&Sample::Gnss(fix)).unwrap();
            }
        }
        assert!(f.is_aligned(), "aligned at the standstill from the magnetometer");
        let (_, pitch, yaw) = f.nom.q_nb.euler_angles();
        let sig = |k: usize| f.p[(k, k)].sqrt();
        // facing north, pitch is a rotation about east: phi_E; true pitch and heading are 0
        let checks = [
            ("pitch", pitch, sig(ATT + 1)),
            ("heading", crate::estimate::wrap_pi(yaw), sig(ATT + 2)),
            ("x accelerometer bias", f.nom.accel_bias.x - b_x, sig(BA)),
        ];
        for (name, err, s) in checks {
            assert!(err.abs() < 3.0 * s, "{name}: error {err:.4} against a 1-sigma of {s:.4}");
        }
        assert!(pitch.to_degrees().abs() > 2.0, "the offset is unobservable at rest: pitch {} deg", pitch.to_degrees());
    }
}
