//! The FMI 3.0 co-simulation C API over a [`Slave`], and [`export_fmi3!`](crate::export_fmi3).
//!
//! Signatures follow the FMI 3.0 standard (fmi3FunctionTypes.h): fmi3Instance = void*,
//! fmi3ValueReference = uint32_t, fmi3Float64 = double, fmi3Int32 = int32_t, fmi3Boolean = bool,
//! status = int. Real variables are Float64, Integer ones Int32; Float32, Int8..UInt64 use the C types
//! of the same width, fmi3Boolean = bool, fmi3String = const char* (a get text is owned by the
//! instance until the next String get, a set text is copied); `time` ([`crate::xml::TIME_VR`]) is
//! readable. Every function runs inside `catch_unwind`; a panic is logged and returns fmi3Error.
//! Importers (FMPy) resolve every FMI 3.0 symbol, so all are exported; the ones this co-simulation-only
//! FMU does not support (model exchange, scheduled execution, clocks, FMU state, derivatives, Binary
//! values) return fmi3Error.
#![allow(unsafe_code)]

use crate::instance::{self, Sink, Status, slice, slice_mut};
use crate::slave::Slave;
use crate::vars::{Kind, Value};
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

/// The C value of a Float32 variable.
pub fn to_f32(v: Value<'_>) -> Option<f32> {
    if let Value::Float32(x) = v { Some(x) } else { None }
}
/// The C value of an integer variable of type `X`: None when the model's value is out of its range.
pub fn to_int<X: TryFrom<i64> + TryFrom<u64>>(v: Value<'_>) -> Option<X> {
    match v {
        Value::Int(i) => X::try_from(i).ok(),
        Value::UInt(u) => X::try_from(u).ok(),
        _ => None,
    }
}
/// The C value of a Boolean variable.
pub fn to_bool(v: Value<'_>) -> Option<bool> {
    if let Value::Bool(b) = v { Some(b) } else { None }
}
/// A Float32 from the importer.
pub fn from_f32(x: f32) -> Value<'static> {
    Value::Float32(x)
}
/// A signed integer from the importer.
pub fn from_signed<X: Into<i64>>(x: X) -> Value<'static> {
    Value::Int(x.into())
}
/// An unsigned integer from the importer.
pub fn from_unsigned<X: Into<u64>>(x: X) -> Value<'static> {
    Value::UInt(x.into())
}
/// A Boolean from the importer.
pub fn from_bool(x: bool) -> Value<'static> {
    Value::Bool(x)
}

/// fmi3Get<Type> of a scalar type other than Float64/Int32/String.
///
/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv` (= nvr for scalars).
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_typed<T: Slave, X>(
    c: *mut c_void,
    function: &'static str,
    kind: Kind,
    vr: *const u32,
    nvr: usize,
    value: *mut X,
    nv: usize,
    conv: fn(Value<'_>) -> Option<X>,
) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, function, |i| match (slice(vr, nvr), slice_mut(value, nv)) {
            (Some(v), Some(o)) if nv == nvr => i.get_values(function, kind, v, o, conv),
            _ => i.fail(Status::Error, &format!("{function}: null array or nValues != nValueReferences")),
        })
    }
}

/// fmi3Set<Type> of a scalar type other than Float64/Int32/String.
///
/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn set_typed<T: Slave, X: Copy>(
    c: *mut c_void,
    function: &'static str,
    kind: Kind,
    vr: *const u32,
    nvr: usize,
    value: *const X,
    nv: usize,
    conv: fn(X) -> Value<'static>,
) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, function, |i| match (slice(vr, nvr), slice(value, nv)) {
            (Some(v), Some(x)) if nv == nvr => {
                let values: Vec<Value<'_>> = x.iter().map(|&e| conv(e)).collect();
                i.set_values(function, kind, v, &values)
            }
            _ => i.fail(Status::Error, &format!("{function}: null array or nValues != nValueReferences")),
        })
    }
}

/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv`.
pub unsafe fn get_string<T: Slave>(c: *mut c_void, vr: *const u32, nvr: usize, value: *mut *const c_char, nv: usize) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3GetString", |i| match (slice(vr, nvr), slice_mut(value, nv)) {
            (Some(v), Some(o)) if nv == nvr => i.get_strings("fmi3GetString", v, o),
            _ => i.fail(Status::Error, "fmi3GetString: null array or nValues != nValueReferences"),
        })
    }
}

/// # Safety
/// FMI contract: `vr` holds `nvr` elements and `value` `nv`, each text NUL-terminated.
pub unsafe fn set_string<T: Slave>(c: *mut c_void, vr: *const u32, nvr: usize, value: *const *const c_char, nv: usize) -> c_int {
    // SAFETY: FMI contract.
    unsafe {
        instance::with::<T>(c, "fmi3SetString", |i| match (slice(vr, nvr), slice(value, nv)) {
            (Some(v), Some(x)) if nv == nvr => instance::set_texts(i, "fmi3SetString", v, x),
            _ => i.fail(Status::Error, "fmi3SetString: null array or nValues != nValueReferences"),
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

/// Defines the exported fmi3Get<Type> / fmi3Set<Type> pair of each listed type over
/// [`get_typed`] / [`set_typed`]: (getter, setter, C type, [`Kind`], to C, from C).
#[macro_export]
#[doc(hidden)]
macro_rules! fmi3_typed {
    ($t:ty; $($get:ident, $set:ident, $x:ty, $kind:ident, $to:expr, $from:expr;)*) => {
        $(
            /// # Safety
            /// FMI contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $get(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, v: *mut $x, nv: usize) -> ::std::ffi::c_int {
                unsafe { $crate::fmi3::get_typed::<$t, $x>(c, stringify!($get), $crate::vars::Kind::$kind, vr, n, v, nv, $to) }
            }
            /// # Safety
            /// FMI contract.
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $set(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, v: *const $x, nv: usize) -> ::std::ffi::c_int {
                unsafe { $crate::fmi3::set_typed::<$t, $x>(c, stringify!($set), $crate::vars::Kind::$kind, vr, n, v, nv, $from) }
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
        // The other scalar types, each with the C type of its width.
        $crate::fmi3_typed! { $t;
            fmi3GetFloat32, fmi3SetFloat32, f32, Float32, $crate::fmi3::to_f32, $crate::fmi3::from_f32;
            fmi3GetInt8, fmi3SetInt8, i8, Int8, $crate::fmi3::to_int::<i8>, $crate::fmi3::from_signed::<i8>;
            fmi3GetUInt8, fmi3SetUInt8, u8, UInt8, $crate::fmi3::to_int::<u8>, $crate::fmi3::from_unsigned::<u8>;
            fmi3GetInt16, fmi3SetInt16, i16, Int16, $crate::fmi3::to_int::<i16>, $crate::fmi3::from_signed::<i16>;
            fmi3GetUInt16, fmi3SetUInt16, u16, UInt16, $crate::fmi3::to_int::<u16>, $crate::fmi3::from_unsigned::<u16>;
            fmi3GetUInt32, fmi3SetUInt32, u32, UInt32, $crate::fmi3::to_int::<u32>, $crate::fmi3::from_unsigned::<u32>;
            fmi3GetInt64, fmi3SetInt64, i64, Int64, $crate::fmi3::to_int::<i64>, $crate::fmi3::from_signed::<i64>;
            fmi3GetUInt64, fmi3SetUInt64, u64, UInt64, $crate::fmi3::to_int::<u64>, $crate::fmi3::from_unsigned::<u64>;
            fmi3GetBoolean, fmi3SetBoolean, bool, Boolean, $crate::fmi3::to_bool, $crate::fmi3::from_bool;
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetString(c: P, vr: *const u32, n: usize, v: *mut *const c_char, nv: usize) -> c_int {
            unsafe { $crate::fmi3::get_string::<$t>(c, vr, n, v, nv) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetString(c: P, vr: *const u32, n: usize, v: *const *const c_char, nv: usize) -> c_int {
            unsafe { $crate::fmi3::set_string::<$t>(c, vr, n, v, nv) }
        }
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
