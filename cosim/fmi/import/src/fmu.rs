//! Loading an FMI 2.0 or FMI 3.0 co-simulation FMU and calling it through the bindgen-generated types.
//!
//! `unsafe` is confined to this module: resolving symbols from the FMU's shared library and calling
//! them with the FMI contract (arrays of `nvr` elements, a live `fmi2Component` / `fmi3Instance`).
//! Both versions sit behind the same [`Fmu`] / [`Instance`] API: FMI 2.0 Real/Integer are FMI 3.0
//! Float64/Int32; FMI 3.0 takes the start and stop time at fmi3EnterInitializationMode, so
//! [`Instance::setup`] only stores them there.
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

/// The bindgen output for `include/fmi3.h`.
#[allow(non_camel_case_types, non_upper_case_globals, non_snake_case, dead_code, missing_debug_implementations)]
pub mod sys3 {
    include!(concat!(env!("OUT_DIR"), "/fmi3_bindings.rs"));
}

/// The platform folder of this build (FMI 2.0 names).
pub const PLATFORM: &str = "linux64";
/// The platform tuple of this build (FMI 3.0 names).
pub const PLATFORM_FMI3: &str = if cfg!(target_arch = "aarch64") { "aarch64-linux" } else { "x86_64-linux" };

/// Name of an fmi3Status value.
pub fn status3_name(s: sys3::fmi3Status) -> &'static str {
    match s {
        sys3::fmi3Status_fmi3OK => "fmi3OK",
        sys3::fmi3Status_fmi3Warning => "fmi3Warning",
        sys3::fmi3Status_fmi3Discard => "fmi3Discard",
        sys3::fmi3Status_fmi3Error => "fmi3Error",
        sys3::fmi3Status_fmi3Fatal => "fmi3Fatal",
        _ => "an unknown fmi3Status",
    }
}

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
    // resolved when present (an FMU without them fails only when they are used)
    get_boolean: sys::fmi2GetBooleanTYPE,
    set_boolean: sys::fmi2SetBooleanTYPE,
    get_string: sys::fmi2GetStringTYPE,
    set_string: sys::fmi2SetStringTYPE,
}

struct Fns3 {
    instantiate: sys3::fmi3InstantiateCoSimulationTYPE,
    free_instance: sys3::fmi3FreeInstanceTYPE,
    enter_init: sys3::fmi3EnterInitializationModeTYPE,
    exit_init: sys3::fmi3ExitInitializationModeTYPE,
    terminate: sys3::fmi3TerminateTYPE,
    get_float64: sys3::fmi3GetFloat64TYPE,
    set_float64: sys3::fmi3SetFloat64TYPE,
    get_int32: sys3::fmi3GetInt32TYPE,
    set_int32: sys3::fmi3SetInt32TYPE,
    do_step: sys3::fmi3DoStepTYPE,
    get_version: sys3::fmi3GetVersionTYPE,
    typed: Typed3,
}

/// The getters and setters of the other FMI 3.0 scalar types (resolved when present).
struct Typed3 {
    get_float32: sys3::fmi3GetFloat32TYPE,
    set_float32: sys3::fmi3SetFloat32TYPE,
    get_int8: sys3::fmi3GetInt8TYPE,
    set_int8: sys3::fmi3SetInt8TYPE,
    get_uint8: sys3::fmi3GetUInt8TYPE,
    set_uint8: sys3::fmi3SetUInt8TYPE,
    get_int16: sys3::fmi3GetInt16TYPE,
    set_int16: sys3::fmi3SetInt16TYPE,
    get_uint16: sys3::fmi3GetUInt16TYPE,
    set_uint16: sys3::fmi3SetUInt16TYPE,
    get_uint32: sys3::fmi3GetUInt32TYPE,
    set_uint32: sys3::fmi3SetUInt32TYPE,
    get_int64: sys3::fmi3GetInt64TYPE,
    set_int64: sys3::fmi3SetInt64TYPE,
    get_uint64: sys3::fmi3GetUInt64TYPE,
    set_uint64: sys3::fmi3SetUInt64TYPE,
    get_boolean: sys3::fmi3GetBooleanTYPE,
    set_boolean: sys3::fmi3SetBooleanTYPE,
    get_string: sys3::fmi3GetStringTYPE,
    set_string: sys3::fmi3SetStringTYPE,
}

impl Typed3 {
    fn load(lib: &libloading::Library, path: &Path) -> Self {
        // a generic function, not a closure: every field has its own function type
        macro_rules! o {
            ($name:literal) => {
                sym(lib, path, $name).unwrap_or(None)
            };
        }
        Self {
            get_float32: o!("fmi3GetFloat32"),
            set_float32: o!("fmi3SetFloat32"),
            get_int8: o!("fmi3GetInt8"),
            set_int8: o!("fmi3SetInt8"),
            get_uint8: o!("fmi3GetUInt8"),
            set_uint8: o!("fmi3SetUInt8"),
            get_int16: o!("fmi3GetInt16"),
            set_int16: o!("fmi3SetInt16"),
            get_uint16: o!("fmi3GetUInt16"),
            set_uint16: o!("fmi3SetUInt16"),
            get_uint32: o!("fmi3GetUInt32"),
            set_uint32: o!("fmi3SetUInt32"),
            get_int64: o!("fmi3GetInt64"),
            set_int64: o!("fmi3SetInt64"),
            get_uint64: o!("fmi3GetUInt64"),
            set_uint64: o!("fmi3SetUInt64"),
            get_boolean: o!("fmi3GetBoolean"),
            set_boolean: o!("fmi3SetBoolean"),
            get_string: o!("fmi3GetString"),
            set_string: o!("fmi3SetString"),
        }
    }
}

/// One value of any scalar type the importer reads or sets (FMI 2.0 Enumeration = `Int`; FMI 3.0
/// Enumeration = Int64, as FMPy reads it).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Float32(f32),
    Int(i64),
    UInt(u64),
    Bool(bool),
    Text(String),
}

/// The functions of one FMI version.
enum Api {
    V2(Fns),
    V3(Fns3),
}

/// A loaded FMU: its model description and its shared library (extracted to a temporary folder).
pub struct Fmu {
    pub path: PathBuf,
    pub md: ModelDescription,
    api: Api,
    /// The archive's `resources/` folder, extracted (empty when the archive has none).
    pub resources: PathBuf,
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
        let v3 = md.fmi_version.starts_with("3.");
        if md.fmi_version != "2.0" && !v3 {
            return Err(corrupt(format!("fmiVersion {} (this importer reads 2.0 and 3.0)", md.fmi_version)));
        }
        let id = md.cs_model_identifier.clone().ok_or_else(|| corrupt("no <CoSimulation modelIdentifier>".into()))?;
        let entry = format!("binaries/{}/{id}.so", if v3 { PLATFORM_FMI3 } else { PLATFORM });
        let mut so = Vec::new();
        zip.by_name(&entry)
            .map_err(|_| FmiError::MissingBinary { path: p.clone(), entry: entry.clone() })?
            .read_to_end(&mut so)
            .map_err(|e| corrupt(format!("{entry} unreadable ({e})")))?;
        let dir = tempfile::tempdir().map_err(|e| FmiError::Io { path: p.clone(), reason: e.to_string() })?;
        let resources = extract_resources(&mut zip, dir.path()).map_err(|e| corrupt(format!("resources/: {e}")))?;
        let so_path = dir.path().join(format!("{id}.so"));
        std::fs::write(&so_path, &so).map_err(|e| FmiError::Io { path: so_path.clone(), reason: e.to_string() })?;
        // SAFETY: loading a shared library runs its initialisers; an FMU is trusted code by definition.
        let lib = unsafe { libloading::Library::new(&so_path) }
            .map_err(|e| FmiError::Library { path: p.clone(), entry: entry.clone(), reason: e.to_string() })?;
        let api = if v3 {
            Api::V3(Fns3 {
                instantiate: sym(&lib, path, "fmi3InstantiateCoSimulation")?,
                free_instance: sym(&lib, path, "fmi3FreeInstance")?,
                enter_init: sym(&lib, path, "fmi3EnterInitializationMode")?,
                exit_init: sym(&lib, path, "fmi3ExitInitializationMode")?,
                terminate: sym(&lib, path, "fmi3Terminate")?,
                get_float64: sym(&lib, path, "fmi3GetFloat64")?,
                set_float64: sym(&lib, path, "fmi3SetFloat64")?,
                get_int32: sym(&lib, path, "fmi3GetInt32")?,
                set_int32: sym(&lib, path, "fmi3SetInt32")?,
                do_step: sym(&lib, path, "fmi3DoStep")?,
                get_version: sym(&lib, path, "fmi3GetVersion")?,
                typed: Typed3::load(&lib, path),
            })
        } else {
            Api::V2(Fns {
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
                get_boolean: sym(&lib, path, "fmi2GetBoolean").unwrap_or(None),
                set_boolean: sym(&lib, path, "fmi2SetBoolean").unwrap_or(None),
                get_string: sym(&lib, path, "fmi2GetString").unwrap_or(None),
                set_string: sym(&lib, path, "fmi2SetString").unwrap_or(None),
            })
        };
        Ok(Self { path: p, md, api, resources, _lib: lib, _dir: dir })
    }

    /// True for an FMI 3.0 FMU.
    pub fn is_fmi3(&self) -> bool {
        matches!(self.api, Api::V3(_))
    }

    /// fmi2GetVersion / fmi3GetVersion of the binary.
    pub fn binary_version(&self) -> String {
        let f = match &self.api {
            Api::V2(f) => f.get_version,
            Api::V3(f) => f.get_version,
        };
        let Some(f) = f else { return String::new() };
        // SAFETY: returns a static NUL-terminated string (FMI contract).
        let s = unsafe { f() };
        if s.is_null() { String::new() } else { unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned() }
    }

    /// The variable of that name (an error naming it when the modelDescription has none).
    pub fn variable(&self, name: &str) -> Result<&crate::model_description::ScalarVariable> {
        self.md
            .variables
            .iter()
            .find(|v| v.name == name)
            .ok_or_else(|| FmiError::MissingVariable { path: self.path.clone(), name: name.to_string() })
    }

    /// Value reference of a variable of base type `base`, by name.
    pub fn vr(&self, name: &str, base: BaseType) -> Result<u32> {
        let v = self.variable(name)?;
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
        let name = CString::new(instance_name).unwrap_or_default();
        let guid = CString::new(self.md.guid.clone()).unwrap_or_default();
        // FMI 2.0: the URI of the extracted resources folder; FMI 3.0: its path with a trailing slash
        let loc = CString::new(format!("file://{}", self.resources.display())).unwrap_or_default();
        let missing = |s: &str| FmiError::MissingSymbol { path: self.path.clone(), symbol: s.into() };
        let (c, callbacks) = match &self.api {
            Api::V2(fns) => {
                // SAFETY: a non-variadic logger through the variadic pointer type: on the C ABIs this
                // importer targets (x86_64 / aarch64 Linux) the fixed arguments are passed identically and
                // the callee simply never reads the variadic ones; the message is kept unformatted.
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
                let f = fns.instantiate.ok_or_else(|| missing("fmi2Instantiate"))?;
                // SAFETY: valid NUL-terminated strings and a callbacks struct that outlives the instance.
                let c = unsafe {
                    f(name.as_ptr(), sys::fmi2Type::fmi2CoSimulation, guid.as_ptr(), loc.as_ptr(), &*callbacks, 0, 0)
                };
                (c, Some(callbacks))
            }
            Api::V3(fns) => {
                let f = fns.instantiate.ok_or_else(|| missing("fmi3InstantiateCoSimulation"))?;
                let res = CString::new(format!("{}/", self.resources.display())).unwrap_or_default();
                // SAFETY: valid NUL-terminated strings; env (the log sink) outlives the instance.
                let c = unsafe {
                    f(name.as_ptr(), guid.as_ptr(), res.as_ptr(), false, false, false, false, std::ptr::null(), 0, env, Some(logger3), None)
                };
                (c, None)
            }
        };
        if c.is_null() {
            return Err(FmiError::Instantiate { path: self.path.clone(), messages: log.take() });
        }
        Ok(Instance { fmu: self, c, log, _callbacks: callbacks, t_s: 0.0, start_s: 0.0, stop_s: None })
    }
}

/// Extracts the archive's `resources/` entries below `dir` (entries that would leave `dir` are skipped)
/// and returns `dir/resources` (created even when empty).
fn extract_resources(zip: &mut zip::ZipArchive<std::fs::File>, dir: &Path) -> std::result::Result<PathBuf, String> {
    let root = dir.join("resources");
    std::fs::create_dir_all(&root).map_err(|e| e.to_string())?;
    for i in 0..zip.len() {
        let mut e = zip.by_index(i).map_err(|e| e.to_string())?;
        let Some(rel) = e.enclosed_name() else { continue };
        if !rel.starts_with("resources") || e.is_dir() {
            continue;
        }
        let out = dir.join(&rel);
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
        }
        let mut f = std::fs::File::create(&out).map_err(|e| format!("{}: {e}", out.display()))?;
        std::io::copy(&mut e, &mut f).map_err(|e| format!("{}: {e}", rel.display()))?;
    }
    Ok(root)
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

unsafe extern "C" fn logger3(env: *mut c_void, status: sys3::fmi3Status, _category: *const c_char, message: *const c_char) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: env is the LogSink given at instantiation (alive as long as the instance).
        let Some(sink) = (unsafe { (env as *const LogSink).as_ref() }) else { return };
        // SAFETY: NUL-terminated by the FMI contract (FMI 3.0 messages are already formatted).
        let msg = if message.is_null() { String::new() } else { unsafe { CStr::from_ptr(message) }.to_string_lossy().into_owned() };
        if let Ok(mut v) = sink.0.lock() {
            v.push(format!("[{}] {msg}", status3_name(status)));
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

/// One instance of a co-simulation FMU (FMI 2.0 or 3.0). Freed on drop.
pub struct Instance<'a> {
    fmu: &'a Fmu,
    c: *mut c_void,
    log: Box<LogSink>,
    _callbacks: Option<Box<sys::fmi2CallbackFunctions>>,
    /// Current communication point (s).
    pub t_s: f64,
    start_s: f64,
    stop_s: Option<f64>,
}

impl std::fmt::Debug for Instance<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance").field("fmu", &self.fmu.path).field("t_s", &self.t_s).finish_non_exhaustive()
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        let f = match &self.fmu.api {
            Api::V2(f) => f.free_instance,
            Api::V3(f) => f.free_instance,
        };
        if let Some(f) = f {
            // SAFETY: c is a live instance of this library, freed exactly once.
            unsafe { f(self.c) };
        }
    }
}

/// The function pointer of the FMU's API version, or a MissingSymbol error (cannot happen after load).
macro_rules! fun {
    ($self:ident, $v2:ident, $v3:ident, $n2:literal, $n3:literal) => {
        match &$self.fmu.api {
            Api::V2(f) => Fun::V2(f.$v2.ok_or_else(|| $self.missing($n2))?),
            Api::V3(f) => Fun::V3(f.$v3.ok_or_else(|| $self.missing($n3))?),
        }
    };
}

enum Fun<A, B> {
    V2(A),
    V3(B),
}

impl Instance<'_> {
    /// Maps a status of either version; `function` is the FMI 2.0 name (the FMI 3.0 one is derived).
    fn check(&self, function: &'static str, status: Fun<sys::fmi2Status, sys3::fmi3Status>, variables: &[String]) -> Result<()> {
        let (ok, name, function) = match status {
            Fun::V2(s) => (s == sys::fmi2Status_fmi2OK || s == sys::fmi2Status_fmi2Warning, status_name(s), function),
            Fun::V3(s) => (s == sys3::fmi3Status_fmi3OK || s == sys3::fmi3Status_fmi3Warning, status3_name(s), fmi3_name(function)),
        };
        if ok {
            return Ok(());
        }
        Err(FmiError::Status {
            path: self.fmu.path.clone(),
            function,
            status: name,
            t_s: self.t_s,
            variables: variables.to_vec(),
            messages: self.log.take(),
        })
    }

    fn missing(&self, symbol: &str) -> FmiError {
        FmiError::MissingSymbol { path: self.fmu.path.clone(), symbol: symbol.into() }
    }

    /// fmi2SetupExperiment (no tolerance, optional stop time); FMI 3.0: kept for fmi3EnterInitializationMode.
    pub fn setup(&mut self, start_s: f64, stop_s: Option<f64>) -> Result<()> {
        self.t_s = start_s;
        self.start_s = start_s;
        self.stop_s = stop_s;
        match &self.fmu.api {
            Api::V3(_) => Ok(()),
            Api::V2(f) => {
                let f = f.setup_experiment.ok_or_else(|| self.missing("fmi2SetupExperiment"))?;
                // SAFETY: live instance.
                let s = unsafe { f(self.c, 0, 0.0, start_s, i32::from(stop_s.is_some()), stop_s.unwrap_or(0.0)) };
                self.check("fmi2SetupExperiment", Fun::V2(s), &[])
            }
        }
    }

    /// fmi2EnterInitializationMode / fmi3EnterInitializationMode (with the times given to `setup`).
    pub fn enter_initialization(&mut self) -> Result<()> {
        let s = match fun!(self, enter_init, enter_init, "fmi2EnterInitializationMode", "fmi3EnterInitializationMode") {
            // SAFETY: live instance.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c) }),
            // SAFETY: live instance.
            Fun::V3(f) => Fun::V3(unsafe { f(self.c, false, 0.0, self.start_s, self.stop_s.is_some(), self.stop_s.unwrap_or(0.0)) }),
        };
        self.check("fmi2EnterInitializationMode", s, &[])
    }

    /// fmi2ExitInitializationMode / fmi3ExitInitializationMode.
    pub fn exit_initialization(&mut self) -> Result<()> {
        let s = match fun!(self, exit_init, exit_init, "fmi2ExitInitializationMode", "fmi3ExitInitializationMode") {
            // SAFETY: live instance.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c) }),
            // SAFETY: live instance.
            Fun::V3(f) => Fun::V3(unsafe { f(self.c) }),
        };
        self.check("fmi2ExitInitializationMode", s, &[])
    }

    /// fmi2DoStep / fmi3DoStep from the current point by `h_s`.
    pub fn do_step(&mut self, h_s: f64) -> Result<()> {
        let s = match fun!(self, do_step, do_step, "fmi2DoStep", "fmi3DoStep") {
            // SAFETY: live instance.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c, self.t_s, h_s, 1) }),
            Fun::V3(f) => {
                let (mut event, mut term, mut early, mut last) = (false, false, false, 0.0);
                // SAFETY: live instance, valid out-pointers.
                Fun::V3(unsafe { f(self.c, self.t_s, h_s, true, &mut event, &mut term, &mut early, &mut last) })
            }
        };
        self.check("fmi2DoStep", s, &[])?;
        self.t_s += h_s;
        Ok(())
    }

    /// fmi2Terminate / fmi3Terminate.
    pub fn terminate(&mut self) -> Result<()> {
        let s = match fun!(self, terminate, terminate, "fmi2Terminate", "fmi3Terminate") {
            // SAFETY: live instance.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c) }),
            // SAFETY: live instance.
            Fun::V3(f) => Fun::V3(unsafe { f(self.c) }),
        };
        self.check("fmi2Terminate", s, &[])
    }

    /// fmi2GetReal / fmi3GetFloat64; `names` are used only in error messages.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64], names: &[String]) -> Result<()> {
        let n = vrs.len().min(out.len());
        let s = match fun!(self, get_real, get_float64, "fmi2GetReal", "fmi3GetFloat64") {
            // SAFETY: both arrays hold n elements.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c, vrs.as_ptr(), n, out.as_mut_ptr()) }),
            // SAFETY: both arrays hold n elements (scalars: nValues = n).
            Fun::V3(f) => Fun::V3(unsafe { f(self.c, vrs.as_ptr(), n, out.as_mut_ptr(), n) }),
        };
        self.check("fmi2GetReal", s, names)
    }

    /// fmi2SetReal / fmi3SetFloat64 of several variables; `names` only for error messages.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64], names: &[String]) -> Result<()> {
        let n = vrs.len().min(values.len());
        let s = match fun!(self, set_real, set_float64, "fmi2SetReal", "fmi3SetFloat64") {
            // SAFETY: both arrays hold n elements.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c, vrs.as_ptr(), n, values.as_ptr()) }),
            // SAFETY: both arrays hold n elements.
            Fun::V3(f) => Fun::V3(unsafe { f(self.c, vrs.as_ptr(), n, values.as_ptr(), n) }),
        };
        self.check("fmi2SetReal", s, names)
    }

    /// fmi2SetInteger / fmi3SetInt32 of several variables; `names` only for error messages.
    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32], names: &[String]) -> Result<()> {
        let n = vrs.len().min(values.len());
        let s = match fun!(self, set_integer, set_int32, "fmi2SetInteger", "fmi3SetInt32") {
            // SAFETY: both arrays hold n elements.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c, vrs.as_ptr(), n, values.as_ptr()) }),
            // SAFETY: both arrays hold n elements.
            Fun::V3(f) => Fun::V3(unsafe { f(self.c, vrs.as_ptr(), n, values.as_ptr(), n) }),
        };
        self.check("fmi2SetInteger", s, names)
    }

    /// fmi2GetInteger / fmi3GetInt32 of several variables.
    pub fn get_integers(&self, vrs: &[u32], out: &mut [i32], names: &[String]) -> Result<()> {
        let n = vrs.len().min(out.len());
        let s = match fun!(self, get_integer, get_int32, "fmi2GetInteger", "fmi3GetInt32") {
            // SAFETY: both arrays hold n elements.
            Fun::V2(f) => Fun::V2(unsafe { f(self.c, vrs.as_ptr(), n, out.as_mut_ptr()) }),
            // SAFETY: both arrays hold n elements.
            Fun::V3(f) => Fun::V3(unsafe { f(self.c, vrs.as_ptr(), n, out.as_mut_ptr(), n) }),
        };
        self.check("fmi2GetInteger", s, names)
    }

    /// Set one Real variable.
    pub fn set_real(&mut self, vr: u32, v: f64, name: &str) -> Result<()> {
        self.set_reals(&[vr], &[v], &[name.to_string()])
    }

    /// Set one Integer variable.
    pub fn set_integer(&mut self, vr: u32, v: i32, name: &str) -> Result<()> {
        self.set_integers(&[vr], &[v], &[name.to_string()])
    }

    /// Get one Integer variable.
    pub fn get_integer(&self, vr: u32, name: &str) -> Result<i32> {
        let mut v = [0];
        self.get_integers(&[vr], &mut v, &[name.to_string()])?;
        Ok(v[0])
    }
}

mod values;

/// The FMI 3.0 name of a function given by its FMI 2.0 name.
fn fmi3_name(f2: &'static str) -> &'static str {
    match f2 {
        "fmi2EnterInitializationMode" => "fmi3EnterInitializationMode",
        "fmi2ExitInitializationMode" => "fmi3ExitInitializationMode",
        "fmi2DoStep" => "fmi3DoStep",
        "fmi2Terminate" => "fmi3Terminate",
        "fmi2GetReal" => "fmi3GetFloat64",
        "fmi2SetReal" => "fmi3SetFloat64",
        "fmi2GetInteger" => "fmi3GetInt32",
        "fmi2SetInteger" => "fmi3SetInt32",
        other => other,
    }
}
