//! The plant as an FMU model ([`fmi_export::Slave`]): parameters and outputs by value reference from the
//! table in `vars.rs`, parameter checks at the end of initialisation, RK4 steps, and the documented test
//! hook `fault_kind` (1 = Discard, 2 = Error, 3 = panic, each once, on the first doStep ending after
//! `fault_time_s`).

use crate::model::{N_PROFILES, Outputs, PROFILE_NAMES, Params, Plant};
use crate::vars::{self, INFO, VARS};
use fmi_export::{ModelInfo, Slave, StepError, Value, Var};

/// The plant model behind the C API.
#[derive(Debug, Clone)]
pub struct PlantSlave {
    params: Params,
    plant: Plant,
    /// Outputs at the current communication point (recomputed after each change of state).
    out: Outputs,
    faulted: bool,
    /// The String parameter `profile_name` (empty = the Integer `profile` decides).
    profile_name: String,
    /// Communication steps completed since initialisation.
    steps: u64,
}

impl Slave for PlantSlave {
    const INFO: ModelInfo = INFO;
    const VARS: &'static [Var] = VARS;

    fn new() -> Self {
        let params = vars::default_params();
        let plant = Plant::new(params, 0.0);
        let out = plant.outputs();
        Self { params, plant, out, faulted: false, profile_name: String::new(), steps: 0 }
    }

    fn get_real(&self, vr: u32) -> Option<f64> {
        vars::real_output(&self.out, vr).or_else(|| vars::real_param(&self.params, vr))
    }

    fn set_real(&mut self, vr: u32, v: f64) -> bool {
        vars::set_real_param(&mut self.params, vr, v)
    }

    fn get_integer(&self, vr: u32) -> Option<i32> {
        vars::integer_param(&self.params, vr)
    }

    fn set_integer(&mut self, vr: u32, v: i32) -> bool {
        vars::set_integer_param(&mut self.params, vr, v)
    }

    fn get_value(&self, vr: u32) -> Option<Value<'_>> {
        if vr == 9 {
            return Some(Value::Text(&self.profile_name));
        }
        vars::value_output(&self.out, &self.params, self.plant.state.t_s, self.steps, vr).or_else(|| vars::value_param(&self.params, vr))
    }

    fn set_value(&mut self, vr: u32, v: Value<'_>) -> bool {
        match (vr, v) {
            (9, Value::Text(t)) => {
                self.profile_name = t.to_string();
                true
            }
            _ => vars::set_value_param(&mut self.params, vr, v),
        }
    }

    fn initialize(&mut self, start_s: f64) -> Result<(), String> {
        if !self.profile_name.is_empty() {
            let Some(i) = PROFILE_NAMES.iter().position(|n| *n == self.profile_name) else {
                return Err(format!("parameter profile_name = {:?} unknown (one of {})", self.profile_name, PROFILE_NAMES.join(", ")));
            };
            self.params.profile = i as i32;
        }
        let p = self.params;
        if !(p.speed_scale > 0.0 && p.speed_scale.is_finite()) {
            return Err(format!("parameter speed_scale = {} must be positive", p.speed_scale));
        }
        if !(p.wheelbase_m > 0.0 && p.wheelbase_m.is_finite() && p.track_m >= 0.0 && p.track_m.is_finite()) {
            return Err(format!("parameters: wheelbase_m {} / track_m {} invalid", p.wheelbase_m, p.track_m));
        }
        if !(0..N_PROFILES).contains(&p.profile) {
            return Err(format!("parameter profile = {} unknown (0..{N_PROFILES})", p.profile));
        }
        if !(p.lat0_deg.abs() < 89.0 && p.lon0_deg.is_finite() && p.alt0_m.is_finite()) {
            return Err("parameters: lat0_deg/lon0_deg/alt0_m invalid".into());
        }
        self.plant = Plant::new(p, start_s);
        self.out = self.plant.outputs();
        self.faulted = false;
        self.steps = 0;
        Ok(())
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), StepError> {
        let p = self.params;
        if p.fault_kind != 0 && p.fault_time_s >= 0.0 && t_s + h_s > p.fault_time_s && !self.faulted {
            self.faulted = true;
            let msg = format!("fault injected at t = {t_s} (fault_kind = {})", p.fault_kind);
            match p.fault_kind {
                1 => return Err(StepError::Discard(msg)),
                3 => panic!("{msg}"),
                _ => return Err(StepError::Error(msg)),
            }
        }
        self.plant.step(h_s);
        self.out = self.plant.outputs();
        self.steps += 1;
        Ok(())
    }
}
