//! Frame statistics and the mode of a still signal (thesis Section 3, Figs. 3.1-3.3).
//!
//! `frame_stats` splits a series into consecutive frames of `frame_len` samples (the thesis uses
//! 1000) and gives the mean and standard deviation of each: warm-up drift shows as a trend of the
//! frame means (up to 20 min for the MotionNode). `mode_value` estimates the constant bias of a
//! still, quantised signal as its most frequent value.

use crate::charact::CharactError;

/// Statistics of one frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FrameStat {
    /// Frame number (0-based).
    pub index: usize,
    /// Time of the frame's first sample from the series start, s.
    pub t_start_s: f64,
    /// Mean, input unit.
    pub mean: f64,
    /// Sample standard deviation (n - 1), input unit.
    pub std: f64,
}

/// Mean and standard deviation per frame (a trailing partial frame is dropped).
pub fn frame_stats(y: &[f64], frame_len: usize, sample_rate_hz: f64) -> Result<Vec<FrameStat>, CharactError> {
    if frame_len < 2 {
        return Err(CharactError::Invalid(format!("frames: frame length {frame_len} must be >= 2")));
    }
    Ok(y
        .chunks_exact(frame_len)
        .enumerate()
        .map(|(index, c)| {
            let n = c.len() as f64;
            let mean = c.iter().sum::<f64>() / n;
            let var = c.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
            FrameStat { index, t_start_s: (index * frame_len) as f64 / sample_rate_hz, mean, std: var.sqrt() }
        })
        .collect())
}

/// The mode of a signal: values are binned with width `bin` (the sensor resolution; if `None`, the
/// smallest positive difference between distinct values, i.e. the quantisation step, or the
/// Freedman-Diaconis width when the data look continuous, more distinct values than n/4), and the
/// mean of the values in the most populated bin is returned.
pub fn mode_value(y: &[f64], bin: Option<f64>) -> Result<f64, CharactError> {
    let mut v: Vec<f64> = y.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return Err(CharactError::Invalid("mode: no finite samples".into()));
    }
    v.sort_by(f64::total_cmp);
    let width = match bin {
        Some(b) if b > 0.0 => b,
        Some(b) => return Err(CharactError::Invalid(format!("mode: bin width {b} must be > 0"))),
        None => {
            let mut distinct = 1usize;
            let mut min_step = f64::INFINITY;
            for w in v.windows(2) {
                let d = w[1] - w[0];
                if d > 0.0 {
                    distinct += 1;
                    min_step = min_step.min(d);
                }
            }
            if distinct * 4 <= v.len() && min_step.is_finite() {
                min_step
            } else {
                let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
                let iqr = q(0.75) - q(0.25);
                let fd = 2.0 * iqr / (v.len() as f64).cbrt();
                if fd > 0.0 { fd } else { 1.0 }
            }
        }
    };
    let origin = v[0] - 0.5 * width;
    let (mut best_count, mut best_sum) = (0usize, 0.0);
    let (mut cur_bin, mut cur_count, mut cur_sum) = (i64::MIN, 0usize, 0.0);
    for &x in &v {
        let b = ((x - origin) / width).floor() as i64;
        if b != cur_bin {
            cur_bin = b;
            cur_count = 0;
            cur_sum = 0.0;
        }
        cur_count += 1;
        cur_sum += x;
        if cur_count > best_count {
            best_count = cur_count;
            best_sum = cur_sum;
        }
    }
    Ok(best_sum / best_count as f64)
}
