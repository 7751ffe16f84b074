//! One FMU instance behind the C API, shared by FMI 2.0 and 3.0: the phase machine, the table checks of
//! every get/set, the communication-time check of doStep, the logger, and the panic guard.
//!
//! `unsafe` here: calling the importer's logger, dereferencing the instance pointer and the importer's
//! arrays (FMI contract: arrays of `n` elements, a live instance).
#![allow(unsafe_code)]

use crate::slave::{Slave, StepError};
use crate::vars::{self, Causality, Kind, Value};
use std::ffi::{CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// FMI status (same values in FMI 2.0 and 3.0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// `fmi2CallbackLogger` (variadic, printf-style message).
pub type Fmi2Logger =
    Option<unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...)>;
/// `fmi3LogMessageCallback`.
pub type Fmi3Logger = Option<unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char)>;

/// Where log messages go.
#[derive(Debug)]
pub enum Sink {
    None,
    Fmi2 { f: Fmi2Logger, env: *mut c_void },
    Fmi3 { f: Fmi3Logger, env: *mut c_void },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialisation,
    StepMode,
    Terminated,
    Failed,
}

/// An instance: the model, its phase and time, and the logger.
#[derive(Debug)]
pub struct Instance<T> {
    pub name: CString,
    pub sink: Sink,
    pub model: T,
    pub phase: Phase,
    pub start_s: f64,
    /// Current communication point, s.
    pub t_s: f64,
    /// The texts of the last String get (FMI: valid until the next call on the instance).
    pub strings: Vec<CString>,
}

impl<T: Slave> Instance<T> {
    pub fn new(name: CString, sink: Sink) -> Self {
        Self { name, sink, model: T::new(), phase: Phase::Instantiated, start_s: 0.0, t_s: 0.0, strings: Vec::new() }
    }

    /// Sends `msg` to the importer's logger.
    pub fn log(&self, status: Status, msg: &str) {
        let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
        let cat = if status >= Status::Error { c"logStatusError" } else { c"logAll" };
        match self.sink {
            Sink::None => {}
            Sink::Fmi2 { f: Some(f), env } => {
                // The message goes as the format string with '%' escaped, so no variadic argument is
                // needed (importers that do not format printf strings still read the whole text).
                let fm = CString::new(msg.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
                // SAFETY: the importer's callback; the format has no conversion left.
                unsafe { f(env, self.name.as_ptr(), status as c_int, cat.as_ptr(), fm.as_ptr()) };
            }
            Sink::Fmi3 { f: Some(f), env } => {
                // SAFETY: the importer's callback with NUL-terminated strings.
                unsafe { f(env, status as c_int, cat.as_ptr(), m.as_ptr()) };
            }
            Sink::Fmi2 { f: None, .. } | Sink::Fmi3 { f: None, .. } => {}
        }
    }

    /// Logs and returns `status`; Error and Fatal make the instance unusable.
    pub fn fail(&mut self, status: Status, msg: &str) -> Status {
        self.log(status, msg);
        if status >= Status::Error {
            self.phase = Phase::Failed;
        }
        status
    }

    fn settable(&self, function: &str, vr: u32, kind: Kind) -> Result<(), String> {
        let Some(v) = vars::find(T::VARS, vr) else {
            return Err(format!("{function}: unknown value reference {vr}"));
        };
        if v.kind != kind {
            return Err(format!("{function}: `{}` (value reference {vr}) is {:?}", v.name, v.kind));
        }
        match (v.causality, self.phase) {
            (Causality::Output, _) => Err(format!("{function}: `{}` is an output", v.name)),
            (Causality::Parameter, Phase::Instantiated | Phase::Initialisation) => Ok(()),
            (Causality::Parameter, _) => Err(format!("{function}: parameter `{}` is fixed after initialization", v.name)),
            (Causality::Input, Phase::Terminated | Phase::Failed) => Err(format!("{function}: instance terminated or failed")),
            (Causality::Input, _) => Ok(()),
        }
    }

    fn gettable(&self, function: &str, vr: u32, kind: Kind) -> Result<(), String> {
        match vars::find(T::VARS, vr) {
            Some(v) if v.kind == kind => Ok(()),
            Some(v) => Err(format!("{function}: `{}` (value reference {vr}) is {:?}", v.name, v.kind)),
            None => Err(format!("{function}: unknown value reference {vr}")),
        }
    }

    pub fn set_reals(&mut self, function: &str, vrs: &[u32], values: &[f64]) -> Status {
        for (&vr, &v) in vrs.iter().zip(values) {
            if let Err(m) = self.settable(function, vr, Kind::Real) {
                return self.fail(Status::Error, &m);
            }
            if !self.model.set_real(vr, v) {
                return self.fail(Status::Error, &format!("{function}: value reference {vr} refused"));
            }
        }
        Status::Ok
    }

    pub fn set_integers(&mut self, function: &str, vrs: &[u32], values: &[i32]) -> Status {
        for (&vr, &v) in vrs.iter().zip(values) {
            if let Err(m) = self.settable(function, vr, Kind::Integer) {
                return self.fail(Status::Error, &m);
            }
            if !self.model.set_integer(vr, v) {
                return self.fail(Status::Error, &format!("{function}: value reference {vr} refused"));
            }
        }
        Status::Ok
    }

    /// Reads Reals; `time_vr` (FMI 3.0 `time`) gives the communication time.
    pub fn get_reals(&mut self, function: &str, vrs: &[u32], out: &mut [f64], time_vr: Option<u32>) -> Status {
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            if Some(vr) == time_vr {
                *o = self.t_s;
                continue;
            }
            if let Err(m) = self.gettable(function, vr, Kind::Real) {
                return self.fail(Status::Error, &m);
            }
            match self.model.get_real(vr) {
                Some(x) => *o = x,
                None => return self.fail(Status::Error, &format!("{function}: value reference {vr} not served")),
            }
        }
        Status::Ok
    }

    pub fn get_integers(&mut self, function: &str, vrs: &[u32], out: &mut [i32]) -> Status {
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            if let Err(m) = self.gettable(function, vr, Kind::Integer) {
                return self.fail(Status::Error, &m);
            }
            match self.model.get_integer(vr) {
                Some(x) => *o = x,
                None => return self.fail(Status::Error, &format!("{function}: value reference {vr} not served")),
            }
        }
        Status::Ok
    }

    /// Sets Boolean, String or FMI 3.0-only variables of `kind` (the model receives [`Value`]s).
    pub fn set_values(&mut self, function: &str, kind: Kind, vrs: &[u32], values: &[Value<'_>]) -> Status {
        for (&vr, &v) in vrs.iter().zip(values) {
            if let Err(m) = self.settable(function, vr, kind) {
                return self.fail(Status::Error, &m);
            }
            if !self.model.set_value(vr, v) {
                return self.fail(Status::Error, &format!("{function}: value reference {vr} refused"));
            }
        }
        Status::Ok
    }

    /// Reads Boolean or FMI 3.0-only variables of `kind`; `conv` gives the C value, None when the
    /// model's value does not fit the variable's type.
    pub fn get_values<X>(&mut self, function: &str, kind: Kind, vrs: &[u32], out: &mut [X], conv: impl Fn(Value<'_>) -> Option<X>) -> Status {
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            if let Err(m) = self.gettable(function, vr, kind) {
                return self.fail(Status::Error, &m);
            }
            match self.model.get_value(vr).and_then(&conv) {
                Some(x) => *o = x,
                None => return self.fail(Status::Error, &format!("{function}: value reference {vr} not served as {kind:?}")),
            }
        }
        Status::Ok
    }

    /// Reads String variables: the texts are kept in [`Instance::strings`] until the next String get.
    pub fn get_strings(&mut self, function: &str, vrs: &[u32], out: &mut [*const c_char]) -> Status {
        self.strings.clear();
        for &vr in vrs {
            if let Err(m) = self.gettable(function, vr, Kind::String) {
                return self.fail(Status::Error, &m);
            }
            let Some(Value::Text(t)) = self.model.get_value(vr) else {
                return self.fail(Status::Error, &format!("{function}: value reference {vr} not served as String"));
            };
            self.strings.push(CString::new(t.replace('\0', " ")).unwrap_or_default());
        }
        for (o, s) in out.iter_mut().zip(&self.strings) {
            *o = s.as_ptr();
        }
        Status::Ok
    }

    pub fn setup(&mut self, start_s: f64) -> Status {
        if self.phase != Phase::Instantiated {
            return self.fail(Status::Error, "setup: only allowed right after instantiation");
        }
        if !start_s.is_finite() {
            return self.fail(Status::Error, "setup: start time not finite");
        }
        self.start_s = start_s;
        self.t_s = start_s;
        Status::Ok
    }

    pub fn enter_initialization(&mut self) -> Status {
        if self.phase != Phase::Instantiated {
            return self.fail(Status::Error, "enter initialization mode: wrong state");
        }
        self.phase = Phase::Initialisation;
        Status::Ok
    }

    pub fn exit_initialization(&mut self) -> Status {
        if self.phase != Phase::Initialisation {
            return self.fail(Status::Error, "exit initialization mode: not in initialization mode");
        }
        if let Err(m) = self.model.initialize(self.start_s) {
            return self.fail(Status::Error, &m);
        }
        self.t_s = self.start_s;
        self.phase = Phase::StepMode;
        Status::Ok
    }

    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Status {
        if self.phase != Phase::StepMode {
            return self.fail(Status::Error, "doStep: not in step mode");
        }
        if !(h_s > 0.0 && h_s.is_finite()) {
            return self.fail(Status::Error, &format!("doStep: step size {h_s} must be positive"));
        }
        if (t_s - self.t_s).abs() > 1e-9 * self.t_s.abs().max(1.0) {
            let now = self.t_s;
            return self.fail(Status::Error, &format!("doStep: communication point {t_s} differs from the FMU time {now}"));
        }
        match self.model.do_step(t_s, h_s) {
            Ok(()) => {
                self.t_s = t_s + h_s;
                Status::Ok
            }
            Err(StepError::Discard(m)) => self.fail(Status::Discard, &m),
            Err(StepError::Error(m)) => self.fail(Status::Error, &m),
        }
    }

    pub fn terminate(&mut self) -> Status {
        self.phase = Phase::Terminated;
        Status::Ok
    }

    pub fn reset(&mut self) -> Status {
        self.model = T::new();
        self.phase = Phase::Instantiated;
        self.start_s = 0.0;
        self.t_s = 0.0;
        Status::Ok
    }
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without message".into())
}

/// Runs `f` on the instance behind `c` inside `catch_unwind`. A null instance gives Error; a panic is
/// logged through the instance's logger, makes the instance Failed and gives Error.
///
/// # Safety
/// `c` is null or a live pointer from this crate's instantiate function for the same `T`.
pub unsafe fn with<T: Slave>(c: *mut c_void, function: &str, f: impl FnOnce(&mut Instance<T>) -> Status) -> c_int {
    let p = c as *mut Instance<T>;
    if p.is_null() {
        return Status::Error as c_int;
    }
    // SAFETY: see the function contract; the reference lives only for this call.
    let r = catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *p })));
    match r {
        Ok(s) => s as c_int,
        Err(payload) => {
            let msg = format!("{function}: panic caught at the FMI boundary: {}", panic_text(&*payload));
            // The instance may be half-updated but is memory-safe; report through its logger.
            // SAFETY: as above.
            let _ = catch_unwind(AssertUnwindSafe(|| unsafe { &mut *p }.fail(Status::Error, &msg)));
            Status::Error as c_int
        }
    }
}

/// A slice from (pointer, length), empty for a zero length (the pointer may then be null).
///
/// # Safety
/// `p` points to `n` valid elements when `n > 0` (FMI contract).
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: function contract.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// `p` points to `n` valid, writable elements when `n > 0` (FMI contract).
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: function contract.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The texts behind C string pointers (lossy UTF-8); None when one is null.
///
/// # Safety
/// Each pointer is null or NUL-terminated (FMI contract).
pub unsafe fn texts(p: &[*const c_char]) -> Option<Vec<String>> {
    p.iter()
        .map(|&c| {
            // SAFETY: NUL-terminated by the function contract.
            (!c.is_null()).then(|| unsafe { std::ffi::CStr::from_ptr(c) }.to_string_lossy().into_owned())
        })
        .collect()
}

/// Sets String variables from C strings (a null pointer is an error).
pub fn set_texts<T: Slave>(i: &mut Instance<T>, function: &str, vrs: &[u32], p: &[*const c_char]) -> Status {
    // SAFETY: each pointer null or NUL-terminated (FMI contract, passed on by the caller).
    let Some(t) = (unsafe { texts(p) }) else { return i.fail(Status::Error, &format!("{function}: null string")) };
    let values: Vec<Value<'_>> = t.iter().map(|s| Value::Text(s)).collect();
    i.set_values(function, Kind::String, vrs, &values)
}

/// Builds an instance after checking the GUID / instantiation token; logs to `sink` and returns null on
/// a mismatch.
pub fn create<T: Slave>(name: CString, sink: Sink, token: &str) -> *mut c_void {
    let inst = Instance::<T>::new(name, sink);
    if token != T::INFO.guid {
        inst.log(Status::Error, &format!("instantiate: token {token:?} does not match this FMU's {}", T::INFO.guid));
        return std::ptr::null_mut();
    }
    Box::into_raw(Box::new(inst)) as *mut c_void
}

/// Frees an instance made by [`create`].
///
/// # Safety
/// `c` is null or from [`create`] with the same `T`, freed once.
pub unsafe fn destroy<T: Slave>(c: *mut c_void) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if !c.is_null() {
            // SAFETY: created by Box::into_raw in `create`.
            drop(unsafe { Box::from_raw(c as *mut Instance<T>) });
        }
    }));
}
