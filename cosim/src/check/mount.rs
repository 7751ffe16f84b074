//! drive.toml's `to_vehicle`: a rotation (orthonormal, determinant +1). A matrix written with a few
//! decimals is ordinary input and is replaced by the nearest rotation; a real non-rotation is an error.

use nalgebra::Matrix3;

use super::Report;
use crate::drive::Drive;

/// Orthonormality errors up to this are re-orthonormalised with a note (a matrix with 4 or more decimals).
const NOTE_MAX: f64 = 1e-4;
/// Up to this the matrix is re-orthonormalised with a warning (2 to 3 decimals); above it is an error.
const WARN_MAX: f64 = 1e-2;
/// Below this the matrix is used as written (float rounding of an exact rotation).
const EXACT: f64 = 1e-9;

/// The largest |(M M^T - I)_ij|: 0 for a rotation, about 1e-6 for one written with 6 decimals.
pub fn orthonormality_error(m: &Matrix3<f64>) -> f64 {
    (m * m.transpose() - Matrix3::identity()).abs().max()
}

/// The rotation nearest to `m` in the Frobenius norm (`U V^T` of its SVD), when `m` has a positive
/// determinant and full rank.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let det = m.determinant();
    if det.is_nan() || det <= 0.0 {
        return None;
    }
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let r = u * vt;
    (r.determinant() > 0.0).then_some(r)
}

/// Checks `to_vehicle`; returns the nearest rotation when the written matrix is to be replaced.
pub(crate) fn check(d: &Drive, r: &mut Report) -> Option<Matrix3<f64>> {
    let m = d.meta.to_vehicle();
    let key = Some("imu.to_vehicle");
    if m.iter().any(|x| !x.is_finite()) {
        r.error("drive.toml", None, key, "has a value that is not a finite number: expected a rotation matrix".into());
        return None;
    }
    let err = orthonormality_error(&m);
    let det = m.determinant();
    r.measured("drive.toml", format!("to_vehicle orthonormality error {err:.2e}, determinant {det:.9}"));
    let rows: Vec<String> = (0..3).map(|i| format!("{:.6}", m.row(i).norm())).collect();
    let shape = format!("orthonormality error {err:.2e} (largest |M M^T - I|), row lengths {}, determinant {det:.6}", rows.join(", "));
    if det < 0.0 {
        r.error(
            "drive.toml",
            None,
            key,
            format!("is a reflection, not a rotation ({shape}): is an axis sign flipped? expected a rotation with v_vehicle = M v_sensor, determinant +1"),
        );
        return None;
    }
    if err <= EXACT {
        return None;
    }
    if err > WARN_MAX {
        r.error("drive.toml", None, key, format!("is not a rotation ({shape}): expected orthonormal rows, determinant +1"));
        return None;
    }
    let Some(fixed) = nearest_rotation(&m) else {
        r.error("drive.toml", None, key, format!("is not a rotation ({shape})"));
        return None;
    };
    let change = (fixed - m).abs().max();
    let msg = format!("{shape}: replaced by the nearest rotation (largest change of an element {change:.2e})");
    if err <= NOTE_MAX {
        r.note("drive.toml", None, key, msg);
    } else {
        r.warn("drive.toml", None, key, format!("{msg}; more decimals would say which rotation is meant"));
    }
    Some(fixed)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn six_decimals_are_fixed() {
        let a = 0.3f64;
        let exact = Matrix3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0);
        let rounded = exact.map(|x| (x * 1e6).round() / 1e6);
        let e = orthonormality_error(&rounded);
        assert!(e > 1e-8 && e < 2e-6, "{e}");
        let r = nearest_rotation(&rounded).unwrap();
        assert!(orthonormality_error(&r) < 1e-14);
        assert!((r - exact).abs().max() < 1e-6);
    }
}
