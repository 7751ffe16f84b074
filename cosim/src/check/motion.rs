//! Physical plausibility of the motion sensors: units (m/s^2 not g, rad/s not deg/s, m/s not km/h, uT
//! not gauss) and ranges of a land vehicle, the wheel / GNSS speed ratio, the still specific force up.

use nalgebra::{Matrix3, Vector3};

use super::Report;
use super::stats::{median, nearest, quantile};
use crate::drive::Drive;
use crate::geo;

/// Standard gravity (m/s^2): a specific force in g times this is m/s^2.
const G0: f64 = ecu::sample::STANDARD_GRAVITY_MPS2;
const DEG: f64 = std::f64::consts::PI / 180.0;
/// 1 km/h in m/s; 1 mph in m/s.
const KMH: f64 = 1.0 / 3.6;
const MPH: f64 = 0.44704;

/// Horizontal GNSS speed (m/s) per epoch of the time-sorted GNSS, from the reported velocity, else from
/// the neighbouring fixes (up to 2 s apart).
pub(crate) fn gnss_speeds(d: &Drive) -> Vec<(i64, f64)> {
    let mut g = d.gnss.clone();
    g.sort_by_key(|x| x.t_ns);
    let mut out = Vec::with_capacity(g.len());
    for (i, x) in g.iter().enumerate() {
        if let Some(v) = x.vel_ned_mps {
            out.push((x.t_ns, v[0].hypot(v[1])));
        } else if let Some(p) = i.checked_sub(1).map(|k| &g[k]) {
            let dt = ecu::time::ns_to_s(x.t_ns - p.t_ns);
            if dt > 0.0 && dt <= 2.0 {
                let ll = geo::LocalLevel::new(&geo::Lla::from_deg(p.lat_deg, p.lon_deg, p.alt_m));
                let n = ll.ned(&geo::Lla::from_deg(x.lat_deg, x.lon_deg, x.alt_m));
                out.push((x.t_ns, n.x.hypot(n.y) / dt));
            }
        }
    }
    out.retain(|(_, v)| v.is_finite());
    out
}

/// Indices of the IMU samples (of the time-sorted list `imu`) taken as still: where the GNSS speed is
/// under 0.3 m/s (the nearest epoch within 1 s), when there are at least 50 such samples; else those in
/// 1 s blocks whose specific force is steady (every axis' standard deviation under 2 % of the mean
/// magnitude: standing, or driving steadily). Returns the indices and how they were chosen.
fn still_samples(imu: &[(i64, Vector3<f64>, Vector3<f64>)], speeds: &[(i64, f64)]) -> (Vec<usize>, &'static str) {
    let ts: Vec<i64> = speeds.iter().map(|x| x.0).collect();
    let by_gnss: Vec<usize> = (0..imu.len())
        .filter(|&i| nearest(&ts, imu[i].0, ecu::time::NS_PER_S).is_some_and(|k| speeds[k].1 < 0.3))
        .collect();
    if by_gnss.len() >= 50 {
        return (by_gnss, "still samples: GNSS speed under 0.3 m/s");
    }
    let mut out = Vec::new();
    let mut start = 0;
    while start < imu.len() {
        let mut end = start;
        while end < imu.len() && imu[end].0 - imu[start].0 < ecu::time::NS_PER_S {
            end += 1;
        }
        let block = &imu[start..end];
        if block.len() >= 5 {
            let n = block.len() as f64;
            let mean: Vector3<f64> = block.iter().map(|x| x.1).sum::<Vector3<f64>>() / n;
            let var: Vector3<f64> = block.iter().map(|x| (x.1 - mean).component_mul(&(x.1 - mean))).sum::<Vector3<f64>>() / n;
            let mag = block.iter().map(|x| x.1.norm()).sum::<f64>() / n;
            if var.iter().all(|v| v.sqrt() < 0.02 * mag) {
                out.extend(start..end);
            }
        }
        start = end.max(start + 1);
    }
    if out.len() >= 50 {
        return (out, "steady samples: 1 s blocks with the specific force steady to 2 %");
    }
    ((0..imu.len()).collect(), "samples, all of them: no still or steady period found")
}

fn specific_force(d: &Drive, m: &Matrix3<f64>, imu: &[(i64, Vector3<f64>, Vector3<f64>)], still: &[usize], how: &str, r: &mut Report) {
    let mags: Vec<f64> = still.iter().map(|&i| imu[i].1.norm()).collect();
    let Some(f) = median(&mags) else { return };
    let lat = d.gnss.first().map_or(45.0, |g| g.lat_deg);
    let g = geo::normal_gravity(lat * DEG, 0.0);
    let what = format!("still specific force {f:.3} m/s^2 (median magnitude over {} {how})", mags.len());
    let ratio = f / g;
    r.measured("imu.csv", format!("{what}, {ratio:.4} g"));
    if (0.8..=1.25).contains(&(f * G0 / g)) && ratio < 0.5 {
        r.error("imu.csv", None, Some("ax"), format!("{what} is about 1/9.81 of g: is the accelerometer in g? expected m/s^2, about g = {g:.3} m/s^2"));
        return;
    }
    if !(0.8..=1.25).contains(&ratio) {
        r.error("imu.csv", None, Some("ax"), format!("{what} is {ratio:.3} g: expected about g = {g:.3} m/s^2 (specific force in m/s^2)"));
        return;
    }
    if !(0.95..=1.05).contains(&ratio) {
        r.warn("imu.csv", None, Some("ax"), format!("{what} is {ratio:.3} g: expected within 5 % of g = {g:.3} m/s^2 (accelerometer scale?)"));
    }
    // the still specific force points up: -z of the vehicle frame (FRD)
    let mean: Vector3<f64> = still.iter().map(|&i| m * imu[i].1).sum::<Vector3<f64>>() / still.len() as f64;
    let angle = (-mean.z / mean.norm()).clamp(-1.0, 1.0).acos() / DEG;
    r.measured("drive.toml", format!("still specific force {angle:.2} deg from up in the vehicle frame"));
    let msg = format!(
        "the still specific force in the vehicle frame (to_vehicle applied) is [{:.2}, {:.2}, {:.2}] m/s^2, {angle:.1} deg from up (-z of FRD)",
        mean.x, mean.y, mean.z
    );
    if angle > 60.0 {
        r.error("drive.toml", None, Some("imu.to_vehicle"), format!("{msg}: is to_vehicle right? expected about [0, 0, -{g:.2}] on level ground"));
    } else if angle > 20.0 {
        r.warn("drive.toml", None, Some("imu.to_vehicle"), format!("{msg}: expected within 20 deg of up (a road grade or a mounting error?)"));
    }
}

/// A rate (rad/s) stream against a land vehicle's range: the 99th percentile of |rate|.
fn rates(file: &str, col: &str, what: &str, v: &[f64], r: &mut Report) {
    let Some(p99) = quantile(v, 0.99) else { return };
    let msg = format!("{what} 99th percentile of |rate| {p99:.3} rad/s ({:.1} deg/s)", p99 / DEG);
    r.measured(file, msg.clone());
    if p99 > 4.0 {
        let hint = if p99 * DEG <= 2.0 { ": is it in deg/s? expected rad/s" } else { ": expected rad/s" };
        r.error(file, None, Some(col), format!("{msg} is beyond a land vehicle's (under 2 rad/s){hint}"));
    } else if p99 > 2.0 {
        r.warn(file, None, Some(col), format!("{msg}: expected under 2 rad/s for a land vehicle"));
    }
}

fn gyro(imu: &[(i64, Vector3<f64>, Vector3<f64>)], still: &[usize], how: &str, r: &mut Report) {
    let all: Vec<f64> = imu.iter().map(|x| x.2.norm()).collect();
    rates("imu.csv", "gx", "gyro", &all, r);
    let st: Vec<f64> = still.iter().map(|&i| imu[i].2.norm()).collect();
    if let Some(w) = median(&st) {
        r.measured("imu.csv", format!("still gyro rate {w:.4} rad/s (median)"));
        if w > 0.1 {
            r.warn(
                "imu.csv",
                None,
                Some("gx"),
                format!("still gyro rate {w:.4} rad/s ({:.2} deg/s, median over {} {how}): expected under 0.1 rad/s (a MEMS bias is under 0.02); deg/s?", w / DEG, st.len()),
            );
        }
    }
}

fn mag(d: &Drive, r: &mut Report) {
    let v: Vec<f64> = d.mag.iter().map(|m| Vector3::from(m.mag_ut).norm()).collect();
    let Some(b) = median(&v) else { return };
    let msg = format!("field magnitude {b:.3} uT (median over {} samples)", v.len());
    r.measured("mag.csv", msg.clone());
    if !(5.0..=200.0).contains(&b) {
        let hint = if (15.0..=100.0).contains(&(b * 100.0)) {
            ": is it in gauss? expected uT (1 G = 100 uT)"
        } else if (15.0..=100.0).contains(&(b / 1000.0)) {
            ": is it in nT? expected uT"
        } else {
            ""
        };
        r.error("mag.csv", None, Some("mx_ut"), format!("{msg}: expected the Earth's field, 22 to 67 uT{hint}"));
    } else if !(15.0..=100.0).contains(&b) {
        r.warn("mag.csv", None, Some("mx_ut"), format!("{msg}: expected the Earth's field, 22 to 67 uT, plus iron offsets"));
    }
}

/// Reads one wheel speed column group of a sample.
type WheelGet = fn(&crate::drive::WheelSample) -> Option<f64>;

/// One wheel speed column group: `speed_mps`, or the mean of the four wheels.
fn wheels(d: &Drive, speeds: &[(i64, f64)], r: &mut Report) {
    let groups: [(&str, WheelGet); 2] = [
        ("speed_mps", |w| w.speed_mps),
        ("fl_mps", |w| w.wheels_mps.map(|a| a.iter().sum::<f64>() / 4.0)),
    ];
    for (col, get) in groups {
        let mut w: Vec<(i64, f64)> = d.wheels.iter().filter_map(|x| Some((x.t_ns, get(x)?))).filter(|x| x.1.is_finite()).collect();
        if !w.is_empty() {
            w.sort_by_key(|x| x.0);
            wheel_group(col, &w, speeds, r);
        }
    }
}

fn wheel_group(col: &str, w: &[(i64, f64)], speeds: &[(i64, f64)], r: &mut Report) {
    let what = if col == "speed_mps" { "vehicle speed speed_mps" } else { "mean of the four wheel speeds" };
    let abs: Vec<f64> = w.iter().map(|x| x.1.abs()).collect();
    let top = quantile(&abs, 1.0).unwrap_or(0.0);
    if top > 90.0 {
        let hint = if top * KMH <= 90.0 { ": is it in km/h? expected m/s" } else { ": expected m/s" };
        r.error("wheels.csv", None, Some(col), format!("largest {what} {top:.2} m/s ({:.0} km/h) is beyond a land vehicle's (under 90 m/s){hint}", top * 3.6));
        return;
    }
    let ts: Vec<i64> = w.iter().map(|x| x.0).collect();
    let ratios: Vec<f64> = speeds
        .iter()
        .filter(|(_, v)| *v > 3.0)
        .filter_map(|(t, v)| nearest(&ts, *t, 250_000_000).map(|k| w[k].1 / v))
        .collect();
    if ratios.len() < 10 {
        r.note("wheels.csv", None, Some(col), format!("{what} not compared with the GNSS speed: {} GNSS epochs above 3 m/s with a wheel sample within 0.25 s (10 needed)", ratios.len()));
        return;
    }
    let Some(q) = median(&ratios) else { return };
    let msg = format!("{what} / GNSS speed = {q:.3} (median over {} GNSS epochs above 3 m/s)", ratios.len());
    r.measured("wheels.csv", format!("{msg}; largest {top:.2} m/s"));
    let near = |x: f64, unit: f64| (x * unit - 1.0).abs() < 0.15;
    if near(q, KMH) {
        r.error("wheels.csv", None, Some(col), format!("{msg}: is the wheel speed in km/h? expected m/s, a ratio near 1"));
    } else if near(q, MPH) {
        r.error("wheels.csv", None, Some(col), format!("{msg}: is the wheel speed in mph? expected m/s, a ratio near 1"));
    } else if q < 0.0 && near(-q, 1.0) {
        r.error("wheels.csv", None, Some(col), format!("{msg}: the wheel speeds are negative while the vehicle moves: expected positive forward (or `direction`)"));
    } else if !(0.7..=1.4).contains(&q) {
        r.error("wheels.csv", None, Some(col), format!("{msg}: expected a ratio near 1 (wheel speeds in m/s)"));
    } else if !(0.95..=1.05).contains(&q) {
        r.warn("wheels.csv", None, Some(col), format!("{msg}: expected within 5 % of 1 (tyre radius or scale?)"));
    }
}

pub(crate) fn check(d: &Drive, fixed: Option<&Matrix3<f64>>, r: &mut Report) {
    let m = fixed.copied().unwrap_or_else(|| d.meta.to_vehicle());
    let mut imu: Vec<(i64, Vector3<f64>, Vector3<f64>)> = d
        .imu
        .iter()
        .filter(|s| s.accel_mps2.iter().chain(&s.gyro_radps).all(|v| v.is_finite()))
        .map(|s| (s.t_ns, Vector3::from(s.accel_mps2), Vector3::from(s.gyro_radps)))
        .collect();
    imu.sort_by_key(|x| x.0);
    let speeds = gnss_speeds(d);
    if !imu.is_empty() {
        let off = ecu::time::s_to_ns(d.meta.imu.time_offset_s);
        let shifted: Vec<(i64, f64)> = speeds.iter().map(|(t, v)| (t - off, *v)).collect();
        let (still, how) = still_samples(&imu, &shifted);
        specific_force(d, &m, &imu, &still, how, r);
        gyro(&imu, &still, how, r);
    }
    let yaw: Vec<f64> = d.yaw_rate.iter().map(|y| y.yaw_rate_radps.abs()).collect();
    rates("yaw_rate.csv", "yaw_rate_radps", "yaw rate", &yaw, r);
    mag(d, r);
    wheels(d, &speeds, r);
}
