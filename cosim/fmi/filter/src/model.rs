//! The filter model behind the C API: input values -> `ecu::Sample`s -> the chosen estimator ->
//! output values. Sans-IO apart from the value array; no allocation per step (the estimator is built
//! once, at the end of initialisation; the samples of a step live in a fixed array).

use crate::vars::*;
use ecu::sample::Stream;
use ecu::{
    Estimate, EstimatorConfig, EstimatorKind, GnssFix, GnssSample, ImuSample, MagSample, Mode, Sample, VehicleSpeedSample,
    WheelSpeedSample, YawRateSample,
};
use fmi_export::{Kind, ModelInfo, Slave, StepError, Var};

/// The core's sensor streams with the value reference of their time input, in the order the core's
/// replay puts samples of equal time (`cosim::bench::input_stream`: IMU, GNSS, wheels/vehicle speed, yaw
/// rate, magnetometer; not [`Stream`]'s own order).
const STREAMS: [(u32, Stream); Stream::COUNT] = [
    (IMU_T, Stream::Imu),
    (GNSS_T, Stream::Gnss),
    (WHEEL_T, Stream::WheelSpeed),
    (VSPEED_T, Stream::VehicleSpeed),
    (YAW_T, Stream::YawRate),
    (MAG_T, Stream::Mag),
];

/// Seconds on the drive clock -> the core's nanoseconds (rounded to the nearest ns: the core's one helper).
pub use ecu::time::s_to_ns;

/// `gnss_fix` code -> fix type, by the project's one fix-code table ([`frames::gnss_fix`], the NMEA GGA
/// quality numbering: 1 autonomous, 2 DGNSS, 4 RTK fixed, 5 RTK float); codes that are no measurement
/// (6 estimated, 7 manual, 8 simulation, others) are no fix, which the core counts as `NoFix`.
pub fn fix_from_code(c: i32) -> GnssFix {
    frames::gnss_fix::fix_from_code(i64::from(c)).unwrap_or(GnssFix::None)
}

/// Fix type -> `gnss_fix` code ([`frames::gnss_fix::fix_code`]; a 2-D fix is written as 1).
pub fn fix_code(f: GnssFix) -> i32 {
    i32::from(frames::gnss_fix::fix_code(f))
}

/// The filter FMU model.
#[derive(Debug)]
pub struct FilterSlave {
    /// Every variable's value by value reference (Integers stored exactly as f64).
    vals: [f64; N_VARS],
    /// The estimator (built at the end of initialisation).
    est: Option<Box<dyn ecu::Estimator>>,
    /// Timestamp of the last sample handed over, per stream (indexed by [`Stream`]).
    last_ns: [Option<i64>; Stream::COUNT],
    n_samples: u64,
}

impl FilterSlave {
    fn v(&self, vr: u32) -> f64 {
        self.vals[vr as usize]
    }
    fn v3(&self, vr: u32) -> [f64; 3] {
        [self.v(vr), self.v(vr + 1), self.v(vr + 2)]
    }
    fn int(&self, vr: u32) -> i32 {
        self.v(vr) as i32
    }
    fn opt_nonneg(&self, vr: u32) -> Option<f64> {
        let x = self.v(vr);
        (x >= 0.0).then_some(x)
    }

    /// The sample of `stream` at the inputs, stamped `t_ns`.
    fn sample(&self, stream: Stream, t_ns: i64) -> Sample {
        match stream {
            Stream::Imu => Sample::Imu(ImuSample { t_ns, accel_frd_mps2: self.v3(IMU_ACCEL), gyro_frd_radps: self.v3(IMU_GYRO) }),
            Stream::WheelSpeed => Sample::WheelSpeed(WheelSpeedSample {
                t_ns,
                wheels_mps: [self.v(WHEEL), self.v(WHEEL + 1), self.v(WHEEL + 2), self.v(WHEEL + 3)],
                direction: ecu::Direction::Unknown,
            }),
            Stream::VehicleSpeed => Sample::VehicleSpeed(VehicleSpeedSample { t_ns, speed_mps: self.v(VSPEED), direction: ecu::Direction::Unknown }),
            Stream::Gnss => Sample::Gnss(GnssSample {
                t_ns,
                lat_rad: self.v(GNSS_LAT),
                lon_rad: self.v(GNSS_LON),
                alt_m: self.v(GNSS_ALT),
                vel_ned_mps: (self.int(GNSS_VEL_VALID) != 0).then(|| self.v3(GNSS_VEL)),
                fix: fix_from_code(self.int(GNSS_FIX)),
                num_sats: u8::try_from(self.int(GNSS_NUM_SATS)).ok(),
                hdop: self.opt_nonneg(GNSS_HDOP),
                h_acc_m: self.opt_nonneg(GNSS_H_ACC),
                speed_acc_mps: self.opt_nonneg(GNSS_SPEED_ACC),
            }),
            Stream::Mag => Sample::Mag(MagSample { t_ns, mag_frd_t: self.v3(MAG) }),
            Stream::YawRate => Sample::YawRate(YawRateSample { t_ns, yaw_rate_radps: self.v(YAW_RATE) }),
        }
    }

    fn set3(&mut self, vr: u32, x: [f64; 3]) {
        self.vals[vr as usize..vr as usize + 3].copy_from_slice(&x);
    }

    /// Writes the output variables from an estimate (absent values: 0 with a validity flag, or -1 for a
    /// standard deviation of a quantity that is not a state).
    fn write_outputs(&mut self, e: &Estimate, rejected: u64) {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        self.vals[EST_T as usize] = ecu::time::ns_to_s(e.t_ns);
        // the output frames' NAV_STATUS MODE code (one table, the frames layer's)
        self.vals[MODE as usize] = frames::output::mode_code(e.mode);
        self.vals[DR_SINCE as usize] = match e.mode {
            Mode::DeadReckoning { since_ns } => ecu::time::ns_to_s(since_ns),
            _ => -1.0,
        };
        self.vals[POS_VALID as usize] = b(e.pos_ned_m.is_some());
        self.set3(POS_NED, e.pos_ned_m.unwrap_or_default());
        // geodetic outputs: lat rad, lon rad, height m in three variables (0 when absent)
        let lla = |g: Option<ecu::geodesy::Geodetic>| g.map_or([0.0; 3], |g| [g.lat_rad, g.lon_rad, g.alt_m]);
        self.set3(REF, lla(e.ref_geodetic));
        self.vals[LLA_VALID as usize] = b(e.lat_lon_alt.is_some());
        self.set3(LLA, lla(e.lat_lon_alt));
        self.set3(VEL_NED, e.vel_ned_mps);
        self.vals[SPEED as usize] = e.speed_mps;
        self.vals[HEADING as usize] = e.heading_rad;
        self.vals[DISTANCE as usize] = e.distance_m;
        self.set3(ACCEL_BIAS, e.accel_bias_frd_mps2);
        self.set3(GYRO_BIAS, e.gyro_bias_frd_radps);
        self.vals[ACCEL_SCALE_VALID as usize] = b(e.accel_scale_x.is_some());
        self.vals[ACCEL_SCALE as usize] = e.accel_scale_x.unwrap_or(0.0);
        self.vals[STD_SPEED as usize] = e.std.speed_mps;
        self.vals[STD_DISTANCE as usize] = e.std.distance_m;
        self.set3(STD_VEL_NED, e.std.vel_ned_mps.unwrap_or([-1.0; 3]));
        self.vals[STD_HEADING as usize] = e.std.heading_rad.unwrap_or(-1.0);
        self.set3(STD_POS_NED, e.std.pos_ned_m.unwrap_or([-1.0; 3]));
        // counters saturate at the largest exact fmi2Integer
        self.vals[N_SAMPLES as usize] = self.n_samples.min(i32::MAX as u64) as f64;
        self.vals[N_REJECTED as usize] = rejected.min(i32::MAX as u64) as f64;
    }

    /// The estimator's current estimate (None before initialisation).
    pub fn estimate(&self) -> Option<Estimate> {
        self.est.as_ref().map(|e| e.estimate())
    }
}

impl Slave for FilterSlave {
    const INFO: ModelInfo = INFO;
    const VARS: &'static [Var] = VARS;

    fn new() -> Self {
        let mut vals = [0.0; N_VARS];
        for v in VARS {
            vals[v.vr as usize] = v.start.unwrap_or(0.0);
        }
        let mut s = Self { vals, est: None, last_ns: [None; Stream::COUNT], n_samples: 0 };
        s.write_outputs(&Estimate::default(), 0);
        s
    }

    fn get_real(&self, vr: u32) -> Option<f64> {
        VARS.get(vr as usize).filter(|v| v.kind == Kind::Real).map(|_| self.v(vr))
    }

    fn set_real(&mut self, vr: u32, v: f64) -> bool {
        match VARS.get(vr as usize) {
            Some(var) if var.kind == Kind::Real => {
                self.vals[vr as usize] = v;
                true
            }
            _ => false,
        }
    }

    fn get_integer(&self, vr: u32) -> Option<i32> {
        VARS.get(vr as usize).filter(|v| v.kind == Kind::Integer).map(|_| self.int(vr))
    }

    fn set_integer(&mut self, vr: u32, v: i32) -> bool {
        match VARS.get(vr as usize) {
            Some(var) if var.kind == Kind::Integer => {
                self.vals[vr as usize] = f64::from(v);
                true
            }
            _ => false,
        }
    }

    fn initialize(&mut self, _start_s: f64) -> Result<(), String> {
        let k = self.int(ESTIMATOR);
        let kind = usize::try_from(k)
            .ok()
            .and_then(|i| EstimatorKind::ALL.get(i).copied())
            .ok_or_else(|| format!("parameter estimator = {k} unknown (0..{})", EstimatorKind::ALL.len()))?;
        let est = ecu::build(kind, &EstimatorConfig::default()).map_err(|e| format!("estimator {kind}: {e}"))?;
        self.write_outputs(&est.estimate(), 0);
        self.est = Some(est);
        self.last_ns = [None; Stream::COUNT];
        self.n_samples = 0;
        Ok(())
    }

    fn do_step(&mut self, _t_s: f64, _h_s: f64) -> Result<(), StepError> {
        // the new samples at the inputs, at most one per stream, ordered by (time, stream order)
        let mut pending: [(i64, usize); Stream::COUNT] = [(0, 0); Stream::COUNT];
        let mut n = 0;
        for (k, &(t_vr, stream)) in STREAMS.iter().enumerate() {
            let t_s = self.v(t_vr);
            if !(t_s >= 0.0 && t_s.is_finite()) {
                continue;
            }
            let t_ns = s_to_ns(t_s);
            if self.last_ns[stream as usize] != Some(t_ns) {
                self.last_ns[stream as usize] = Some(t_ns);
                // insertion keeps (time, stream order): later streams go after equal times
                let mut j = n;
                while j > 0 && pending[j - 1].0 > t_ns {
                    pending[j] = pending[j - 1];
                    j -= 1;
                }
                pending[j] = (t_ns, k);
                n += 1;
            }
        }
        let mut est = self.est.take().ok_or_else(|| StepError::Error("doStep before initialisation".into()))?;
        for &(t_ns, k) in &pending[..n] {
            let s = self.sample(STREAMS[k].1, t_ns);
            // a rejection is counted by the estimator (bad-input rules); the filter goes on
            let _ = est.process(&s);
            self.n_samples += 1;
        }
        let rejected = est.rejections().total();
        self.write_outputs(&est.estimate(), rejected);
        self.est = Some(est);
        Ok(())
    }
}

/// The `gnss_fix` code and the other GNSS input values of a core sample (for masters and tests).
pub fn gnss_inputs(g: &GnssSample) -> [(u32, f64); 12] {
    let v = g.vel_ned_mps.unwrap_or_default();
    [
        (GNSS_LAT, g.lat_rad),
        (GNSS_LON, g.lon_rad),
        (GNSS_ALT, g.alt_m),
        (GNSS_VEL_VALID, if g.vel_ned_mps.is_some() { 1.0 } else { 0.0 }),
        (GNSS_VEL, v[0]),
        (GNSS_VEL + 1, v[1]),
        (GNSS_VEL + 2, v[2]),
        (GNSS_FIX, f64::from(fix_code(g.fix))),
        (GNSS_NUM_SATS, g.num_sats.map_or(-1.0, f64::from)),
        (GNSS_HDOP, g.hdop.unwrap_or(-1.0)),
        (GNSS_H_ACC, g.h_acc_m.unwrap_or(-1.0)),
        (GNSS_SPEED_ACC, g.speed_acc_mps.unwrap_or(-1.0)),
    ]
}

/// The input values (value reference, value; Integers as f64) that deliver the core sample `s`, with its
/// time given as `t_s` (seconds on the master's clock; `round(t_s * 1e9)` must be the sample's `t_ns`).
/// Fills `out` and returns how many entries it used (at most 13).
pub fn sample_inputs(s: &Sample, t_s: f64, out: &mut [(u32, f64); 13]) -> usize {
    let mut n = 0;
    let mut push = |vr: u32, x: f64| {
        out[n] = (vr, x);
        n += 1;
    };
    match s {
        Sample::Imu(i) => {
            push(IMU_T, t_s);
            for a in 0..3 {
                push(IMU_ACCEL + a as u32, i.accel_frd_mps2[a]);
                push(IMU_GYRO + a as u32, i.gyro_frd_radps[a]);
            }
        }
        Sample::WheelSpeed(w) => {
            push(WHEEL_T, t_s);
            for (a, x) in w.wheels_mps.iter().enumerate() {
                push(WHEEL + a as u32, *x);
            }
        }
        Sample::VehicleSpeed(v) => {
            push(VSPEED_T, t_s);
            push(VSPEED, v.speed_mps);
        }
        Sample::Gnss(g) => {
            push(GNSS_T, t_s);
            for (vr, x) in gnss_inputs(g) {
                push(vr, x);
            }
        }
        Sample::Mag(m) => {
            push(MAG_T, t_s);
            for a in 0..3 {
                push(MAG + a as u32, m.mag_frd_t[a]);
            }
        }
        Sample::YawRate(y) => {
            push(YAW_T, t_s);
            push(YAW_RATE, y.yaw_rate_radps);
        }
    }
    n
}

/// Names of the output variables, in table order (the columns masters record).
pub fn output_names() -> impl Iterator<Item = &'static str> {
    VARS.iter().filter(|v| v.causality == fmi_export::Causality::Output).map(|v| v.name)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn imu(t_ns: i64) -> Sample {
        Sample::Imu(ImuSample { t_ns, accel_frd_mps2: [0.01, -0.02, -9.81], gyro_frd_radps: [0.0, 0.0, 0.001] })
    }
    fn gnss(t_ns: i64) -> Sample {
        Sample::Gnss(GnssSample { h_acc_m: Some(2.0), ..GnssSample::position(t_ns, 0.99, 0.42, 10.0) })
    }

    fn deliver(f: &mut FilterSlave, s: &Sample) {
        let mut buf = [(0, 0.0); 13];
        let t_s = ecu::time::ns_to_s(s.t_ns());
        let n = sample_inputs(s, t_s, &mut buf);
        for &(vr, x) in &buf[..n] {
            if VARS[vr as usize].kind == Kind::Real {
                assert!(f.set_real(vr, x));
            } else {
                assert!(f.set_integer(vr, x as i32));
            }
        }
    }

    /// The model fed through its inputs, one sample per step, gives the same estimate as the estimator
    /// fed directly; a repeated timestamp is not a new sample.
    #[test]
    fn inputs_reach_the_estimator_like_a_direct_replay() {
        for kind in [EstimatorKind::FusionEkf, EstimatorKind::Ekf, EstimatorKind::Ukf] {
            let mut f = FilterSlave::new();
            f.set_integer(ESTIMATOR, EstimatorKind::ALL.iter().position(|k| *k == kind).unwrap() as i32);
            f.initialize(0.0).unwrap();
            let mut direct = ecu::build(kind, &EstimatorConfig::default()).unwrap();
            let mut samples = Vec::new();
            for k in 0..2000i64 {
                samples.push(imu(k * 10_000_000));
                if k % 20 == 0 {
                    samples.push(gnss(k * 10_000_000));
                }
            }
            for (k, s) in samples.iter().enumerate() {
                deliver(&mut f, s);
                f.do_step(k as f64, 1.0).unwrap();
                let _ = direct.process(s);
            }
            // nothing new: no sample
            f.do_step(1e4, 1.0).unwrap();
            assert_eq!(f.int(N_SAMPLES) as usize, samples.len());
            assert_eq!(f.estimate().unwrap(), direct.estimate(), "{kind}");
            assert_eq!(f.v(SPEED), direct.estimate().speed_mps);
        }
    }

    #[test]
    fn samples_of_one_step_are_ordered_by_time_then_stream() {
        let mut f = FilterSlave::new();
        f.initialize(0.0).unwrap();
        // GNSS stamped before the IMU sample of the same step: GNSS goes first
        deliver(&mut f, &imu(20_000_000));
        deliver(&mut f, &gnss(10_000_000));
        f.do_step(0.0, 0.1).unwrap();
        let mut direct = ecu::build(EstimatorKind::FusionEkf, &EstimatorConfig::default()).unwrap();
        let _ = direct.process(&gnss(10_000_000));
        let _ = direct.process(&imu(20_000_000));
        assert_eq!(f.estimate().unwrap(), direct.estimate());
    }

    #[test]
    fn unknown_estimator_is_an_initialisation_error() {
        let mut f = FilterSlave::new();
        f.set_integer(ESTIMATOR, 42);
        let e = f.initialize(0.0).unwrap_err();
        assert!(e.contains("estimator = 42"), "{e}");
        assert_eq!(output_names().count(), N_VARS - EST_T as usize);
    }
}
