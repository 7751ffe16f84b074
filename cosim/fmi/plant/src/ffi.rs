//! The FMI 2.0 co-simulation C API of the plant.
//!
//! `unsafe` is confined to this module (raw pointers from the importer). Every exported function runs its
//! body inside `catch_unwind`: a panic becomes `fmi2Fatal` (or a null instance / an error string), never an
//! unwind across the C boundary. Signatures follow the FMI 2.0 standard (fmi2FunctionTypes.h):
//! fmi2Component = void*, fmi2ValueReference = unsigned int, fmi2Real = double, fmi2Integer = fmi2Boolean = int.
#![allow(unsafe_code)]

use crate::model::{N_PROFILES, Params, Plant};
use crate::vars::{self, GUID};
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

pub type Fmi2Status = c_int;
pub const OK: Fmi2Status = 0;
pub const WARNING: Fmi2Status = 1;
pub const DISCARD: Fmi2Status = 2;
pub const ERROR: Fmi2Status = 3;
pub const FATAL: Fmi2Status = 4;
const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackLogger` (variadic, printf-style message).
pub type Logger =
    Option<unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    pub logger: Logger,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    pub component_environment: *mut c_void,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialisation,
    StepMode,
    Terminated,
    Failed,
}

#[derive(Debug)]
struct Instance {
    name: CString,
    logger: Logger,
    env: *mut c_void,
    params: Params,
    plant: Plant,
    start_s: f64,
    phase: Phase,
    faulted: bool,
}

impl Instance {
    fn log(&self, status: Fmi2Status, msg: &str) {
        if let Some(f) = self.logger {
            // The message is the format string itself with '%' escaped, so no variadic argument is needed
            // (importers that cannot format printf strings still read the whole text).
            let m = CString::new(msg.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
            let cat = c"logStatusError";
            // SAFETY: the logger is the importer's callback; the format has no conversion left.
            unsafe { f(self.env, self.name.as_ptr(), status, cat.as_ptr(), m.as_ptr()) };
        }
    }
    fn fail(&mut self, status: Fmi2Status, msg: &str) -> Fmi2Status {
        self.log(status, msg);
        if status >= ERROR {
            self.phase = Phase::Failed;
        }
        status
    }
}

fn guard(f: impl FnOnce() -> Fmi2Status) -> Fmi2Status {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(FATAL)
}

/// The instance behind `c`, or None for a null pointer.
///
/// SAFETY (caller): `c` is null or a pointer returned by `fmi2Instantiate` and not yet freed.
unsafe fn inst<'a>(c: *mut c_void) -> Option<&'a mut Instance> {
    // SAFETY: see the function contract.
    unsafe { (c as *mut Instance).as_mut() }
}

/// Slices from (pointer, length), empty for a zero length (the pointer may then be null).
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the importer passes arrays of n elements (FMI contract).
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the importer passes arrays of n elements (FMI contract).
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI contract for `c`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(c: *mut c_void, _on: c_int, _n: usize, _cats: *const *const c_char) -> Fmi2Status {
    // SAFETY: FMI contract for `c`.
    guard(|| if unsafe { inst(c) }.is_some() { OK } else { ERROR })
}

/// # Safety
/// FMI 2.0 contract: strings are null or NUL-terminated, `functions` is null or valid for the instance's life.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    _resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    _logging_on: c_int,
) -> *mut c_void {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI contract (see above).
        let cb = unsafe { functions.as_ref() };
        let name = if instance_name.is_null() {
            CString::from(c"navecu_plant")
        } else {
            // SAFETY: NUL-terminated by contract.
            CString::from(unsafe { CStr::from_ptr(instance_name) })
        };
        let params = vars::default_params();
        let inst = Instance {
            name,
            logger: cb.and_then(|c| c.logger),
            env: cb.map_or(std::ptr::null_mut(), |c| c.component_environment),
            params,
            plant: Plant::new(params, 0.0),
            start_s: 0.0,
            phase: Phase::Instantiated,
            faulted: false,
        };
        let given = if guid.is_null() {
            String::new()
        } else {
            // SAFETY: NUL-terminated by contract.
            unsafe { CStr::from_ptr(guid) }.to_string_lossy().into_owned()
        };
        if given != GUID {
            inst.log(ERROR, &format!("fmi2Instantiate: GUID {given:?} does not match this FMU's {GUID}"));
            return std::ptr::null_mut();
        }
        if fmu_type != CO_SIMULATION {
            inst.log(ERROR, "fmi2Instantiate: this FMU supports co-simulation only");
            return std::ptr::null_mut();
        }
        Box::into_raw(Box::new(inst)) as *mut c_void
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is null or an instance from `fmi2Instantiate`, freed once.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if !c.is_null() {
            // SAFETY: created by Box::into_raw in fmi2Instantiate.
            drop(unsafe { Box::from_raw(c as *mut Instance) });
        }
    }));
}

/// # Safety
/// FMI contract for `c`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tol_defined: c_int,
    _tol: f64,
    start: f64,
    _stop_defined: c_int,
    _stop: f64,
) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        if i.phase != Phase::Instantiated {
            return i.fail(ERROR, "fmi2SetupExperiment: only allowed after fmi2Instantiate");
        }
        if !start.is_finite() {
            return i.fail(ERROR, "fmi2SetupExperiment: start time not finite");
        }
        i.start_s = start;
        OK
    })
}

/// # Safety
/// FMI contract for `c`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        if i.phase != Phase::Instantiated {
            return i.fail(ERROR, "fmi2EnterInitializationMode: wrong state");
        }
        i.phase = Phase::Initialisation;
        i.plant = Plant::new(i.params, i.start_s);
        OK
    })
}

/// # Safety
/// FMI contract for `c`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        if i.phase != Phase::Initialisation {
            return i.fail(ERROR, "fmi2ExitInitializationMode: not in initialization mode");
        }
        let p = i.params;
        if !(p.wheelbase_m > 0.0 && p.wheelbase_m.is_finite() && p.track_m >= 0.0 && p.track_m.is_finite()) {
            return i.fail(ERROR, &format!("parameters: wheelbase_m {} / track_m {} invalid", p.wheelbase_m, p.track_m));
        }
        if !(0..N_PROFILES).contains(&p.profile) {
            return i.fail(ERROR, &format!("parameter profile = {} unknown (0..{N_PROFILES})", p.profile));
        }
        if !(p.lat0_deg.abs() < 89.0 && p.lon0_deg.is_finite() && p.alt0_m.is_finite()) {
            return i.fail(ERROR, "parameters: lat0_deg/lon0_deg/alt0_m invalid");
        }
        i.plant = Plant::new(p, i.start_s);
        i.phase = Phase::StepMode;
        OK
    })
}

/// # Safety
/// FMI contract for `c`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        i.phase = Phase::Terminated;
        OK
    })
}

/// # Safety
/// FMI contract for `c`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        i.params = vars::default_params();
        i.plant = Plant::new(i.params, 0.0);
        i.start_s = 0.0;
        i.faulted = false;
        i.phase = Phase::Instantiated;
        OK
    })
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut f64) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        // SAFETY: FMI contract.
        let (Some(vr), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) }) else {
            return i.fail(ERROR, "fmi2GetReal: null array");
        };
        let o = i.plant.outputs();
        for (r, v) in vr.iter().zip(out.iter_mut()) {
            match vars::real_output(&o, *r).or_else(|| vars::real_param(&i.params, *r)) {
                Some(x) => *v = x,
                None => return i.fail(ERROR, &format!("fmi2GetReal: unknown value reference {r}")),
            }
        }
        OK
    })
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const f64) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        // SAFETY: FMI contract.
        let (Some(vr), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) }) else {
            return i.fail(ERROR, "fmi2SetReal: null array");
        };
        if !matches!(i.phase, Phase::Instantiated | Phase::Initialisation) {
            return i.fail(ERROR, "fmi2SetReal: parameters are fixed after initialization");
        }
        for (r, v) in vr.iter().zip(vals) {
            if !vars::set_real_param(&mut i.params, *r, *v) {
                return i.fail(ERROR, &format!("fmi2SetReal: value reference {r} is not a Real parameter"));
            }
        }
        OK
    })
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut c_int) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        // SAFETY: FMI contract.
        let (Some(vr), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) }) else {
            return i.fail(ERROR, "fmi2GetInteger: null array");
        };
        for (r, v) in vr.iter().zip(out.iter_mut()) {
            match vars::integer_param(&i.params, *r) {
                Some(x) => *v = x,
                None => return i.fail(ERROR, &format!("fmi2GetInteger: unknown value reference {r}")),
            }
        }
        OK
    })
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const c_int) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        // SAFETY: FMI contract.
        let (Some(vr), Some(vals)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) }) else {
            return i.fail(ERROR, "fmi2SetInteger: null array");
        };
        if !matches!(i.phase, Phase::Instantiated | Phase::Initialisation) {
            return i.fail(ERROR, "fmi2SetInteger: parameters are fixed after initialization");
        }
        for (r, v) in vr.iter().zip(vals) {
            if !vars::set_integer_param(&mut i.params, *r, *v) {
                return i.fail(ERROR, &format!("fmi2SetInteger: value reference {r} is not an Integer parameter"));
            }
        }
        OK
    })
}

/// No Boolean or String variables: any non-empty request is an error.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetBoolean(_c: *mut c_void, _vr: *const c_uint, nvr: usize, _v: *mut c_int) -> Fmi2Status {
    if nvr == 0 { OK } else { ERROR }
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetBoolean(_c: *mut c_void, _vr: *const c_uint, nvr: usize, _v: *const c_int) -> Fmi2Status {
    if nvr == 0 { OK } else { ERROR }
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetString(_c: *mut c_void, _vr: *const c_uint, nvr: usize, _v: *mut *const c_char) -> Fmi2Status {
    if nvr == 0 { OK } else { ERROR }
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetString(_c: *mut c_void, _vr: *const c_uint, nvr: usize, _v: *const *const c_char) -> Fmi2Status {
    if nvr == 0 { OK } else { ERROR }
}

/// FMU state and derivatives are not supported (canGetAndSetFMUstate = false): always fmi2Error.
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetFMUstate(_c: *mut c_void, _s: *mut *mut c_void) -> Fmi2Status {
    ERROR
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetFMUstate(_c: *mut c_void, _s: *mut c_void) -> Fmi2Status {
    ERROR
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2FreeFMUstate(_c: *mut c_void, _s: *mut *mut c_void) -> Fmi2Status {
    ERROR
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializedFMUstateSize(_c: *mut c_void, _s: *mut c_void, _n: *mut usize) -> Fmi2Status {
    ERROR
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SerializeFMUstate(_c: *mut c_void, _s: *mut c_void, _b: *mut c_char, _n: usize) -> Fmi2Status {
    ERROR
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2DeSerializeFMUstate(_c: *mut c_void, _b: *const c_char, _n: usize, _s: *mut *mut c_void) -> Fmi2Status {
    ERROR
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetDirectionalDerivative(
    _c: *mut c_void,
    _u: *const c_uint,
    _nu: usize,
    _k: *const c_uint,
    _nk: usize,
    _dk: *const f64,
    _du: *mut f64,
) -> Fmi2Status {
    ERROR
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2SetRealInputDerivatives(
    _c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _o: *const c_int,
    _v: *const f64,
) -> Fmi2Status {
    if nvr == 0 { OK } else { ERROR }
}
#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    _c: *mut c_void,
    _vr: *const c_uint,
    nvr: usize,
    _o: *const c_int,
    _v: *mut f64,
) -> Fmi2Status {
    if nvr == 0 { OK } else { ERROR }
}

/// # Safety
/// FMI contract for `c`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_prior: c_int) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let Some(i) = (unsafe { inst(c) }) else { return ERROR };
        if i.phase != Phase::StepMode {
            return i.fail(ERROR, "fmi2DoStep: not in step mode");
        }
        if !(h > 0.0 && h.is_finite()) {
            return i.fail(ERROR, &format!("fmi2DoStep: step size {h} must be positive"));
        }
        let now = i.plant.state.t_s;
        if (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return i.fail(ERROR, &format!("fmi2DoStep: communication point {t} differs from the FMU time {now}"));
        }
        let p = i.params;
        if p.fault_kind != 0 && p.fault_time_s >= 0.0 && t + h > p.fault_time_s && !i.faulted {
            i.faulted = true;
            let status = if p.fault_kind == 1 { DISCARD } else { ERROR };
            return i.fail(status, &format!("fault injected at t = {t} (fault_kind = {})", p.fault_kind));
        }
        i.plant.step(h);
        OK
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2CancelStep(_c: *mut c_void) -> Fmi2Status {
    ERROR
}

/// # Safety
/// FMI contract for `c`, `value` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, value: *mut Fmi2Status) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let (Some(_), false) = (unsafe { inst(c) }, value.is_null()) else { return ERROR };
        // SAFETY: checked non-null.
        unsafe { *value = OK };
        DISCARD
    })
}

/// # Safety
/// FMI contract for `c`, `value` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let (Some(i), false) = (unsafe { inst(c) }, value.is_null()) else { return ERROR };
        if kind == 2 {
            // fmi2LastSuccessfulTime
            // SAFETY: checked non-null.
            unsafe { *value = i.plant.state.t_s };
            OK
        } else {
            DISCARD
        }
    })
}

/// # Safety
/// FMI contract for `c`, `value` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(_c: *mut c_void, _kind: c_int, _value: *mut c_int) -> Fmi2Status {
    DISCARD
}

/// # Safety
/// FMI contract for `c`, `value` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Fmi2Status {
    guard(|| {
        // SAFETY: FMI contract.
        let (Some(i), false) = (unsafe { inst(c) }, value.is_null()) else { return ERROR };
        if kind == 3 {
            // fmi2Terminated
            // SAFETY: checked non-null.
            unsafe { *value = c_int::from(i.phase == Phase::Terminated) };
            OK
        } else {
            DISCARD
        }
    })
}

/// # Safety
/// FMI contract for `c`, `value` valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(_c: *mut c_void, _kind: c_int, _value: *mut *const c_char) -> Fmi2Status {
    DISCARD
}

/// Keeps the WARNING constant referenced (it is part of the status enum).
pub const STATUS_NAMES: [(&str, Fmi2Status); 5] =
    [("fmi2OK", OK), ("fmi2Warning", WARNING), ("fmi2Discard", DISCARD), ("fmi2Error", ERROR), ("fmi2Fatal", FATAL)];
