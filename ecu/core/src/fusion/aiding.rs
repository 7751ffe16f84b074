//! Measurement models and the one gated, adaptive Kalman update they all go through.
//!
//! Every model gives the innovation `y = z - h(x_hat)` and the Jacobian `H = dh/d(dx)` with the error
//! convention of [`super::state`] (true minus estimated, `C_nb = (I + [phi x]) C_nb_hat`):
//! - GNSS position of the antenna `p + C_nb l_b`: `H_pos = I`, `H_phi = -[(C_nb l_b) x]`;
//! - GNSS velocity `v + C_nb (w x l_b) + a dt` at the fix's time of validity
//!   (`dt` = validity minus filter time, `gnss.latency_s` included): `H_vel = I` (N, E rows, and the D row
//!   with `gnss.use_vertical_velocity`); R of both adds the uncompensated latency through the velocity
//!   and acceleration, `E[(L - L_u)^2] v_h v_h^T` and `E[(L - L_u)^2] a a^T` (`gnss.latency_prior_max_s`,
//!   [`super::latency`]); with `gnss.latency_state` instead the latencies are states: `H[pos, L_p] = -v`,
//!   `H[vel, L_v] = -a`, each compared at its own time of validity, no term in R;
//! - NHC at the rear axle: `z = (v_v - w_v x l)_y = 0` and `(v_v - w_v x l)_z - v_v,x kappa a_x = 0` with
//!   `l` = `nhc.imu_from_axle_m`, the bias-corrected rate `w_v` and the low-passed vehicle-frame
//!   acceleration `a_x` taken as known (same H as `v_v`, and on the vertical row `H_kappa = -v_v,x a_x`):
//!   the body pitched nose-up by `kappa a_x` against its velocity (squat and dive, docs/fusion.md);
//! - vehicle-frame velocity `v_v = C_vb C_nb^T v` (wheels, NHC, ZUPT): `H_vel = C_vb C_nb^T`,
//!   `H_phi = C_vb C_nb^T [v x]`, `H_mount = [v_v x]` (pitch, yaw columns), and for the odometer
//!   `z = (1 + k) v_v,x`: `H_k = v_v,x`;
//! - ZARU `z = w_meas = C_nb^T w_ie + b_g`: `H_bg = I`;
//! - CAN yaw rate `z = (C_vb (w_meas - b_g))_z + o` with its own offset state o: `H_bg = -(C_vb)_z`, `H_o = 1`;
//! - magnetometer heading (IMU yaw), tilt-compensated with the estimated roll/pitch:
//!   `y = psi_m - psi_hat = (d psi - J d tilt)(phi)` with `J = d psi_m / d(roll, pitch)` (about tan(I),
//!   I = the field's inclination), so H carries the tilt and the heading error a tilt error causes stays
//!   correlated with it; R = sigma_mag^2 (`FusionEkf::mag_update`).
//!
//! Gating: `NIS = y^T S^-1 y` above the chi-square quantile of `integrity.gate_probability` with
//! m degrees of freedom = rejected and counted. Adaptive R: per kind, a scale s on R follows the
//! normalised NIS, `s <- clamp(s (1 - a) + a s NIS / m)`. Covariance update in Joseph form.

use super::FusionEkf;
use super::earth;
use super::state::{ATT, BG, GLAT, LEV, MNT, N, ODO, POS, SQUAT, VEL, Vn, YRB, skew};
use crate::estimator::Rejection;
use crate::geodesy::{Geodetic, geodetic_to_ecef, ecef_to_ned_rotation};
use crate::sample::{GnssFix, GnssSample};
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

/// Largest change of a car's velocity, m/s^2 (about 1.5 g: beyond what tyres transmit on a road).
pub const MAX_VEHICLE_ACCEL_MPS2: f64 = 15.0;

/// Measurement kinds (counter index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeasKind {
    /// GNSS position.
    GnssPos = 0,
    /// GNSS velocity.
    GnssVel = 1,
    /// Odometer speed.
    Wheel = 2,
    /// Non-holonomic constraints.
    Nhc = 3,
    /// Zero velocity.
    Zupt = 4,
    /// Zero angular rate.
    Zaru = 5,
    /// Magnetometer heading.
    Mag = 6,
    /// CAN yaw rate.
    YawRate = 7,
}

impl MeasKind {
    /// Number of kinds.
    pub const COUNT: usize = 8;
    /// Every kind in counter order.
    pub const ALL: [MeasKind; 8] = [
        MeasKind::GnssPos,
        MeasKind::GnssVel,
        MeasKind::Wheel,
        MeasKind::Nhc,
        MeasKind::Zupt,
        MeasKind::Zaru,
        MeasKind::Mag,
        MeasKind::YawRate,
    ];
    /// Short name.
    pub fn as_str(&self) -> &'static str {
        match self {
            MeasKind::GnssPos => "gnss-pos",
            MeasKind::GnssVel => "gnss-vel",
            MeasKind::Wheel => "wheel",
            MeasKind::Nhc => "nhc",
            MeasKind::Zupt => "zupt",
            MeasKind::Zaru => "zaru",
            MeasKind::Mag => "mag",
            MeasKind::YawRate => "yaw-rate",
        }
    }
}

/// Counters of one measurement kind.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeasStats {
    /// Updates applied.
    pub accepted: u64,
    /// Updates rejected by the chi-square gate.
    pub gated: u64,
    /// Updates (accepted or gated) whose NIS was within the two-sided 95 % chi-square interval.
    pub nis_in_95: u64,
    /// Sum of the NIS of all tested updates.
    pub nis_sum: f64,
    /// Innovation covariance not invertible.
    pub failures: u64,
}

impl MeasStats {
    /// Number of tested updates.
    pub fn tested(&self) -> u64 {
        self.accepted + self.gated
    }
}

/// The Joseph-form covariance update `(I - K H) P (I - K H)^T + K R K^T`, expanded: with `P H^T` = `pht`
/// and `S = H P H^T + R` it is `P - K (H P) - (K (H P))^T + K S K^T`, exact for any gain K as the product
/// form is (a test checks it with a gain that is not Kalman's), in N^2 M multiplications where the product
/// form takes 2 N^3. Symmetrised.
pub(super) fn joseph<const M: usize>(
    p: &SMatrix<f64, N, N>,
    k: &SMatrix<f64, N, M>,
    pht: &SMatrix<f64, N, M>,
    s: &SMatrix<f64, M, M>,
) -> SMatrix<f64, N, N> {
    let khp = k * pht.transpose();
    let out = p - khp - khp.transpose() + (k * s) * k.transpose();
    0.5 * (out + out.transpose())
}

/// Two-sided 95 % chi-square interval for m = 1, 2, 3 (scipy.stats.chi2.ppf(0.025 / 0.975, m)).
const CHI2_95: [(f64, f64); 3] = [(0.000_982, 5.024), (0.050_64, 7.378), (0.215_8, 9.348)];

impl FusionEkf {
    /// The gated, adaptive Kalman update with Joseph covariance form. Returns true when applied.
    pub(super) fn update<const M: usize>(
        &mut self,
        kind: MeasKind,
        y: SVector<f64, M>,
        h: SMatrix<f64, M, N>,
        r_diag: SVector<f64, M>,
    ) -> bool {
        self.update_full(kind, y, h, SMatrix::<f64, M, M>::from_diagonal(&r_diag))
    }

    /// [`Self::update`] with a full measurement covariance `r0` (before the adaptive scale).
    pub(super) fn update_full<const M: usize>(
        &mut self,
        kind: MeasKind,
        y: SVector<f64, M>,
        h: SMatrix<f64, M, N>,
        r0: SMatrix<f64, M, M>,
    ) -> bool {
        let k_ix = kind as usize;
        let scale = if self.cfg.integrity.adaptive_r { self.adapt[k_ix] } else { 1.0 };
        let r = r0 * scale;
        let pht = self.p * h.transpose();
        let s = h * pht + r;
        let st = &mut self.stats.meas[k_ix];
        let Some(s_inv) = s.try_inverse() else {
            st.failures += 1;
            self.guard.counts.count(Rejection::NumericalFailure);
            return false;
        };
        let nis = (y.transpose() * s_inv * y)[(0, 0)];
        if !nis.is_finite() {
            st.failures += 1;
            return false;
        }
        st.nis_sum += nis;
        let rows = M.min(2);
        let (mut e2, mut p2) = (0.0, 0.0);
        for i in 0..rows {
            e2 += y[i] * y[i] / rows as f64;
            p2 += (s[(i, i)] - r[(i, i)]) / rows as f64;
        }
        self.last_innov[k_ix] = Some((nis, e2, p2));
        if let Some(&(lo, hi)) = CHI2_95.get(M - 1)
            && nis >= lo && nis <= hi {
                st.nis_in_95 += 1;
            }
        if nis > self.gates[M.min(3) - 1] {
            st.gated += 1;
            self.note_calibration_nis(kind, M, nis);
            return false;
        }
        st.accepted += 1;
        let k = pht * s_inv;
        let dx: Vn = k * y;
        self.p = joseph(&self.p, &k, &pht, &s);
        self.nom.inject(&dx);
        // a receiver delivers a fix after its time of validity, within the configuration's 0..1 s
        for l in &mut self.nom.gnss_latency_s {
            *l = l.clamp(0.0, super::state::GNSS_LATENCY_MAX_S);
        }
        if self.cfg.integrity.adaptive_r {
            let ic = &self.cfg.integrity;
            let a = ic.adaptive_rate;
            self.adapt[k_ix] = (scale * (1.0 - a) + a * scale * nis / M as f64).clamp(ic.adaptive_min, ic.adaptive_max);
        }
        self.note_calibration_nis(kind, M, nis);
        true
    }

    /// Horizontal 1-sigma of a fix: the receiver's accuracy, else by fix type, times HDOP when given.
    pub(super) fn gnss_pos_std(&self, g: &GnssSample) -> f64 {
        let c = &self.cfg.gnss;
        let by_fix = match g.fix {
            GnssFix::Fix2d => c.pos_std_by_fix_m[0],
            GnssFix::Fix3d | GnssFix::None => c.pos_std_by_fix_m[1],
            GnssFix::Dgnss => c.pos_std_by_fix_m[2],
            GnssFix::RtkFloat => c.pos_std_by_fix_m[3],
            GnssFix::RtkFixed => c.pos_std_by_fix_m[4],
        };
        let s = match (g.h_acc_m, g.hdop) {
            (Some(a), _) => a / core::f64::consts::SQRT_2,
            (None, Some(h)) => by_fix * h.max(0.5),
            (None, None) => by_fix,
        };
        s.max(c.pos_std_floor_m)
    }

    /// GNSS position (antenna, lever arm) and horizontal velocity, with glitch detection and reset.
    pub(super) fn gnss_update(&mut self, g: &GnssSample, vel: Option<Vector3<f64>>, vel_down: Option<f64>) {
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        let lever_n = c_nb * self.nom.lever_arm_m;
        // GNSS time of validity (stamp minus the receiver latency) vs the filter's (last IMU) time
        let lat = self.gnss_latency_in_use_s();
        let lat_state = self.learns_latency_state();
        let dt = self.validity_dt_s(g.t_ns, lat);
        // fix - estimate in NED at the estimate (exact ECEF difference)
        let est = Geodetic { lat_rad: self.nom.lat_rad, lon_rad: self.nom.lon_rad, alt_m: self.nom.alt_m };
        let fix = Geodetic { lat_rad: g.lat_rad, lon_rad: g.lon_rad, alt_m: g.alt_m };
        let d_ned = ecef_to_ned_rotation(est.lat_rad, est.lon_rad) * (geodetic_to_ecef(&fix) - geodetic_to_ecef(&est));
        let y = d_ned - lever_n - self.nom.vel_ned * dt;
        let mut h = SMatrix::<f64, 3, N>::zeros();
        h.fixed_view_mut::<3, 3>(0, POS).copy_from(&Matrix3::identity());
        h.fixed_view_mut::<3, 3>(0, ATT).copy_from(&(-skew(&lever_n)));
        h.fixed_view_mut::<3, 3>(0, LEV).copy_from(&c_nb);
        if lat_state {
            // fix = p(t - L): a latency error dL moves it by -v dL
            h.fixed_view_mut::<3, 1>(0, GLAT).copy_from(&(-self.nom.vel_ned));
        }
        let sh = self.gnss_pos_std(g);
        let sv = sh * self.cfg.gnss.vertical_factor;
        // the latency not compensated, mapped through the velocity (fusion::latency, module docs)
        let lat_ms = self.uncompensated_latency_ms_s2();
        let v_h = Vector3::new(self.nom.vel_ned.x, self.nom.vel_ned.y, 0.0);
        let r = Matrix3::from_diagonal(&Vector3::new(sh * sh, sh * sh, sv * sv)) + v_h * v_h.transpose() * lat_ms;
        let pos_ok = self.update_full(MeasKind::GnssPos, y, h, r);
        self.learn_floor_pos();
        if pos_ok {
            self.gnss_gated_run = 0;
            self.last_gnss_update_ns = Some(g.t_ns);
        } else {
            self.gnss_gated_run += 1;
        }
        if let Some(v) = vel {
            let w_b = self.last_gyro - self.nom.gyro_bias;
            let v_lever = c_nb * w_b.cross(&self.nom.lever_arm_m);
            // d(C_nb (w x l)) / dl = C_nb [w x]
            let h_lev = c_nb * skew(&w_b);
            // the velocity at the time of validity: v + a dt (dt < 0 for a late fix)
            let lat_v = self.gnss_velocity_latency_in_use_s();
            let dt_v = self.validity_dt_s(g.t_ns, lat_v);
            let pred = self.nom.vel_ned + v_lever + self.acc_ned * dt_v;
            let s = g.speed_acc_mps.unwrap_or(self.cfg.gnss.vel_std_mps).max(self.vel_floor.floor());
            let accepted = match vel_down {
                // 3-D: the receiver's vertical velocity too (gnss.use_vertical_velocity)
                Some(vd) => {
                    let yv = Vector3::new(v.x - pred.x, v.y - pred.y, vd - pred.z);
                    let mut hv = SMatrix::<f64, 3, N>::zeros();
                    hv.fixed_view_mut::<3, 3>(0, VEL).copy_from(&Matrix3::identity());
                    hv.fixed_view_mut::<3, 3>(0, LEV).copy_from(&h_lev);
                    if lat_state {
                        hv.fixed_view_mut::<3, 1>(0, GLAT + 1).copy_from(&(-self.acc_ned));
                    }
                    let sz = s * self.cfg.gnss.vertical_velocity_factor;
                    let a = self.acc_ned;
                    let rv = Matrix3::from_diagonal(&Vector3::new(s * s, s * s, sz * sz)) + a * a.transpose() * lat_ms;
                    let ok = self.update_full(MeasKind::GnssVel, yv, hv, rv);
                    self.learn_floor_vel(3);
                    ok
                }
                None => {
                    let yv = SVector::<f64, 2>::new(v.x - pred.x, v.y - pred.y);
                    let mut hv = SMatrix::<f64, 2, N>::zeros();
                    hv[(0, VEL)] = 1.0;
                    hv[(1, VEL + 1)] = 1.0;
                    hv.fixed_view_mut::<2, 3>(0, LEV).copy_from(&h_lev.fixed_view::<2, 3>(0, 0));
                    if lat_state {
                        hv[(0, GLAT + 1)] = -self.acc_ned.x;
                        hv[(1, GLAT + 1)] = -self.acc_ned.y;
                    }
                    let a = SVector::<f64, 2>::new(self.acc_ned.x, self.acc_ned.y);
                    let rv = SMatrix::<f64, 2, 2>::from_diagonal_element(s * s) + a * a.transpose() * lat_ms;
                    let ok = self.update_full(MeasKind::GnssVel, yv, hv, rv);
                    self.learn_floor_vel(2);
                    ok
                }
            };
            // a filter that keeps refusing the GNSS velocity has diverged (or the receiver glitches)
            if accepted {
                self.gnss_vel_gated_run = 0;
            } else {
                self.gnss_vel_gated_run += 1;
            }
            if self.cfg.integrity.adaptive_q && accepted {
                let k = MeasKind::GnssVel as usize;
                self.accel_q_scale = self.adapt[k].sqrt().clamp(1.0, 5.0);
            }
        }
        let n = self.cfg.gnss.glitch_reset_count;
        if self.gnss_gated_run >= n || self.gnss_vel_gated_run >= 2 * n {
            self.glitch_reset(g, vel);
        }
    }

    /// A fix's time of validity (its stamp minus `latency_s`) against the filter's (last IMU) time, s,
    /// clamped to -0.05 - latency..0.05.
    fn validity_dt_s(&self, stamp_ns: i64, latency_s: f64) -> f64 {
        (crate::time::ns_to_s(stamp_ns - self.last_imu_ns()) - latency_s).clamp(-0.05 - latency_s, 0.05)
    }

    fn last_imu_ns(&self) -> i64 {
        self.guard.last_ns(crate::sample::Stream::Imu).unwrap_or(self.t_ns)
    }

    /// Whether a receiver velocity may replace the state's in a reset: the sensor bus may carry damage
    /// nothing can see (no CRC), and a reset takes the fix without a gate. Physics, not tuning: the
    /// horizontal speed agrees with fresh wheel speeds (within 2 m/s + 10 %: slip, scale, the fix's age),
    /// and the velocity did not change faster than a car can ([`MAX_VEHICLE_ACCEL_MPS2`]) since the
    /// previous fix's.
    fn reset_velocity_plausible(&self, v: &Vector3<f64>) -> bool {
        let speed = v.xy().norm();
        let wheels_agree = self.fresh_wheel_speed().is_none_or(|(z, _)| (speed - z.abs()).abs() <= 2.0 + 0.1 * z.abs());
        wheels_agree && self.gnss_vel_change_plausible
    }

    /// Reset position (and velocity, when known and plausible: [`Self::reset_velocity_plausible`]) to the
    /// GNSS and their covariance to the measurement's, dropping their correlations with the rest of the
    /// state. An implausible receiver velocity is not taken: the state keeps its own with a wide variance.
    fn glitch_reset(&mut self, g: &GnssSample, vel: Option<Vector3<f64>>) {
        let vel = match vel {
            Some(v) if !self.reset_velocity_plausible(&v) => {
                self.stats.reset_velocity_refused += 1;
                None
            }
            v => v,
        };
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        let lever_n = c_nb * self.nom.lever_arm_m;
        self.nom.lat_rad = g.lat_rad;
        self.nom.lon_rad = g.lon_rad;
        self.nom.alt_m = g.alt_m;
        let mut dx = Vn::zeros();
        dx.fixed_rows_mut::<3>(POS).copy_from(&(-lever_n));
        self.nom.inject(&dx);
        let sh = self.gnss_pos_std(g);
        let sv = if vel.is_some() { self.cfg.gnss.vel_std_mps } else { 2.0 };
        if let Some(v) = vel {
            self.nom.vel_ned = Vector3::new(v.x, v.y, self.nom.vel_ned.z);
        }
        for i in 0..6 {
            for j in 0..N {
                self.p[(i, j)] = 0.0;
                self.p[(j, i)] = 0.0;
            }
        }
        for k in 0..3 {
            self.p[(POS + k, POS + k)] = sh * sh;
            self.p[(VEL + k, VEL + k)] = (2.0 * sv).powi(2);
        }
        self.p[(POS + 2, POS + 2)] *= self.cfg.gnss.vertical_factor.powi(2);
        self.couple_position_to_lever_arm();
        self.gnss_gated_run = 0;
        self.gnss_vel_gated_run = 0;
        self.stats.glitch_resets += 1;
        self.last_gnss_update_ns = Some(g.t_ns);
        self.degraded_until_ns = g.t_ns + crate::time::s_to_ns_trunc(self.cfg.integrity.degraded_hold_s);
    }

    /// After the position was put on a fix minus the lever arm in use (alignment, glitch reset) with its
    /// own variance and no correlations: its error is then `-n - C_nb dl` (n the fix's error, dl the lever
    /// arm's, fusion/selfcal.md), so it takes the lever arm's uncertainty and correlations,
    /// `P_pp = P_nn + C P_ll C^T` and `P_px = -C P_lx` for every other state x.
    pub(super) fn couple_position_to_lever_arm(&mut self) {
        let c = self.nom.q_nb.to_rotation_matrix().into_inner();
        let cross: SMatrix<f64, 3, N> = -c * self.p.fixed_rows::<3>(LEV);
        let p_ll: Matrix3<f64> = self.p.fixed_view::<3, 3>(LEV, LEV).into_owned();
        let p_pp: Matrix3<f64> = self.p.fixed_view::<3, 3>(POS, POS).into_owned() + c * p_ll * c.transpose();
        for j in (0..N).filter(|j| !(POS..POS + 3).contains(j)) {
            for i in 0..3 {
                self.p[(POS + i, j)] = cross[(i, j)];
                self.p[(j, POS + i)] = cross[(i, j)];
            }
        }
        self.p.fixed_view_mut::<3, 3>(POS, POS).copy_from(&p_pp);
    }

    /// Vehicle-frame velocity and its Jacobians (vel, phi, mount) at the current state.
    fn vehicle_velocity(&self) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>, Matrix3<f64>) {
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        let c_vb = self.nom.c_bv().transpose();
        let a = c_vb * c_nb.transpose();
        let v_v = a * self.nom.vel_ned;
        (v_v, a, a * skew(&self.nom.vel_ned), skew(&v_v))
    }

    /// A wheel or vehicle speed sample: averaged over `wheels.update_period_s`, then one odometer update.
    pub(super) fn on_speed(&mut self, t_ns: i64, speed_mps: f64, still: bool) {
        self.wheel_speed_mps = Some((t_ns, speed_mps, still));
        if !self.cfg.wheels.enabled {
            return;
        }
        self.wheel_acc.push(t_ns, speed_mps);
        let Some(z) = self.wheel_acc.take(t_ns, self.cfg.wheels.update_period_s) else { return };
        if !self.aligned || self.still {
            return;
        }
        // the samples were signed as they arrived (`note_speed_direction`): a magnitude while reversing
        // is -|v| there, and the state's v_x is negative then
        let (v_v, a, a_phi, s_v) = self.vehicle_velocity();
        let sf = 1.0 + self.nom.odo_scale;
        let y = SVector::<f64, 1>::new(z - sf * v_v.x);
        let mut h = SMatrix::<f64, 1, N>::zeros();
        for j in 0..3 {
            h[(0, VEL + j)] = sf * a[(0, j)];
            h[(0, ATT + j)] = sf * a_phi[(0, j)];
        }
        h[(0, ODO)] = v_v.x;
        if self.cfg.mounting.estimate {
            h[(0, MNT)] = sf * s_v[(0, 1)];
            h[(0, MNT + 1)] = sf * s_v[(0, 2)];
        }
        let s = self.cfg.wheels.speed_std_mps;
        let accepted = self.update(MeasKind::Wheel, y, h, SVector::<f64, 1>::new(s * s));
        if accepted && z < 0.0 {
            self.stats.reverse_odometer_updates += 1;
        }
        // the wheels measure the speed: a state that keeps contradicting them has diverged
        if self.divergence_rule(MeasKind::Wheel, accepted, self.cfg.wheels.gated_reset_count, y[0] * y[0]) {
            self.stats.wheel_resets += 1;
        }
    }

    /// The divergence rule of the measurements that always hold (NHC, odometer, ZUPT): `count`
    /// consecutive gated updates of `kind` mean the velocity has left what it measures, so the velocity
    /// variance is inflated by the squared innovation `y2` and the measurement is accepted again. Returns
    /// whether it fired (the caller counts it).
    fn divergence_rule(&mut self, kind: MeasKind, accepted: bool, count: u32, y2: f64) -> bool {
        let run = &mut self.gated_run[kind as usize];
        if accepted {
            *run = 0;
            return false;
        }
        *run += 1;
        if *run < count {
            return false;
        }
        *run = 0;
        for k in 0..3 {
            self.p[(VEL + k, VEL + k)] += y2;
        }
        true
    }

    /// The IMU-rate scheduled aiding: ZUPT/ZARU when still, else NHC; CAN yaw rate.
    pub(super) fn apply_periodic_aiding(&mut self, t_ns: i64) {
        let due = |last: i64, period_s: f64| last == i64::MIN || crate::time::ns_to_s(t_ns - last) + 1e-9 >= period_s;
        if self.still && self.cfg.zupt.enabled {
            if due(self.zupt_last_ns, self.cfg.zupt.update_period_s) {
                self.zupt_last_ns = t_ns;
                self.zupt();
            }
        } else if self.cfg.nhc.enabled && due(self.nhc_last_ns, self.cfg.nhc.update_period_s) {
            self.nhc_last_ns = t_ns;
            self.nhc();
        }
        if self.cfg.yaw_rate.enabled
            && let Some(z) = self.yaw_acc.take(t_ns, self.cfg.yaw_rate.update_period_s)
                && let Some(gz) = self.gyro_z_acc.take(t_ns, 0.0) {
                    self.yaw_rate_update(z, gz);
                }
    }

    fn nhc(&mut self) {
        let (v_v, a, a_phi, s_v) = self.vehicle_velocity();
        // a car whose wheels all stand has no lateral or vertical velocity either: at a standstill the
        // IMU's detector misses, this is what keeps those axes from drifting freely
        let wheels_still = self.fresh_wheel_speed().is_some_and(|(_, still)| still);
        if v_v.x.abs() < self.cfg.nhc.min_speed_mps && !wheels_still {
            return;
        }
        // the constraint holds at the rear axle: v_axle = v_imu - w x l (vehicle frame)
        let n = self.cfg.nhc;
        // the rate low-passed like the still detector (tau `zupt.detector_tau_s`): the vibration of the
        // instantaneous rate does not move the IMU measurably
        let w_v = self.nom.c_bv().transpose() * (self.gyr_mean - self.nom.gyro_bias);
        let v_axle = v_v - w_v.cross(&Vector3::from(n.imu_from_axle_m));
        // squat and dive: the body pitches by kappa a_x against its wheels (a_x the low-passed kinematic
        // acceleration along the vehicle x axis), so the velocity of a body pitched nose-up by theta has
        // v_z = v_x theta in the body frame: the constraint is v_z - v_x kappa a_x = 0
        let a_x = (a * self.acc_ned).x;
        let squat = v_v.x * self.nom.squat_rad_per_mps2 * a_x;
        let y = SVector::<f64, 2>::new(-v_axle.y, -(v_axle.z - squat));
        let mut h = SMatrix::<f64, 2, N>::zeros();
        for (row, ax) in [(0usize, 1usize), (1, 2)] {
            for j in 0..3 {
                h[(row, VEL + j)] = a[(ax, j)];
                h[(row, ATT + j)] = a_phi[(ax, j)];
            }
            if self.cfg.mounting.estimate {
                h[(row, MNT)] = s_v[(ax, 1)];
                h[(row, MNT + 1)] = s_v[(ax, 2)];
            }
        }
        if n.learns_squat() {
            h[(1, SQUAT)] = -v_v.x * a_x;
        }
        let wz = (self.last_gyro.z - self.nom.gyro_bias.z).abs();
        let sl = n.lateral_std_mps + n.lateral_std_per_yaw_rate_mps_per_radps * wz;
        let r = SVector::<f64, 2>::new(sl * sl, n.vertical_std_mps * n.vertical_std_mps);
        let accepted = self.update(MeasKind::Nhc, y, h, r);
        // the constraint always holds (up to slip): a velocity that keeps violating it is wrong
        if self.divergence_rule(MeasKind::Nhc, accepted, n.gated_reset_count, y.norm_squared()) {
            self.stats.nhc_resets += 1;
        }
    }

    fn zupt(&mut self) {
        let v = self.nom.vel_ned;
        let mut h = SMatrix::<f64, 3, N>::zeros();
        h.fixed_view_mut::<3, 3>(0, VEL).copy_from(&Matrix3::identity());
        let s = self.cfg.zupt.vel_std_mps;
        let accepted = self.update(MeasKind::Zupt, -v, h, Vector3::repeat(s * s));
        // standing still is a fact: a velocity that keeps contradicting it is wrong
        if self.divergence_rule(MeasKind::Zupt, accepted, self.cfg.zupt.gated_reset_count, v.norm_squared()) {
            self.stats.zupt_resets += 1;
        }
        // zero angular rate: the mean gyro over the detector window is Earth rate + bias
        let c_nb = self.nom.q_nb.to_rotation_matrix().into_inner();
        let pred = c_nb.transpose() * earth::omega_ie_ned(self.nom.lat_rad) + self.nom.gyro_bias;
        let y = self.gyr_mean - pred;
        let mut hb = SMatrix::<f64, 3, N>::zeros();
        hb.fixed_view_mut::<3, 3>(0, BG).copy_from(&Matrix3::identity());
        let sr = self.cfg.zupt.rate_std_radps;
        self.update(MeasKind::Zaru, y, hb, Vector3::repeat(sr * sr));
    }

    fn yaw_rate_update(&mut self, can_yaw_rate_radps: f64, gyro_z_mean_radps: f64) {
        if !self.aligned {
            return;
        }
        let c_vb = self.nom.c_bv().transpose();
        // the IMU rate about the vehicle z axis: mean gyro z plus the x/y cross terms of the last sample
        let mut w = self.last_gyro - self.nom.gyro_bias;
        w.z = gyro_z_mean_radps - self.nom.gyro_bias.z;
        let pred = (c_vb * w).z + self.nom.yaw_rate_offset_radps;
        let y = SVector::<f64, 1>::new(can_yaw_rate_radps - pred);
        let mut h = SMatrix::<f64, 1, N>::zeros();
        for j in 0..3 {
            h[(0, BG + j)] = -c_vb[(2, j)];
        }
        h[(0, YRB)] = 1.0;
        let s = self.cfg.yaw_rate.std_radps;
        self.update(MeasKind::YawRate, y, h, SVector::<f64, 1>::new(s * s));
    }

    /// Magnetometer: tilt-compensated heading + declination; before alignment it is kept (with the field
    /// it came from) for a still magnetometer alignment, after it one heading update per
    /// `mag.update_period_s`.
    pub(super) fn on_mag(&mut self, t_ns: i64, mag_frd: &Vector3<f64>) {
        if !self.cfg.mag.enabled {
            return;
        }
        if !self.aligned {
            let (r, p) = crate::attitude::roll_pitch_from_accel(&self.acc_mean);
            self.mag_pending = Some((self.mag_heading_imu(mag_frd, r, p) + self.nom.mount_yaw_rad, *mag_frd));
            return;
        }
        if self.mag_last_ns != i64::MIN && crate::time::ns_to_s(t_ns - self.mag_last_ns) < self.cfg.mag.update_period_s {
            return;
        }
        self.mag_last_ns = t_ns;
        self.mag_update(mag_frd);
    }

    /// One magnetometer heading update. The heading is tilt-compensated with the filter's own roll and
    /// pitch, so a tilt error moves it: measured `z = psi_m(m; tilt_hat) ~ psi - J dtilt` with
    /// `J = d psi_m / d(roll, pitch)` (about `tan(I)`, I the field's inclination: 72.5 deg in Riga, 3.2 deg
    /// of heading per deg of tilt). So `y = z - psi_hat = (d psi - J d tilt)(phi)`: H carries the tilt,
    /// and the error that the tilt puts into the heading stays correlated with the tilt (and through it
    /// with the accelerometer bias, `FusionEkf::couple_tilt_to_accel_bias`) instead of being
    /// averaged down as white noise update after update. Both derivatives are taken numerically (central
    /// differences of the Euler angles under a nav-frame rotation `exp(phi) C_nb`, the error convention
    /// of [`super::state`]).
    pub(super) fn mag_update(&mut self, mag_frd: &Vector3<f64>) -> bool {
        let (roll, pitch, yaw) = self.nom.q_nb.euler_angles();
        let heading = |r: f64, p: f64| self.mag_heading_imu(mag_frd, r, p);
        let y = SVector::<f64, 1>::new(crate::estimate::wrap_pi(heading(roll, pitch) - yaw));
        const EPS: f64 = 1e-6;
        let j_r = crate::estimate::wrap_pi(heading(roll + EPS, pitch) - heading(roll - EPS, pitch)) / (2.0 * EPS);
        let j_p = crate::estimate::wrap_pi(heading(roll, pitch + EPS) - heading(roll, pitch - EPS)) / (2.0 * EPS);
        let mut h = SMatrix::<f64, 1, N>::zeros();
        for i in 0..3 {
            let e = Vector3::ith(i, EPS);
            let (rp, pp, yp) = (UnitQuaternion::from_scaled_axis(e) * self.nom.q_nb).euler_angles();
            let (rm, pm, ym) = (UnitQuaternion::from_scaled_axis(-e) * self.nom.q_nb).euler_angles();
            let d_yaw = crate::estimate::wrap_pi(yp - ym);
            let (d_roll, d_pitch) = (crate::estimate::wrap_pi(rp - rm), pp - pm);
            h[(0, ATT + i)] = (d_yaw - j_r * d_roll - j_p * d_pitch) / (2.0 * EPS);
        }
        let s = self.cfg.mag.heading_std_deg.to_radians();
        self.update(MeasKind::Mag, y, h, SVector::<f64, 1>::new(s * s))
    }

    /// The IMU's true heading from the field, tilt-compensated with `roll`, `pitch`, plus the declination.
    fn mag_heading_imu(&self, mag_frd: &Vector3<f64>, roll: f64, pitch: f64) -> f64 {
        crate::attitude::tilt_compensated_heading(mag_frd, roll, pitch) + self.cfg.mag.declination_deg.to_radians()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::rng::Xoshiro256pp;

    #[test]
    fn expanded_joseph_equals_the_product_form_for_any_gain() {
        let mut rng = Xoshiro256pp::seed(14);
        for _ in 0..20 {
            let a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.normal());
            let p = a * a.transpose() + SMatrix::<f64, N, N>::identity() * 0.1;
            let h = SMatrix::<f64, 3, N>::from_fn(|_, _| rng.normal());
            let r = SMatrix::<f64, 3, 3>::from_diagonal(&SVector::<f64, 3>::from_fn(|_, _| 0.5 + rng.uniform()));
            let pht = p * h.transpose();
            let s = h * pht + r;
            // Kalman's gain and one 30 % off it: the Joseph form holds for both.
            let k_opt = pht * s.try_inverse().unwrap();
            for k in [k_opt, k_opt * 1.3] {
                let ikh = SMatrix::<f64, N, N>::identity() - k * h;
                let product = ikh * p * ikh.transpose() + k * r * k.transpose();
                let err = (product - joseph(&p, &k, &pht, &s)).abs().max() / product.abs().max();
                assert!(err < 1e-11, "relative difference {err:e}");
            }
        }
    }
}
