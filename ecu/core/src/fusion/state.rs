//! Error-state layout, the nominal navigation state, and the strapdown mechanisation with its error
//! dynamics (local-level NED frame, WGS-84, Earth rotation and transport rate).
//!
//! Error convention: every error is TRUE minus ESTIMATED (so the correction is `x_hat += dx`); the
//! attitude error phi (NED, rad) is defined by `C_nb = (I + [phi x]) C_nb_hat`. With
//! `f = f_meas - b_a`, `w = w_meas - b_g` (IEEE 952: measured = true + bias) the linearised dynamics are
//! - `d(dp)/dt = dv` (NED, m),
//! - `d(dv)/dt = -[f^n x] phi - C_nb_hat db_a - [(2 w_ie + w_en) x] dv - C_nb_hat n_a`,
//! - `d(phi)/dt = -[w_in x] phi - C_nb_hat db_g - C_nb_hat n_g`,
//! - `d(db)/dt = -db / tau + w_b` (first-order Gauss-Markov, variance 2 sigma^2 / tau),
//! - odometer scale k, mounting pitch/yaw and the CAN yaw-rate offset: random constants (tiny random walk);
//! - the GNSS antenna lever arm (IMU frame, m): a constant (no process noise);
//! - the body's pitch per longitudinal acceleration (suspension squat and dive, rad per m/s^2): a random
//!   constant, seen only by the vertical non-holonomic constraint (`aiding.rs`, docs/fusion.md "Squat and
//!   dive");
//! - the GNSS latencies of the position and of the velocity (s): random constants (tiny random walk), in
//!   use only with `gnss.latency_state` (`latency.rs`, "Latency state"); otherwise they keep the
//!   configured latency and a negligible variance.

use super::config::FusionConfig;
use super::earth;
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

/// Error-state dimension.
pub const N: usize = 25;
/// Position error, NED, m.
pub const POS: usize = 0;
/// Velocity error, NED, m/s.
pub const VEL: usize = 3;
/// Attitude error phi, NED, rad.
pub const ATT: usize = 6;
/// Accelerometer bias error, IMU frame, m/s^2.
pub const BA: usize = 9;
/// Gyro bias error, IMU frame, rad/s.
pub const BG: usize = 12;
/// Odometer scale-factor error (wheel = (1 + k) v_forward).
pub const ODO: usize = 15;
/// Mounting residual pitch (MNT) and yaw (MNT + 1), rad.
pub const MNT: usize = 16;
/// Offset of the vehicle's (CAN) yaw-rate sensor, rad/s (measured = true + offset).
pub const YRB: usize = 18;
/// GNSS antenna lever arm error, IMU frame (FRD), m: the antenna is at `C_nb l` from the IMU.
pub const LEV: usize = 19;
/// Pitch of the body relative to its velocity per unit longitudinal acceleration (squat and dive), rad
/// per m/s^2: `theta_body - theta_velocity = kappa a_x`.
pub const SQUAT: usize = 22;
/// GNSS latencies: the fix's position (GLAT) and velocity (GLAT + 1) are valid this long before its time
/// stamp, s.
pub const GLAT: usize = 23;
/// The states with dynamics are `0..DYN` (position to gyro bias); `DYN..N` (odometer scale, mounting,
/// yaw-rate offset, lever arm, squat, GNSS latencies) are random constants: their rows and columns of `Phi = I + F dt` are the
/// identity's, so [`error_dynamics`] gives only the `DYN x DYN` block and the time update multiplies only it.
pub const DYN: usize = ODO;
/// The random constants' count, `N - DYN`.
pub const CONST: usize = N - DYN;

/// Error-state vector.
pub type Vn = SVector<f64, N>;
/// Error-state covariance.
pub type Mn = SMatrix<f64, N, N>;

/// Skew-symmetric matrix: `skew(a) b = a x b`.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// The nominal (full) navigation state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    /// Geodetic latitude, rad.
    pub lat_rad: f64,
    /// Longitude, rad.
    pub lon_rad: f64,
    /// Ellipsoidal height, m.
    pub alt_m: f64,
    /// Velocity, NED, m/s.
    pub vel_ned: Vector3<f64>,
    /// Attitude, rotation IMU (FRD) -> NED.
    pub q_nb: UnitQuaternion<f64>,
    /// Accelerometer bias, IMU frame, m/s^2.
    pub accel_bias: Vector3<f64>,
    /// Gyro bias, IMU frame, rad/s.
    pub gyro_bias: Vector3<f64>,
    /// Odometer scale-factor error k (wheel = (1 + k) true).
    pub odo_scale: f64,
    /// Residual mounting pitch and yaw of the vehicle frame relative to the IMU frame, rad.
    pub mount_pitch_rad: f64,
    /// See `mount_pitch_rad`.
    pub mount_yaw_rad: f64,
    /// Offset of the CAN yaw-rate sensor, rad/s.
    pub yaw_rate_offset_radps: f64,
    /// GNSS antenna position from the IMU, IMU frame (FRD), m.
    pub lever_arm_m: Vector3<f64>,
    /// Body pitch per longitudinal acceleration (squat and dive), rad per m/s^2.
    pub squat_rad_per_mps2: f64,
    /// GNSS latencies of the position and the velocity (time of validity before the stamp), s.
    pub gnss_latency_s: [f64; 2],
}

impl Nominal {
    /// Rotation vehicle -> IMU: `C_bv = R_z(yaw) R_y(pitch)`; for small angles `C_vb ~ I - [mu x]` with
    /// `mu = [0, pitch, yaw]`.
    pub fn c_bv(&self) -> Matrix3<f64> {
        let r = UnitQuaternion::from_euler_angles(0.0, self.mount_pitch_rad, self.mount_yaw_rad);
        r.to_rotation_matrix().into_inner()
    }

    /// Move the nominal state by an error-state estimate (the "injection"), then the error is zero.
    pub fn inject(&mut self, dx: &Vn) {
        let (rm, rn) = earth::radii(self.lat_rad);
        self.lat_rad += dx[POS] / (rm + self.alt_m);
        self.lon_rad += dx[POS + 1] / ((rn + self.alt_m) * self.lat_rad.cos());
        self.alt_m -= dx[POS + 2];
        self.vel_ned += dx.fixed_rows::<3>(VEL);
        let phi: Vector3<f64> = dx.fixed_rows::<3>(ATT).into_owned();
        self.q_nb = UnitQuaternion::from_scaled_axis(phi) * self.q_nb;
        self.accel_bias += dx.fixed_rows::<3>(BA);
        self.gyro_bias += dx.fixed_rows::<3>(BG);
        self.odo_scale += dx[ODO];
        self.mount_pitch_rad += dx[MNT];
        self.mount_yaw_rad += dx[MNT + 1];
        self.yaw_rate_offset_radps += dx[YRB];
        self.lever_arm_m += dx.fixed_rows::<3>(LEV);
        self.squat_rad_per_mps2 += dx[SQUAT];
        self.gnss_latency_s[0] += dx[GLAT];
        self.gnss_latency_s[1] += dx[GLAT + 1];
    }

    /// The error state that takes `base` to `self` (the inverse of [`Nominal::inject`] to first
    /// order): `self = base.inject(self.boxminus(base))`. Position as NED metres at `base`, attitude as
    /// the rotation vector of `q_self q_base^-1`.
    pub fn boxminus(&self, base: &Nominal) -> Vn {
        let (rm, rn) = earth::radii(base.lat_rad);
        let mut d = Vn::zeros();
        d[POS] = (self.lat_rad - base.lat_rad) * (rm + base.alt_m);
        d[POS + 1] = (self.lon_rad - base.lon_rad) * (rn + base.alt_m) * base.lat_rad.cos();
        d[POS + 2] = -(self.alt_m - base.alt_m);
        d.fixed_rows_mut::<3>(VEL).copy_from(&(self.vel_ned - base.vel_ned));
        d.fixed_rows_mut::<3>(ATT).copy_from(&(self.q_nb * base.q_nb.inverse()).scaled_axis());
        d.fixed_rows_mut::<3>(BA).copy_from(&(self.accel_bias - base.accel_bias));
        d.fixed_rows_mut::<3>(BG).copy_from(&(self.gyro_bias - base.gyro_bias));
        d[ODO] = self.odo_scale - base.odo_scale;
        d[MNT] = self.mount_pitch_rad - base.mount_pitch_rad;
        d[MNT + 1] = self.mount_yaw_rad - base.mount_yaw_rad;
        d[YRB] = self.yaw_rate_offset_radps - base.yaw_rate_offset_radps;
        d.fixed_rows_mut::<3>(LEV).copy_from(&(self.lever_arm_m - base.lever_arm_m));
        d[SQUAT] = self.squat_rad_per_mps2 - base.squat_rad_per_mps2;
        d[GLAT] = self.gnss_latency_s[0] - base.gnss_latency_s[0];
        d[GLAT + 1] = self.gnss_latency_s[1] - base.gnss_latency_s[1];
        d
    }

    /// One strapdown step over `dt_s` with the (bias-corrected inside) IMU sample; returns the specific
    /// force in NED (for the error dynamics).
    pub fn propagate(&mut self, dt_s: f64, accel_meas: &Vector3<f64>, gyro_meas: &Vector3<f64>) -> Vector3<f64> {
        let f_b = accel_meas - self.accel_bias;
        let w_b = gyro_meas - self.gyro_bias;
        let w_ie = earth::omega_ie_ned(self.lat_rad);
        let w_en = earth::omega_en_ned(self.lat_rad, self.alt_m, &self.vel_ned);
        let c_old = self.q_nb;
        // attitude: C_nb(t+dt) = exp(-[w_in x] dt) C_nb(t) exp([w_ib x] dt)
        self.q_nb = UnitQuaternion::from_scaled_axis(-(w_ie + w_en) * dt_s) * self.q_nb * UnitQuaternion::from_scaled_axis(w_b * dt_s);
        // specific force rotated with the mid-interval attitude
        let c_mid = c_old.slerp(&self.q_nb, 0.5);
        let f_n = c_mid * f_b;
        let g_n = Vector3::new(0.0, 0.0, earth::gravity_mps2(self.lat_rad, self.alt_m));
        let a_n = f_n + g_n - (2.0 * w_ie + w_en).cross(&self.vel_ned);
        let v_old = self.vel_ned;
        self.vel_ned += a_n * dt_s;
        let v_mid = 0.5 * (v_old + self.vel_ned);
        let (rm, rn) = earth::radii(self.lat_rad);
        self.lat_rad += v_mid.x * dt_s / (rm + self.alt_m);
        self.lon_rad += v_mid.y * dt_s / ((rn + self.alt_m) * self.lat_rad.cos());
        self.alt_m -= v_mid.z * dt_s;
        f_n
    }
}

/// The dynamic block of the error dynamics.
pub type Mdyn = SMatrix<f64, DYN, DYN>;

/// Continuous-time error dynamics F (see the module doc): its `DYN x DYN` block, the rest of F is zero.
pub fn error_dynamics(nom: &Nominal, f_n: &Vector3<f64>, cfg: &FusionConfig) -> Mdyn {
    let c = nom.q_nb.to_rotation_matrix().into_inner();
    let w_ie = earth::omega_ie_ned(nom.lat_rad);
    let w_en = earth::omega_en_ned(nom.lat_rad, nom.alt_m, &nom.vel_ned);
    let mut f = Mdyn::zeros();
    f.fixed_view_mut::<3, 3>(POS, VEL).copy_from(&Matrix3::identity());
    f.fixed_view_mut::<3, 3>(VEL, VEL).copy_from(&(-skew(&(2.0 * w_ie + w_en))));
    f.fixed_view_mut::<3, 3>(VEL, ATT).copy_from(&(-skew(f_n)));
    f.fixed_view_mut::<3, 3>(VEL, BA).copy_from(&(-c));
    f.fixed_view_mut::<3, 3>(ATT, ATT).copy_from(&(-skew(&(w_ie + w_en))));
    f.fixed_view_mut::<3, 3>(ATT, BG).copy_from(&(-c));
    let ta = -1.0 / cfg.imu.accel_bias_gm_tau_s;
    let tg = -1.0 / cfg.imu.gyro_bias_gm_tau_s;
    for i in 0..3 {
        f[(BA + i, BA + i)] = ta;
        f[(BG + i, BG + i)] = tg;
    }
    f
}

/// `Phi P Phi^T` for `Phi = [[phi_dyn, 0], [0, I]]` (block rows `0..DYN`, `DYN..N`): the dynamic block
/// `phi_dyn P_dd phi_dyn^T`, the cross block `phi_dyn P_dc` (and its transpose), the constants' block
/// unchanged. Equal to the dense product (a test checks it) at about a third of its multiplications.
pub fn propagate_covariance(p: &Mn, phi_dyn: &Mdyn) -> Mn {
    let p_dd = phi_dyn * p.fixed_view::<DYN, DYN>(0, 0) * phi_dyn.transpose();
    let p_dc = phi_dyn * p.fixed_view::<DYN, CONST>(0, DYN);
    let mut out = *p;
    out.fixed_view_mut::<DYN, DYN>(0, 0).copy_from(&p_dd);
    out.fixed_view_mut::<DYN, CONST>(0, DYN).copy_from(&p_dc);
    out.fixed_view_mut::<CONST, DYN>(DYN, 0).copy_from(&p_dc.transpose());
    out
}

/// Random-walk densities of the odometer scale (1/sqrt(s)) and of the mounting angles (rad/sqrt(s)).
pub(super) const ODO_RW: f64 = 1.0e-5;
pub(super) const MNT_RW: f64 = 1.0e-5;
/// Random walk of the CAN yaw-rate offset, rad/s/sqrt(s).
pub(super) const YRB_RW: f64 = 1.0e-5;
/// Random walk of the squat gain, rad per m/s^2 per sqrt(s) (a load change moves it slowly).
pub(super) const SQUAT_RW: f64 = 1.0e-6;
/// Largest GNSS latency, s (the range of `gnss.latency_s`).
pub const GNSS_LATENCY_MAX_S: f64 = 1.0;
/// Random walk of the GNSS latency, s per sqrt(s) (a receiver's latency moves with its load).
pub(super) const GLAT_RW: f64 = 1.0e-4;

/// Discrete process noise over `dt_s` (first order): `Q_d = G Q_c G^T dt`. The accelerometer white
/// noise is isotropic, so its rotation by C_nb drops out (diagonal); the gyro white noise may differ on
/// the z axis, so the attitude block is `C_nb diag(N_x^2, N_y^2, N_z^2) C_nb^T dt` (full 3x3).
pub fn process_noise(cfg: &FusionConfig, c_nb: &Matrix3<f64>, accel_scale: f64, dt_s: f64) -> Mn {
    let i = &cfg.imu;
    let mut q = Mn::zeros();
    let qa = (i.accel_vrw_mps2_per_sqrt_hz * accel_scale).powi(2) * dt_s;
    let nxy = i.gyro_arw_radps_per_sqrt_hz;
    let nz = i.gyro_arw_z_radps_per_sqrt_hz.unwrap_or(nxy);
    let qg = c_nb * Matrix3::from_diagonal(&Vector3::new(nxy * nxy, nxy * nxy, nz * nz)) * c_nb.transpose() * dt_s;
    q.fixed_view_mut::<3, 3>(ATT, ATT).copy_from(&qg);
    let qba = 2.0 * i.accel_bias_gm_std_mps2.powi(2) / i.accel_bias_gm_tau_s * dt_s;
    let qbg = 2.0 * i.gyro_bias_gm_std_radps.powi(2) / i.gyro_bias_gm_tau_s * dt_s;
    for k in 0..3 {
        q[(VEL + k, VEL + k)] = qa;
        q[(BA + k, BA + k)] = qba;
        q[(BG + k, BG + k)] = qbg;
    }
    q[(ODO, ODO)] = ODO_RW * ODO_RW * dt_s;
    q[(MNT, MNT)] = MNT_RW * MNT_RW * dt_s;
    q[(MNT + 1, MNT + 1)] = MNT_RW * MNT_RW * dt_s;
    q[(YRB, YRB)] = YRB_RW * YRB_RW * dt_s;
    if cfg.nhc.learns_squat() {
        q[(SQUAT, SQUAT)] = SQUAT_RW * SQUAT_RW * dt_s;
    }
    if cfg.gnss.learns_latency_state(cfg.gnss.latency_s) {
        q[(GLAT, GLAT)] = GLAT_RW * GLAT_RW * dt_s;
        q[(GLAT + 1, GLAT + 1)] = GLAT_RW * GLAT_RW * dt_s;
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Xoshiro256pp;

    /// A random symmetric positive-definite covariance with correlations between every pair of states.
    fn random_covariance(rng: &mut Xoshiro256pp) -> Mn {
        let a = Mn::from_fn(|_, _| rng.normal());
        a * a.transpose() + Mn::identity() * 0.1
    }

    #[test]
    fn block_time_update_equals_the_dense_product() {
        let mut rng = Xoshiro256pp::seed(19);
        for _ in 0..20 {
            let p = random_covariance(&mut rng);
            let phi_dyn = Mdyn::identity() + Mdyn::from_fn(|_, _| 0.05 * rng.normal());
            let mut phi = Mn::identity();
            phi.fixed_view_mut::<DYN, DYN>(0, 0).copy_from(&phi_dyn);
            let dense = phi * p * phi.transpose();
            let block = propagate_covariance(&p, &phi_dyn);
            let err = (dense - block).abs().max() / dense.abs().max();
            assert!(err < 1e-13, "relative difference {err:e}");
        }
    }
}
