//! Six-position accelerometer calibration (thesis Section 2.3, Table 2.1).
//!
//! The IMU rests with each axis pointing up and then down. A still accelerometer measures the
//! specific force, which points up with magnitude g, so with the model `f_meas = (1 + s) f + b`
//! the axis reads `f_up = (1 + s) g + b` and `f_down = -(1 + s) g + b`:
//! `b = (f_up + f_down)/2`, `s = (f_up - f_down)/(2 g) - 1`. The axis's readings in the other four
//! positions give the cross-axis terms (misalignment), reported as the mean of the off-axis
//! readings over the other four positions relative to g (small-angle, bias removed).

use crate::charact::CharactError;

/// Mean specific force (m/s^2, sensor axes) in each of the six positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SixPositions {
    /// `[x up, x down, y up, y down, z up, z down]`, each the mean vector `[fx, fy, fz]`.
    pub means_mps2: [[f64; 3]; 6],
}

/// Result per axis.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SixPosCalibration {
    /// Bias per axis, m/s^2.
    pub bias_mps2: [f64; 3],
    /// Scale factor error per axis (dimensionless, 0 = perfect).
    pub scale_factor: [f64; 3],
    /// `cross[i][j]`: reading of axis i per g of specific force along axis j (i != j), rad-like.
    pub cross_axis: [[f64; 3]; 3],
}

/// Computes bias, scale factor and cross-axis sensitivity; `g_mps2` is local gravity.
pub fn six_position(p: &SixPositions, g_mps2: f64) -> Result<SixPosCalibration, CharactError> {
    if g_mps2.is_nan() || g_mps2 <= 0.0 {
        return Err(CharactError::Invalid(format!("sixpos: gravity {g_mps2} must be > 0")));
    }
    let mut bias = [0.0; 3];
    let mut sf = [0.0; 3];
    for i in 0..3 {
        let up = p.means_mps2[2 * i][i];
        let down = p.means_mps2[2 * i + 1][i];
        if up <= down {
            return Err(CharactError::Invalid(format!(
                "sixpos: axis {i} reads {up} up and {down} down; positions out of order?"
            )));
        }
        bias[i] = 0.5 * (up + down);
        sf[i] = (up - down) / (2.0 * g_mps2) - 1.0;
    }
    let mut cross = [[0.0; 3]; 3];
    for (i, row) in cross.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            if i != j {
                let up = p.means_mps2[2 * j][i];
                let down = p.means_mps2[2 * j + 1][i];
                *c = (up - down) / (2.0 * g_mps2);
            }
        }
    }
    Ok(SixPosCalibration { bias_mps2: bias, scale_factor: sf, cross_axis: cross })
}
