//! The FMI 3.0 co-simulation C API over a [`Slave`], and [`export_fmi3!`](crate::export_fmi3).
//!
//! Signatures follow the FMI 3.0 standard (fmi3FunctionTypes.h): fmi3Instance = void*,
//! fmi3ValueReference = uint32_t, fmi3Float64 = double, fmi3Int32 = int32_t, fmi3Boolean = bool,
//! status = int. Real variables are Float64, Integer ones Int32; `time` ([`crate::xml::TIME_VR`]) is
//! readable. Every function runs inside `catch_unwind`; a panic is logged and returns fmi3Error.
//! Importers (FMPy) resolve every FMI 3.0 symbol, so all are exported; the ones this co-simulation-only
//! FMU does not support (model exchange, scheduled execution, clocks, FMU state, derivatives, other
//! integer widths, Boolean/String/Binary values) return fmi3Error, or fmi3OK for an empty request.
#![allow(unsafe_code)]

use crate::instance::{self, Sink, Status, slice, slice_mut};
use crate::slave::Slave;
use crate::xml::TIME_VR;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// # Safety
/// FMI 3.0 contract: strings null or NUL-terminated; `env` and `log` valid for the instance's life.
pub unsafe fn instantiate_cs<T: Slave>(
    instance_name: *const c_char,
    token: *const c_char,
    env: *mut c_void,
    log: instance::Fmi3Logger,
) -> *mut c_void {
    catch_unwind(AssertUnwindSafe(|| {
        let sink = Sink::Fmi3 { f: log, env };
        let name = if instance_name.is_null() {
            CString::new(T::INFO.model_identifier).unwrap_or_default()
        } else {
            // SAFETY: NUL-terminated by contract.
            CString::from(unsafe { CStr::from_ptr(instance_name) })
        };
        let token = if token.is_null() {
            String::new()
        } else {
            // SAFETY: NUL-terminated by contract.
            unsafe { CStr::from_ptr(token) }.to_string_lossy().into_owned()
        };
        instance::create::<T>(name, sink, &token)
    }))
    .unwrap_or(std::ptr::null_mut())
}

/// fmi3EnterInitializationMode: the start time is given here in FMI 3.0.
///
/// # Safety
/// FMI contract for `c`.
pub unsafe fn enter_initialization<T: Slave>(c: *mut c_void, start: f64) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3EnterInitializationMode", |i| match i.setup(start) {
            Status::Ok => i.enter_initialization(),
            s => s,
        })
    }
}

/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv` (= nvr for scalars).
pub unsafe fn get_float64<T: Slave>(c: *mut c_void, vr: *const u32, nvr: usize, value: *mut f64, nv: usize) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3GetFloat64", |i| match (slice(vr, nvr), slice_mut(value, nv)) {
            (Some(v), Some(o)) if nv == nvr => i.get_reals("fmi3GetFloat64", v, o, Some(TIME_VR)),
            _ => i.fail(Status::Error, "fmi3GetFloat64: null array or nValues != nValueReferences"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv`.
pub unsafe fn set_float64<T: Slave>(c: *mut c_void, vr: *const u32, nvr: usize, value: *const f64, nv: usize) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3SetFloat64", |i| match (slice(vr, nvr), slice(value, nv)) {
            (Some(v), Some(x)) if nv == nvr => i.set_reals("fmi3SetFloat64", v, x),
            _ => i.fail(Status::Error, "fmi3SetFloat64: null array or nValues != nValueReferences"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv`.
pub unsafe fn get_int32<T: Slave>(c: *mut c_void, vr: *const u32, nvr: usize, value: *mut i32, nv: usize) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3GetInt32", |i| match (slice(vr, nvr), slice_mut(value, nv)) {
            (Some(v), Some(o)) if nv == nvr => i.get_integers("fmi3GetInt32", v, o),
            _ => i.fail(Status::Error, "fmi3GetInt32: null array or nValues != nValueReferences"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv`.
pub unsafe fn set_int32<T: Slave>(c: *mut c_void, vr: *const u32, nvr: usize, value: *const i32, nv: usize) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3SetInt32", |i| match (slice(vr, nvr), slice(value, nv)) {
            (Some(v), Some(x)) if nv == nvr => i.set_integers("fmi3SetInt32", v, x),
            _ => i.fail(Status::Error, "fmi3SetInt32: null array or nValues != nValueReferences"),
        })
    }
}

/// fmi3DoStep; the out-parameters (each may be null) say: no event handling, no termination, no early
/// return, and the last successful time.
///
/// # Safety
/// FMI contract for `c`; each out pointer null or valid.
pub unsafe fn do_step<T: Slave>(
    c: *mut c_void,
    t: f64,
    h: f64,
    event: *mut bool,
    terminate: *mut bool,
    early: *mut bool,
    last: *mut f64,
) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3DoStep", |i| {
            let s = i.do_step(t, h);
            // SAFETY: each pointer is null or valid (FMI contract).
            if let Some(p) = event.as_mut() {
                *p = false;
            }
            if let Some(p) = terminate.as_mut() {
                *p = s >= Status::Error;
            }
            if let Some(p) = early.as_mut() {
                *p = false;
            }
            if let Some(p) = last.as_mut() {
                *p = i.t_s;
            }
            s
        })
    }
}

/// Defines exported functions that only return a fixed status (unsupported features), with the
/// standard's argument list (pointers as `*mut c_void`, sizes as `usize`).
#[macro_export]
#[doc(hidden)]
macro_rules! fmi3_unsupported {
    ($status:expr; $($name:ident($($arg:ident: $ty:ty),*);)*) => {
        $(
            #[unsafe(no_mangle)]
            pub extern "C" fn $name($($arg: $ty),*) -> ::std::ffi::c_int {
                $(let _ = $arg;)*
                $status as ::std::ffi::c_int
            }
        )*
    };
}

/// Defines exported value getters/setters of types this FMU has no variables of: fmi3OK for an empty
/// request, fmi3Error otherwise.
#[macro_export]
#[doc(hidden)]
macro_rules! fmi3_empty_ok {
    ($($name:ident),*) => {
        $(
            #[unsafe(no_mangle)]
            pub extern "C" fn $name(
                _c: *mut ::std::ffi::c_void,
                _vr: *mut ::std::ffi::c_void,
                n: usize,
                _v: *mut ::std::ffi::c_void,
                _nv: usize,
            ) -> ::std::ffi::c_int {
                if n == 0 { 0 } else { 3 }
            }
        )*
    };
}

/// Exports the FMI 3.0 co-simulation functions of `$t: Slave` (use once per cdylib, in a module that
/// allows `unsafe_code`).
#[macro_export]
macro_rules! export_fmi3 {
    ($t:ty) => {
        /// The FMI 3.0 symbols (exported whatever the module's visibility: `no_mangle`).
        pub mod fmi3_api {
        #![allow(missing_docs, clippy::missing_safety_doc, clippy::too_many_arguments)]
        use super::*;
        use ::std::ffi::{c_char, c_int, c_void};
        use $crate::instance::{Status as S, with as fmi_with};
        type P = *mut c_void;

        #[unsafe(no_mangle)]
        pub extern "C" fn fmi3GetVersion() -> *const c_char {
            c"3.0".as_ptr()
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetDebugLogging(c: P, _on: bool, _n: usize, _cats: *const *const c_char) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi3SetDebugLogging", |_| S::Ok) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
            name: *const c_char,
            token: *const c_char,
            _resources: *const c_char,
            _visible: bool,
            _logging_on: bool,
            _event_mode_used: bool,
            _early_return_allowed: bool,
            _required: *const u32,
            _n_required: usize,
            env: P,
            log: $crate::instance::Fmi3Logger,
            _intermediate_update: P,
        ) -> P {
            unsafe { $crate::fmi3::instantiate_cs::<$t>(name, token, env, log) }
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi3InstantiateModelExchange(_n: *const c_char, _t: *const c_char, _r: *const c_char, _v: bool, _l: bool, _e: P, _log: P) -> P {
            ::std::ptr::null_mut()
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi3InstantiateScheduledExecution(_n: *const c_char, _t: *const c_char, _r: *const c_char, _v: bool, _l: bool, _e: P, _log: P, _cu: P, _lp: P, _up: P) -> P {
            ::std::ptr::null_mut()
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeInstance(c: P) {
            unsafe { $crate::instance::destroy::<$t>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(c: P, _td: bool, _tol: f64, start: f64, _sd: bool, _stop: f64) -> c_int {
            unsafe { $crate::fmi3::enter_initialization::<$t>(c, start) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(c: P) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi3ExitInitializationMode", |i| i.exit_initialization()) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Terminate(c: P) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi3Terminate", |i| i.terminate()) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Reset(c: P) -> c_int {
            unsafe { fmi_with::<$t>(c, "fmi3Reset", |i| i.reset()) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFloat64(c: P, vr: *const u32, nvr: usize, v: *mut f64, nv: usize) -> c_int {
            unsafe { $crate::fmi3::get_float64::<$t>(c, vr, nvr, v, nv) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFloat64(c: P, vr: *const u32, nvr: usize, v: *const f64, nv: usize) -> c_int {
            unsafe { $crate::fmi3::set_float64::<$t>(c, vr, nvr, v, nv) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt32(c: P, vr: *const u32, nvr: usize, v: *mut i32, nv: usize) -> c_int {
            unsafe { $crate::fmi3::get_int32::<$t>(c, vr, nvr, v, nv) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt32(c: P, vr: *const u32, nvr: usize, v: *const i32, nv: usize) -> c_int {
            unsafe { $crate::fmi3::set_int32::<$t>(c, vr, nvr, v, nv) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DoStep(c: P, t: f64, h: f64, _no_prior: bool, event: *mut bool, term: *mut bool, early: *mut bool, last: *mut f64) -> c_int {
            unsafe { $crate::fmi3::do_step::<$t>(c, t, h, event, term, early, last) }
        }
        // Other value types: no such variables; an empty request is fine.
        $crate::fmi3_unsupported! { S::Ok;
            fmi3GetFloat32(c: P, vr: P, n: usize, v: P, nv: usize);
            fmi3SetFloat32(c: P, vr: P, n: usize, v: P, nv: usize);
        }
        $crate::fmi3_empty_ok!(fmi3GetInt8, fmi3GetUInt8, fmi3GetInt16, fmi3GetUInt16, fmi3GetUInt32, fmi3GetInt64, fmi3GetUInt64,
            fmi3GetBoolean, fmi3GetString, fmi3SetInt8, fmi3SetUInt8, fmi3SetInt16, fmi3SetUInt16, fmi3SetUInt32,
            fmi3SetInt64, fmi3SetUInt64, fmi3SetBoolean, fmi3SetString);
        $crate::fmi3_unsupported! { S::Error;
            fmi3GetBinary(c: P, vr: P, n: usize, sizes: P, v: P, nv: usize);
            fmi3SetBinary(c: P, vr: P, n: usize, sizes: P, v: P, nv: usize);
            fmi3GetClock(c: P, vr: P, n: usize, v: P);
            fmi3SetClock(c: P, vr: P, n: usize, v: P);
            fmi3GetNumberOfVariableDependencies(c: P, vr: u32, n: P);
            fmi3GetVariableDependencies(c: P, d: u32, ei: P, ind: P, eii: P, kinds: P, n: usize);
            fmi3GetFMUState(c: P, s: P);
            fmi3SetFMUState(c: P, s: P);
            fmi3FreeFMUState(c: P, s: P);
            fmi3SerializedFMUStateSize(c: P, s: P, n: P);
            fmi3SerializeFMUState(c: P, s: P, b: P, n: usize);
            fmi3DeserializeFMUState(c: P, b: P, n: usize, s: P);
            fmi3GetDirectionalDerivative(c: P, u: P, nu: usize, k: P, nk: usize, s: P, ns: usize, o: P, no: usize);
            fmi3GetAdjointDerivative(c: P, u: P, nu: usize, k: P, nk: usize, s: P, ns: usize, o: P, no: usize);
            fmi3EnterConfigurationMode(c: P);
            fmi3ExitConfigurationMode(c: P);
            fmi3GetIntervalDecimal(c: P, vr: P, n: usize, iv: P, q: P);
            fmi3GetIntervalFraction(c: P, vr: P, n: usize, co: P, r: P, q: P);
            fmi3GetShiftDecimal(c: P, vr: P, n: usize, s: P);
            fmi3GetShiftFraction(c: P, vr: P, n: usize, co: P, r: P);
            fmi3SetIntervalDecimal(c: P, vr: P, n: usize, iv: P);
            fmi3SetIntervalFraction(c: P, vr: P, n: usize, co: P, r: P);
            fmi3SetShiftDecimal(c: P, vr: P, n: usize, s: P);
            fmi3SetShiftFraction(c: P, vr: P, n: usize, co: P, r: P);
            fmi3EvaluateDiscreteStates(c: P);
            fmi3UpdateDiscreteStates(c: P, a: P, b: P, d: P, e: P, f: P, g: P);
            fmi3EnterEventMode(c: P);
            fmi3EnterContinuousTimeMode(c: P);
            fmi3CompletedIntegratorStep(c: P, np: bool, e: P, t: P);
            fmi3SetTime(c: P, t: f64);
            fmi3SetContinuousStates(c: P, x: P, n: usize);
            fmi3GetContinuousStateDerivatives(c: P, x: P, n: usize);
            fmi3GetEventIndicators(c: P, x: P, n: usize);
            fmi3GetContinuousStates(c: P, x: P, n: usize);
            fmi3GetNominalsOfContinuousStates(c: P, x: P, n: usize);
            fmi3GetNumberOfEventIndicators(c: P, n: P);
            fmi3GetNumberOfContinuousStates(c: P, n: P);
            fmi3EnterStepMode(c: P);
            fmi3GetOutputDerivatives(c: P, vr: P, n: usize, o: P, v: P, nv: usize);
            fmi3ActivateModelPartition(c: P, clock: u32, t: f64);
        }
        }
    };
}
