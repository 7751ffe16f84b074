//! The sample-level shell around a planar 9-state core (UKF or particle filter): input guard, trapezoid
//! inputs (Eq. 5.13-5.15 need the previous IMU sample), GNSS velocity measurement (Eq. 5.19), heading
//! initialisation from the GNSS course, and the outputs not in the state (distance = integral of speed,
//! position = GNSS fix + integral of the NED velocity).

use super::common::{GnssFrontEnd, mode_for};
use super::planar_model::{self, NX, NZ, PSI, PlanarInput, PlanarModelConfig, VX, VY, X9};
use super::CommonConfig;
use crate::estimate::{Estimate, EstimateStd, wrap_2pi};
use crate::estimator::{Estimator, InputGuard, Rejection, RejectionCounts};
use crate::sample::{Sample, Stream};
use nalgebra::{SMatrix, Vector2, Vector3};

/// What the shell needs from a core.
pub trait PlanarCore: core::fmt::Debug + Clone + Send + 'static {
    /// Propagate over `dt`; `Err(NumericalFailure)` on a numerical failure (state kept finite).
    fn predict(&mut self, dt: f64, u: &PlanarInput) -> Result<(), Rejection>;
    /// GNSS velocity update; `Err` on a numerical failure (state unchanged).
    fn update(&mut self, z: &Vector2<f64>, r: &SMatrix<f64, NZ, NZ>) -> Result<(), Rejection>;
    /// Mean.
    fn mean(&self) -> X9;
    /// Covariance (symmetric).
    fn cov(&self) -> SMatrix<f64, NX, NX>;
    /// Set heading and its variance (decorrelated), at initialisation.
    fn set_heading(&mut self, psi: f64, var: f64);
    /// Set the body velocity to (v, 0) with variance `var` each (decorrelated), at heading initialisation.
    fn set_forward_speed(&mut self, v: f64, var: f64);
    /// Add to the covariance diagonal (time gaps).
    fn inflate(&mut self, q_diag: &X9);
    /// Model config.
    fn model(&self) -> &PlanarModelConfig;
    /// Successful repairs so far.
    fn repairs(&self) -> u64;
}

/// Sample-level estimator around a planar core.
#[derive(Debug, Clone)]
pub struct PlanarEstimator<C: PlanarCore> {
    name: &'static str,
    core: C,
    common: CommonConfig,
    guard: InputGuard,
    gnss: GnssFrontEnd,
    prev_imu: Option<PlanarInput>,
    heading_ok: bool,
    distance_m: f64,
    distance_var: f64,
    pos_ned_m: Vector3<f64>,
    pos_var: f64,
    has_pos: bool,
    last_update_ns: Option<i64>,
    now_ns: i64,
    degraded: bool,
}

impl<C: PlanarCore> PlanarEstimator<C> {
    /// Wrap a core.
    pub fn new(name: &'static str, mut core: C, common: CommonConfig) -> Self {
        let heading_ok = common.initial_heading_rad.is_some();
        if let Some(h) = common.initial_heading_rad {
            let v = core.model().init_std[PSI].powi(2);
            core.set_heading(h, v);
        }
        Self {
            name,
            core,
            common,
            guard: InputGuard::new(common.max_imu_gap_s),
            gnss: GnssFrontEnd::default(),
            prev_imu: None,
            heading_ok,
            distance_m: 0.0,
            distance_var: 0.0,
            pos_ned_m: Vector3::zeros(),
            pos_var: 1e6,
            has_pos: false,
            last_update_ns: None,
            now_ns: 0,
            degraded: false,
        }
    }
    /// The core.
    pub fn core(&self) -> &C {
        &self.core
    }

    fn heading_var_gap(&mut self, gap: f64) {
        let (sp, var) = self.speed_and_var();
        self.distance_var += var * gap * gap;
        self.pos_var += var * gap * gap + (sp * gap).powi(2) * self.core.cov()[(PSI, PSI)];
    }

    fn speed_and_var(&self) -> (f64, f64) {
        let x = self.core.mean();
        let p = self.core.cov();
        let sp = x[VX].hypot(x[VY]);
        if sp < 1e-6 {
            return (sp, p[(VX, VX)] + p[(VY, VY)]);
        }
        let (jx, jy) = (x[VX] / sp, x[VY] / sp);
        (sp, jx * jx * p[(VX, VX)] + 2.0 * jx * jy * p[(VX, VY)] + jy * jy * p[(VY, VY)])
    }
}

impl<C: PlanarCore> Estimator for PlanarEstimator<C> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn process(&mut self, s: &Sample) -> Result<(), Rejection> {
        let prev_t = self.guard.last_ns(Stream::Imu);
        let dt = match self.guard.admit(s) {
            Ok(dt) => dt,
            Err(Rejection::TimeGap) => {
                let gap = prev_t.map_or(0.0, |p| crate::time::ns_to_s(s.t_ns() - p));
                let mut q = self.core.model().q_diag(gap.max(1e-3));
                let va = (self.common.gap_accel_std_mps2 * gap).powi(2);
                q[VX] += va; // the unknown acceleration is longitudinal: a car's lateral velocity stays ~0

                q[PSI] += (self.common.gap_yaw_rate_std_radps * gap).powi(2);
                self.core.inflate(&q);
                self.heading_var_gap(gap);
                self.prev_imu = None;
                self.now_ns = s.t_ns();
                self.degraded = true;
                return Err(Rejection::TimeGap);
            }
            Err(e) => return Err(e),
        };
        self.now_ns = self.now_ns.max(s.t_ns());
        match s {
            Sample::Imu(imu) => {
                let m = PlanarInput { fx: imu.accel_frd_mps2[0], fy: imu.accel_frd_mps2[1], wz: imu.gyro_frd_radps[2] };
                let prev = self.prev_imu.replace(m);
                if let (Some(dt_ns), Some(p)) = (dt, prev) {
                    let dt = crate::time::ns_to_s(dt_ns);
                    let u = PlanarInput { fx: 0.5 * (m.fx + p.fx), fy: 0.5 * (m.fy + p.fy), wz: 0.5 * (m.wz + p.wz) };
                    let r = self.core.predict(dt, &u);
                    self.guard.counts.repairs = self.core.repairs();
                    if r.is_err() {
                        self.degraded = true;
                        return Err(self.guard.reject(Rejection::NumericalFailure));
                    }
                    let (sp, var) = self.speed_and_var();
                    self.distance_m += sp * dt;
                    self.distance_var += var * dt * dt;
                    let v = planar_model::measure(self.core.model(), &self.core.mean());
                    self.pos_ned_m.x += v.x * dt;
                    self.pos_ned_m.y += v.y * dt;
                    self.pos_var += var * dt * dt + sp * sp * self.core.cov()[(PSI, PSI)] * dt * dt;
                }
                Ok(())
            }
            Sample::Gnss(g) => {
                let Some(obs) = self.gnss.observe(g) else {
                    return Err(self.guard.reject(Rejection::NoFix));
                };
                self.pos_ned_m = obs.pos_ned_m;
                self.pos_var = g.h_acc_m.unwrap_or(2.0).powi(2);
                self.has_pos = true;
                if !obs.has_vel {
                    return Ok(());
                }
                let sv = obs.speed_acc_mps.unwrap_or(self.core.model().gnss_vel_std_mps);
                if !self.heading_ok {
                    // Alignment: a GNSS velocity cannot be interpreted in the body frame before the heading is
                    // known. At standstill (below `gnss_still_speed_mps`) it is used as is (it observes v ~ 0
                    // whatever the heading); at `course_min_speed_mps` or more it sets the heading to the course
                    // and the body velocity to (|v|, 0); in between it is not used.
                    let sp = obs.speed_mps();
                    if sp > self.common.course_min_speed_mps {
                        self.core.set_heading(obs.course_rad(), (sv / sp).powi(2));
                        self.core.set_forward_speed(sp, sv * sv);
                        self.heading_ok = true;
                    } else if sp >= self.common.gnss_still_speed_mps {
                        return Ok(());
                    }
                }
                let z = Vector2::new(obs.vel_ned_mps.x, obs.vel_ned_mps.y);
                let r = SMatrix::<f64, NZ, NZ>::new(sv * sv, 0.0, 0.0, sv * sv);
                let res = self.core.update(&z, &r);
                self.guard.counts.repairs = self.core.repairs();
                if res.is_err() {
                    self.degraded = true;
                    return Err(self.guard.reject(Rejection::NumericalFailure));
                }
                self.degraded = false;
                self.last_update_ns = Some(obs.t_ns);
                Ok(())
            }
            _ => Ok(()),
        }
    }

    fn estimate(&self) -> Estimate {
        let x = self.core.mean();
        let p = self.core.cov();
        let (sp, sp_var) = self.speed_and_var();
        let v = planar_model::measure(self.core.model(), &x);
        let ned = self.gnss.ned();
        let lla = match (ned, self.has_pos) {
            (Some(n), true) => Some(n.ned_to_geodetic(&self.pos_ned_m)),
            _ => None,
        };
        // NED velocity std from the linearised measurement model
        let (s, c) = x[PSI].sin_cos();
        let vn_var = c * c * sp_var + (sp * s).powi(2) * p[(PSI, PSI)];
        let ve_var = s * s * sp_var + (sp * c).powi(2) * p[(PSI, PSI)];
        let ps = self.pos_var.max(0.0).sqrt();
        Estimate {
            t_ns: self.now_ns,
            mode: if self.heading_ok {
                mode_for(self.last_update_ns.is_some(), self.last_update_ns, self.now_ns, self.common.gnss_outage_s, self.degraded)
            } else {
                crate::estimate::Mode::Aligning
            },
            pos_ned_m: self.has_pos.then_some([self.pos_ned_m.x, self.pos_ned_m.y, self.pos_ned_m.z]),
            ref_geodetic: ned.map(|n| n.origin),
            lat_lon_alt: lla,
            vel_ned_mps: [v.x, v.y, 0.0],
            speed_mps: sp,
            heading_rad: wrap_2pi(x[PSI]),
            distance_m: self.distance_m,
            accel_bias_frd_mps2: [x[planar_model::BAX], x[planar_model::BAY], 0.0],
            gyro_bias_frd_radps: [0.0, 0.0, x[planar_model::BWZ]],
            accel_scale_x: None,
            std: EstimateStd {
                speed_mps: sp_var.max(0.0).sqrt(),
                distance_m: self.distance_var.max(0.0).sqrt(),
                vel_ned_mps: Some([vn_var.max(0.0).sqrt(), ve_var.max(0.0).sqrt(), 0.0]),
                heading_rad: Some(p[(PSI, PSI)].max(0.0).sqrt()),
                pos_ned_m: Some([ps, ps, ps]),
            },
            // no 3-D attitude to take gravity out with, no still detector: no vehicle-frame acceleration
            ..Estimate::default()
        }
    }

    fn rejections(&self) -> &RejectionCounts {
        &self.guard.counts
    }
}
