//! The drive loader of the fusion tests and benches (ecu cannot depend on cosim): reads a generic CSV
//! drive folder (docs/contracts/drive-format.md, e.g. made by `cosim import`) and builds the time-ordered
//! ecu sample stream as cosim's `bench::input_stream` does (IMU rotated by `to_vehicle` and shifted by
//! `time_offset_s`, GNSS decimated to the epoch nearest each whole second, four wheels when present else
//! the vehicle speed); replays an estimator to the truth epochs; and writes and compares the regression
//! snapshots of `fusion_golden*.rs`. The benchmark's metrics and the ablation are cosim's (`cosim
//! ablation`, cosim/src/bench/ablation.rs); the accuracy bounds of the rtk snapshot window are checked there
//! too (cosim/tests/fusion_vehicle_rtk_window.rs).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use ecu::geodesy::Geodetic;
use ecu::{Estimate, Estimator, GnssFix, GnssSample, ImuSample, MagSample, Sample, VehicleSpeedSample, WheelSpeedSample, YawRateSample};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// A loaded drive.
#[derive(Debug, Clone)]
pub struct Drive {
    pub name: String,
    pub stream: Vec<Sample>,
    /// The truth epochs (truth.csv times), ns: where [`replay`] estimates.
    pub truth_t_ns: Vec<i64>,
    pub lever_arm_m: [f64; 3],
}

fn s_to_ns(s: &str) -> Option<i64> {
    let (a, b) = s.trim().split_once('.').unwrap_or((s.trim(), "0"));
    let whole: i64 = a.parse().ok()?;
    let mut frac = b.to_string();
    frac.truncate(9);
    while frac.len() < 9 {
        frac.push('0');
    }
    let f: i64 = frac.parse().ok()?;
    Some(if whole < 0 || a.starts_with('-') { whole * 1_000_000_000 - f } else { whole * 1_000_000_000 + f })
}

pub mod rtk_raw;

pub type Row = HashMap<String, Option<f64>>;
pub type Rows = Vec<(i64, Row)>;

fn read_csv(path: &Path) -> Option<Rows> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let header: Vec<String> = lines.next()?.split(',').map(|h| h.trim().to_string()).collect();
    let mut out = Vec::new();
    for l in lines.filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = l.split(',').collect();
        let t = s_to_ns(f[0])?;
        let mut m = HashMap::new();
        for (h, v) in header.iter().zip(&f).skip(1) {
            m.insert(h.clone(), v.trim().parse::<f64>().ok());
        }
        out.push((t, m));
    }
    Some(out)
}

fn get(m: &HashMap<String, Option<f64>>, k: &str) -> Option<f64> {
    m.get(k).copied().flatten()
}

/// Loads a generic CSV drive folder.
pub fn load(dir: &Path) -> Drive {
    let meta: toml::Value = toml::from_str(&std::fs::read_to_string(dir.join("drive.toml")).unwrap()).unwrap();
    let name = meta["name"].as_str().unwrap_or("drive").to_string();
    let mut m = Matrix3::identity();
    if let Some(rows) = meta.get("imu").and_then(|i| i.get("to_vehicle")).and_then(|v| v.as_array()) {
        for (i, r) in rows.iter().enumerate() {
            for (j, x) in r.as_array().unwrap().iter().enumerate() {
                m[(i, j)] = x.as_float().or_else(|| x.as_integer().map(|v| v as f64)).unwrap();
            }
        }
    }
    let off_s = meta.get("imu").and_then(|i| i.get("time_offset_s")).and_then(|v| v.as_float()).unwrap_or(0.0);
    let off_ns = (off_s * 1e9).round() as i64;
    let lever: Vec<f64> = meta
        .get("gnss")
        .and_then(|g| g.get("lever_arm_m"))
        .and_then(|v| v.as_array())
        .map(|a| a.iter().map(|x| x.as_float().or_else(|| x.as_integer().map(|v| v as f64)).unwrap()).collect())
        .unwrap_or_else(|| vec![0.0; 3]);
    let rows = DriveRows {
        imu: read_csv(&dir.join("imu.csv")).unwrap(),
        gnss: read_csv(&dir.join("gnss.csv")).unwrap(),
        wheels: read_csv(&dir.join("wheels.csv")),
        yaw_rate: read_csv(&dir.join("yaw_rate.csv")),
        mag: read_csv(&dir.join("mag.csv")),
        truth: read_csv(&dir.join("truth.csv")).unwrap_or_default(),
    };
    assemble(name, &m, off_ns, [lever[0], lever[1], lever[2]], rows)
}

/// The rows of a drive's CSV files (column name -> value), time in ns.
pub struct DriveRows {
    pub imu: Rows,
    pub gnss: Rows,
    pub wheels: Option<Rows>,
    pub yaw_rate: Option<Rows>,
    pub mag: Option<Rows>,
    pub truth: Rows,
}

/// The time-ordered ecu sample stream and the truth of a drive (IMU rotated by `m` = to_vehicle and
/// shifted by `off_ns`, GNSS decimated to the epoch nearest each whole second).
pub fn assemble(name: String, m: &Matrix3<f64>, off_ns: i64, lever_arm_m: [f64; 3], rows: DriveRows) -> Drive {
    let m = *m;
    let mut stream = Vec::new();
    for (t, r) in rows.imu {
        let a = m * Vector3::new(get(&r, "ax").unwrap(), get(&r, "ay").unwrap(), get(&r, "az").unwrap());
        let g = m * Vector3::new(get(&r, "gx").unwrap(), get(&r, "gy").unwrap(), get(&r, "gz").unwrap());
        stream.push(Sample::Imu(ImuSample { t_ns: t + off_ns, accel_frd_mps2: [a.x, a.y, a.z], gyro_frd_radps: [g.x, g.y, g.z] }));
    }
    // GNSS: nearest epoch to each whole second
    let mut sel: Vec<(i64, (i64, Row))> = Vec::new();
    for (t, r) in rows.gnss {
        let sec = (t as f64 * 1e-9).round() as i64;
        let d = (t - sec * 1_000_000_000).abs();
        match sel.last_mut() {
            Some((s, best)) if *s == sec => {
                if d < (best.0 - sec * 1_000_000_000).abs() {
                    *best = (t, r);
                }
            }
            _ => sel.push((sec, (t, r))),
        }
    }
    for (_, (t, r)) in sel {
        let vel = match (get(&r, "vn_mps"), get(&r, "ve_mps")) {
            (Some(n), Some(e)) => Some([n, e, get(&r, "vu_mps").map_or(0.0, |u| -u)]),
            _ => None,
        };
        let fix = match get(&r, "fix").map(|f| f as i64) {
            None | Some(1) => GnssFix::Fix3d,
            Some(0) => GnssFix::None,
            Some(2) | Some(3) => GnssFix::Dgnss,
            Some(_) => GnssFix::RtkFixed,
        };
        stream.push(Sample::Gnss(GnssSample {
            t_ns: t,
            lat_rad: get(&r, "lat_deg").unwrap().to_radians(),
            lon_rad: get(&r, "lon_deg").unwrap().to_radians(),
            alt_m: get(&r, "alt_m").unwrap(),
            vel_ned_mps: vel,
            fix,
            num_sats: None,
            hdop: None,
            h_acc_m: get(&r, "h_acc_m"),
            speed_acc_mps: None,
        }));
    }
    if let Some(rows) = rows.wheels {
        for (t, r) in rows {
            let w = ["fl_mps", "fr_mps", "rl_mps", "rr_mps"].map(|k| get(&r, k));
            if w.iter().all(Option::is_some) {
                stream.push(Sample::WheelSpeed(WheelSpeedSample { t_ns: t, wheels_mps: w.map(|x| x.unwrap()), direction: ecu::Direction::Unknown }));
            } else if let Some(v) = get(&r, "speed_mps") {
                stream.push(Sample::VehicleSpeed(VehicleSpeedSample { t_ns: t, speed_mps: v, direction: ecu::Direction::Unknown }));
            }
        }
    }
    if let Some(rows) = rows.yaw_rate {
        for (t, r) in rows {
            stream.push(Sample::YawRate(YawRateSample { t_ns: t, yaw_rate_radps: get(&r, "yaw_rate_radps").unwrap() }));
        }
    }
    if let Some(rows) = rows.mag {
        for (t, r) in rows {
            let b = m * Vector3::new(get(&r, "mx_ut").unwrap(), get(&r, "my_ut").unwrap(), get(&r, "mz_ut").unwrap()) * 1e-6;
            stream.push(Sample::Mag(MagSample { t_ns: t, mag_frd_t: [b.x, b.y, b.z] }));
        }
    }
    stream.sort_by_key(Sample::t_ns);
    let truth_t_ns = rows.truth.into_iter().map(|(t, _)| t).collect();
    Drive { name, stream, truth_t_ns, lever_arm_m }
}

/// One outage window (ns, inclusive).
#[derive(Debug, Clone, Copy)]
pub struct Window {
    pub length_s: u32,
    pub start_ns: i64,
    pub end_ns: i64,
}

/// The estimate at each truth epoch (after every sample with t <= epoch), up to `until_ns`, GNSS inside
/// `outage` withheld (None where the estimator has no position yet).
pub fn replay(est: &mut dyn Estimator, d: &Drive, outage: Option<Window>, until_ns: Option<i64>) -> Vec<Option<Estimate>> {
    let mut k = 0;
    let mut out = Vec::with_capacity(d.truth_t_ns.len());
    for &t in &d.truth_t_ns {
        if until_ns.is_some_and(|u| t > u) {
            break;
        }
        while let Some(s) = d.stream.get(k) {
            if s.t_ns() > t {
                break;
            }
            let withheld = matches!(s, Sample::Gnss(g) if outage.is_some_and(|o| g.t_ns >= o.start_ns && g.t_ns <= o.end_ns));
            if !withheld {
                let _ = est.process(s);
            }
            k += 1;
        }
        let e = est.estimate();
        out.push(e.lat_lon_alt.is_some().then_some(e));
    }
    out
}

/// One line of a golden trace: the estimate rounded (t, mode, lat/lon deg, height, NED velocity,
/// heading deg, distance, 1-sigma of north position, north velocity and heading deg).
pub fn golden_line(e: &Estimate) -> String {
    let Geodetic { lat_rad: la, lon_rad: lo, alt_m: h } = e.lat_lon_alt.unwrap_or(Geodetic { lat_rad: 0.0, lon_rad: 0.0, alt_m: 0.0 });
    let sp = e.std.pos_ned_m.map_or(0.0, |p| p[0]);
    let sv = e.std.vel_ned_mps.map_or(0.0, |v| v[0]);
    let sh = e.std.heading_rad.unwrap_or(0.0).to_degrees();
    let mode = match e.mode {
        ecu::Mode::Aligning => "aligning".to_string(),
        ecu::Mode::GnssAided => "aided".to_string(),
        ecu::Mode::DeadReckoning { since_ns } => format!("dr-since-{:.0}", since_ns as f64 * 1e-9),
        ecu::Mode::Degraded => "degraded".to_string(),
    };
    format!(
        "{:.2} {mode} {:.8} {:.8} {:.2} {:.3} {:.3} {:.3} {:.3} {:.2} {:.3} {:.4} {:.3}\n",
        e.t_ns as f64 * 1e-9,
        la.to_degrees(),
        lo.to_degrees(),
        h,
        e.vel_ned_mps[0],
        e.vel_ned_mps[1],
        e.vel_ned_mps[2],
        e.heading_rad.to_degrees(),
        e.distance_m,
        sp,
        sv,
        sh
    )
}

/// Header of a golden trace.
pub const GOLDEN_HEADER: &str = "# t_s mode lat_deg lon_deg alt_m vn ve vd heading_deg distance_m std_pos_n std_vel_n std_heading_deg\n";

// Tolerances of the snapshot columns (see [`SNAPSHOT_COLUMNS`]). Absolute: 1.5 units of the column's
// last printed decimal, because a last-bit change anywhere upstream can flip the rounding of the printed
// text by one unit without the value having moved. Relative (speeds, distance, sigmas): 1e-7, ten times
// the largest relative move measured (2026-12-17, a throwaway probe on the synthetic snapshot's drive):
// one ulp added to every IMU, GNSS and wheel input moved the unrounded columns by at most 6e-9 m/s
// (velocity), 2.4e-9 m (distance), 9e-10 m (height), 4e-9 deg (heading), 1.5e-11 m/s (sigma), relative
// 1.3e-8 where the value is not near zero, and changed no printed line.
const TOL_REL: f64 = 1e-7;
const TOL_LATLON_ABS: f64 = 1.5e-8;
const TOL_ALT_ABS: f64 = 0.015;
const TOL_VEL_ABS: f64 = 0.0015;
const TOL_HEADING_ABS: f64 = 0.0015;
const TOL_DIST_ABS: f64 = 0.015;
const TOL_STD_ABS: f64 = 0.0015;
const TOL_STD_VEL_ABS: f64 = 0.00015;

/// How far a number of a regression snapshot may move: `|got - want| <= abs + rel * max(|got|, |want|)`.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    pub abs: f64,
    pub rel: f64,
}

/// A column of [`GOLDEN_HEADER`] and how it is compared.
#[derive(Debug, Clone, Copy)]
pub enum Column {
    /// Text, compared exactly (the mode: a decision, not a measurement).
    Text(&'static str),
    /// A number within a tolerance.
    Number(&'static str, Tolerance),
    /// An angle in degrees within a tolerance, the difference taken modulo 360 (359.9995 and 0.000 are
    /// 0.0005 apart).
    Degrees(&'static str, Tolerance),
}

const fn tol(abs: f64, rel: f64) -> Tolerance {
    Tolerance { abs, rel }
}

/// The columns of a snapshot line, in [`golden_line`]'s order, with their tolerances: the time exactly
/// (it is printed from integer ns), the mode exactly (a decision), positions, height and heading within
/// 1.5 units of their last printed decimal (1.5e-8 deg is 1.7 mm of latitude), speeds, distance and
/// sigmas within 1.5 printed units plus a relative [`TOL_REL`] of the value (see the constants).
pub const SNAPSHOT_COLUMNS: [Column; 13] = [
    Column::Number("t_s", tol(0.0, 0.0)),
    Column::Text("mode"),
    Column::Number("lat_deg", tol(TOL_LATLON_ABS, 0.0)),
    Column::Number("lon_deg", tol(TOL_LATLON_ABS, 0.0)),
    Column::Number("alt_m", tol(TOL_ALT_ABS, 0.0)),
    Column::Number("vn", tol(TOL_VEL_ABS, TOL_REL)),
    Column::Number("ve", tol(TOL_VEL_ABS, TOL_REL)),
    Column::Number("vd", tol(TOL_VEL_ABS, TOL_REL)),
    Column::Degrees("heading_deg", tol(TOL_HEADING_ABS, 0.0)),
    Column::Number("distance_m", tol(TOL_DIST_ABS, TOL_REL)),
    Column::Number("std_pos_n", tol(TOL_STD_ABS, TOL_REL)),
    Column::Number("std_vel_n", tol(TOL_STD_VEL_ABS, TOL_REL)),
    Column::Number("std_heading_deg", tol(TOL_STD_ABS, TOL_REL)),
];

/// One difference beyond its tolerance, in words.
fn mismatch(file: &str, line: usize, col: &Column, got: &str, want: &str) -> Option<String> {
    let (name, t, angle) = match *col {
        Column::Text(name) => return (got != want).then(|| format!("{file}: line {line}, column {name}: got `{got}`, snapshot `{want}` (text: compared exactly)")),
        Column::Number(name, t) => (name, t, false),
        Column::Degrees(name, t) => (name, t, true),
    };
    let (Ok(g), Ok(w)) = (got.parse::<f64>(), want.parse::<f64>()) else {
        return Some(format!("{file}: line {line}, column {name}: got `{got}`, snapshot `{want}`: not a number"));
    };
    let d = if angle { ((g - w).rem_euclid(360.0)).min((w - g).rem_euclid(360.0)) } else { (g - w).abs() };
    let allowed = t.abs + t.rel * g.abs().max(w.abs());
    (d > allowed || d.is_nan()).then(|| {
        format!("{file}: line {line}, column {name}: got {got}, snapshot {want}: differ by {d:.3e} > tolerance {allowed:.3e} (absolute {:e} + relative {:e})", t.abs, t.rel)
    })
}

/// Compares a trace with its regression snapshot (or writes it with FUSION_BLESS=1): the line count and
/// the header exactly, then each line column by column as [`SNAPSHOT_COLUMNS`] says (the mode exactly,
/// numbers within their tolerance), so that a run on another CPU, whose libm may round a sine or an
/// exponential the other way in the last bit, still matches, while any change of behaviour does not.
/// Panics naming the file, line, column, both values and the tolerance of every difference (the first 20).
pub fn check_snapshot(text: &str, file: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fusion_golden").join(file);
    if std::env::var("FUSION_BLESS").is_ok() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let want = std::fs::read_to_string(&path).expect("snapshot exists (FUSION_BLESS=1 to create it)");
    assert_eq!(text.lines().count(), want.lines().count(), "{file}: line count (trace vs snapshot)");
    let mut bad = Vec::new();
    for (i, (g, w)) in text.lines().zip(want.lines()).enumerate() {
        let n = i + 1;
        if g.starts_with('#') || w.starts_with('#') {
            if g != w {
                bad.push(format!("{file}: line {n}: header `{g}` vs snapshot `{w}`"));
            }
            continue;
        }
        let (gf, wf): (Vec<&str>, Vec<&str>) = (g.split_whitespace().collect(), w.split_whitespace().collect());
        if gf.len() != SNAPSHOT_COLUMNS.len() || wf.len() != SNAPSHOT_COLUMNS.len() {
            bad.push(format!("{file}: line {n}: {} and {} fields (snapshot), {} expected", gf.len(), wf.len(), SNAPSHOT_COLUMNS.len()));
            continue;
        }
        bad.extend(SNAPSHOT_COLUMNS.iter().zip(gf.iter().zip(&wf)).filter_map(|(c, (a, b))| mismatch(file, n, c, a, b)));
    }
    assert!(bad.is_empty(), "{file}: {} differences from the snapshot beyond tolerance:\n{}", bad.len(), bad.iter().take(20).cloned().collect::<Vec<_>>().join("\n"));
}

#[test]
fn snapshot_columns_tolerate_the_last_digit_and_name_a_real_change() {
    let c = &SNAPSHOT_COLUMNS;
    assert!(mismatch("f.txt", 1, &c[2], "45.00000001", "45.00000002").is_none(), "one printed unit of latitude");
    let m = mismatch("f.txt", 7, &c[2], "45.00000010", "45.00000002").expect("8 units is a change");
    assert!(m.contains("f.txt: line 7, column lat_deg: got 45.00000010, snapshot 45.00000002") && m.contains("tolerance"), "{m}");
    assert!(mismatch("f.txt", 1, &c[8], "359.999", "0.000").is_none(), "heading is compared modulo 360");
    assert!(mismatch("f.txt", 1, &c[8], "359.990", "0.000").is_some());
    assert!(mismatch("f.txt", 1, &c[1], "aided", "aligning").is_some(), "the mode is text, compared exactly");
    assert!(mismatch("f.txt", 1, &c[0], "1.00", "1.01").is_some(), "time is exact");
    assert!(mismatch("f.txt", 1, &c[5], "x", "1.0").is_some_and(|m| m.contains("not a number")));
}
