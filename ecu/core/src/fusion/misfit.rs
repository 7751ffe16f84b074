//! Is a restored calibration still this car's? (issue #19 item 4) A calibration restored from the state
//! file may no longer fit: the IMU was remounted, the file came from another car. Its values are then
//! wrong by far more than their restored sigmas, and the updates they enter are inconsistent: the
//! non-holonomic constraint and the odometer see a wrong mounting, the CAN yaw rate a wrong gyro bias
//! or offset, the GNSS velocity the dead reckoning those bring.
//!
//! Test: from the alignment after a restore, the NIS of the tested NHC, odometer, CAN yaw-rate and GNSS
//! velocity updates (at most one per kind and second, so that the terms are close to independent) are
//! summed over windows of [`WINDOW_S`]; with a calibration that fits, a window's sum is chi-square with
//! the summed degrees of freedom D. A window is inconsistent when its sum exceeds the chi-square quantile
//! at 1 - [`WINDOW_FALSE_ALARM`] (Wilson-Hilferty for D > 3); [`PERSIST_WINDOWS`] inconsistent windows
//! among the last [`RECENT_WINDOWS`] are a misfit, so a consistent filter raises a false alarm with
//! probability C(6, 3) 1e-9 = 2e-8 per window (independent windows) and a misfit is detected after
//! three inconsistent windows, at the earliest `PERSIST_WINDOWS * WINDOW_S` seconds of driving.
//!
//! On a misfit the restored calibration is dropped ([`super::FusionEkf::relearn_calibration`]): the
//! odometer scale, yaw-rate offset and mounting return to their cold-start values, every calibration
//! state's covariance to its cold-start prior (cross terms zero), and the biases keep their current
//! values with the cold-start prior sigma, so the filter learns all of them again as on a cold start.
//! Counted in `stats().calibration_relearns`; the monitor then stops (there is no restore left to doubt).

use super::aiding::MeasKind;

/// Length of one window, s.
pub const WINDOW_S: f64 = 20.0;
/// Probability that one window of a calibration that fits is called inconsistent.
pub const WINDOW_FALSE_ALARM: f64 = 1e-3;
/// Inconsistent windows among the last [`RECENT_WINDOWS`] that make a misfit.
pub const PERSIST_WINDOWS: u32 = 3;
/// The windows looked back over.
pub const RECENT_WINDOWS: u32 = 6;
/// The standard normal quantile at 1 - [`WINDOW_FALSE_ALARM`] (scipy.stats.norm.ppf(0.999)).
const Z_FALSE_ALARM: f64 = 3.090_232_306_167_813;

/// Whether `kind`'s NIS is monitored.
fn monitored(kind: MeasKind) -> bool {
    matches!(kind, MeasKind::Nhc | MeasKind::Wheel | MeasKind::YawRate | MeasKind::GnssVel)
}

/// Upper chi-square quantile at 1 - [`WINDOW_FALSE_ALARM`] for `dof` degrees of freedom
/// (Wilson-Hilferty; within 0.3 % of scipy.stats.chi2.ppf from 20 degrees of freedom).
pub fn chi2_upper(dof: u32) -> f64 {
    let d = f64::from(dof.max(1));
    let c = 2.0 / (9.0 * d);
    d * (1.0 - c + Z_FALSE_ALARM * c.sqrt()).powi(3)
}

/// The windowed NIS test of a restored calibration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MisfitMonitor {
    window_start_ns: Option<i64>,
    nis_sum: f64,
    dof: u32,
    /// Inconsistent (bit set) or consistent windows, the last in bit 0.
    recent: u32,
    /// Windows tested.
    pub windows: u64,
    /// Inconsistent windows.
    pub bad_windows: u64,
    /// The last window's sum of NIS over its chi-square quantile (above 1: inconsistent).
    pub last_ratio: f64,
    last_counted_ns: [Option<i64>; MeasKind::COUNT],
}

impl MisfitMonitor {
    /// One tested update (`m` rows, NIS `nis`) at `t_ns`; `true` when it completes a misfit.
    pub fn push(&mut self, kind: MeasKind, m: usize, nis: f64, t_ns: i64) -> bool {
        if !monitored(kind) || !nis.is_finite() {
            return false;
        }
        let k = kind as usize;
        if self.last_counted_ns[k].is_some_and(|t| t_ns - t < 1_000_000_000) {
            return false;
        }
        self.last_counted_ns[k] = Some(t_ns);
        let start = *self.window_start_ns.get_or_insert(t_ns);
        self.nis_sum += nis;
        self.dof += m as u32;
        if crate::time::ns_to_s(t_ns - start) < WINDOW_S {
            return false;
        }
        self.windows += 1;
        self.last_ratio = self.nis_sum / chi2_upper(self.dof);
        let bad = self.last_ratio > 1.0;
        self.bad_windows += u64::from(bad);
        self.recent = ((self.recent << 1) | u32::from(bad)) & ((1 << RECENT_WINDOWS) - 1);
        self.window_start_ns = None;
        self.nis_sum = 0.0;
        self.dof = 0;
        self.recent.count_ones() >= PERSIST_WINDOWS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scipy.stats.chi2.ppf(0.999, D) for D = 20, 100, 300: 45.315, 149.449, 381.425.
    #[test]
    fn quantile_matches_scipy() {
        for (d, want) in [(20, 45.315), (100, 149.449), (300, 381.425)] {
            let got = chi2_upper(d);
            assert!((got - want).abs() / want < 3e-3, "D {d}: {got} vs {want}");
        }
    }

    /// Updates at 1 Hz per kind, NIS = dof (consistent): never a misfit; NIS 5x dof: a misfit at the
    /// third inconsistent window among the last six, consistent windows in between or not.
    #[test]
    fn three_inconsistent_windows_of_six_are_a_misfit() {
        let feed = |mon: &mut MisfitMonitor, t0: i64, secs: i64, scale: f64| -> Option<i64> {
            for s in 0..secs {
                let t = t0 + s * 1_000_000_000;
                for (kind, m) in [(MeasKind::Nhc, 2), (MeasKind::Wheel, 1), (MeasKind::Zupt, 3)] {
                    if mon.push(kind, m, scale * m as f64, t) {
                        return Some(s);
                    }
                    // a second one in the same second is not counted
                    assert!(!mon.push(kind, m, 1e6, t + 1));
                }
            }
            None
        };
        let mut mon = MisfitMonitor::default();
        assert_eq!(feed(&mut mon, 0, 600, 1.0), None);
        assert_eq!(mon.bad_windows, 0);
        let mut bad = MisfitMonitor::default();
        // a window closes at the first update 20 s or more after its first (the next update opens the
        // next): windows [0, 20], [20, 40] inconsistent; [40, 60] mostly consistent (40-41 s at 5x, 42-62 s
        // at 1x); [60, 80] at 5x: the third inconsistent window of the last four, at 80 s.
        assert_eq!(feed(&mut bad, 0, 42, 5.0), None, "two windows");
        assert_eq!(bad.bad_windows, 2);
        assert_eq!(feed(&mut bad, 42_000_000_000, 21, 1.0), None, "a consistent window");
        assert_eq!(feed(&mut bad, 63_000_000_000, 100, 5.0), Some(80 - 63), "the third inconsistent one");
        assert_eq!(bad.bad_windows, 3);
        // inconsistent windows further apart than six windows never add up
        let mut sparse = MisfitMonitor::default();
        for k in 0..10 {
            assert_eq!(feed(&mut sparse, k * 168_000_000_000, 21, 5.0), None);
            assert_eq!(feed(&mut sparse, k * 168_000_000_000 + 21_000_000_000, 147, 1.0), None);
        }
        assert!(sparse.bad_windows >= 10);
    }
}
