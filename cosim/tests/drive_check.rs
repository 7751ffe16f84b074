//! The drive check (issue #15, #18): each broken generic CSV drive of the issue is made here from a
//! simulated drive written to a temp folder and altered as a user's tool would have written it, and the
//! check must stop it with a finding that names the file, line, column, value and what was expected.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use cosim::check::{self, Finding, Level, Report};
use cosim::drive::csv_io::{read_drive_raw, write_drive};
use cosim::drive::{Drive, DriveToml};
use cosim::sim::{Profile, SimConfig, simulate};

fn sim() -> &'static Drive {
    static D: OnceLock<Drive> = OnceLock::new();
    D.get_or_init(|| simulate(&Profile::thesis(), &SimConfig::default(), 4))
}

/// A fresh copy of the simulated drive as a generic CSV folder.
fn folder(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cosim-check-{tag}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    write_drive(sim(), &dir).unwrap();
    dir
}

fn check_dir(dir: &Path) -> Report {
    let mut raw = read_drive_raw(dir).unwrap();
    let r = check::check_and_fix(&mut raw.drive, Some(&raw.sources));
    for f in &r.findings {
        eprintln!("{f}");
    }
    r
}

fn errors(r: &Report) -> Vec<&Finding> {
    r.findings.iter().filter(|f| f.level == Level::Error).collect()
}

/// The one error about `file`/`column` whose message contains `needle`.
fn find<'a>(r: &'a Report, level: Level, file: &str, column: Option<&str>, needle: &str) -> &'a Finding {
    r.findings
        .iter()
        .find(|f| f.level == level && f.file == file && f.column.as_deref() == column && f.msg.contains(needle))
        .unwrap_or_else(|| panic!("no {level} on {file} {column:?} containing {needle:?} in {:#?}", r.findings))
}

/// Rewrites the numeric values of `cols` of a CSV file with `f` (empty fields stay empty).
fn map_cols(path: &Path, cols: &[&str], f: impl Fn(f64) -> f64) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx: Vec<usize> = cols.iter().map(|c| header.iter().position(|h| h == c).unwrap()).collect();
    let mut out = header.join(",") + "\n";
    for l in lines {
        let mut v: Vec<String> = l.split(',').map(str::to_string).collect();
        for &i in &idx {
            if !v[i].is_empty() {
                v[i] = f(v[i].parse().unwrap()).to_string();
            }
        }
        out += &(v.join(",") + "\n");
    }
    std::fs::write(path, out).unwrap();
}

/// Applies `f` to the lines (header first) of a file.
fn edit_lines(path: &Path, f: impl FnOnce(&mut Vec<String>)) {
    let mut v: Vec<String> = std::fs::read_to_string(path).unwrap().lines().map(str::to_string).collect();
    f(&mut v);
    std::fs::write(path, v.join("\n") + "\n").unwrap();
}

fn done(dir: &Path) {
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn simulated_drive_passes_without_findings() {
    let dir = folder("clean");
    let r = check_dir(&dir);
    assert!(r.findings.is_empty(), "{:#?}", r.findings);
    assert!(r.passes(true));
    done(&dir);
}

#[test]
fn typo_in_an_optional_column_is_an_error_with_did_you_mean() {
    let dir = folder("typo");
    // a wheels.csv with only the vehicle speed, its column misspelt
    let text: String = sim().wheels.iter().map(|w| format!("{},{}\n", w.t_ns as f64 * 1e-9, w.speed_mps.unwrap_or(0.0))).collect();
    std::fs::write(dir.join("wheels.csv"), format!("t_s,speed_ms\n{text}")).unwrap();
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "wheels.csv", Some("speed_ms"), "did you mean `speed_mps`?");
    assert_eq!(f.line, Some(1));
    find(&r, Level::Error, "wheels.csv", None, "no wheel speed column");
    assert!(!r.passes(false));
    done(&dir);
}

#[test]
fn gyro_in_deg_per_s() {
    let dir = folder("degps");
    map_cols(&dir.join("imu.csv"), &["gx", "gy", "gz"], f64::to_degrees);
    let r = check_dir(&dir);
    find(&r, Level::Error, "imu.csv", Some("gx"), "is it in deg/s? expected rad/s");
    done(&dir);
}

#[test]
fn accelerometer_in_g() {
    let dir = folder("g");
    map_cols(&dir.join("imu.csv"), &["ax", "ay", "az"], |x| x / 9.80665);
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "imu.csv", Some("ax"), "is the accelerometer in g? expected m/s^2");
    assert!(f.msg.contains("about 1/9.81 of g") && f.msg.contains("still samples"), "{}", f.msg);
    done(&dir);
}

#[test]
fn wheel_speeds_in_kmh() {
    let dir = folder("kmh");
    map_cols(&dir.join("wheels.csv"), &["fl_mps", "fr_mps", "rl_mps", "rr_mps", "speed_mps"], |x| x * 3.6);
    let r = check_dir(&dir);
    for col in ["fl_mps", "speed_mps"] {
        let f = find(&r, Level::Error, "wheels.csv", Some(col), "is the wheel speed in km/h? expected m/s");
        assert!(f.msg.contains("GNSS speed = 3.5") || f.msg.contains("GNSS speed = 3.6"), "{}", f.msg);
    }
    done(&dir);
}

#[test]
fn times_in_milliseconds() {
    let dir = folder("ms");
    for f in ["imu.csv", "gnss.csv", "wheels.csv", "yaw_rate.csv", "mag.csv", "truth.csv"] {
        map_cols(&dir.join(f), &["t_s"], |t| (t * 1000.0).round());
    }
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "imu.csv", Some("t_s"), "are the times in milliseconds? expected seconds");
    assert!(f.msg.contains("rate of 0.1"), "{}", f.msg);
    find(&r, Level::Error, "gnss.csv", Some("t_s"), "are the times in milliseconds?");
    done(&dir);
}

#[test]
fn imu_clock_1000_s_off_the_gnss_clock() {
    let dir = folder("clock");
    map_cols(&dir.join("imu.csv"), &["t_s"], |t| t + 1000.0);
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "imu.csv", Some("t_s"), "they do not overlap");
    assert!(f.msg.contains("802."), "{}", f.msg); // 1000 s minus the 198 s drive
    done(&dir);
}

#[test]
fn time_offset_that_puts_the_imu_off_the_gnss_clock() {
    let dir = folder("offset");
    let mut m: DriveToml = cosim::drive::csv_io::read_drive_toml(&dir).unwrap();
    m.imu.time_offset_s = -1000.0;
    std::fs::write(dir.join("drive.toml"), toml::to_string(&m).unwrap()).unwrap();
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "imu.csv", Some("t_s"), "they do not overlap");
    assert!(f.msg.contains("time_offset_s -1000 s"), "{}", f.msg);
    done(&dir);
}

#[test]
fn lat_lon_swapped_in_gnss_only() {
    let dir = folder("swap");
    edit_lines(&dir.join("gnss.csv"), |v| v[0] = v[0].replace("lat_deg,lon_deg", "lon_deg,lat_deg"));
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "gnss.csv", Some("lat_deg"), "m from truth.csv's");
    assert!(f.msg.contains("lat/lon swapped"), "{}", f.msg);
    find(&r, Level::Error, "gnss.csv", Some("lat_deg"), "positions and velocities disagree");
    done(&dir);
}

#[test]
fn latitude_out_of_range_names_the_line() {
    let dir = folder("lat");
    edit_lines(&dir.join("gnss.csv"), |v| {
        let mut f: Vec<String> = v[5].split(',').map(str::to_string).collect();
        f[1] = "123.5".into();
        v[5] = f.join(",");
    });
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "gnss.csv", Some("lat_deg"), "123.5 is outside -90 to 90 deg");
    assert_eq!(f.line, Some(6));
    done(&dir);
}

fn write_mount(dir: &Path, m: [[f64; 3]; 3]) {
    let mut t = cosim::drive::csv_io::read_drive_toml(dir).unwrap();
    t.imu.to_vehicle = m;
    std::fs::write(dir.join("drive.toml"), toml::to_string(&t).unwrap()).unwrap();
}

#[test]
fn to_vehicle_with_a_2_on_the_diagonal_is_refused() {
    let dir = folder("diag2");
    let mut m = sim().meta.imu.to_vehicle;
    m[0][0] = 2.0;
    write_mount(&dir, m);
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "drive.toml", Some("imu.to_vehicle"), "is not a rotation");
    assert!(f.msg.contains("orthonormality error"), "{}", f.msg);
    done(&dir);
}

#[test]
fn a_reflection_is_refused() {
    let dir = folder("refl");
    write_mount(&dir, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]);
    let r = check_dir(&dir);
    find(&r, Level::Error, "drive.toml", Some("imu.to_vehicle"), "is a reflection");
    done(&dir);
}

#[test]
fn to_vehicle_with_6_decimals_is_reorthonormalised_with_a_note() {
    let dir = folder("dec6");
    let exact = sim().meta.imu.to_vehicle;
    write_mount(&dir, exact.map(|r| r.map(|x| (x * 1e6).round() / 1e6)));
    let mut raw = read_drive_raw(&dir).unwrap();
    let r = check::check_and_fix(&mut raw.drive, Some(&raw.sources));
    let f = find(&r, Level::Note, "drive.toml", Some("imu.to_vehicle"), "replaced by the nearest rotation");
    assert!(f.msg.contains("e-7") || f.msg.contains("e-6"), "{}", f.msg);
    assert!(r.passes(true), "{:#?}", r.findings);
    let m = raw.drive.meta.to_vehicle();
    assert!(check::orthonormality_error(&m) < 1e-12);
    let e = sim().meta.to_vehicle();
    assert!((m - e).abs().max() < 1e-6, "{}", (m - e).abs().max());
    done(&dir);
}

#[test]
fn to_vehicle_with_2_decimals_is_fixed_with_a_warning() {
    let dir = folder("dec2");
    let exact = sim().meta.imu.to_vehicle;
    write_mount(&dir, exact.map(|r| r.map(|x| (x * 1e2).round() / 1e2)));
    let r = check_dir(&dir);
    find(&r, Level::Warning, "drive.toml", Some("imu.to_vehicle"), "replaced by the nearest rotation");
    assert!(r.passes(false) && !r.passes(true));
    done(&dir);
}

#[test]
fn swapped_imu_rows_name_the_line() {
    let dir = folder("swaprows");
    edit_lines(&dir.join("imu.csv"), |v| v.swap(100, 101));
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "imu.csv", Some("t_s"), "is not after line 101's");
    assert_eq!(f.line, Some(102));
    done(&dir);
}

#[test]
fn duplicated_imu_row() {
    let dir = folder("dup");
    edit_lines(&dir.join("imu.csv"), |v| {
        let l = v[200].clone();
        v.insert(200, l);
    });
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "imu.csv", Some("t_s"), "1 with the same time");
    assert_eq!(f.line, Some(202));
    done(&dir);
}

#[test]
fn reversed_imu_rows() {
    let dir = folder("rev");
    edit_lines(&dir.join("imu.csv"), |v| v[1..].reverse());
    let r = check_dir(&dir);
    find(&r, Level::Error, "imu.csv", Some("t_s"), "is the file in reverse order?");
    done(&dir);
}

#[test]
fn nan_names_line_and_column() {
    let dir = folder("nan");
    edit_lines(&dir.join("imu.csv"), |v| {
        let mut f: Vec<String> = v[41].split(',').map(str::to_string).collect();
        f[5] = "NaN".into();
        v[41] = f.join(",");
    });
    let r = check_dir(&dir);
    let f = find(&r, Level::Error, "imu.csv", Some("gy"), "NaN is not a measurement");
    assert_eq!(f.line, Some(42));
    assert_eq!(errors(&r).len(), 1, "{:#?}", r.findings);
    done(&dir);
}

#[test]
fn unknown_columns_and_files() {
    let dir = folder("extra");
    edit_lines(&dir.join("mag.csv"), |v| {
        v[0] += ",comment";
        for l in v.iter_mut().skip(1) {
            l.push_str(",x");
        }
    });
    std::fs::rename(dir.join("yaw_rate.csv"), dir.join("yawrate.csv")).unwrap();
    let r = check_dir(&dir);
    let f = find(&r, Level::Warning, "mag.csv", Some("comment"), "is not read");
    assert_eq!(f.line, Some(1));
    find(&r, Level::Error, "yawrate.csv", None, "did you mean `yaw_rate.csv`?");
    done(&dir);
}

#[test]
fn strict_turns_warnings_into_errors() {
    let dir = folder("strict");
    map_cols(&dir.join("wheels.csv"), &["fl_mps", "fr_mps", "rl_mps", "rr_mps", "speed_mps"], |x| x * 1.1);
    let r = check_dir(&dir);
    find(&r, Level::Warning, "wheels.csv", Some("speed_mps"), "expected within 5 % of 1");
    assert!(errors(&r).is_empty());
    assert!(r.passes(false));
    assert!(!r.passes(true));
    done(&dir);
}

#[test]
fn wheel_direction_is_a_known_column_and_signs_the_speeds() {
    let dir = folder("dir");
    let body: String = sim()
        .wheels
        .iter()
        .map(|w| format!("{},{},{}\n", cosim::drive::ns_to_s_text(w.t_ns), w.speed_mps.unwrap().abs(), if w.t_ns < 150_000_000_000 { 1 } else { -1 }))
        .collect();
    std::fs::write(dir.join("wheels.csv"), format!("t_s,speed_mps,direction\n{body}")).unwrap();
    let mut raw = read_drive_raw(&dir).unwrap();
    let r = check::check_and_fix(&mut raw.drive, Some(&raw.sources));
    assert!(!r.findings.iter().any(|f| f.column.as_deref() == Some("direction")), "{:#?}", r.findings);
    // the speeds stay magnitudes, the direction is carried to the core
    let late = raw.drive.wheels.iter().find(|w| w.t_ns >= 150_000_000_000 && w.speed_mps.unwrap() != 0.0).unwrap();
    assert!(late.speed_mps.unwrap() > 0.0 && late.direction == cosim::drive::WheelDirection::Reverse, "{late:?}");
    let early = raw.drive.wheels.iter().find(|w| w.t_ns < 150_000_000_000).unwrap();
    assert_eq!(early.direction, cosim::drive::WheelDirection::Forward);
    // a negative magnitude with a direction is refused by the reader, with its line
    edit_lines(&dir.join("wheels.csv"), |v| v[3] = "0.05,-1.5,1".into());
    let e = read_drive_raw(&dir).unwrap_err().to_string();
    assert!(e.contains("wheels.csv:4:") && e.contains("magnitudes"), "{e}");
    done(&dir);
}

#[test]
fn semicolon_csv_hints_at_the_separator() {
    let dir = folder("semi");
    edit_lines(&dir.join("gnss.csv"), |v| {
        for l in v.iter_mut() {
            *l = l.replace(',', ";");
        }
    });
    let e = read_drive_raw(&dir).unwrap_err().to_string();
    assert!(e.contains("gnss.csv:1: missing required column `t_s`") && e.contains("the separator looks like ';'"), "{e}");
    done(&dir);
}

#[test]
fn missing_gnss_csv_names_the_file_and_the_os_error_once() {
    let dir = folder("nognss");
    std::fs::remove_file(dir.join("gnss.csv")).unwrap();
    let e = read_drive_raw(&dir).unwrap_err();
    let chain = format!("{:?}", anyhow::Error::from(e));
    assert!(chain.contains("gnss.csv: No such file") && !chain.contains(":0:"), "{chain}");
    assert_eq!(chain.matches("No such file").count(), 1, "{chain}");
    done(&dir);
}

#[test]
fn in_memory_drives_are_checked_too() {
    let mut d = sim().clone();
    for s in &mut d.imu {
        s.accel_mps2 = s.accel_mps2.map(|x| x / 9.80665);
    }
    let r = check::check_and_fix(&mut d, None);
    let f = find(&r, Level::Error, "imu.csv", Some("ax"), "is the accelerometer in g?");
    assert_eq!(f.line, None);
}
