//! What `navd replay` says about a drive besides its counters: how long the estimator spent in each mode,
//! the drive's vehicle events (docs/events.md) in words and units, and the estimator's own warnings about
//! the installation, in words a person can act on.
//!
//! A wrong mounting shows first at rest: a level, correctly mounted IMU measures the reaction to gravity,
//! a specific force of [0, 0, -g] in the vehicle FRD frame (z down, so "up" is -z). An IMU mounted upside
//! down with the identity `to_vehicle` reads [0, 0, +g]; one on its side reads g on x or y. The estimator
//! counts still periods whose force is far from [0, 0, -g] (`fusion.mounting.still_accel_tolerance_mps2`,
//! `still_tilt_warning_deg`) and keeps the last one's force; this module turns that into a sentence and a
//! corrected `to_vehicle`.

use ecu::{Estimate, Mode, StillForceAnomaly};

/// Time per mode over a replay: each epoch's mode holds until the next epoch.
#[derive(Debug, Default, Clone)]
pub struct ModeTimes {
    seconds: [f64; 4],
    epochs: [u64; 4],
    last: Option<(i64, usize)>,
}

impl ModeTimes {
    /// Adds one output epoch at `t_ns` (navd's output clock).
    pub fn push(&mut self, t_ns: i64, mode: &Mode) {
        let k = mode.index();
        if let Some((t0, k0)) = self.last {
            self.seconds[k0] += ecu::time::ns_to_s((t_ns - t0).max(0));
        }
        self.epochs[k] += 1;
        self.last = Some((t_ns, k));
    }

    /// Total seconds covered.
    pub fn total_s(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// Seconds in mode `k` (index of [`Mode::NAMES`]).
    pub fn seconds(&self, k: usize) -> f64 {
        self.seconds[k]
    }

    /// The Markdown table: mode, time, share, epochs.
    pub fn table(&self) -> String {
        let total = self.total_s();
        let mut s = String::from("| mode | time | share | epochs |\n|---|---|---|---|\n");
        for (k, name) in Mode::NAMES.iter().enumerate() {
            let share = if total > 0.0 { 100.0 * self.seconds[k] / total } else { 0.0 };
            s.push_str(&format!("| {name} | {:.1} s | {share:.1} % | {} |\n", self.seconds[k], self.epochs[k]));
        }
        s
    }
}

const AXES: [&str; 3] = ["x (forward)", "y (right)", "z (down)"];

fn matmul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            // + 0.0: no -0 in what a person reads
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum::<f64>() + 0.0;
        }
    }
    c
}

fn matrix(m: &[[f64; 3]; 3]) -> String {
    let row = |r: &[f64; 3]| format!("[{}, {}, {}]", r[0], r[1], r[2]);
    format!("[{}, {}, {}]", row(&m[0]), row(&m[1]), row(&m[2]))
}

/// The warnings of a replay, one sentence each (empty when there is nothing to say).
pub fn warnings(anomaly: Option<StillForceAnomaly>, to_vehicle: Option<[[f64; 3]; 3]>, modes: &ModeTimes) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(a) = anomaly {
        let f = a.last_f_frd_mps2;
        let (axis, sign) = a.dominant_axis();
        let mut w = format!(
            "at rest the IMU read [{:.2}, {:.2}, {:.2}] m/s^2 in the vehicle frame (FRD, after to_vehicle) in {} still period(s); \
             a level, correctly mounted IMU reads [0, 0, -{:.2}]",
            f[0], f[1], f[2], a.periods, a.gravity_mps2
        );
        if axis == 2 && sign > 0.0 {
            w.push_str(&format!(": the IMU reads {:+.1} on z: is it upside down?", f[2]));
        } else if axis != 2 {
            w.push_str(&format!(": gravity is on {}: is the IMU mounted on its side or on end?", AXES[axis]));
        } else {
            w.push_str(": the vehicle is parked on a steep slope, or the IMU is tilted or faulty");
        }
        if let (Some(r), Some(m)) = (a.axis_correction(), to_vehicle) {
            w.push_str(&format!(
                " Expected to_vehicle = {} (the configured {} turned so that gravity reads on -z; \
                 gravity cannot show a turn about the vertical: drive straight and check that the heading follows the GNSS course)",
                matrix(&matmul(&r, &m)),
                matrix(&m)
            ));
        }
        out.push(w);
    }
    let total = modes.total_s();
    let degraded = modes.seconds(Mode::Degraded.index());
    if total > 0.0 && degraded > 0.2 * total {
        out.push(format!(
            "the estimate was degraded {:.0} % of the time ({degraded:.1} of {total:.1} s): its inputs disagree with each other \
             (a wrong mounting, a wrong unit or sign, or a GNSS with glitches); the estimates of such a drive are not to be trusted",
            100.0 * degraded / total
        ));
    }
    out
}

/// The events of a replay: the frames layer's one table of records (`frames::events::EventList`).
pub use navd::events::EventList;

/// The output frames of a replay by message (Markdown): the six navigation messages, one each per epoch;
/// NAV_CALIB (1 Hz and on change) with where the calibration came from at the end (`status`: the
/// estimator's `calibration_status()`); the event records' two frames.
pub fn output_table(epochs: u64, calib_frames: u64, event_frames: u64, status: Option<ecu::calibration::CalibrationStatus>) -> String {
    let source = status.map_or_else(|| "the estimator learns none".to_string(), |s| format!("{} at the end, {} re-learned", s.source.word(), s.relearns));
    format!(
        "| output message | frames |\n|---|---|\n| {} | {epochs} each |\n| NAV_CALIB ({source}) | {calib_frames} |\n| NAV_EVENT, NAV_EVENT_DETAIL | {event_frames} |\n",
        frames::output::MESSAGE_NAMES.join(", ")
    )
}

/// Whether an estimate is worth a row: nothing is known before the first IMU sample (time 0, no state).
pub fn has_state(e: &Estimate) -> bool {
    e.t_ns != 0 || e.lat_lon_alt.is_some()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_are_timed_until_the_next_epoch() {
        let mut m = ModeTimes::default();
        m.push(0, &Mode::Aligning);
        m.push(1_000_000_000, &Mode::GnssAided);
        m.push(4_000_000_000, &Mode::DeadReckoning { since_ns: 3 });
        m.push(5_000_000_000, &Mode::Degraded);
        assert_eq!(m.seconds(0), 1.0);
        assert_eq!(m.seconds(1), 3.0);
        assert_eq!(m.seconds(2), 1.0);
        assert_eq!(m.seconds(3), 0.0);
        assert!(m.table().contains("| GNSS-aided | 3.0 s | 60.0 % | 1 |"), "{}", m.table());
    }

    #[test]
    fn an_upside_down_imu_gets_a_sentence_and_a_matrix() {
        let a = StillForceAnomaly { periods: 2, last_f_frd_mps2: [0.1, 0.0, 9.8], gravity_mps2: 9.81 };
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut m = ModeTimes::default();
        m.push(0, &Mode::Degraded);
        m.push(10_000_000_000, &Mode::GnssAided);
        let w = warnings(Some(a), Some(id), &m);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("reads +9.8 on z: is it upside down?"), "{}", w[0]);
        assert!(w[0].contains("Expected to_vehicle = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]"), "{}", w[0]);
        assert!(w[1].contains("degraded 100 % of the time"), "{}", w[1]);
        assert!(warnings(None, Some(id), &ModeTimes::default()).is_empty());
    }
}
