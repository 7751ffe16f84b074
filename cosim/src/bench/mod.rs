//! The outage benchmark of docs/contracts/outage-benchmark.md, for any estimator implementing [`Nav`].
//!
//! Protocol (the note, exactly):
//! - GNSS reaches the estimator at 1 Hz: of the drive's GNSS epochs, the one nearest each whole second of
//!   the drive clock is kept ([`select_gnss_1hz`]); every other sensor flows at its recorded rate; the
//!   truth is never fed.
//! - Outage windows for L in {30, 60, 90} s start at `t0 = first GNSS epoch + 120 s` (drives under 3
//!   minutes: + 15 s) and then every 60 s, while the window ends before the last truth epoch; lengths
//!   with no window are left out. Each window is its own replay from the start of the drive, in which no
//!   GNSS sample with `start <= t <= end` reaches the estimator; a replay stops after the window's end.
//! - Metrics per window: see [`metrics`]. Plus one replay without outage for the whole-drive position RMSE
//!   and distance.
//!
//! Up to a window's start its replay is the no-outage replay, sample for sample, so [`run_with_progress`]
//! replays the drive once and forks the estimator ([`NavClone`]) just before the first sample at each
//! window start; each fork then goes on with that window's GNSS withheld. Estimators are plain data and
//! deterministic, so this gives the estimates of [`replay`] from the start exactly (a test compares them),
//! in about a fifth of the work on a 10-minute drive.
//!
//! The input stream handed to estimators is the core's own samples ([`ecu::Sample`]) in the VEHICLE frame:
//! IMU and magnetometer samples are rotated by drive.toml's `to_vehicle` and IMU times shifted by
//! `time_offset_s` (the best-known mounting is part of the drive, not of the estimator). A generic CSV
//! drive's samples become the core's directly ([`input_stream`]); a recorded drive's frames go through
//! navd's input mapper and rolling-counter check, as in the car ([`crate::drive::navd_path`],
//! [`stream_of`]).

pub mod ablation;
pub mod consistency;
pub mod ecu_adapter;
pub mod estimators;
pub mod metrics;
pub mod report;
pub mod thesis;

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::drive::{Drive, DriveToml, GnssSample, WheelDirection};
use crate::error::{CosimError, Result};
use crate::geo::Lla;
pub use metrics::{DriveMetrics, WindowMetrics};
pub use report::{BenchReport, LengthStats, Stat};

/// One timestamped input of an estimator: the core's own sample type (vehicle frame FRD, SI, radians,
/// tesla), the type navd's input mapper produces from frames.
pub use ecu::Sample;

/// An estimate of the navigation state at `t_ns`, with optional 1-sigma uncertainties (for the plots'
/// 3-sigma bounds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavEstimate {
    pub t_ns: i64,
    pub pos: Lla,
    pub vel_ned_mps: Vector3<f64>,
    /// Heading (deg clockwise from north); `None` = take it from the velocity.
    pub heading_deg: Option<f64>,
    pub pos_sigma_ned_m: Option<Vector3<f64>>,
    pub vel_sigma_ned_mps: Option<Vector3<f64>>,
    pub heading_sigma_deg: Option<f64>,
    /// Distance travelled since the start as the estimator integrates it (m), when it does (the thesis's
    /// distance estimate); otherwise the benchmark measures the path of the positions.
    pub distance_m: Option<f64>,
}

/// A navigation estimator under test: samples in (time ordered), estimates out. `estimate(t)` may
/// propagate the state from its last sample to `t` without changing it (the benchmark asks at truth
/// epochs, after feeding every sample with a time <= t).
pub trait Nav: NavClone + Send {
    fn feed(&mut self, s: &Sample);
    fn estimate(&self, t_ns: i64) -> Option<NavEstimate>;
}

/// A copy of an estimator in its current state, for the fork at a window start. Every `Clone` [`Nav`]
/// has it.
pub trait NavClone {
    /// The copy.
    fn fork(&self) -> Box<dyn Nav>;
}

impl<T: Nav + Clone + 'static> NavClone for T {
    fn fork(&self) -> Box<dyn Nav> {
        Box::new(self.clone())
    }
}

/// Builds fresh estimators (one per replay) for a drive.
pub trait NavFactory: Sync {
    /// Name used on the command line and in the reports.
    fn name(&self) -> &str;
    /// A fresh estimator for the drive `meta`; `Err` when its configuration does not build (named in the
    /// error: the benchmark stops rather than reporting an estimator that never estimates).
    fn build(&self, meta: &DriveToml) -> Result<Box<dyn Nav>>;
}

/// Keeps, of the GNSS epochs (sorted by time), the one nearest each whole second of the drive clock.
pub fn select_gnss_1hz(gnss: &[ecu::GnssSample]) -> Vec<ecu::GnssSample> {
    let mut out: Vec<(i64, ecu::GnssSample)> = Vec::new();
    for g in gnss {
        let sec = ecu::time::ns_to_s(g.t_ns).round() as i64;
        let dist = (g.t_ns - sec * ecu::time::NS_PER_S).abs();
        match out.last_mut() {
            Some((s, best)) if *s == sec => {
                let bd = (best.t_ns - sec * ecu::time::NS_PER_S).abs();
                if dist < bd {
                    *best = *g;
                }
            }
            _ => out.push((sec, *g)),
        }
    }
    out.into_iter().map(|(_, g)| g).collect()
}

/// The generic CSV drive's fix code as the core's fix: [`crate::drive::csv_fix`] (the frames layer's one
/// table, as the CSV contract has it); an unknown fix (empty column) is taken as a 3-D fix.
pub fn fix_of_code(fix: Option<u8>) -> ecu::GnssFix {
    crate::drive::csv_fix(fix)
}

/// One GNSS epoch of a generic CSV drive as the core's sample (degrees to radians).
fn gnss_sample(g: &GnssSample) -> ecu::GnssSample {
    ecu::GnssSample {
        t_ns: g.t_ns,
        lat_rad: g.lat_deg.to_radians(),
        lon_rad: g.lon_deg.to_radians(),
        alt_m: g.alt_m,
        vel_ned_mps: g.vel_ned_mps,
        fix: fix_of_code(g.fix),
        num_sats: None,
        hdop: None,
        h_acc_m: g.h_acc_m,
        speed_acc_mps: None,
    }
}

/// wheels.csv's direction as the core's.
fn direction(d: WheelDirection) -> ecu::Direction {
    match d {
        WheelDirection::Forward => ecu::Direction::Forward,
        WheelDirection::Reverse => ecu::Direction::Reverse,
        WheelDirection::Unknown => ecu::Direction::Unknown,
    }
}

/// The time-ordered input stream of a generic CSV drive (no frames: its samples become the core's
/// directly): GNSS at 1 Hz, IMU and magnetometer rotated into the vehicle frame by drive.toml's
/// `to_vehicle` (field uT -> T), IMU time offset applied; a wheel sample is its four wheel speeds when it
/// has them, else its vehicle speed.
pub fn input_stream(d: &Drive) -> Vec<Sample> {
    let m: Matrix3<f64> = d.meta.to_vehicle();
    let mut v = Vec::with_capacity(d.imu.len() + d.gnss.len() + d.wheels.len() + d.yaw_rate.len() + d.mag.len());
    for s in &d.imu {
        let a = m * Vector3::from(s.accel_mps2);
        let g = m * Vector3::from(s.gyro_radps);
        v.push(Sample::Imu(ecu::ImuSample { t_ns: s.t_ns, accel_frd_mps2: [a.x, a.y, a.z], gyro_frd_radps: [g.x, g.y, g.z] }));
    }
    v.extend(d.gnss.iter().map(|g| Sample::Gnss(gnss_sample(g))));
    for w in &d.wheels {
        let direction = direction(w.direction);
        match (w.wheels_mps, w.speed_mps) {
            (Some(ws), _) => v.push(Sample::WheelSpeed(ecu::WheelSpeedSample { t_ns: w.t_ns, wheels_mps: ws, direction })),
            (None, Some(s)) => v.push(Sample::VehicleSpeed(ecu::VehicleSpeedSample { t_ns: w.t_ns, speed_mps: s, direction })),
            (None, None) => {}
        }
    }
    v.extend(d.yaw_rate.iter().map(|y| Sample::YawRate(ecu::YawRateSample { t_ns: y.t_ns, yaw_rate_radps: y.yaw_rate_radps })));
    for s in &d.mag {
        let b = m * Vector3::from(s.mag_ut);
        v.push(Sample::Mag(ecu::MagSample { t_ns: s.t_ns, mag_frd_t: [b.x * 1e-6, b.y * 1e-6, b.z * 1e-6] }));
    }
    stream_of(v, d.meta.imu.time_offset_s)
}

/// Order of the sample kinds at one time stamp: IMU, GNSS, speeds, yaw rate, magnetometer.
fn kind_rank(s: &Sample) -> u8 {
    match s {
        Sample::Imu(_) => 0,
        Sample::Gnss(_) => 1,
        Sample::WheelSpeed(_) | Sample::VehicleSpeed(_) => 2,
        Sample::YawRate(_) => 3,
        Sample::Mag(_) => 4,
    }
}

/// The benchmark's input stream from the core's samples (a CSV drive's, or what navd's mapper made of a
/// recorded drive's frames, see [`crate::drive::navd_path`]): IMU times shifted by `imu_time_offset_s`,
/// GNSS thinned to 1 Hz ([`select_gnss_1hz`]), then in time order (stable; at one time stamp by
/// [`kind_rank`], each kind keeping its own order).
pub fn stream_of(samples: Vec<Sample>, imu_time_offset_s: f64) -> Vec<Sample> {
    let off_ns = ecu::time::s_to_ns(imu_time_offset_s);
    let mut gnss = Vec::new();
    let mut v: Vec<Sample> = Vec::with_capacity(samples.len());
    for mut s in samples {
        match &mut s {
            Sample::Gnss(g) => gnss.push(*g),
            Sample::Imu(i) => {
                i.t_ns += off_ns;
                v.push(s);
            }
            _ => v.push(s),
        }
    }
    v.extend(select_gnss_1hz(&gnss).into_iter().map(Sample::Gnss));
    v.sort_by_key(|s| (s.t_ns(), kind_rank(s)));
    v
}

/// One outage window (ns on the drive clock, both ends inclusive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outage {
    pub length_s: u32,
    pub start_ns: i64,
    pub end_ns: i64,
}

/// The benchmark's outage lengths (s).
pub const LENGTHS_S: [u32; 3] = [30, 60, 90];

/// The windows of the protocol for a drive whose 1 Hz GNSS starts at `first_gnss_ns` and whose truth spans
/// `[first_truth_ns, last_truth_ns]`.
pub fn outage_windows(first_gnss_ns: i64, first_truth_ns: i64, last_truth_ns: i64) -> Vec<Outage> {
    let s = ecu::time::NS_PER_S;
    let short = last_truth_ns - first_truth_ns < 180 * s;
    let t0 = first_gnss_ns + if short { 15 } else { 120 } * s;
    let mut out = Vec::new();
    for &l in &LENGTHS_S {
        let mut start = t0;
        while start + i64::from(l) * s < last_truth_ns {
            out.push(Outage { length_s: l, start_ns: start, end_ns: start + i64::from(l) * s });
            start += 60 * s;
        }
    }
    out
}

/// The estimates of one replay at the truth epochs it covers (None where the estimator had none).
pub type Track = Vec<Option<NavEstimate>>;

/// Replays `stream` into a fresh estimator, withholding GNSS during `outage`, and returns its estimate at
/// each truth epoch up to `until_ns` (all truth epochs if `None`).
pub fn replay(
    factory: &dyn NavFactory,
    meta: &DriveToml,
    stream: &[Sample],
    truth_t_ns: &[i64],
    outage: Option<&Outage>,
    until_ns: Option<i64>,
) -> Result<Track> {
    let mut nav = factory.build(meta)?;
    let mut out = Vec::with_capacity(truth_t_ns.len());
    advance(nav.as_mut(), stream, truth_t_ns, &mut Cursor::default(), outage, until_ns, None, &mut out);
    Ok(out)
}

/// Where a replay stands: the next sample of the stream, the next truth epoch to estimate at.
#[derive(Debug, Clone, Copy, Default)]
struct Cursor {
    k: usize,
    i: usize,
}

/// The replay loop from `at`: feeds every sample up to each truth epoch (GNSS inside `outage` withheld),
/// then estimates there, up to `until_ns`. With `stop_before_ns`, returns `true` as soon as the next
/// sample to feed is at or after that time (the fork point; the estimate of the epoch in progress is not
/// taken yet). `false`: the truth or `until_ns` ran out.
#[allow(clippy::too_many_arguments)]
fn advance(
    nav: &mut dyn Nav,
    stream: &[Sample],
    truth_t_ns: &[i64],
    at: &mut Cursor,
    outage: Option<&Outage>,
    until_ns: Option<i64>,
    stop_before_ns: Option<i64>,
    out: &mut Track,
) -> bool {
    while let Some(&t) = truth_t_ns.get(at.i) {
        if until_ns.is_some_and(|u| t > u) {
            return false;
        }
        while let Some(s) = stream.get(at.k) {
            if s.t_ns() > t {
                break;
            }
            if stop_before_ns.is_some_and(|f| s.t_ns() >= f) {
                return true;
            }
            let withheld = matches!(s, Sample::Gnss(g) if outage.is_some_and(|o| g.t_ns >= o.start_ns && g.t_ns <= o.end_ns));
            if !withheld {
                nav.feed(s);
            }
            at.k += 1;
        }
        out.push(nav.estimate(t));
        at.i += 1;
    }
    false
}

/// The no-outage track and one track per window, by one replay forked at the window starts (module doc).
fn forked_tracks(
    factory: &dyn NavFactory,
    meta: &DriveToml,
    stream: &[Sample],
    truth_t_ns: &[i64],
    windows: &[Outage],
    progress: &(dyn Fn() + Sync),
) -> Result<(Track, Vec<Track>)> {
    // Windows by start: the replay stops before each start and forks once per window there (windows of
    // every length share a start; at a start already reached `advance` stops at once).
    let mut by_start: Vec<usize> = (0..windows.len()).collect();
    by_start.sort_by_key(|&w| windows[w].start_ns);
    let mut nav = factory.build(meta)?;
    let mut at = Cursor::default();
    let mut full = Vec::with_capacity(truth_t_ns.len());
    let mut forks: Vec<(usize, Box<dyn Nav>, Cursor)> = Vec::with_capacity(windows.len());
    for w in by_start {
        advance(nav.as_mut(), stream, truth_t_ns, &mut at, None, None, Some(windows[w].start_ns), &mut full);
        forks.push((w, nav.fork(), at));
    }
    advance(nav.as_mut(), stream, truth_t_ns, &mut at, None, None, None, &mut full);
    progress();
    let mut tracks: Vec<(usize, Track)> = forks
        .into_par_iter()
        .map(|(w, mut nav, mut at)| {
            let o = windows[w];
            // what the window's replay estimated before its start, as the no-outage one did
            let mut tr: Track =
                full[..at.i].iter().zip(truth_t_ns).take_while(|(_, t)| **t <= o.end_ns).map(|(e, _)| *e).collect();
            advance(nav.as_mut(), stream, truth_t_ns, &mut at, Some(&o), Some(o.end_ns), None, &mut tr);
            progress();
            (w, tr)
        })
        .collect();
    tracks.sort_unstable_by_key(|(w, _)| *w);
    Ok((full, tracks.into_iter().map(|(_, tr)| tr).collect()))
}

/// Runs the whole benchmark of one estimator on one drive (windows in parallel).
pub fn run(drive: &Drive, factory: &dyn NavFactory) -> Result<BenchReport> {
    let stream = input_stream(drive);
    run_with_stream(drive, &stream, factory).map(|(r, _)| r)
}

/// As [`run`] on a prepared stream; also returns the no-outage track and the per-window tracks (for plots).
pub fn run_with_stream(
    drive: &Drive,
    stream: &[Sample],
    factory: &dyn NavFactory,
) -> Result<(BenchReport, Tracks)> {
    run_with_progress(drive, stream, factory, &|| {})
}

/// The number of replays [`run_with_stream`] makes on a drive (the no-outage one and one per window), for
/// progress bars; 0 when the benchmark cannot run (no truth or no GNSS).
pub fn replay_count(drive: &Drive, stream: &[Sample]) -> usize {
    let first_gnss = stream.iter().find_map(|s| if let Sample::Gnss(g) = s { Some(g.t_ns) } else { None });
    match (first_gnss, drive.truth.first(), drive.truth.last()) {
        (Some(g), Some(a), Some(b)) if drive.truth.len() >= 2 => 1 + outage_windows(g, a.t_ns, b.t_ns).len(),
        _ => 0,
    }
}

/// As [`run_with_stream`], calling `progress` after each replay (from the worker threads).
pub fn run_with_progress(
    drive: &Drive,
    stream: &[Sample],
    factory: &dyn NavFactory,
    progress: &(dyn Fn() + Sync),
) -> Result<(BenchReport, Tracks)> {
    if drive.truth.len() < 2 {
        return Err(CosimError::Invalid(format!("drive `{}` has no truth: nothing to measure", drive.meta.name)));
    }
    let first_gnss = stream
        .iter()
        .find_map(|s| if let Sample::Gnss(g) = s { Some(g.t_ns) } else { None })
        .ok_or_else(|| CosimError::Invalid(format!("drive `{}` has no GNSS", drive.meta.name)))?;
    let truth_t: Vec<i64> = drive.truth.iter().map(|t| t.t_ns).collect();
    let (t_first, t_last) = (truth_t[0], truth_t[truth_t.len() - 1]);
    let windows = outage_windows(first_gnss, t_first, t_last);
    let ctx = metrics::TruthCtx::new(&drive.truth);
    let (full, tracks) = forked_tracks(factory, &drive.meta, stream, &truth_t, &windows, progress)?;
    let no_outage = metrics::drive_metrics(&ctx, &full);
    let per_window: Vec<(Outage, WindowMetrics)> = windows
        .iter()
        .zip(&tracks)
        .map(|(o, tr)| (*o, metrics::window_metrics(&ctx, tr, o)))
        .collect();
    let report = report::summarise(&drive.meta.name, factory.name(), &no_outage, &per_window);
    Ok((report, Tracks { no_outage: full, windows: windows.into_iter().zip(tracks).collect(), per_window }))
}

/// Tracks of one benchmark run, for the plots.
#[derive(Debug, Clone)]
pub struct Tracks {
    pub no_outage: Track,
    pub windows: Vec<(Outage, Track)>,
    pub per_window: Vec<(Outage, WindowMetrics)>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(t_ns: i64) -> ecu::GnssSample {
        ecu::GnssSample::position(t_ns, 0.0, 0.0, 0.0)
    }

    #[test]
    fn gnss_1hz_selection_keeps_nearest_to_whole_seconds() {
        let ms = 1_000_000;
        let v: Vec<ecu::GnssSample> = (0..40).map(|k| g(10_000 * ms + 45 * ms + k * 100 * ms)).collect();
        let s = select_gnss_1hz(&v);
        let t: Vec<i64> = s.iter().map(|x| x.t_ns / ms).collect();
        // epochs at .045, .145, ..., .945: nearest to k is k+0.045 (and 10.045 is nearest to 10)
        assert_eq!(t, vec![10_045, 11_045, 12_045, 13_045, 13_945]);
    }

    #[test]
    fn windows_follow_the_protocol() {
        let s = ecu::time::NS_PER_S;
        let w = outage_windows(2 * s, 0, 548 * s);
        let starts = |l: u32| w.iter().filter(|o| o.length_s == l).map(|o| o.start_ns / s).collect::<Vec<_>>();
        assert_eq!(starts(30), vec![122, 182, 242, 302, 362, 422, 482]);
        assert_eq!(starts(60), vec![122, 182, 242, 302, 362, 422, 482]);
        assert_eq!(starts(90), vec![122, 182, 242, 302, 362, 422]);
        // short drive (60 s): + 15 s, only L = 30 fits
        let w = outage_windows(s, 0, 60 * s);
        assert_eq!(w, vec![Outage { length_s: 30, start_ns: 16 * s, end_ns: 46 * s }]);
    }
}
