//! Magnetometer hard- and soft-iron calibration by ellipsoid fitting (thesis Section 4: the
//! magnetometer gives the heading when GNSS is unavailable; its calibration is part of the attitude
//! procedure).
//!
//! Model: `m_meas = S m_true + b`, b the hard-iron offset, S the soft-iron (and scale) matrix. The
//! measurements of a constant field of magnitude F under all attitudes lie on the ellipsoid
//! `(m - b)^T A (m - b) = 1`, `A = S^-T S^-1 / F^2`. The general quadric
//! `a x^2 + b y^2 + c z^2 + 2f yz + 2g xz + 2h xy + 2p x + 2q y + 2r z = 1` is fitted by linear least
//! squares; then `b = -M^-1 [p q r]` with `M` the symmetric matrix of the quadratic part, and
//! `A = M / (1 + b^T M b)`. The correction is `m_cal = W (m - b)`, `W = F A^(1/2)` (symmetric
//! square root): S is only determined up to a rotation, and the symmetric choice assumes none
//! (a rotation of the magnetometer against the IMU needs a separate alignment).
//!
//! Observability: the fit needs the field to sweep a good part of the sphere. The spread of the
//! measurement directions (eigenvalues of the covariance of `m - mean`) and the condition of the
//! least-squares system are checked; a recording that only turns a few degrees (a straight drive)
//! is rejected rather than "calibrated".

use nalgebra::{DMatrix, DVector, Matrix3, SymmetricEigen, Vector3};

use crate::charact::CharactError;

/// Result of the ellipsoid fit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MagCalibration {
    /// Hard-iron offset b, input unit (uT).
    pub hard_iron: [f64; 3],
    /// Soft-iron correction W (row-major): `m_cal = W (m - b)`.
    pub soft_iron_correction: [[f64; 3]; 3],
    /// Field magnitude the calibrated vectors are scaled to (uT).
    pub field_norm: f64,
    /// RMS of `|m_cal| - field_norm` over the fit data (uT).
    pub rms_norm_residual: f64,
    /// Coverage of the data, [`direction_spread`]: near 0 means a line, a point or a plane.
    pub direction_spread: f64,
    /// Condition number of the least-squares normal matrix (column-scaled).
    pub condition: f64,
}

impl MagCalibration {
    /// Applies the calibration to one reading.
    pub fn apply(&self, m: &Vector3<f64>) -> Vector3<f64> {
        let w = Matrix3::from_fn(|i, j| self.soft_iron_correction[i][j]);
        w * (m - Vector3::from(self.hard_iron))
    }
}

/// Coverage of the data: `sqrt(lambda_min) / median|m|`, with `lambda_min` the smallest eigenvalue
/// of the covariance of the readings. The cloud must extend a fair fraction of the field magnitude
/// along every axis: for readings that sweep the whole sphere it is about 0.5; for a straight drive
/// (one direction plus noise) or a flat turn-table (a plane) it is near 0.
pub fn direction_spread(m: &[Vector3<f64>]) -> f64 {
    if m.len() < 2 {
        return 0.0;
    }
    let mean = m.iter().fold(Vector3::zeros(), |a, v| a + v) / m.len() as f64;
    let cov = m.iter().fold(Matrix3::zeros(), |a, v| a + (v - mean) * (v - mean).transpose()) / m.len() as f64;
    let lo = SymmetricEigen::new(cov).eigenvalues.min().max(0.0);
    let mut norms: Vec<f64> = m.iter().map(|v| v.norm()).collect();
    norms.sort_by(f64::total_cmp);
    let med = norms[norms.len() / 2];
    if med > 0.0 { lo.sqrt() / med } else { 0.0 }
}

/// Fits hard and soft iron; `field_norm` is the local field magnitude (uT) or `None` to keep the
/// fitted mean magnitude. Rejects data whose `direction_spread` is below `min_spread` (0.05 is a
/// reasonable floor: the thinnest axis of the data cloud has a standard deviation of at least 5 % of
/// the field magnitude).
pub fn fit_ellipsoid(m: &[Vector3<f64>], field_norm: Option<f64>, min_spread: f64) -> Result<MagCalibration, CharactError> {
    if m.len() < 12 {
        return Err(CharactError::Invalid(format!("magcal: {} samples, need at least 12", m.len())));
    }
    let spread = direction_spread(m);
    if spread < min_spread {
        return Err(CharactError::Invalid(format!(
            "magcal: not observable: direction spread {spread:.2e} < {min_spread} (the field barely changed direction; \
             turn the sensor through many headings and tilts)"
        )));
    }
    // centre and scale for conditioning
    let c0 = m.iter().fold(Vector3::zeros(), |a, v| a + v) / m.len() as f64;
    let s0 = (m.iter().map(|v| (v - c0).norm_squared()).sum::<f64>() / m.len() as f64).sqrt().max(1e-12);
    let n = m.len();
    let mut a = DMatrix::zeros(n, 9);
    let b = DVector::from_element(n, 1.0);
    for (i, v) in m.iter().enumerate() {
        let u = (v - c0) / s0;
        let (x, y, z) = (u.x, u.y, u.z);
        let row = [x * x, y * y, z * z, 2.0 * y * z, 2.0 * x * z, 2.0 * x * y, 2.0 * x, 2.0 * y, 2.0 * z];
        for (j, r) in row.iter().enumerate() {
            a[(i, j)] = *r;
        }
    }
    let ata = a.transpose() * &a;
    let ev = SymmetricEigen::new(ata.clone()).eigenvalues;
    let condition = ev.max() / ev.min().abs().max(1e-300);
    let sol = ata
        .try_inverse()
        .map(|inv| inv * a.transpose() * b)
        .ok_or_else(|| CharactError::Invalid("magcal: singular least-squares system".into()))?;
    let mq = Matrix3::new(sol[0], sol[5], sol[4], sol[5], sol[1], sol[3], sol[4], sol[3], sol[2]);
    let lin = Vector3::new(sol[6], sol[7], sol[8]);
    let mq_inv = mq.try_inverse().ok_or_else(|| CharactError::Invalid("magcal: degenerate quadric".into()))?;
    let centre_u = -(mq_inv * lin);
    let k = 1.0 + centre_u.dot(&(mq * centre_u));
    let a_u = mq / k;
    let eig = SymmetricEigen::new(a_u);
    if eig.eigenvalues.min() <= 0.0 {
        return Err(CharactError::Invalid("magcal: fitted quadric is not an ellipsoid".into()));
    }
    let sqrt_a = eig.eigenvectors * Matrix3::from_diagonal(&eig.eigenvalues.map(f64::sqrt)) * eig.eigenvectors.transpose();
    // back to input units: u = (m - c0)/s0, so (m - b)^T (A_u/s0^2) (m - b) = 1
    let hard = c0 + centre_u * s0;
    let w_unit = sqrt_a / s0; // maps m - b to the unit sphere
    // without a given field magnitude, keep the mean raw radius of the (hard-iron removed) data
    let norm = match field_norm {
        Some(f) if f > 0.0 => f,
        _ => m.iter().map(|v| (v - hard).norm()).sum::<f64>() / n as f64,
    };
    let w = w_unit * norm;
    let rms = (m.iter().map(|v| ((w * (v - hard)).norm() - norm).powi(2)).sum::<f64>() / n as f64).sqrt();
    Ok(MagCalibration {
        hard_iron: [hard.x, hard.y, hard.z],
        soft_iron_correction: [[w[(0, 0)], w[(0, 1)], w[(0, 2)]], [w[(1, 0)], w[(1, 1)], w[(1, 2)]], [w[(2, 0)], w[(2, 1)], w[(2, 2)]]],
        field_norm: norm,
        rms_norm_residual: rms,
        direction_spread: spread,
        condition,
    })
}

/// Reference-aided hard iron: with known attitudes (`r_ned_from_frd`) and the local field in NED
/// (`m_ned`, uT), the least-squares offset is the mean of `m_frd - R^T m_ned`. Only meaningful
/// as a floor when the recording cannot support an ellipsoid fit; it uses the reference.
pub fn hard_iron_from_reference(m_frd: &[Vector3<f64>], r_ned_from_frd: &[Matrix3<f64>], m_ned: &Vector3<f64>) -> Vector3<f64> {
    let n = m_frd.len().min(r_ned_from_frd.len()).max(1);
    m_frd.iter().zip(r_ned_from_frd).fold(Vector3::zeros(), |a, (m, r)| a + (m - r.transpose() * m_ned)) / n as f64
}
