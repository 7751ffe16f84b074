//! The filter FMU's accuracy in the loop: cosim's outage benchmark (docs/contracts/outage-benchmark.md,
//! `cosim::bench`) with the filter FMU as the estimator, on a drive whose truth is the plant FMU's.
//!
//! Same protocol and the same metric code as the in-process estimators of `fmi-cosim`'s table: the drive's
//! input stream (`cosim::bench::input_stream`: vehicle frame, GNSS at 1 Hz), the outage windows of
//! `cosim::bench::outage_windows`, one replay without outage and one replay per window from the start of
//! the drive with the window's GNSS withheld, metrics by `cosim::bench::metrics` against the truth, the
//! report by `cosim::bench::report::summarise`. Only the estimator differs: each replay is a fresh
//! instance of the filter FMU (an FMU cannot be copied mid-run, so there is no fork at the window start).
//!
//! Stepping: one communication point per distinct sample time `t` (s); the samples of that time are set
//! at the inputs, then `doStep(t, h)` to the next sample time, so the FMU hands over every sample at its
//! own time (at most one per stream and step, as its input interface requires). Before the first sample
//! later than a truth epoch, the outputs are read as the estimate at that epoch, extrapolated with the
//! estimated velocity from `est_t_s` to the epoch (at most 50 ms) exactly as cosim's adapter of the
//! in-process core does, so the FMU's report equals the core's (tests/fmu_accuracy.rs).

use crate::cosim_loop::InputBatch;
use crate::error::{FmiError, Result};
use crate::fmu::{Fmu, Instance};
use crate::model_description::BaseType;
use cosim::bench::metrics::{TruthCtx, drive_metrics, window_metrics};
use cosim::bench::{BenchReport, NavEstimate, Outage, Sample, Track, input_stream, outage_windows};
use cosim::drive::Drive;
use cosim::geo::{self, Lla};
use ecu::EstimatorKind;
use nalgebra::Vector3;

/// Real outputs read at every truth epoch, in this order.
const REALS: [&str; 19] = [
    "est_t_s",
    "lat_rad",
    "lon_rad",
    "alt_m",
    "pos_n_m",
    "pos_e_m",
    "pos_d_m",
    "ref_lat_rad",
    "ref_lon_rad",
    "ref_alt_m",
    "vel_n_mps",
    "vel_e_mps",
    "vel_d_mps",
    "heading_rad",
    "speed_mps",
    "distance_m",
    "std_pos_n_m",
    "std_vel_n_mps",
    "std_heading_rad",
];
/// The sigma outputs after `std_pos_n_m` / `std_vel_n_mps` (east, down).
const SIGMAS: [&str; 4] = ["std_pos_e_m", "std_pos_d_m", "std_vel_e_mps", "std_vel_d_mps"];

/// Value references of the outputs the benchmark reads.
struct Outputs {
    reals: Vec<u32>,
    sigmas: Vec<u32>,
    ints: [u32; 2],
    names: Vec<String>,
}

impl Outputs {
    fn of(f: &Fmu) -> Result<Self> {
        let real = |n: &&str| f.vr(n, BaseType::Real);
        Ok(Self {
            reals: REALS.iter().map(real).collect::<Result<_>>()?,
            sigmas: SIGMAS.iter().map(real).collect::<Result<_>>()?,
            ints: [f.vr("lla_valid", BaseType::Integer)?, f.vr("pos_valid", BaseType::Integer)?],
            names: REALS.iter().chain(&SIGMAS).map(|s| s.to_string()).collect(),
        })
    }

    /// The estimate at truth epoch `t_ns` from the FMU's current outputs (None without a position).
    fn read(&self, inst: &Instance<'_>, t_ns: i64) -> Result<Option<NavEstimate>> {
        let mut r = [0.0; 19];
        let mut s = [0.0; 4];
        let mut flags = [0i32; 2];
        inst.get_real(&self.reals, &mut r, &self.names)?;
        inst.get_real(&self.sigmas, &mut s, &self.names[19..])?;
        inst.get_integers(&self.ints, &mut flags, &["lla_valid".into(), "pos_valid".into()])?;
        let pos = if flags[0] == 1 {
            Lla { lat_rad: r[1], lon_rad: r[2], alt_m: r[3] }
        } else if flags[1] == 1 {
            geo::LocalLevel::new(&Lla { lat_rad: r[7], lon_rad: r[8], alt_m: r[9] }).lla(&Vector3::new(r[4], r[5], r[6]))
        } else {
            return Ok(None);
        };
        if !(pos.lat_rad.is_finite() && pos.lon_rad.is_finite()) {
            return Ok(None);
        }
        let v = Vector3::new(r[10], r[11], r[12]);
        let est_ns = ecu::time::s_to_ns(r[0]);
        let dt = ecu::time::ns_to_s(t_ns - est_ns).clamp(0.0, 0.05);
        // -1 = not a state of this estimator
        let sigma3 = |a: f64, b: f64, c: f64| (a >= 0.0).then(|| Vector3::new(a, b, c));
        Ok(Some(NavEstimate {
            t_ns,
            pos: geo::displace(&pos, &(v * dt)),
            vel_ned_mps: v,
            heading_deg: Some(geo::wrap_deg_360(r[13].to_degrees())),
            pos_sigma_ned_m: sigma3(r[16], s[0], s[1]),
            vel_sigma_ned_mps: sigma3(r[17], s[2], s[3]),
            heading_sigma_deg: (r[18] >= 0.0).then(|| r[18].to_degrees()),
            distance_m: Some(r[15] + r[14] * dt),
        }))
    }
}

/// Index of `kind` in `EstimatorKind::ALL` (the filter FMU's `estimator` parameter).
pub fn estimator_index(kind: EstimatorKind) -> Result<i32> {
    EstimatorKind::ALL
        .iter()
        .position(|k| *k == kind)
        .map(|i| i as i32)
        .ok_or_else(|| FmiError::Config { path: "estimator".into(), reason: format!("{kind} is not a filter FMU estimator") })
}

/// One replay of `stream` through a fresh filter FMU instance (GNSS inside `outage` withheld), with the
/// estimate at each truth epoch up to `until_ns`.
fn replay(
    filter: &Fmu,
    estimator: i32,
    stream: &[Sample],
    truth_t_ns: &[i64],
    outage: Option<&Outage>,
    until_ns: Option<i64>,
) -> Result<Track> {
    let outs = Outputs::of(filter)?;
    let withheld = |s: &Sample| matches!(s, Sample::Gnss(g) if outage.is_some_and(|o| g.t_ns >= o.start_ns && g.t_ns <= o.end_ns));
    let fed: Vec<ecu::Sample> = stream.iter().filter(|s| !withheld(s)).copied().collect();
    let t0 = fed.first().map_or(0.0, |s| ecu::time::ns_to_s(s.t_ns()));
    let mut inst = filter.instantiate("navecu_filter_accuracy")?;
    inst.setup(t0, None)?;
    inst.enter_initialization()?;
    inst.set_integer(filter.vr("estimator", BaseType::Integer)?, estimator, "estimator")?;
    inst.exit_initialization()?;
    let mut batch = InputBatch::default();
    let mut track = Track::with_capacity(truth_t_ns.len());
    let mut truth = truth_t_ns.iter().copied().filter(|t| until_ns.is_none_or(|u| *t <= u)).peekable();
    let mut k = 0;
    while k < fed.len() {
        if truth.peek().is_none() {
            break; // past the last epoch asked for (a window's end)
        }
        let t_ns = fed[k].t_ns();
        // every truth epoch before this sample time: the outputs hold the samples up to the epoch
        while let Some(t) = truth.next_if(|t| *t < t_ns) {
            track.push(outs.read(&inst, t)?);
        }
        let t_s = ecu::time::ns_to_s(t_ns);
        batch.clear();
        while k < fed.len() && fed[k].t_ns() == t_ns {
            batch.push(&fed[k], t_s);
            k += 1;
        }
        batch.set(&mut inst)?;
        let next_s = fed.get(k).map_or(t_s + 0.01, |s| ecu::time::ns_to_s(s.t_ns()));
        inst.t_s = t_s;
        inst.do_step(next_s - t_s)?;
    }
    for t in truth {
        track.push(outs.read(&inst, t)?);
    }
    inst.terminate()?;
    Ok(track)
}

/// The outage benchmark of the filter FMU with estimator `kind` on `drive` (named `<kind> (filter FMU)`).
pub fn filter_fmu_report(filter: &Fmu, kind: EstimatorKind, drive: &Drive) -> Result<BenchReport> {
    let invalid = |reason: String| FmiError::Config { path: filter.path.clone(), reason };
    if drive.truth.len() < 2 {
        return Err(invalid(format!("drive `{}` has no truth: nothing to measure", drive.meta.name)));
    }
    let idx = estimator_index(kind)?;
    let stream = input_stream(drive);
    let first_gnss = stream
        .iter()
        .find_map(|s| if let Sample::Gnss(g) = s { Some(g.t_ns) } else { None })
        .ok_or_else(|| invalid(format!("drive `{}` has no GNSS", drive.meta.name)))?;
    let truth_t: Vec<i64> = drive.truth.iter().map(|t| t.t_ns).collect();
    let windows = outage_windows(first_gnss, truth_t[0], truth_t[truth_t.len() - 1]);
    let ctx = TruthCtx::new(&drive.truth);
    let full = replay(filter, idx, &stream, &truth_t, None, None)?;
    let mut per_window = Vec::with_capacity(windows.len());
    for o in &windows {
        let tr = replay(filter, idx, &stream, &truth_t, Some(o), Some(o.end_ns))?;
        per_window.push((*o, window_metrics(&ctx, &tr, o)));
    }
    let name = format!("{kind} (filter FMU)");
    Ok(cosim::bench::report::summarise(&drive.meta.name, &name, &drive_metrics(&ctx, &full), &per_window))
}

/// The accuracy table of `fmi-cosim --filter` for a plant and a filter FMU: the plant run of `cfg`, the
/// master's sensor models ([`crate::master::noisy_drive`]), the round trip through the built-in sensor
/// DBC, then cosim's outage benchmark of each estimator of `kinds` in-process (row `NAME`) and inside
/// the filter FMU (row `NAME (filter FMU)`), in that order.
pub fn in_loop_reports(plant: &Fmu, filter: &Fmu, cfg: &crate::master::MasterConfig, kinds: &[EstimatorKind]) -> Result<Vec<BenchReport>> {
    let table = crate::master::run_plant(plant, cfg)?;
    let drive = crate::master::noisy_drive(&table, cfg);
    let dir = tempfile::tempdir().map_err(|e| FmiError::Io { path: "temporary folder".into(), reason: e.to_string() })?;
    let drive = crate::master::through_project_dbc(&drive, dir.path())?;
    let mut reports = Vec::with_capacity(2 * kinds.len());
    for &k in kinds {
        reports.extend(crate::master::benchmark(&drive, k.as_str())?);
        reports.push(filter_fmu_report(filter, k, &drive)?);
    }
    Ok(reports)
}
