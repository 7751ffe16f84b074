//! The FMI 2.0 co-simulation C API over a [`Slave`], and [`export_fmi2!`](crate::export_fmi2) that
//! exports its symbols from an FMU crate.
//!
//! Signatures follow the FMI 2.0 standard (fmi2FunctionTypes.h): fmi2Component = void*,
//! fmi2ValueReference = unsigned int, fmi2Real = double, fmi2Integer = fmi2Boolean = int. Every function
//! runs inside `catch_unwind` ([`instance::with`]); a panic is logged and returns fmi2Error.
//! Boolean values are fmi2Boolean (int: 0 false, anything else true; the FMU returns 0 or 1), String
//! values `const char*`: an fmi2GetString text is owned by the instance and valid until the next
//! String get, a set text is copied. Not supported (fmi2Error): FMU state, directional and input
//! derivatives, cancelStep.
#![allow(unsafe_code)]

use crate::instance::{self, Instance, Sink, Status, slice, slice_mut};
use crate::vars::{Kind, Value};
use crate::slave::Slave;
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Debug)]
pub struct CallbackFunctions {
    pub logger: instance::Fmi2Logger,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    pub component_environment: *mut c_void,
}

/// # Safety
/// FMI 2.0 contract: strings are null or NUL-terminated, `functions` is null or valid for the instance's life.
pub unsafe fn instantiate<T: Slave>(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    functions: *const CallbackFunctions,
) -> *mut c_void {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: FMI contract.
        let cb = unsafe { functions.as_ref() };
        let sink = Sink::Fmi2 {
            f: cb.and_then(|c| c.logger),
            env: cb.map_or(std::ptr::null_mut(), |c| c.component_environment),
        };
        let name = if instance_name.is_null() {
            CString::new(T::INFO.model_identifier).unwrap_or_default()
        } else {
            // SAFETY: NUL-terminated by contract.
            CString::from(unsafe { CStr::from_ptr(instance_name) })
        };
        if fmu_type != CO_SIMULATION {
            Instance::<T>::new(name, sink).log(Status::Error, "fmi2Instantiate: this FMU supports co-simulation only");
            return std::ptr::null_mut();
        }
        let token = if guid.is_null() {
            String::new()
        } else {
            // SAFETY: NUL-terminated by contract.
            unsafe { CStr::from_ptr(guid) }.to_string_lossy().into_owned()
        };
        instance::create::<T>(name, sink, &token)
    }))
    .unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// FMI contract for `c`.
pub unsafe fn setup_experiment<T: Slave>(c: *mut c_void, start: f64) -> c_int {
    // SAFETY: FMI contract.
    unsafe { instance::with::<T>(c, "fmi2SetupExperiment", |i| i.setup(start)) }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_real<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut f64) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2GetReal", |i| match (slice(vr, nvr), slice_mut(value, nvr)) {
            (Some(v), Some(o)) => i.get_reals("fmi2GetReal", v, o, None),
            _ => i.fail(Status::Error, "fmi2GetReal: null array"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_real<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const f64) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2SetReal", |i| match (slice(vr, nvr), slice(value, nvr)) {
            (Some(v), Some(x)) => i.set_reals("fmi2SetReal", v, x),
            _ => i.fail(Status::Error, "fmi2SetReal: null array"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_integer<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut c_int) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2GetInteger", |i| match (slice(vr, nvr), slice_mut(value, nvr)) {
            (Some(v), Some(o)) => i.get_integers("fmi2GetInteger", v, o),
            _ => i.fail(Status::Error, "fmi2GetInteger: null array"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_integer<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const c_int) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2SetInteger", |i| match (slice(vr, nvr), slice(value, nvr)) {
            (Some(v), Some(x)) => i.set_integers("fmi2SetInteger", v, x),
            _ => i.fail(Status::Error, "fmi2SetInteger: null array"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_boolean<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut c_int) -> c_int {
    let conv = |v: Value<'_>| if let Value::Bool(b) = v { Some(c_int::from(b)) } else { None };
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2GetBoolean", |i| match (slice(vr, nvr), slice_mut(value, nvr)) {
            (Some(v), Some(o)) => i.get_values("fmi2GetBoolean", Kind::Boolean, v, o, conv),
            _ => i.fail(Status::Error, "fmi2GetBoolean: null array"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_boolean<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const c_int) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2SetBoolean", |i| match (slice(vr, nvr), slice(value, nvr)) {
            (Some(v), Some(x)) => {
                let values: Vec<Value<'_>> = x.iter().map(|&b| Value::Bool(b != 0)).collect();
                i.set_values("fmi2SetBoolean", Kind::Boolean, v, &values)
            }
            _ => i.fail(Status::Error, "fmi2SetBoolean: null array"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_string<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *mut *const c_char) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2GetString", |i| match (slice(vr, nvr), slice_mut(value, nvr)) {
            (Some(v), Some(o)) => i.get_strings("fmi2GetString", v, o),
            _ => i.fail(Status::Error, "fmi2GetString: null array"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` and `value` hold `nvr` elements, each text NUL-terminated.
pub unsafe fn set_string<T: Slave>(c: *mut c_void, vr: *const c_uint, nvr: usize, value: *const *const c_char) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2SetString", |i| match (slice(vr, nvr), slice(value, nvr)) {
            (Some(v), Some(x)) => instance::set_texts(i, "fmi2SetString", v, x),
            _ => i.fail(Status::Error, "fmi2SetString: null array"),
        })
    }
}

/// # Safety
/// FMI contract for `c`, `value` valid.
pub unsafe fn get_real_status<T: Slave>(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2GetRealStatus", |i| {
            if kind == 2 && !value.is_null() {
                // fmi2LastSuccessfulTime
                // SAFETY: checked non-null.
                *value = i.t_s;
                Status::Ok
            } else {
                Status::Discard
            }
        })
    }
}

/// # Safety
/// FMI contract for `c`, `value` valid.
pub unsafe fn get_boolean_status<T: Slave>(c: *mut c_void, kind: c_int, value: *mut c_int) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi2GetBooleanStatus", |i| {
            if kind == 3 && !value.is_null() {
                // fmi2Terminated
                // SAFETY: checked non-null.
                *value = c_int::from(i.phase == instance::Phase::Terminated);
                Status::Ok
            } else {
                Status::Discard
            }
        })
    }
}

/// Exports the FMI 2.0 co-simulation functions of `$t: Slave` (use once per cdylib, in a module that
/// allows `unsafe_code`).
#[macro_export]
macro_rules! export_fmi2 {
    ($t:ty) => {
        /// The FMI 2.0 symbols (exported whatever the module's visibility: `no_mangle`).
        pub mod fmi2_api {
        #![allow(missing_docs, clippy::missing_safety_doc)]
        use super::*;
        use ::std::ffi::{c_char, c_int, c_uint, c_void};
        use $crate::instance::{Status as S, with as fmi_with};

        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
            c"default".as_ptr()
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const c_char {
            c"2.0".as_ptr()
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(c: *mut c_void, _on: c_int, _n: usize, _cats: *const *const c_char) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi2SetDebugLogging", |_| S::Ok) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            name: *const c_char,
            fmu_type: c_int,
            guid: *const c_char,
            _resources: *const c_char,
            functions: *const $crate::fmi2::CallbackFunctions,
            _visible: c_int,
            _logging_on: c_int,
        ) -> *mut c_void {
            unsafe { $crate::fmi2::instantiate::<$t>(name, fmu_type, guid, functions) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
            unsafe { $crate::instance::destroy::<$t>(c) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(c: *mut c_void, _td: c_int, _tol: f64, start: f64, _sd: c_int, _stop: f64) -> c_int {
            unsafe { $crate::fmi2::setup_experiment::<$t>(c, start) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi2EnterInitializationMode", |i| i.enter_initialization()) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi2ExitInitializationMode", |i| i.exit_initialization()) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi2Terminate", |i| i.terminate()) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi2Reset", |i| i.reset()) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetReal(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut f64) -> c_int {
            unsafe { $crate::fmi2::get_real::<$t>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetReal(c: *mut c_void, vr: *const c_uint, n: usize, v: *const f64) -> c_int {
            unsafe { $crate::fmi2::set_real::<$t>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetInteger(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut c_int) -> c_int {
            unsafe { $crate::fmi2::get_integer::<$t>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetInteger(c: *mut c_void, vr: *const c_uint, n: usize, v: *const c_int) -> c_int {
            unsafe { $crate::fmi2::set_integer::<$t>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut c_int) -> c_int {
            unsafe { $crate::fmi2::get_boolean::<$t>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: *const c_uint, n: usize, v: *const c_int) -> c_int {
            unsafe { $crate::fmi2::set_boolean::<$t>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetString(c: *mut c_void, vr: *const c_uint, n: usize, v: *mut *const c_char) -> c_int {
            unsafe { $crate::fmi2::get_string::<$t>(c, vr, n, v) }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetString(c: *mut c_void, vr: *const c_uint, n: usize, v: *const *const c_char) -> c_int {
            unsafe { $crate::fmi2::set_string::<$t>(c, vr, n, v) }
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetFMUstate(_c: *mut c_void, _s: *mut *mut c_void) -> c_int {
            S::Error as c_int
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2SetFMUstate(_c: *mut c_void, _s: *mut c_void) -> c_int {
            S::Error as c_int
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2FreeFMUstate(_c: *mut c_void, _s: *mut *mut c_void) -> c_int {
            S::Error as c_int
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2SerializedFMUstateSize(_c: *mut c_void, _s: *mut c_void, _n: *mut usize) -> c_int {
            S::Error as c_int
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2SerializeFMUstate(_c: *mut c_void, _s: *mut c_void, _b: *mut c_char, _n: usize) -> c_int {
            S::Error as c_int
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2DeSerializeFMUstate(_c: *mut c_void, _b: *const c_char, _n: usize, _s: *mut *mut c_void) -> c_int {
            S::Error as c_int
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
        ) -> c_int {
            S::Error as c_int
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2SetRealInputDerivatives(_c: *mut c_void, _vr: *const c_uint, n: usize, _o: *const c_int, _v: *const f64) -> c_int {
            if n == 0 { S::Ok as c_int } else { S::Error as c_int }
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetRealOutputDerivatives(_c: *mut c_void, _vr: *const c_uint, n: usize, _o: *const c_int, _v: *mut f64) -> c_int {
            if n == 0 { S::Ok as c_int } else { S::Error as c_int }
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_prior: c_int) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi2DoStep", |i| i.do_step(t, h)) }
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2CancelStep(_c: *mut c_void) -> c_int {
            S::Error as c_int
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStatus(_c: *mut c_void, _kind: c_int, _v: *mut c_int) -> c_int {
            S::Discard as c_int
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, v: *mut f64) -> c_int {
            unsafe { $crate::fmi2::get_real_status::<$t>(c, kind, v) }
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetIntegerStatus(_c: *mut c_void, _kind: c_int, _v: *mut c_int) -> c_int {
            S::Discard as c_int
        }
        /// # Safety
        /// FMI contract.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, v: *mut c_int) -> c_int {
            unsafe { $crate::fmi2::get_boolean_status::<$t>(c, kind, v) }
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetStringStatus(_c: *mut c_void, _kind: c_int, _v: *mut *const c_char) -> c_int {
            S::Discard as c_int
        }
        }
    };
}
