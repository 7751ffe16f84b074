//! The UKF variant of the fusion filter (`fusion.variant = "ukf"`), on the same error-state model.
//!
//! Time update by the unscented transform (Julier's symmetric set, kappa = 0, so the central point has
//! zero weight): with `L L^T = N P` (Cholesky, N = 25 error states), each of the 2N sigma points
//! `x_i = x_hat [+] (+-L_i)` (the nominal state moved by the error, [`Nominal::inject`]) goes through the
//! nonlinear strapdown mechanisation ([`Nominal::propagate`]) with the same IMU sample, and is taken back
//! to the error space about the propagated nominal `x_hat'` ([`Nominal::boxminus`]):
//! `d_i = x_i' [-] x_hat'`. The Gauss-Markov decay of the bias errors (`-db / tau`, not part of the
//! nominal mechanisation) is applied to the bias rows. Then
//! `m = sum w_i d_i`, `x_hat' <- x_hat' [+] m`, `P' = sum w_i (d_i - m)(d_i - m)^T + Q_d`, `w_i = 1 / 2N`.
//! What the EKF linearises (attitude error x specific force, the quaternion update with a biased rate,
//! transport rate and Coriolis with a velocity error) is evaluated exactly on every sigma point.
//!
//! Measurement updates are the EKF's (`aiding.rs`): every aiding model is linear in the error state up to
//! products of small angles with the state, so an unscented update would change nothing measurable while
//! costing 2N model evaluations per update.
//!
//! Cost: 2N = 50 mechanisation steps and a 25x25 Cholesky per IMU sample, fixed-size nalgebra, no
//! allocation. A covariance that is not positive definite (Cholesky fails) takes the EKF step instead
//! (counted in `FusionStats::ukf_fallbacks`).

use super::FusionEkf;
use super::state::{self, BA, BG, Mn, N, Vn};
use nalgebra::Vector3;

impl FusionEkf {
    /// The unscented time update over `dt_s`; returns the specific force in NED of the central point.
    pub(super) fn ukf_time_update(&mut self, dt_s: f64, f_meas: &Vector3<f64>, w_meas: &Vector3<f64>) -> Vector3<f64> {
        let nom0 = self.nom;
        let Some(chol) = (self.p * N as f64).cholesky() else {
            self.stats.ukf_fallbacks += 1;
            return self.ekf_time_update(dt_s, f_meas, w_meas);
        };
        let l = chol.l();
        let f_n = self.nom.propagate(dt_s, f_meas, w_meas);
        let center = self.nom;
        let decay_a = 1.0 - dt_s / self.cfg.imu.accel_bias_gm_tau_s;
        let decay_g = 1.0 - dt_s / self.cfg.imu.gyro_bias_gm_tau_s;
        let w = 1.0 / (2 * N) as f64;
        let mut mean = Vn::zeros();
        let mut second = Mn::zeros();
        for i in 0..N {
            let col: Vn = l.column(i).into_owned();
            for sign in [1.0, -1.0] {
                let mut x = nom0;
                x.inject(&(col * sign));
                x.propagate(dt_s, f_meas, w_meas);
                let mut d = x.boxminus(&center);
                for k in 0..3 {
                    d[BA + k] *= decay_a;
                    d[BG + k] *= decay_g;
                }
                mean += d * w;
                second += d * d.transpose() * w;
            }
        }
        // sum w (d - m)(d - m)^T = sum w d d^T - m m^T (the weights sum to one)
        let c_nb = center.q_nb.to_rotation_matrix().into_inner();
        self.p = second - mean * mean.transpose() + state::process_noise(&self.cfg, &c_nb, self.accel_q_scale, dt_s);
        self.p = 0.5 * (self.p + self.p.transpose());
        self.nom.inject(&mean);
        f_n
    }
}
