//! Reader and writer of the generic CSV drive (shared/notes/generic-drive-csv.md).
//!
//! Columns are found by their header name (extra columns are ignored, optional columns may be empty or
//! absent). Times are parsed exactly into ns; numbers are written in Rust's shortest round-trip form, so
//! `write_drive` then `read_drive` gives back the identical `Drive`.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{
    Drive, DriveToml, GnssSample, ImuSample, MagSample, TruthSample, WheelSample, YawRateSample, ns_to_s_text,
    parse_s_to_ns,
};
use crate::error::{CosimError, Result};

/// One parsed CSV table: a column index by name and the rows of raw text fields.
struct Table {
    path: PathBuf,
    cols: HashMap<String, usize>,
    rows: Vec<(u64, csv::StringRecord)>,
}

impl Table {
    fn read(path: &Path) -> Result<Self> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| CosimError::Csv { path: path.into(), line: 0, msg: e.to_string() })?;
        let headers = rdr
            .headers()
            .map_err(|e| CosimError::Csv { path: path.into(), line: 1, msg: e.to_string() })?
            .clone();
        let cols = headers.iter().enumerate().map(|(i, h)| (h.trim().to_string(), i)).collect();
        let mut rows = Vec::new();
        for (k, rec) in rdr.records().enumerate() {
            let line = k as u64 + 2;
            let rec = rec.map_err(|e| CosimError::Csv { path: path.into(), line, msg: e.to_string() })?;
            if rec.iter().all(str::is_empty) {
                continue;
            }
            rows.push((line, rec));
        }
        Ok(Self { path: path.into(), cols, rows })
    }

    fn err(&self, line: u64, msg: String) -> CosimError {
        CosimError::Csv { path: self.path.clone(), line, msg }
    }

    fn require(&self, name: &str) -> Result<usize> {
        self.cols.get(name).copied().ok_or_else(|| self.err(1, format!("missing required column `{name}`")))
    }

    fn time(&self, line: u64, rec: &csv::StringRecord, col: usize) -> Result<i64> {
        let f = rec.get(col).unwrap_or("");
        parse_s_to_ns(f).ok_or_else(|| self.err(line, format!("bad time `{f}`")))
    }

    fn req_f64(&self, line: u64, rec: &csv::StringRecord, col: usize) -> Result<f64> {
        let f = rec.get(col).unwrap_or("");
        f.parse::<f64>().map_err(|_| self.err(line, format!("bad number `{f}` in column {}", col + 1)))
    }

    fn opt_f64(&self, line: u64, rec: &csv::StringRecord, name: &str) -> Result<Option<f64>> {
        let Some(&col) = self.cols.get(name) else { return Ok(None) };
        let f = rec.get(col).unwrap_or("");
        if f.is_empty() {
            return Ok(None);
        }
        f.parse::<f64>().map(Some).map_err(|_| self.err(line, format!("bad number `{f}` in column `{name}`")))
    }
}

fn req_cols<const N: usize>(t: &Table, names: [&str; N]) -> Result<[usize; N]> {
    let mut out = [0; N];
    for (o, n) in out.iter_mut().zip(names) {
        *o = t.require(n)?;
    }
    Ok(out)
}

fn read_imu(path: &Path) -> Result<Vec<ImuSample>> {
    let t = Table::read(path)?;
    let c = req_cols(&t, ["t_s", "ax", "ay", "az", "gx", "gy", "gz"])?;
    let mut out = Vec::with_capacity(t.rows.len());
    for (line, r) in &t.rows {
        let v = |i: usize| t.req_f64(*line, r, c[i]);
        out.push(ImuSample {
            t_ns: t.time(*line, r, c[0])?,
            accel_mps2: [v(1)?, v(2)?, v(3)?],
            gyro_radps: [v(4)?, v(5)?, v(6)?],
        });
    }
    Ok(out)
}

fn vel_enu_to_ned(vn: Option<f64>, ve: Option<f64>, vu: Option<f64>) -> Option<[f64; 3]> {
    match (vn, ve) {
        (Some(n), Some(e)) => Some([n, e, vu.map_or(0.0, |u| -u)]),
        _ => None,
    }
}

fn read_gnss(path: &Path) -> Result<Vec<GnssSample>> {
    let t = Table::read(path)?;
    let c = req_cols(&t, ["t_s", "lat_deg", "lon_deg", "alt_m"])?;
    let mut out = Vec::with_capacity(t.rows.len());
    for (line, r) in &t.rows {
        let l = *line;
        let fix = t.opt_f64(l, r, "fix")?.map(|f| f as u8);
        out.push(GnssSample {
            t_ns: t.time(l, r, c[0])?,
            lat_deg: t.req_f64(l, r, c[1])?,
            lon_deg: t.req_f64(l, r, c[2])?,
            alt_m: t.req_f64(l, r, c[3])?,
            vel_ned_mps: vel_enu_to_ned(
                t.opt_f64(l, r, "vn_mps")?,
                t.opt_f64(l, r, "ve_mps")?,
                t.opt_f64(l, r, "vu_mps")?,
            ),
            h_acc_m: t.opt_f64(l, r, "h_acc_m")?,
            v_acc_m: t.opt_f64(l, r, "v_acc_m")?,
            fix,
        });
    }
    Ok(out)
}

fn read_wheels(path: &Path) -> Result<Vec<WheelSample>> {
    let t = Table::read(path)?;
    let c = t.require("t_s")?;
    let mut out = Vec::with_capacity(t.rows.len());
    for (line, r) in &t.rows {
        let l = *line;
        let w = [
            t.opt_f64(l, r, "fl_mps")?,
            t.opt_f64(l, r, "fr_mps")?,
            t.opt_f64(l, r, "rl_mps")?,
            t.opt_f64(l, r, "rr_mps")?,
        ];
        let wheels_mps = match w {
            [Some(a), Some(b), Some(c), Some(d)] => Some([a, b, c, d]),
            _ => None,
        };
        out.push(WheelSample { t_ns: t.time(l, r, c)?, wheels_mps, speed_mps: t.opt_f64(l, r, "speed_mps")? });
    }
    Ok(out)
}

fn read_yaw(path: &Path) -> Result<Vec<YawRateSample>> {
    let t = Table::read(path)?;
    let c = req_cols(&t, ["t_s", "yaw_rate_radps"])?;
    t.rows
        .iter()
        .map(|(l, r)| Ok(YawRateSample { t_ns: t.time(*l, r, c[0])?, yaw_rate_radps: t.req_f64(*l, r, c[1])? }))
        .collect()
}

fn read_mag(path: &Path) -> Result<Vec<MagSample>> {
    let t = Table::read(path)?;
    let c = req_cols(&t, ["t_s", "mx_ut", "my_ut", "mz_ut"])?;
    t.rows
        .iter()
        .map(|(l, r)| {
            let v = |i: usize| t.req_f64(*l, r, c[i]);
            Ok(MagSample { t_ns: t.time(*l, r, c[0])?, mag_ut: [v(1)?, v(2)?, v(3)?] })
        })
        .collect()
}

fn read_truth(path: &Path) -> Result<Vec<TruthSample>> {
    let t = Table::read(path)?;
    let c = req_cols(&t, ["t_s", "lat_deg", "lon_deg", "alt_m"])?;
    let mut out = Vec::with_capacity(t.rows.len());
    for (line, r) in &t.rows {
        let l = *line;
        out.push(TruthSample {
            t_ns: t.time(l, r, c[0])?,
            lat_deg: t.req_f64(l, r, c[1])?,
            lon_deg: t.req_f64(l, r, c[2])?,
            alt_m: t.req_f64(l, r, c[3])?,
            vel_ned_mps: vel_enu_to_ned(
                t.opt_f64(l, r, "vn_mps")?,
                t.opt_f64(l, r, "ve_mps")?,
                t.opt_f64(l, r, "vu_mps")?,
            ),
            roll_deg: t.opt_f64(l, r, "roll_deg")?,
            pitch_deg: t.opt_f64(l, r, "pitch_deg")?,
            heading_deg: t.opt_f64(l, r, "heading_deg")?,
        });
    }
    Ok(out)
}

/// Reads `drive.toml` of a generic CSV drive folder.
pub fn read_drive_toml(dir: &Path) -> Result<DriveToml> {
    let p = dir.join("drive.toml");
    let text = std::fs::read_to_string(&p).map_err(|e| CosimError::io(&p, e))?;
    toml::from_str(&text).map_err(|e| CosimError::Toml { path: p, msg: e.to_string() })
}

/// Reads a generic CSV drive folder (imu.csv, gnss.csv and drive.toml required; the others optional).
/// Samples are sorted by time (stable) after reading.
pub fn read_drive(dir: &Path) -> Result<Drive> {
    let meta = read_drive_toml(dir)?;
    let opt = |name: &str| {
        let p = dir.join(name);
        p.exists().then_some(p)
    };
    let mut d = Drive {
        meta,
        imu: read_imu(&dir.join("imu.csv"))?,
        gnss: read_gnss(&dir.join("gnss.csv"))?,
        wheels: opt("wheels.csv").map(|p| read_wheels(&p)).transpose()?.unwrap_or_default(),
        yaw_rate: opt("yaw_rate.csv").map(|p| read_yaw(&p)).transpose()?.unwrap_or_default(),
        mag: opt("mag.csv").map(|p| read_mag(&p)).transpose()?.unwrap_or_default(),
        truth: opt("truth.csv").map(|p| read_truth(&p)).transpose()?.unwrap_or_default(),
    };
    d.imu.sort_by_key(|s| s.t_ns);
    d.gnss.sort_by_key(|s| s.t_ns);
    d.wheels.sort_by_key(|s| s.t_ns);
    d.yaw_rate.sort_by_key(|s| s.t_ns);
    d.mag.sort_by_key(|s| s.t_ns);
    d.truth.sort_by_key(|s| s.t_ns);
    Ok(d)
}

fn opt_text(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

fn write_lines(path: &Path, header: &str, lines: impl Iterator<Item = String>) -> Result<()> {
    let f = File::create(path).map_err(|e| CosimError::io(path, e))?;
    let mut w = BufWriter::new(f);
    let io = |e| CosimError::io(path, e);
    writeln!(w, "{header}").map_err(io)?;
    for l in lines {
        writeln!(w, "{l}").map_err(io)?;
    }
    w.flush().map_err(io)
}

/// NED velocity -> (vn, ve, vu) text fields; `-0.0` is avoided so that a zero vertical reads back as 0.
fn vel_fields(v: Option<[f64; 3]>) -> String {
    match v {
        Some([n, e, d]) => format!("{n},{e},{}", if d == 0.0 { 0.0 } else { -d }),
        None => ",,".to_string(),
    }
}

/// Writes `d` as a generic CSV drive into `dir` (created if needed). Optional files are written only when
/// the drive has such samples.
pub fn write_drive(d: &Drive, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| CosimError::io(dir, e))?;
    let toml_text =
        toml::to_string(&d.meta).map_err(|e| CosimError::Toml { path: dir.join("drive.toml"), msg: e.to_string() })?;
    let p = dir.join("drive.toml");
    std::fs::write(&p, toml_text).map_err(|e| CosimError::io(&p, e))?;
    write_lines(
        &dir.join("imu.csv"),
        "t_s,ax,ay,az,gx,gy,gz",
        d.imu.iter().map(|s| {
            let [ax, ay, az] = s.accel_mps2;
            let [gx, gy, gz] = s.gyro_radps;
            format!("{},{ax},{ay},{az},{gx},{gy},{gz}", ns_to_s_text(s.t_ns))
        }),
    )?;
    write_lines(
        &dir.join("gnss.csv"),
        "t_s,lat_deg,lon_deg,alt_m,vn_mps,ve_mps,vu_mps,h_acc_m,v_acc_m,fix",
        d.gnss.iter().map(|s| {
            format!(
                "{},{},{},{},{},{},{},{}",
                ns_to_s_text(s.t_ns),
                s.lat_deg,
                s.lon_deg,
                s.alt_m,
                vel_fields(s.vel_ned_mps),
                opt_text(s.h_acc_m),
                opt_text(s.v_acc_m),
                s.fix.map(|f| f.to_string()).unwrap_or_default()
            )
        }),
    )?;
    if !d.wheels.is_empty() {
        write_lines(
            &dir.join("wheels.csv"),
            "t_s,fl_mps,fr_mps,rl_mps,rr_mps,speed_mps",
            d.wheels.iter().map(|s| {
                let w = match s.wheels_mps {
                    Some([a, b, c, e]) => format!("{a},{b},{c},{e}"),
                    None => ",,,".to_string(),
                };
                format!("{},{w},{}", ns_to_s_text(s.t_ns), opt_text(s.speed_mps))
            }),
        )?;
    }
    if !d.yaw_rate.is_empty() {
        write_lines(
            &dir.join("yaw_rate.csv"),
            "t_s,yaw_rate_radps",
            d.yaw_rate.iter().map(|s| format!("{},{}", ns_to_s_text(s.t_ns), s.yaw_rate_radps)),
        )?;
    }
    if !d.mag.is_empty() {
        write_lines(
            &dir.join("mag.csv"),
            "t_s,mx_ut,my_ut,mz_ut",
            d.mag.iter().map(|s| {
                let [x, y, z] = s.mag_ut;
                format!("{},{x},{y},{z}", ns_to_s_text(s.t_ns))
            }),
        )?;
    }
    if !d.truth.is_empty() {
        write_lines(
            &dir.join("truth.csv"),
            "t_s,lat_deg,lon_deg,alt_m,vn_mps,ve_mps,vu_mps,roll_deg,pitch_deg,heading_deg",
            d.truth.iter().map(|s| {
                format!(
                    "{},{},{},{},{},{},{},{}",
                    ns_to_s_text(s.t_ns),
                    s.lat_deg,
                    s.lon_deg,
                    s.alt_m,
                    vel_fields(s.vel_ned_mps),
                    opt_text(s.roll_deg),
                    opt_text(s.pitch_deg),
                    opt_text(s.heading_deg)
                )
            }),
        )?;
    }
    Ok(())
}
