//! A small, self-contained outage-benchmark driver for the fusion tests (ecu cannot depend on cosim):
//! reads a generic CSV drive folder (docs/contracts/drive-format.md, e.g. made by `cosim import`),
//! builds the time-ordered ecu sample stream exactly like cosim's `bench::input_stream` + `to_ecu`
//! (IMU rotated by `to_vehicle` and shifted by `time_offset_s`, GNSS decimated to the epoch nearest each
//! whole second, four wheels when present else the vehicle speed), and computes the metrics of
//! docs/contracts/outage-benchmark.md. Cross-checked against `cosim eval` on the default configuration
//! (docs/fusion.md, "Results on the real drives").
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use ecu::geodesy::{Geodetic, LocalNed};
use ecu::{Estimate, Estimator, GnssFix, GnssSample, ImuSample, MagSample, Sample, VehicleSpeedSample, WheelSpeedSample, YawRateSample};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// One truth epoch.
#[derive(Debug, Clone, Copy)]
pub struct Truth {
    pub t_ns: i64,
    pub geo: Geodetic,
    pub vel_ned: Option<Vector3<f64>>,
    pub heading_deg: Option<f64>,
}

/// A loaded drive.
#[derive(Debug, Clone)]
pub struct Drive {
    pub name: String,
    pub stream: Vec<Sample>,
    pub truth: Vec<Truth>,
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
    let truth = rows
        .truth
        .into_iter()
        .map(|(t, r)| Truth {
            t_ns: t,
            geo: Geodetic { lat_rad: get(&r, "lat_deg").unwrap().to_radians(), lon_rad: get(&r, "lon_deg").unwrap().to_radians(), alt_m: get(&r, "alt_m").unwrap() },
            vel_ned: match (get(&r, "vn_mps"), get(&r, "ve_mps")) {
                (Some(n), Some(e)) => Some(Vector3::new(n, e, get(&r, "vu_mps").map_or(0.0, |u| -u))),
                _ => None,
            },
            heading_deg: get(&r, "heading_deg"),
        })
        .collect();
    Drive { name, stream, truth, lever_arm_m }
}

/// One outage window (ns, inclusive).
#[derive(Debug, Clone, Copy)]
pub struct Window {
    pub length_s: u32,
    pub start_ns: i64,
    pub end_ns: i64,
}

/// The protocol's windows.
pub fn windows(d: &Drive) -> Vec<Window> {
    let s = 1_000_000_000i64;
    let first_gnss = d.stream.iter().find_map(|x| if let Sample::Gnss(g) = x { Some(g.t_ns) } else { None }).unwrap();
    let (t_first, t_last) = (d.truth[0].t_ns, d.truth[d.truth.len() - 1].t_ns);
    let t0 = first_gnss + if t_last - t_first < 180 * s { 15 } else { 120 } * s;
    let mut out = Vec::new();
    for l in [30u32, 60, 90] {
        let mut start = t0;
        while start + i64::from(l) * s < t_last {
            out.push(Window { length_s: l, start_ns: start, end_ns: start + i64::from(l) * s });
            start += 60 * s;
        }
    }
    out
}

/// The estimate at each truth epoch (after every sample with t <= epoch), up to `until_ns`.
/// `on_step` sees the estimator after each truth epoch (for NEES/NIS).
pub fn replay(est: &mut dyn Estimator, d: &Drive, outage: Option<Window>, until_ns: Option<i64>) -> Vec<Option<Estimate>> {
    let mut k = 0;
    let mut out = Vec::with_capacity(d.truth.len());
    for tr in &d.truth {
        if until_ns.is_some_and(|u| tr.t_ns > u) {
            break;
        }
        while let Some(s) = d.stream.get(k) {
            if s.t_ns() > tr.t_ns {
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

/// Horizontal NED of an estimate at a truth epoch (extrapolated with its velocity, at most 50 ms).
pub fn est_pos_vel(e: &Estimate, t_ns: i64, frame: &LocalNed) -> (Vector3<f64>, Vector3<f64>) {
    let g = e.lat_lon_alt.unwrap_or(Geodetic { lat_rad: 0.0, lon_rad: 0.0, alt_m: 0.0 });
    let v = Vector3::from(e.vel_ned_mps);
    let dt = ((t_ns - e.t_ns) as f64 * 1e-9).clamp(0.0, 0.05);
    let p = frame.geodetic_to_ned(&g) + v * dt;
    (p, v)
}

/// The 95 % quantile of chi-square with 2 dof, `-2 ln 0.05` (scipy `chi2.ppf(0.95, 2)` = 5.991464547107979).
pub const CHI2_2DOF_95: f64 = 5.991_464_547_107_979;

/// Integrity of the reported sigmas over epochs (cosim's `bench::consistency`, the same definition): a
/// horizontal error is inside its 95 % bound when `(e_N / s_N)^2 + (e_E / s_E)^2 <= 5.991` (per-axis
/// sigmas of the estimate, north-east correlation assumed zero); the sigma beside it is the median of
/// `sqrt(s_N^2 + s_E^2)`.
#[derive(Debug, Clone, Default)]
pub struct Integrity {
    pos_in: usize,
    vel_in: usize,
    pos_sigma: Vec<f64>,
    vel_sigma: Vec<f64>,
}

/// As cosim's `bench::consistency::inside_95`: a non-finite sigma is outside.
fn inside_95(e: Vector3<f64>, s: [f64; 3]) -> bool {
    s[0].is_finite() && s[1].is_finite() && (e.x / s[0]).powi(2) + (e.y / s[1]).powi(2) <= CHI2_2DOF_95
}

impl Integrity {
    /// Adds one epoch (position and velocity errors, estimate minus truth).
    pub fn add(&mut self, e: &Estimate, dp: Vector3<f64>, dv: Vector3<f64>) {
        if let Some(sp) = e.std.pos_ned_m {
            self.pos_in += usize::from(inside_95(dp, sp));
            self.pos_sigma.push(sp[0].hypot(sp[1]));
        }
        if let Some(sv) = e.std.vel_ned_mps {
            self.vel_in += usize::from(inside_95(dv, sv));
            self.vel_sigma.push(sv[0].hypot(sv[1]));
        }
    }
    /// Share of the epochs with a position sigma whose position error is inside the bound (NaN: none).
    pub fn pos_in_95(&self) -> f64 {
        self.pos_in as f64 / self.pos_sigma.len() as f64
    }
    pub fn vel_in_95(&self) -> f64 {
        self.vel_in as f64 / self.vel_sigma.len() as f64
    }
    /// Median horizontal position 1-sigma, m (NaN: none).
    pub fn pos_sigma_m(&self) -> f64 {
        median_max(&self.pos_sigma).0
    }
    pub fn vel_sigma_mps(&self) -> f64 {
        median_max(&self.vel_sigma).0
    }
}

/// The metrics of one window.
#[derive(Debug, Clone, Copy, Default)]
pub struct WindowMetrics {
    pub speed_rmse_kmh: f64,
    pub vel_rmse_kmh: f64,
    pub max_dv_kmh: f64,
    pub end_error_m: f64,
    pub end_error_pct: f64,
    pub heading_rmse_deg: f64,
    pub pos_in_95: f64,
    pub vel_in_95: f64,
    pub pos_sigma_m: f64,
    pub vel_sigma_mps: f64,
}

fn truth_vel(d: &Drive, i: usize, frame: &LocalNed) -> Vector3<f64> {
    if let Some(v) = d.truth[i].vel_ned {
        return v;
    }
    let (a, b) = if i + 1 < d.truth.len() { (i, i + 1) } else { (i - 1, i) };
    let pa = frame.geodetic_to_ned(&d.truth[a].geo);
    let pb = frame.geodetic_to_ned(&d.truth[b].geo);
    (pb - pa) / ((d.truth[b].t_ns - d.truth[a].t_ns) as f64 * 1e-9)
}

/// Metrics of a window's track.
pub fn window_metrics(d: &Drive, track: &[Option<Estimate>], w: &Window) -> WindowMetrics {
    let frame = LocalNed::new(d.truth[0].geo);
    let (mut ss, mut sv, mut n, mut maxdv, mut hs, mut hn) = (0.0, 0.0, 0usize, 0.0f64, 0.0, 0usize);
    let mut dist = 0.0;
    let mut last_p: Option<Vector3<f64>> = None;
    let mut end = None;
    let mut integ = Integrity::default();
    for (i, e) in track.iter().enumerate() {
        let t = d.truth[i].t_ns;
        if t < w.start_ns || t > w.end_ns {
            continue;
        }
        let pt = frame.geodetic_to_ned(&d.truth[i].geo);
        if let Some(lp) = last_p {
            dist += (pt - lp).xy().norm();
        }
        last_p = Some(pt);
        let vt = truth_vel(d, i, &frame);
        let Some(e) = e else { continue };
        let (pe, ve) = est_pos_vel(e, t, &frame);
        let dv = (ve - vt).xy().norm();
        sv += dv * dv;
        let ds = ve.xy().norm() - vt.xy().norm();
        ss += ds * ds;
        n += 1;
        maxdv = maxdv.max(dv);
        if vt.xy().norm() > 2.0 {
            let th = d.truth[i].heading_deg.map_or(vt.y.atan2(vt.x), f64::to_radians);
            let dh = ecu::estimate::wrap_pi(e.heading_rad - th);
            hs += dh * dh;
            hn += 1;
        }
        end = Some((pe - pt).xy().norm());
        integ.add(e, pe - pt, ve - vt);
    }
    let k = 3.6;
    let end_m = end.unwrap_or(f64::NAN);
    WindowMetrics {
        speed_rmse_kmh: (ss / n as f64).sqrt() * k,
        vel_rmse_kmh: (sv / n as f64).sqrt() * k,
        max_dv_kmh: maxdv * k,
        end_error_m: end_m,
        end_error_pct: 100.0 * end_m / dist,
        heading_rmse_deg: if hn > 0 { (hs / hn as f64).sqrt().to_degrees() } else { f64::NAN },
        pos_in_95: integ.pos_in_95(),
        vel_in_95: integ.vel_in_95(),
        pos_sigma_m: integ.pos_sigma_m(),
        vel_sigma_mps: integ.vel_sigma_mps(),
    }
}

/// No-outage metrics: horizontal position RMSE, distance vs truth, and the [`Integrity`] of the whole
/// drive (shares of epochs whose horizontal position and velocity NEES, 2 dof, diagonal std of the
/// estimate, are within the 95 % chi-square bound 5.991, and the median sigmas).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoOutage {
    pub pos_rmse_m: f64,
    pub distance_m: f64,
    pub distance_true_m: f64,
    pub distance_error_pct: f64,
    pub nees_pos_share_95: f64,
    pub nees_vel_share_95: f64,
    pub pos_sigma_m: f64,
    pub vel_sigma_mps: f64,
    /// 100 (sum |v_est,h| / sum |v_true,h| - 1) over the truth epochs, %.
    pub mean_speed_error_pct: f64,
}

pub fn no_outage_metrics(d: &Drive, track: &[Option<Estimate>]) -> NoOutage {
    let frame = LocalNed::new(d.truth[0].geo);
    let (mut s2, mut n, mut dist_t) = (0.0, 0usize, 0.0);
    let mut integ = Integrity::default();
    let mut last: Option<Vector3<f64>> = None;
    let mut d_first = None;
    let mut d_last = 0.0;
    let (mut sum_se, mut sum_st) = (0.0, 0.0);
    for (i, e) in track.iter().enumerate() {
        let pt = frame.geodetic_to_ned(&d.truth[i].geo);
        if let Some(lp) = last
            && d_first.is_some() {
                dist_t += (pt - lp).xy().norm();
            }
        last = Some(pt);
        let Some(e) = e else { continue };
        let (pe, ve) = est_pos_vel(e, d.truth[i].t_ns, &frame);
        d_first.get_or_insert(e.distance_m);
        d_last = e.distance_m;
        let dp = pe - pt;
        sum_se += ve.xy().norm();
        sum_st += truth_vel(d, i, &frame).xy().norm();
        s2 += dp.xy().norm_squared();
        n += 1;
        integ.add(e, dp, ve - truth_vel(d, i, &frame));
    }
    let dist = d_last - d_first.unwrap_or(0.0);
    NoOutage {
        pos_rmse_m: (s2 / n as f64).sqrt(),
        distance_m: dist,
        distance_true_m: dist_t,
        distance_error_pct: 100.0 * (dist - dist_t) / dist_t,
        nees_pos_share_95: integ.pos_in_95(),
        nees_vel_share_95: integ.vel_in_95(),
        pos_sigma_m: integ.pos_sigma_m(),
        vel_sigma_mps: integ.vel_sigma_mps(),
        mean_speed_error_pct: 100.0 * (sum_se / sum_st - 1.0),
    }
}

/// Median and max of finite values.
pub fn median_max(v: &[f64]) -> (f64, f64) {
    let mut x: Vec<f64> = v.iter().copied().filter(|a| a.is_finite()).collect();
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    x.sort_by(f64::total_cmp);
    let m = if x.len() % 2 == 1 { x[x.len() / 2] } else { 0.5 * (x[x.len() / 2 - 1] + x[x.len() / 2]) };
    (m, x[x.len() - 1])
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

/// Compares a trace with its snapshot (or writes it with FUSION_BLESS=1), line by line.
pub fn check_snapshot(text: &str, file: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fusion_golden").join(file);
    if std::env::var("FUSION_BLESS").is_ok() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let want = std::fs::read_to_string(&path).expect("snapshot exists (FUSION_BLESS=1 to create it)");
    for (i, (g, w)) in text.lines().zip(want.lines()).enumerate() {
        assert_eq!(g, w, "{file}: snapshot line {} differs", i + 1);
    }
    assert_eq!(text.lines().count(), want.lines().count(), "{file}: line count");
}
