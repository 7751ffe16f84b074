//! The block `navcal identify` writes: the fusion filter's IMU noise keys, `[filter.fusion.imu]`, exactly as
//! navd's configuration (`[filter]` is an `ecu::EstimatorConfig`) and cosim's per-vehicle files
//! (docs/fusion/configs, the same `[filter]` table) read them. One schema: the file navcal writes is
//! pasted into, or appended to, either configuration as it is.
//!
//! From the per-axis fits (IEEE Std 952 terms, sensor axes in the order the columns were given, x y z):
//! - `gyro_arw_radps_per_sqrt_hz`: the angle random walk N of the x and y gyros, their root mean square
//!   (the filter has one value for both tilt axes; RMS keeps the noise power);
//! - `gyro_arw_z_radps_per_sqrt_hz`: N of the z gyro (yaw), which on a car often differs from x/y by a
//!   factor of several (engine vibration couples into roll and pitch);
//! - `accel_vrw_mps2_per_sqrt_hz`: the velocity random walk N of the accelerometer axes, their RMS. This is
//!   the sensor's own noise; the filter's default (5e-3) also covers model error (vibration, lever arm), so a
//!   still bench figure is a lower bound for a moving car;
//! - `gyro_bias_gm_*` / `accel_bias_gm_*`: the first-order Gauss-Markov bias, only when it was fitted
//!   (`--gauss-markov`): the RMS of the axes' stationary sigmas and the mean correlation time. A bias
//!   instability B alone is not a Gauss-Markov process, so it goes into a comment, not into a key.

use std::collections::BTreeMap;

use crate::charact::identify::{NoiseFit, Term};
use crate::error::CosimError;

/// Which sensor a fit is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorKind {
    /// Accelerometer, m/s^2.
    Accel,
    /// Gyro, rad/s.
    Gyro,
}

/// The keys of `[filter.fusion.imu]` one kind of sensor sets.
pub const fn keys_of(kind: SensorKind) -> &'static [&'static str] {
    match kind {
        SensorKind::Accel => &["accel_vrw_mps2_per_sqrt_hz", "accel_bias_gm_std_mps2", "accel_bias_gm_tau_s"],
        SensorKind::Gyro => &[
            "gyro_arw_radps_per_sqrt_hz",
            "gyro_arw_z_radps_per_sqrt_hz",
            "gyro_bias_gm_std_radps",
            "gyro_bias_gm_tau_s",
        ],
    }
}

/// One key with the value and a short note on where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterKey {
    /// Key inside `[filter.fusion.imu]`.
    pub key: &'static str,
    /// Value in the key's unit.
    pub value: f64,
    /// Where it came from (a comment after the value).
    pub note: String,
}

fn rms(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt())
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The filter keys from the fits of up to three axes (x, y, z, in that order).
pub fn filter_keys(kind: SensorKind, fits: &[NoiseFit]) -> Vec<FilterKey> {
    let fits = &fits[..fits.len().min(3)];
    let term = |f: &NoiseFit, t: Term| f.get(t).map(|e| e.value);
    let axes_with = |t: Term, which: &[usize]| -> (Vec<f64>, String) {
        let mut vals = Vec::new();
        let mut names = Vec::new();
        for &i in which {
            if let Some(v) = fits.get(i).and_then(|f| term(f, t)) {
                vals.push(v);
                names.push(AXES[i]);
            }
        }
        (vals, names.join(", "))
    };
    let mut out = Vec::new();
    let mut push = |key: &'static str, value: Option<f64>, note: String| {
        if let Some(value) = value.filter(|v| v.is_finite() && *v > 0.0) {
            out.push(FilterKey { key, value, note });
        }
    };
    let all: Vec<usize> = (0..fits.len()).collect();
    match kind {
        SensorKind::Gyro => {
            let (xy, names) = axes_with(Term::White, &[0, 1]);
            push("gyro_arw_radps_per_sqrt_hz", rms(&xy), format!("N of gyro {names} (RMS)"));
            let (z, _) = axes_with(Term::White, &[2]);
            push("gyro_arw_z_radps_per_sqrt_hz", z.first().copied(), "N of gyro z".into());
            let (s, names) = axes_with(Term::GaussMarkovSigma, &all);
            push("gyro_bias_gm_std_radps", rms(&s), format!("Gauss-Markov sigma of gyro {names} (RMS)"));
            let (t, names) = axes_with(Term::GaussMarkovTau, &all);
            push("gyro_bias_gm_tau_s", mean(&t), format!("Gauss-Markov time of gyro {names} (mean)"));
        }
        SensorKind::Accel => {
            let (n, names) = axes_with(Term::White, &all);
            push("accel_vrw_mps2_per_sqrt_hz", rms(&n), format!("N of accel {names} (RMS); sensor noise only"));
            let (s, names) = axes_with(Term::GaussMarkovSigma, &all);
            push("accel_bias_gm_std_mps2", rms(&s), format!("Gauss-Markov sigma of accel {names} (RMS)"));
            let (t, names) = axes_with(Term::GaussMarkovTau, &all);
            push("accel_bias_gm_tau_s", mean(&t), format!("Gauss-Markov time of accel {names} (mean)"));
        }
    }
    out
}

/// The keys an earlier navcal file holds in `[filter.fusion.imu]`. The file must hold nothing else: a
/// navcal file is not a whole configuration, and writing over one would lose what is not ours.
pub fn previous_keys(path: &std::path::Path, text: &str) -> Result<BTreeMap<String, f64>, CosimError> {
    let bad = |msg: String| CosimError::Toml { path: path.to_path_buf(), msg };
    let doc: toml::Table = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
    let mut keys = BTreeMap::new();
    let only_block = "holds more than a navcal [filter.fusion.imu] block; write to a new file, or paste the block by hand";
    for (k, v) in &doc {
        let imu = (k == "filter")
            .then_some(v)
            .and_then(|f| f.as_table())
            .filter(|f| f.len() == 1)
            .and_then(|f| f.get("fusion"))
            .and_then(|f| f.as_table())
            .filter(|f| f.len() == 1)
            .and_then(|f| f.get("imu"))
            .and_then(|f| f.as_table())
            .ok_or_else(|| bad(only_block.into()))?;
        for (key, val) in imu {
            let x = val.as_float().ok_or_else(|| bad(format!("filter.fusion.imu.{key} = {val}: expected a number")))?;
            keys.insert(key.clone(), x);
        }
    }
    Ok(keys)
}

/// The TOML text: `header` lines as comments, then `[filter.fusion.imu]` with the new keys, and the keys
/// of `previous` that this kind does not set (so accel and gyro runs can write one file in turn).
pub fn render(kind: SensorKind, header: &[String], keys: &[FilterKey], previous: &BTreeMap<String, f64>) -> String {
    let mut s = String::new();
    for h in header {
        s.push_str("# ");
        s.push_str(h);
        s.push('\n');
    }
    s.push_str("[filter.fusion.imu]\n");
    for k in keys {
        s.push_str(&format!("{} = {:.4e}   # {}\n", k.key, k.value, k.note));
    }
    let ours = keys_of(kind);
    for (key, value) in previous {
        if !ours.contains(&key.as_str()) {
            s.push_str(&format!("{key} = {value:.4e}   # kept from the file's earlier run\n"));
        }
    }
    s
}

/// Whether a fit's chi-square is beyond what its degrees of freedom allow: above dof + 3 sqrt(2 dof) (the
/// chi-square distribution's mean plus three standard deviations; about the 99.7 % point for dof >= 5).
pub fn poor_fit(fit: &NoiseFit) -> bool {
    let dof = fit.dof as f64;
    fit.dof > 0 && fit.chi2 > dof + 3.0 * (2.0 * dof).sqrt()
}
