//! Reading and setting variables of every FMI scalar type as [`Value`]s (FMI 2.0 Real, Integer,
//! Enumeration, Boolean, String; FMI 3.0 Float32/64, Int8..UInt64, Boolean, String, Enumeration), with the
//! range checks of the setters. A child of [`super`], the only module allowed `unsafe`.

#![allow(unsafe_code)]

use super::{Api, Fmu, Fun, Instance, Value, sys};
use crate::error::{FmiError, Result};
use crate::model_description::BaseType;
use std::ffi::{CStr, CString, c_char};

/// fmi3Get<Type> of `$vrs` through the field `$field` of [`Typed3`], each C value mapped by `$wrap`.
macro_rules! get3 {
    ($self:ident, $t:ident, $vrs:ident, $names:ident, $field:ident, $fname:literal, $zero:expr, $wrap:expr) => {{
        let g = $t.$field.ok_or_else(|| $self.missing($fname))?;
        let mut o = vec![$zero; $vrs.len()];
        // SAFETY: both arrays hold n elements (scalars: nValues = n).
        let s = unsafe { g($self.c, $vrs.as_ptr(), $vrs.len(), o.as_mut_ptr(), $vrs.len()) };
        $self.check($fname, Fun::V3(s), $names)?;
        o.into_iter().map($wrap).collect::<Vec<Value>>()
    }};
}

/// fmi3Set<Type> of one variable through the field `$field` of [`Typed3`].
macro_rules! set3 {
    ($self:ident, $t:ident, $vr:ident, $name:ident, $field:ident, $fname:literal, $x:expr) => {{
        let f = $t.$field.ok_or_else(|| $self.missing($fname))?;
        let x = [$x];
        // SAFETY: one value reference, one value.
        let s = unsafe { f($self.c, &$vr, 1, x.as_ptr(), 1) };
        $self.check($fname, Fun::V3(s), &[$name.to_string()])
    }};
}

/// The text behind an FMU's string pointer (null = empty).
///
/// # Safety
/// `p` is null or NUL-terminated and valid (the FMU keeps it until its next call).
unsafe fn text(p: *const c_char) -> Value {
    // SAFETY: function contract.
    Value::Text(if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() })
}

impl Instance<'_> {
    /// Reads the variables `vrs` of one base type (any type but Binary and Clock) as [`Value`]s;
    /// `names` are used only in error messages. A String text is copied before the next FMU call.
    pub fn get_values(&self, base: BaseType, vrs: &[u32], names: &[String]) -> Result<Vec<Value>> {
        let n = vrs.len();
        Ok(match (&self.fmu.api, base) {
            (_, BaseType::Real) => {
                let mut o = vec![0.0; n];
                self.get_real(vrs, &mut o, names)?;
                o.into_iter().map(Value::Real).collect()
            }
            (_, BaseType::Integer) | (Api::V2(_), BaseType::Enumeration) => {
                let mut o = vec![0; n];
                self.get_integers(vrs, &mut o, names)?;
                o.into_iter().map(|x| Value::Int(i64::from(x))).collect()
            }
            (Api::V2(f), BaseType::Boolean) => {
                let g = f.get_boolean.ok_or_else(|| self.missing("fmi2GetBoolean"))?;
                let mut o: Vec<sys::fmi2Boolean> = vec![0; n];
                // SAFETY: both arrays hold n elements.
                let s = unsafe { g(self.c, vrs.as_ptr(), n, o.as_mut_ptr()) };
                self.check("fmi2GetBoolean", Fun::V2(s), names)?;
                o.into_iter().map(|b| Value::Bool(b != 0)).collect()
            }
            (Api::V2(f), BaseType::String) => {
                let g = f.get_string.ok_or_else(|| self.missing("fmi2GetString"))?;
                let mut o: Vec<*const c_char> = vec![std::ptr::null(); n];
                // SAFETY: both arrays hold n elements.
                let s = unsafe { g(self.c, vrs.as_ptr(), n, o.as_mut_ptr()) };
                self.check("fmi2GetString", Fun::V2(s), names)?;
                // SAFETY: the FMU's texts, valid until its next call.
                o.into_iter().map(|p| unsafe { text(p) }).collect()
            }
            (Api::V3(f), b) => {
                let t = &f.typed;
                match b {
                    BaseType::Float32 => get3!(self, t, vrs, names, get_float32, "fmi3GetFloat32", 0.0, Value::Float32),
                    BaseType::Int8 => get3!(self, t, vrs, names, get_int8, "fmi3GetInt8", 0, |x| Value::Int(x.into())),
                    BaseType::UInt8 => get3!(self, t, vrs, names, get_uint8, "fmi3GetUInt8", 0, |x| Value::UInt(x.into())),
                    BaseType::Int16 => get3!(self, t, vrs, names, get_int16, "fmi3GetInt16", 0, |x| Value::Int(x.into())),
                    BaseType::UInt16 => get3!(self, t, vrs, names, get_uint16, "fmi3GetUInt16", 0, |x| Value::UInt(x.into())),
                    BaseType::UInt32 => get3!(self, t, vrs, names, get_uint32, "fmi3GetUInt32", 0, |x| Value::UInt(x.into())),
                    BaseType::Int64 | BaseType::Enumeration => get3!(self, t, vrs, names, get_int64, "fmi3GetInt64", 0, Value::Int),
                    BaseType::UInt64 => get3!(self, t, vrs, names, get_uint64, "fmi3GetUInt64", 0, Value::UInt),
                    BaseType::Boolean => get3!(self, t, vrs, names, get_boolean, "fmi3GetBoolean", false, Value::Bool),
                    // SAFETY: the FMU's texts, valid until its next call.
                    BaseType::String => get3!(self, t, vrs, names, get_string, "fmi3GetString", std::ptr::null(), |p| unsafe { text(p) }),
                    _ => return Err(self.unreadable(names, b)),
                }
            }
            (Api::V2(_), b) => return Err(self.unreadable(names, b)),
        })
    }

    fn unreadable(&self, names: &[String], base: BaseType) -> FmiError {
        let what = if self.fmu.is_fmi3() { "FMI 3.0" } else { "FMI 2.0" };
        FmiError::Config { path: self.fmu.path.clone(), reason: format!("{}: {base:?} variables cannot be read or set through {what} by this importer", names.join(", ")) }
    }

    /// Sets one variable of base type `base` to `v` (a value of the matching kind: [`Value::Real`] for
    /// Real, `Float32`, `Int`/`UInt` within the type's range, `Bool`, `Text`).
    pub fn set_value(&mut self, base: BaseType, vr: u32, v: &Value, name: &str) -> Result<()> {
        let fmu: &Fmu = self.fmu;
        let mismatch = || FmiError::Config { path: fmu.path.clone(), reason: format!("`{name}`: the value does not fit a {base:?} variable") };
        let int = |v: &Value| match v {
            Value::Int(i) => Some(*i),
            _ => None,
        };
        let uint = |v: &Value| match v {
            Value::UInt(u) => Some(*u),
            Value::Int(i) => u64::try_from(*i).ok(),
            _ => None,
        };
        let fits = |x: Option<i64>, lo: i64, hi: i64| x.filter(|x| (lo..=hi).contains(x)).ok_or_else(mismatch);
        match (&fmu.api, base, v) {
            (_, BaseType::Real, Value::Real(x)) => self.set_real(vr, *x, name),
            (_, BaseType::Integer, _) | (Api::V2(_), BaseType::Enumeration, _) => {
                let x = fits(int(v), i64::from(i32::MIN), i64::from(i32::MAX))?;
                self.set_integer(vr, x as i32, name)
            }
            (Api::V2(f), BaseType::Boolean, Value::Bool(b)) => {
                let g = f.set_boolean.ok_or_else(|| self.missing("fmi2SetBoolean"))?;
                let x: sys::fmi2Boolean = (*b).into();
                // SAFETY: one value reference, one value.
                let s = unsafe { g(self.c, &vr, 1, &x) };
                self.check("fmi2SetBoolean", Fun::V2(s), &[name.to_string()])
            }
            (Api::V2(f), BaseType::String, Value::Text(t)) => {
                let g = f.set_string.ok_or_else(|| self.missing("fmi2SetString"))?;
                let c = CString::new(t.as_str()).map_err(|_| mismatch())?;
                let p = c.as_ptr();
                // SAFETY: one value reference, one NUL-terminated text alive during the call.
                let s = unsafe { g(self.c, &vr, 1, &p) };
                self.check("fmi2SetString", Fun::V2(s), &[name.to_string()])
            }
            (Api::V3(f), b, _) => {
                let t = &f.typed;
                match (b, v) {
                    (BaseType::Float32, Value::Float32(x)) => set3!(self, t, vr, name, set_float32, "fmi3SetFloat32", *x),
                    (BaseType::Int8, _) => set3!(self, t, vr, name, set_int8, "fmi3SetInt8", fits(int(v), -128, 127)? as i8),
                    (BaseType::Int16, _) => set3!(self, t, vr, name, set_int16, "fmi3SetInt16", fits(int(v), -32768, 32767)? as i16),
                    (BaseType::Int64 | BaseType::Enumeration, _) => set3!(self, t, vr, name, set_int64, "fmi3SetInt64", int(v).ok_or_else(mismatch)?),
                    (BaseType::UInt8, _) => set3!(self, t, vr, name, set_uint8, "fmi3SetUInt8", u8::try_from(uint(v).ok_or_else(mismatch)?).map_err(|_| mismatch())?),
                    (BaseType::UInt16, _) => set3!(self, t, vr, name, set_uint16, "fmi3SetUInt16", u16::try_from(uint(v).ok_or_else(mismatch)?).map_err(|_| mismatch())?),
                    (BaseType::UInt32, _) => set3!(self, t, vr, name, set_uint32, "fmi3SetUInt32", u32::try_from(uint(v).ok_or_else(mismatch)?).map_err(|_| mismatch())?),
                    (BaseType::UInt64, _) => set3!(self, t, vr, name, set_uint64, "fmi3SetUInt64", uint(v).ok_or_else(mismatch)?),
                    (BaseType::Boolean, Value::Bool(x)) => set3!(self, t, vr, name, set_boolean, "fmi3SetBoolean", *x),
                    (BaseType::String, Value::Text(x)) => {
                        let c = CString::new(x.as_str()).map_err(|_| mismatch())?;
                        set3!(self, t, vr, name, set_string, "fmi3SetString", c.as_ptr())
                    }
                    _ => Err(mismatch()),
                }
            }
            _ => Err(mismatch()),
        }
    }
}
