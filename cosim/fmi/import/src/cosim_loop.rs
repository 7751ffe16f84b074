//! The interleaved co-simulation loop with the navigation filter in it: at every communication point
//! `t_k = k * step_s` the plant FMU is stepped to `t_k` and read, cosim's sensor models turn its truth
//! into samples (IMU every step, wheels every `wheel_every` steps, GNSS at 1 Hz), and the samples go to
//! the filter, either the filter FMU (inputs set, `doStep(t_k, step_s)`, outputs read) or the core
//! estimator called in-process (the baseline). Used by the steps-per-second benchmark (`fmi-bench`) and
//! by the test that the filter FMU in the loop gives the core's estimates bit for bit.
//!
//! Sensors: the IMU model is cosim's `ImuModel` (MotionNode errors) with the identity mounting, so its
//! output is already in the vehicle frame; wheels are cosim's `WheelModel`; GNSS is the plant's true
//! position and velocity with a 3-D fix and 2 m accuracy (no noise: the loop is about throughput and
//! equivalence, the accuracy benchmark is `master::benchmark`).

use crate::error::{FmiError, Result};
use crate::fmu::{Fmu, Instance};
use crate::master::{MasterConfig, mapped_names, start_plant, truth_state};
use crate::model_description::BaseType;
use cosim::sim::imu::{ImuConfig, ImuModel};
use cosim::sim::sensors::{WheelConfig, WheelModel};
use ecu::{EstimatorConfig, EstimatorKind, GnssSample, ImuSample, Sample, VehicleSpeedSample, WheelSpeedSample};
use fmi_export::Kind;
use fmi_filter::model::sample_inputs;
use nalgebra::Matrix3;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

/// Where the samples go.
#[derive(Debug)]
pub enum FilterSide<'a> {
    /// No filter: the plant alone (with the sensor models).
    None,
    /// The filter FMU with its `estimator` parameter.
    Fmu(&'a Fmu, i32),
    /// The core estimator, in-process.
    Core(EstimatorKind),
}

/// Output of one loop: the number of communication steps and, every 100 steps, the filter's
/// (speed, heading, vel_n, vel_e, n_samples) (empty without a filter).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopResult {
    pub steps: usize,
    pub trace: Vec<[f64; 5]>,
}

const TRACE_OUTPUTS: [&str; 5] = ["speed_mps", "heading_rad", "vel_n_mps", "vel_e_mps", "n_samples"];

/// The samples of communication point `k` (time `t_s`) from the plant outputs `r` (mapped order).
struct Sensors {
    imu: ImuModel,
    wheels: WheelModel,
    rng_imu: ChaCha20Rng,
    rng_wheel: ChaCha20Rng,
    wheel_every: usize,
    gnss_every: usize,
}

impl Sensors {
    fn new(cfg: &MasterConfig) -> Self {
        let mut rng_imu = ChaCha20Rng::seed_from_u64(cfg.seed);
        let mut rng_wheel = ChaCha20Rng::seed_from_u64(cfg.seed.wrapping_add(1));
        let imu_cfg = ImuConfig { rate_hz: 1.0 / cfg.step_s, ..ImuConfig::default() };
        let imu = ImuModel::new(&imu_cfg, Matrix3::identity(), &mut rng_imu);
        let wheel_cfg = WheelConfig { rate_hz: 1.0 / (cfg.step_s * cfg.wheel_every as f64), ..WheelConfig::default() };
        let wheels = WheelModel::new(&wheel_cfg, &mut rng_wheel);
        let gnss_every = (1.0 / cfg.step_s).round().max(1.0) as usize;
        Self { imu, wheels, rng_imu, rng_wheel, wheel_every: cfg.wheel_every, gnss_every }
    }

    /// Fills `out` with this point's samples; returns how many.
    fn samples(&mut self, k: usize, t_s: f64, r: &[f64], out: &mut [Sample; 3]) -> usize {
        let s = truth_state(t_s, r);
        let (a, g) = self.imu.measure(&s.accel_frd_mps2, &s.gyro_frd_radps, t_s, &mut self.rng_imu);
        out[0] = Sample::Imu(ImuSample { t_ns: s.t_ns, accel_frd_mps2: [a.x, a.y, a.z], gyro_frd_radps: [g.x, g.y, g.z] });
        let mut n = 1;
        if k.is_multiple_of(self.gnss_every) {
            out[n] = Sample::Gnss(GnssSample {
                vel_ned_mps: Some([r[3], r[4], 0.0]),
                h_acc_m: Some(2.0),
                ..GnssSample::position(s.t_ns, s.pos.lat_rad, s.pos.lon_rad, s.pos.alt_m)
            });
            n += 1;
        }
        if k.is_multiple_of(self.wheel_every) {
            let w = self.wheels.measure(&s, &mut self.rng_wheel);
            out[n] = match (w.wheels_mps, w.speed_mps) {
                (Some(ws), _) => Sample::WheelSpeed(WheelSpeedSample { t_ns: s.t_ns, wheels_mps: ws, direction: ecu::Direction::Unknown }),
                (None, v) => Sample::VehicleSpeed(VehicleSpeedSample { t_ns: s.t_ns, speed_mps: v.unwrap_or(0.0), direction: ecu::Direction::Unknown }),
            };
            n += 1;
        }
        n
    }
}

/// The filter FMU's input values that deliver some samples, split by base type (reused buffers).
#[derive(Debug, Default)]
pub(crate) struct InputBatch {
    rvr: Vec<u32>,
    rval: Vec<f64>,
    ivr: Vec<u32>,
    ival: Vec<i32>,
}

impl InputBatch {
    pub(crate) fn clear(&mut self) {
        self.rvr.clear();
        self.rval.clear();
        self.ivr.clear();
        self.ival.clear();
    }

    /// Adds the inputs delivering `s` with its time given as `t_s` (see `fmi_filter::model::sample_inputs`).
    pub(crate) fn push(&mut self, s: &Sample, t_s: f64) {
        let mut buf = [(0u32, 0.0f64); 13];
        let m = sample_inputs(s, t_s, &mut buf);
        for &(vr, x) in &buf[..m] {
            if fmi_filter::vars::VARS[vr as usize].kind == Kind::Integer {
                self.ivr.push(vr);
                self.ival.push(x as i32);
            } else {
                self.rvr.push(vr);
                self.rval.push(x);
            }
        }
    }

    /// Sets the inputs on the filter FMU instance.
    pub(crate) fn set(&self, inst: &mut Instance<'_>) -> Result<()> {
        inst.set_reals(&self.rvr, &self.rval, &[])?;
        inst.set_integers(&self.ivr, &self.ival, &[])
    }
}

/// Runs the loop over the config's scenario.
pub fn run_loop(plant: &Fmu, filter: FilterSide<'_>, cfg: &MasterConfig) -> Result<LoopResult> {
    let names = mapped_names(&cfg.map);
    let vrs: Vec<u32> = names.iter().map(|n| plant.vr(n, BaseType::Real)).collect::<Result<_>>()?;
    let mut p = start_plant(plant, cfg)?;
    p.exit_initialization()?;
    let mut sensors = Sensors::new(cfg);
    let n_steps = (cfg.duration_s / cfg.step_s).round() as usize;
    let mut row = vec![0.0; vrs.len()];
    let mut samples = [Sample::Imu(ImuSample { t_ns: 0, accel_frd_mps2: [0.0; 3], gyro_frd_radps: [0.0; 3] }); 3];
    let mut trace = Vec::new();

    // filter FMU side: instance, output value references, reusable input buffers
    let mut fi = None;
    let mut out_vrs = Vec::new();
    let mut out_names = Vec::new();
    let mut trace_cols = Vec::new();
    if let FilterSide::Fmu(f, estimator) = &filter {
        let mut inst = f.instantiate("navecu_filter_in_loop")?;
        inst.setup(0.0, Some(cfg.duration_s + cfg.step_s))?;
        inst.enter_initialization()?;
        inst.set_integer(f.vr("estimator", BaseType::Integer)?, *estimator, "estimator")?;
        inst.exit_initialization()?;
        for v in f.md.variables.iter().filter(|v| v.causality == "output" && v.base == BaseType::Real) {
            out_vrs.push(v.vr);
            out_names.push(v.name.clone());
        }
        for n in TRACE_OUTPUTS {
            trace_cols.push(out_names.iter().position(|x| x == n));
        }
        fi = Some(inst);
    }
    let mut core = match filter {
        FilterSide::Core(kind) => Some(
            ecu::build(kind, &EstimatorConfig::default())
                .map_err(|e| FmiError::Config { path: "estimator".into(), reason: e.to_string() })?,
        ),
        _ => None,
    };
    let mut out = vec![0.0; out_vrs.len()];
    let n_count = fi.as_ref().map(|_| fmi_filter::vars::N_SAMPLES);
    let mut batch = InputBatch::default();
    let mut n_core = 0usize;

    for k in 0..=n_steps {
        let t_s = k as f64 * cfg.step_s;
        if k > 0 {
            let h = t_s - p.t_s;
            p.do_step(h)?;
            p.t_s = t_s;
        }
        p.get_real(&vrs, &mut row, &names)?;
        let n = sensors.samples(k, t_s, &row, &mut samples);
        if let Some(inst) = fi.as_mut() {
            batch.clear();
            for s in &samples[..n] {
                batch.push(s, t_s);
            }
            batch.set(inst)?;
            inst.t_s = t_s;
            inst.do_step(cfg.step_s)?;
            inst.get_real(&out_vrs, &mut out, &out_names)?;
            if k % 100 == 0 {
                let count = match n_count {
                    Some(vr) => f64::from(inst.get_integer(vr, "n_samples")?),
                    None => 0.0,
                };
                let col = |i: usize| trace_cols[i].map_or(count, |c| out[c]);
                trace.push([col(0), col(1), col(2), col(3), count]);
            }
        }
        if let Some(c) = core.as_mut() {
            for s in &samples[..n] {
                let _ = c.process(s);
                n_core += 1;
            }
            if k % 100 == 0 {
                let e = c.estimate();
                trace.push([e.speed_mps, e.heading_rad, e.vel_ned_mps[0], e.vel_ned_mps[1], n_core as f64]);
            }
        }
    }
    p.terminate()?;
    Ok(LoopResult { steps: n_steps + 1, trace })
}
