//! Loading an FMI 2.0 co-simulation FMU and calling it through the bindgen-generated types.
//!
//! `unsafe` is confined to this module: resolving symbols from the FMU's shared library and calling
//! them with the FMI 2.0 contract (arrays of `nvr` elements, a live `fmi2Component`).
#![allow(unsafe_code)]

use crate::error::{FmiError, Result};
use crate::model_description::{BaseType, ModelDescription, parse};
use std::ffi::{CStr, CString, c_char, c_void};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The bindgen output for `include/fmi2.h`.
#[allow(non_camel_case_types, non_upper_case_globals, non_snake_case, dead_code, missing_debug_implementations)]
pub mod sys {
    include!(concat!(env!("OUT_DIR"), "/fmi2_bindings.rs"));
}

/// The platform folder of this build (FMI 2.0 names).
pub const PLATFORM: &str = "linux64";

/// Name of an fmi2Status value.
pub fn status_name(s: sys::fmi2Status) -> &'static str {
    match s {
        sys::fmi2Status_fmi2OK => "fmi2OK",
        sys::fmi2Status_fmi2Warning => "fmi2Warning",
        sys::fmi2Status_fmi2Discard => "fmi2Discard",
        sys::fmi2Status_fmi2Error => "fmi2Error",
        sys::fmi2Status_fmi2Fatal => "fmi2Fatal",
        sys::fmi2Status_fmi2Pending => "fmi2Pending",
        _ => "an unknown fmi2Status",
    }
}

struct Fns {
    instantiate: sys::fmi2InstantiateTYPE,
    free_instance: sys::fmi2FreeInstanceTYPE,
    setup_experiment: sys::fmi2SetupExperimentTYPE,
    enter_init: sys::fmi2EnterInitializationModeTYPE,
    exit_init: sys::fmi2ExitInitializationModeTYPE,
    terminate: sys::fmi2TerminateTYPE,
    get_real: sys::fmi2GetRealTYPE,
    set_real: sys::fmi2SetRealTYPE,
    get_integer: sys::fmi2GetIntegerTYPE,
    set_integer: sys::fmi2SetIntegerTYPE,
    do_step: sys::fmi2DoStepTYPE,
    get_version: sys::fmi2GetVersionTYPE,
}

/// A loaded FMU: its model description and its shared library (extracted to a temporary folder).
pub struct Fmu {
    pub path: PathBuf,
    pub md: ModelDescription,
    fns: Fns,
    _lib: libloading::Library,
    _dir: tempfile::TempDir,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu").field("path", &self.path).field("md", &self.md).finish_non_exhaustive()
    }
}

fn sym<T: Copy>(lib: &libloading::Library, path: &Path, name: &str) -> Result<T> {
    // SAFETY: T is the bindgen function type of the FMI function of that name (FMI 2.0 contract).
    let s: libloading::Symbol<T> = unsafe { lib.get(name.as_bytes()) }
        .map_err(|_| FmiError::MissingSymbol { path: path.to_path_buf(), symbol: name.to_string() })?;
    Ok(*s)
}

impl Fmu {
    /// Opens the archive, reads modelDescription.xml, extracts and loads `binaries/linux64/<id>.so`.
    pub fn load(path: &Path) -> Result<Self> {
        let p = path.to_path_buf();
        if !path.is_file() {
            return Err(FmiError::MissingFile { path: p });
        }
        let corrupt = |reason: String| FmiError::Corrupt { path: path.to_path_buf(), reason };
        let file = std::fs::File::open(path).map_err(|e| FmiError::Io { path: p.clone(), reason: e.to_string() })?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| corrupt(format!("not a zip archive ({e})")))?;
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .map_err(|_| corrupt("no modelDescription.xml in the archive".into()))?
            .read_to_string(&mut xml)
            .map_err(|e| corrupt(format!("modelDescription.xml unreadable ({e})")))?;
        let md = parse(&xml).map_err(|r| corrupt(format!("modelDescription.xml: {r}")))?;
        if md.fmi_version != "2.0" {
            return Err(corrupt(format!("fmiVersion {} (this importer reads 2.0)", md.fmi_version)));
        }
        let id = md.cs_model_identifier.clone().ok_or_else(|| corrupt("no <CoSimulation modelIdentifier>".into()))?;
        let entry = format!("binaries/{PLATFORM}/{id}.so");
        let mut so = Vec::new();
        zip.by_name(&entry)
            .map_err(|_| FmiError::MissingBinary { path: p.clone(), entry: entry.clone() })?
            .read_to_end(&mut so)
            .map_err(|e| corrupt(format!("{entry} unreadable ({e})")))?;
        let dir = tempfile::tempdir().map_err(|e| FmiError::Io { path: p.clone(), reason: e.to_string() })?;
        let so_path = dir.path().join(format!("{id}.so"));
        std::fs::write(&so_path, &so).map_err(|e| FmiError::Io { path: so_path.clone(), reason: e.to_string() })?;
        // SAFETY: loading a shared library runs its initialisers; an FMU is trusted code by definition.
        let lib = unsafe { libloading::Library::new(&so_path) }
            .map_err(|e| FmiError::Library { path: p.clone(), entry: entry.clone(), reason: e.to_string() })?;
        let fns = Fns {
            instantiate: sym(&lib, path, "fmi2Instantiate")?,
            free_instance: sym(&lib, path, "fmi2FreeInstance")?,
            setup_experiment: sym(&lib, path, "fmi2SetupExperiment")?,
            enter_init: sym(&lib, path, "fmi2EnterInitializationMode")?,
            exit_init: sym(&lib, path, "fmi2ExitInitializationMode")?,
            terminate: sym(&lib, path, "fmi2Terminate")?,
            get_real: sym(&lib, path, "fmi2GetReal")?,
            set_real: sym(&lib, path, "fmi2SetReal")?,
            get_integer: sym(&lib, path, "fmi2GetInteger")?,
            set_integer: sym(&lib, path, "fmi2SetInteger")?,
            do_step: sym(&lib, path, "fmi2DoStep")?,
            get_version: sym(&lib, path, "fmi2GetVersion")?,
        };
        Ok(Self { path: p, md, fns, _lib: lib, _dir: dir })
    }

    /// fmi2GetVersion of the binary.
    pub fn binary_version(&self) -> String {
        let Some(f) = self.fns.get_version else { return String::new() };
        // SAFETY: returns a static NUL-terminated string (FMI contract).
        let s = unsafe { f() };
        if s.is_null() { String::new() } else { unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned() }
    }

    /// Value reference of a variable of base type `base`, by name.
    pub fn vr(&self, name: &str, base: BaseType) -> Result<u32> {
        let v = self
            .md
            .variables
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| FmiError::MissingVariable { path: self.path.clone(), name: name.to_string() })?;
        if v.base != base {
            return Err(FmiError::WrongType {
                path: self.path.clone(),
                name: name.to_string(),
                found: format!("{:?}", v.base),
                expected: if base == BaseType::Real { "Real" } else { "Integer" },
            });
        }
        Ok(v.vr)
    }

    /// A co-simulation instance.
    pub fn instantiate(&self, instance_name: &str) -> Result<Instance<'_>> {
        let log = Box::new(LogSink(Mutex::new(Vec::new())));
        let env = &*log as *const LogSink as *mut c_void;
        // SAFETY: a non-variadic logger through the variadic pointer type: on the C ABIs this importer
        // targets (x86_64 / aarch64 Linux) the fixed arguments are passed identically and the callee
        // simply never reads the variadic ones; the message is kept unformatted.
        let logger: sys::fmi2CallbackLogger = unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(*mut c_void, *const c_char, sys::fmi2Status, *const c_char, *const c_char),
                sys::fmi2CallbackLogger,
            >(logger)
        };
        let callbacks = Box::new(sys::fmi2CallbackFunctions {
            logger,
            allocateMemory: Some(alloc),
            freeMemory: Some(free),
            stepFinished: None,
            componentEnvironment: env,
        });
        let name = CString::new(instance_name).unwrap_or_default();
        let guid = CString::new(self.md.guid.clone()).unwrap_or_default();
        let loc = CString::new(format!("file://{}", self.path.display())).unwrap_or_default();
        let Some(f) = self.fns.instantiate else {
            return Err(FmiError::MissingSymbol { path: self.path.clone(), symbol: "fmi2Instantiate".into() });
        };
        // SAFETY: valid NUL-terminated strings and a callbacks struct that outlives the instance.
        let c = unsafe { f(name.as_ptr(), sys::fmi2Type::fmi2CoSimulation, guid.as_ptr(), loc.as_ptr(), &*callbacks, 0, 0) };
        if c.is_null() {
            return Err(FmiError::Instantiate { path: self.path.clone(), messages: log.take() });
        }
        Ok(Instance { fmu: self, c, log, _callbacks: callbacks, t_s: 0.0 })
    }
}

/// Messages logged by the FMU (componentEnvironment points here).
#[derive(Debug)]
struct LogSink(Mutex<Vec<String>>);
impl LogSink {
    fn take(&self) -> Vec<String> {
        self.0.lock().map(|mut v| std::mem::take(&mut *v)).unwrap_or_default()
    }
}

unsafe extern "C" fn logger(
    env: *mut c_void,
    _instance: *const c_char,
    status: sys::fmi2Status,
    _category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: env is the LogSink given at instantiation (alive as long as the instance).
        let Some(sink) = (unsafe { (env as *const LogSink).as_ref() }) else { return };
        let msg = if message.is_null() {
            String::new()
        } else {
            // SAFETY: NUL-terminated by the FMI contract.
            // unformatted: only the "%%" escape is undone (the variadic arguments cannot be read here)
            unsafe { CStr::from_ptr(message) }.to_string_lossy().replace("%%", "%")
        };
        if let Ok(mut v) = sink.0.lock() {
            v.push(format!("[{}] {msg}", status_name(status)));
        }
    });
}

unsafe extern "C" fn alloc(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc semantics as FMI requires.
    unsafe { libc_calloc(n, size) }
}
unsafe extern "C" fn free(p: *mut c_void) {
    // SAFETY: p came from alloc (calloc) or is null.
    unsafe { libc_free(p) }
}
unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}

/// One instance of a co-simulation FMU. Freed on drop.
pub struct Instance<'a> {
    fmu: &'a Fmu,
    c: sys::fmi2Component,
    log: Box<LogSink>,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
    /// Current communication point (s).
    pub t_s: f64,
}

impl std::fmt::Debug for Instance<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance").field("fmu", &self.fmu.path).field("t_s", &self.t_s).finish_non_exhaustive()
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        if let Some(f) = self.fmu.fns.free_instance {
            // SAFETY: c is a live instance of this library, freed exactly once.
            unsafe { f(self.c) };
        }
    }
}

impl Instance<'_> {
    fn check(&self, function: &'static str, s: sys::fmi2Status, variables: &[String]) -> Result<()> {
        if s == sys::fmi2Status_fmi2OK || s == sys::fmi2Status_fmi2Warning {
            return Ok(());
        }
        Err(FmiError::Status {
            path: self.fmu.path.clone(),
            function,
            status: status_name(s),
            t_s: self.t_s,
            variables: variables.to_vec(),
            messages: self.log.take(),
        })
    }

    fn missing(&self, symbol: &str) -> FmiError {
        FmiError::MissingSymbol { path: self.fmu.path.clone(), symbol: symbol.into() }
    }

    /// fmi2SetupExperiment (no tolerance, optional stop time).
    pub fn setup(&mut self, start_s: f64, stop_s: Option<f64>) -> Result<()> {
        let f = self.fmu.fns.setup_experiment.ok_or_else(|| self.missing("fmi2SetupExperiment"))?;
        // SAFETY: live instance.
        let s = unsafe { f(self.c, 0, 0.0, start_s, i32::from(stop_s.is_some()), stop_s.unwrap_or(0.0)) };
        self.t_s = start_s;
        self.check("fmi2SetupExperiment", s, &[])
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) -> Result<()> {
        let f = self.fmu.fns.enter_init.ok_or_else(|| self.missing("fmi2EnterInitializationMode"))?;
        // SAFETY: live instance.
        let s = unsafe { f(self.c) };
        self.check("fmi2EnterInitializationMode", s, &[])
    }

    /// fmi2ExitInitializationMode.
    pub fn exit_initialization(&mut self) -> Result<()> {
        let f = self.fmu.fns.exit_init.ok_or_else(|| self.missing("fmi2ExitInitializationMode"))?;
        // SAFETY: live instance.
        let s = unsafe { f(self.c) };
        self.check("fmi2ExitInitializationMode", s, &[])
    }

    /// fmi2DoStep from the current point by `h_s`.
    pub fn do_step(&mut self, h_s: f64) -> Result<()> {
        let f = self.fmu.fns.do_step.ok_or_else(|| self.missing("fmi2DoStep"))?;
        // SAFETY: live instance.
        let s = unsafe { f(self.c, self.t_s, h_s, 1) };
        self.check("fmi2DoStep", s, &[])?;
        self.t_s += h_s;
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<()> {
        let f = self.fmu.fns.terminate.ok_or_else(|| self.missing("fmi2Terminate"))?;
        // SAFETY: live instance.
        let s = unsafe { f(self.c) };
        self.check("fmi2Terminate", s, &[])
    }

    /// fmi2GetReal; `names` are used only in error messages.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64], names: &[String]) -> Result<()> {
        let f = self.fmu.fns.get_real.ok_or_else(|| self.missing("fmi2GetReal"))?;
        let n = vrs.len().min(out.len());
        // SAFETY: both arrays hold n elements.
        let s = unsafe { f(self.c, vrs.as_ptr(), n, out.as_mut_ptr()) };
        self.check("fmi2GetReal", s, names)
    }

    /// fmi2SetReal of one variable.
    pub fn set_real(&mut self, vr: u32, v: f64, name: &str) -> Result<()> {
        let f = self.fmu.fns.set_real.ok_or_else(|| self.missing("fmi2SetReal"))?;
        // SAFETY: one-element arrays.
        let s = unsafe { f(self.c, &vr, 1, &v) };
        self.check("fmi2SetReal", s, &[name.to_string()])
    }

    /// fmi2SetInteger of one variable.
    pub fn set_integer(&mut self, vr: u32, v: i32, name: &str) -> Result<()> {
        let f = self.fmu.fns.set_integer.ok_or_else(|| self.missing("fmi2SetInteger"))?;
        // SAFETY: one-element arrays.
        let s = unsafe { f(self.c, &vr, 1, &v) };
        self.check("fmi2SetInteger", s, &[name.to_string()])
    }

    /// fmi2GetInteger of one variable.
    pub fn get_integer(&self, vr: u32, name: &str) -> Result<i32> {
        let f = self.fmu.fns.get_integer.ok_or_else(|| self.missing("fmi2GetInteger"))?;
        let mut v = 0;
        // SAFETY: one-element arrays.
        let s = unsafe { f(self.c, &vr, 1, &mut v) };
        self.check("fmi2GetInteger", s, &[name.to_string()])?;
        Ok(v)
    }
}
