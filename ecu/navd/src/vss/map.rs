//! The estimate -> VSS mapping (sans-IO): which signal carries which estimate, in the VSS release's
//! datatype and unit, and when a value is known at all. A value the filter does not know is `None` and is
//! not published: never NaN, never a stand-in 0.
//!
//! Units and datatypes, from the releases' JSON (checked by `tests/vss_catalogue.rs` against the
//! vendored VSS 4.0, 5.1 and 6.0 JSON, and by `tests/vss_broker.rs` against the broker's metadata):
//!
//! | signal | 4.0, 5.1 | 6.0 | from |
//! |---|---|---|---|
//! | `Vehicle.CurrentLocation.Latitude`, `.Longitude` | double, degrees | same | position estimate (WGS-84) |
//! | `Vehicle.CurrentLocation.Altitude` | double, m | same | height above the WGS-84 ellipsoid |
//! | `Vehicle.CurrentLocation.Heading` | double, degrees [0, 360) | same | heading, clockwise from true north |
//! | `Vehicle.CurrentLocation.HorizontalAccuracy` | double, m | same | sqrt(sigma_N^2 + sigma_E^2) |
//! | `Vehicle.CurrentLocation.VerticalAccuracy` | double, m | same | sigma_D |
//! | `Vehicle.CurrentLocation.Timestamp` | string, ISO 8601 UTC | same | epoch time (host clock) |
//! | `Vehicle.Speed` | float, km/h | same | ground speed x 3.6 |
//! | `Vehicle.TraveledDistance` | float, km | uint32, m | lifetime distance (persisted base + trip) |
//! | `Vehicle.AngularVelocity.Yaw` | float, degrees/s | same | yaw rate, ISO 8855 (z up): -FRD z rate |
//! | `Vehicle.Acceleration.Longitudinal` | float, m/s^2 | same | the filter's kinematic acceleration (gravity removed, bias corrected), FRD x |
//! | `Vehicle.Acceleration.Lateral` | float, m/s^2 | same | the same, ISO 8855 y (left): -FRD y |
//! | `Vehicle.Acceleration.Vertical` | float, m/s^2 | same | the same, ISO 8855 z (up): -FRD z |
//! | `Vehicle.AngularVelocity.Roll` | float, degrees/s | same | the IMU's bias-corrected rate about FRD x (ISO 8855 x is forward too) |
//! | `Vehicle.AngularVelocity.Pitch` | float, degrees/s | same | the same about ISO 8855 y (left): -FRD y rate |
//! | `Vehicle.CurrentLocation.GNSSReceiver.FixType` | string, allowed values | same | the receiver's last fix ([`fix_type`]); `NONE` once it stopped |
//!
//! ISO 8855 (the VSS axis definition: "Axis definitions according to ISO 8855" in the releases' JSON) has
//! x forward, y left, z up; navd's body frame is FRD (z down), so a left turn, negative FRD yaw rate, is a
//! positive VSS yaw rate, and a left turn's centripetal acceleration (FRD -y) a positive VSS Lateral. The
//! acceleration is what the estimator reports as `Estimate::accel_frd_mps2` (the fusion filter once
//! aligned: its NED acceleration rotated into the vehicle frame); an estimator without one publishes none.

use ecu::estimate::{Estimate, Mode};
use ecu::sample::Stream;

use crate::output::Health;
use crate::pipeline::Epoch;

/// A VSS release navd can publish to (the one the broker loads: the datatypes and units differ).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
pub enum VssRelease {
    /// VSS 4.0 (the broker's own default catalogue).
    #[serde(rename = "4.0")]
    V4_0,
    /// VSS 5.1.
    #[serde(rename = "5.1")]
    V5_1,
    /// VSS 6.0 (TraveledDistance became a uint32 in metres).
    #[serde(rename = "6.0")]
    V6_0,
}

impl VssRelease {
    /// "4.0", "5.1", "6.0".
    pub fn name(self) -> &'static str {
        match self {
            Self::V4_0 => "4.0",
            Self::V5_1 => "5.1",
            Self::V6_0 => "6.0",
        }
    }
}

/// A VSS datatype navd sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    /// 64-bit float.
    Double,
    /// 32-bit float.
    Float,
    /// Unsigned 32-bit integer.
    Uint32,
    /// Text.
    String,
}

impl DataType {
    /// The datatype's name in the VSS catalogue (`"double"`, `"float"`, `"uint32"`, `"string"`).
    pub fn vss_name(self) -> &'static str {
        match self {
            Self::Double => "double",
            Self::Float => "float",
            Self::Uint32 => "uint32",
            Self::String => "string",
        }
    }
}

/// The signals navd publishes, in this order everywhere (arrays are indexed by `Signal as usize`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// `Vehicle.CurrentLocation.Latitude`.
    Latitude,
    /// `Vehicle.CurrentLocation.Longitude`.
    Longitude,
    /// `Vehicle.CurrentLocation.Altitude`.
    Altitude,
    /// `Vehicle.CurrentLocation.Heading`.
    Heading,
    /// `Vehicle.CurrentLocation.HorizontalAccuracy`.
    HorizontalAccuracy,
    /// `Vehicle.CurrentLocation.VerticalAccuracy`.
    VerticalAccuracy,
    /// `Vehicle.CurrentLocation.Timestamp`.
    Timestamp,
    /// `Vehicle.Speed`.
    Speed,
    /// `Vehicle.TraveledDistance`.
    TraveledDistance,
    /// `Vehicle.AngularVelocity.Yaw`.
    Yaw,
    /// `Vehicle.Acceleration.Longitudinal`.
    AccelLongitudinal,
    /// `Vehicle.Acceleration.Lateral`.
    AccelLateral,
    /// `Vehicle.Acceleration.Vertical`.
    AccelVertical,
    /// `Vehicle.AngularVelocity.Roll`.
    Roll,
    /// `Vehicle.AngularVelocity.Pitch`.
    Pitch,
    /// `Vehicle.CurrentLocation.GNSSReceiver.FixType`.
    FixType,
}

/// How many signals.
pub const N: usize = 16;

impl Signal {
    /// Every signal, in index order.
    pub const ALL: [Signal; N] = [
        Self::Latitude,
        Self::Longitude,
        Self::Altitude,
        Self::Heading,
        Self::HorizontalAccuracy,
        Self::VerticalAccuracy,
        Self::Timestamp,
        Self::Speed,
        Self::TraveledDistance,
        Self::Yaw,
        Self::AccelLongitudinal,
        Self::AccelLateral,
        Self::AccelVertical,
        Self::Roll,
        Self::Pitch,
        Self::FixType,
    ];

    /// The VSS path.
    pub fn path(self) -> &'static str {
        match self {
            Self::Latitude => "Vehicle.CurrentLocation.Latitude",
            Self::Longitude => "Vehicle.CurrentLocation.Longitude",
            Self::Altitude => "Vehicle.CurrentLocation.Altitude",
            Self::Heading => "Vehicle.CurrentLocation.Heading",
            Self::HorizontalAccuracy => "Vehicle.CurrentLocation.HorizontalAccuracy",
            Self::VerticalAccuracy => "Vehicle.CurrentLocation.VerticalAccuracy",
            Self::Timestamp => "Vehicle.CurrentLocation.Timestamp",
            Self::Speed => "Vehicle.Speed",
            Self::TraveledDistance => "Vehicle.TraveledDistance",
            Self::Yaw => "Vehicle.AngularVelocity.Yaw",
            Self::AccelLongitudinal => "Vehicle.Acceleration.Longitudinal",
            Self::AccelLateral => "Vehicle.Acceleration.Lateral",
            Self::AccelVertical => "Vehicle.Acceleration.Vertical",
            Self::Roll => "Vehicle.AngularVelocity.Roll",
            Self::Pitch => "Vehicle.AngularVelocity.Pitch",
            Self::FixType => "Vehicle.CurrentLocation.GNSSReceiver.FixType",
        }
    }

    /// The signal with that VSS path.
    pub fn from_path(p: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.path() == p)
    }

    /// Its datatype in `release`.
    pub fn datatype(self, release: VssRelease) -> DataType {
        match self {
            Self::Latitude | Self::Longitude | Self::Altitude | Self::Heading | Self::HorizontalAccuracy | Self::VerticalAccuracy => DataType::Double,
            Self::Timestamp | Self::FixType => DataType::String,
            Self::Speed | Self::Yaw | Self::Roll | Self::Pitch | Self::AccelLongitudinal | Self::AccelLateral | Self::AccelVertical => DataType::Float,
            Self::TraveledDistance if release == VssRelease::V6_0 => DataType::Uint32,
            Self::TraveledDistance => DataType::Float,
        }
    }

    /// Its unit in `release` as the release's JSON writes it (`None`: no unit there).
    pub fn unit(self, release: VssRelease) -> Option<&'static str> {
        match self {
            Self::Latitude | Self::Longitude | Self::Heading => Some("degrees"),
            Self::Altitude | Self::HorizontalAccuracy | Self::VerticalAccuracy => Some("m"),
            Self::Timestamp if release == VssRelease::V4_0 => None,
            Self::Timestamp => Some("iso8601"),
            Self::Speed => Some("km/h"),
            Self::TraveledDistance if release == VssRelease::V6_0 => Some("m"),
            Self::TraveledDistance => Some("km"),
            Self::Yaw | Self::Roll | Self::Pitch => Some("degrees/s"),
            Self::FixType => None,
            Self::AccelLongitudinal | Self::AccelLateral | Self::AccelVertical => Some("m/s^2"),
        }
    }
}

/// The VSS signals of issue #17 that navd does not publish, and why (for the docs and `check-config`).
pub const NOT_PUBLISHED: [(&str, &str); 1] = [
    ("(all of them)", "while the filter is aligning, except TraveledDistance and the receiver's FixType"),
];

/// One value in its VSS datatype.
#[derive(Debug, Clone, PartialEq)]
pub enum VssValue {
    /// double.
    Double(f64),
    /// float.
    Float(f32),
    /// uint32.
    Uint32(u32),
    /// string.
    Str(String),
}

/// What of an epoch the mapping reads.
#[derive(Debug, Clone, Copy)]
pub struct EpochView<'a> {
    /// Epoch time, ns on the pipeline's clock (monotonic in `navd run`, the log's in a replay): rate limits.
    pub t_ns: i64,
    /// The UTC label of the epoch, Unix ns: the receiver's UTC when known (`Epoch::utc_ns`, from
    /// `[inputs.gnss.time]` or the NMEA input's RMC), else the wall clock's label of the epoch's instant
    /// in `navd run` (`transport::clock::wall_at`) and the epoch time in a replay:
    /// `Vehicle.CurrentLocation.Timestamp` and the datapoints' timestamps.
    pub utc_ns: i64,
    /// The estimate.
    pub estimate: &'a Estimate,
    /// The yaw rate about FRD z, rad/s, when an input measures it now.
    pub yaw_rate_radps: Option<f64>,
    /// The IMU's bias-corrected rate, FRD, rad/s, while the IMU is live.
    pub rate_frd_radps: Option<[f64; 3]>,
    /// The receiver's fix: its last one while it is live, `GnssFix::None` once it stopped; `None` without
    /// a GNSS input or before its first sample.
    pub gnss_fix: Option<ecu::sample::GnssFix>,
    /// Lifetime distance, m.
    pub total_distance_m: f64,
}

impl<'a> From<&'a Epoch> for EpochView<'a> {
    fn from(e: &'a Epoch) -> Self {
        // The pipeline's yaw rate is the IMU's (bias-corrected) while it is live, the vehicle's yaw-rate
        // signal when there is no IMU, and 0 when neither exists: only a live source counts as known.
        let (imu, yaw) = (e.health[Stream::Imu as usize], e.health[Stream::YawRate as usize]);
        let known = imu == Health::Ok || (imu == Health::NotConfigured && yaw == Health::Ok);
        let rate_frd_radps = e.rate_frd_radps.filter(|_| imu == Health::Ok);
        let gnss_fix = e.gnss_fix.map(|f| if e.health[Stream::Gnss as usize] == Health::Ok { f } else { ecu::sample::GnssFix::None });
        Self { t_ns: e.t_ns, utc_ns: e.utc_ns.unwrap_or(e.t_ns), estimate: &e.estimate, yaw_rate_radps: known.then_some(e.yaw_rate_radps), rate_frd_radps, gnss_fix, total_distance_m: e.total_distance_m }
    }
}

/// The VSS `GNSSReceiver.FixType` value (one of the releases' `allowed` strings, the same in 4.0, 5.1 and
/// 6.0) of a fix. RTK (float or fixed) corrects with a ground reference station: ground-based
/// augmentation. A differential fix without more detail (`Dgnss`: NMEA GGA quality 2, which automotive
/// receivers report for SBAS as well as for DGPS beacons) is called satellite-based, SBAS being what a
/// car receiver has in practice: the sample type cannot tell the two apart. All of navd's fixes are 3-D
/// except `Fix2d`.
pub fn fix_type(f: ecu::sample::GnssFix) -> &'static str {
    use ecu::sample::GnssFix;
    match f {
        GnssFix::None => "NONE",
        GnssFix::Fix2d => "TWO_D",
        GnssFix::Fix3d => "THREE_D",
        GnssFix::Dgnss => "THREE_D_SATELLITE_BASED_AUGMENTATION",
        GnssFix::RtkFloat | GnssFix::RtkFixed => "THREE_D_GROUND_BASED_AUGMENTATION",
    }
}

/// 2000-01-01T00:00:00Z, ns: earlier epoch times are not taken as UTC (a replay on a boot clock).
pub const UTC_PLAUSIBLE_FROM_NS: i64 = crate::nmea_out::UTC_PLAUSIBLE_FROM_NS;

/// ISO 8601 UTC with milliseconds (`2026-12-16T23:04:05.123Z`), or `None` before 2000.
pub fn iso8601_utc(t_ns: i64) -> Option<String> {
    if t_ns < UTC_PLAUSIBLE_FROM_NS {
        return None;
    }
    let t = chrono::DateTime::from_timestamp(t_ns.div_euclid(1_000_000_000), t_ns.rem_euclid(1_000_000_000) as u32)?;
    use chrono::{Datelike, Timelike};
    Some(format!(
        "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z",
        t.year(),
        t.month(),
        t.day(),
        t.hour(),
        t.minute(),
        t.second(),
        t.nanosecond() / 1_000_000
    ))
}

/// Every signal's value at this epoch in `release`'s datatype and unit; `None` where the filter does not
/// know it. `gnss_seen`: the filter has had a GNSS update since start (the time is then called UTC).
pub fn map(v: &EpochView<'_>, release: VssRelease, gnss_seen: bool) -> [Option<VssValue>; N] {
    let e = v.estimate;
    let mut out: [Option<VssValue>; N] = Default::default();
    let finite = |x: f64| x.is_finite().then_some(x);
    let dist = finite(v.total_distance_m).filter(|d| *d >= 0.0);
    out[Signal::TraveledDistance as usize] = dist.and_then(|d| match release {
        VssRelease::V6_0 => (d < f64::from(u32::MAX)).then(|| VssValue::Uint32(d.floor() as u32)),
        VssRelease::V4_0 | VssRelease::V5_1 => Some(VssValue::Float((d / 1000.0) as f32)),
    });
    // The receiver's own state, whatever the filter does.
    out[Signal::FixType as usize] = v.gnss_fix.map(|f| VssValue::Str(fix_type(f).to_owned()));
    if matches!(e.mode, Mode::Aligning) {
        return out;
    }
    if let Some([p, q, _]) = v.rate_frd_radps.filter(|r| r.iter().all(|x| x.is_finite())) {
        // FRD -> ISO 8855: roll about x forward (same), pitch about y left (-FRD y)
        out[Signal::Roll as usize] = Some(VssValue::Float(p.to_degrees() as f32));
        out[Signal::Pitch as usize] = Some(VssValue::Float((-q).to_degrees() as f32));
    }
    if let Some(ecu::geodesy::Geodetic { lat_rad: lat, lon_rad: lon, alt_m: alt }) = e.lat_lon_alt {
        let (lat, lon) = (lat.to_degrees(), ecu::estimate::wrap_pi(lon).to_degrees());
        if lat.is_finite() && lat.abs() <= 90.0 && lon.is_finite() {
            out[Signal::Latitude as usize] = Some(VssValue::Double(lat));
            out[Signal::Longitude as usize] = Some(VssValue::Double(lon));
            out[Signal::Altitude as usize] = finite(alt).map(VssValue::Double);
        }
        if gnss_seen {
            out[Signal::Timestamp as usize] = iso8601_utc(v.utc_ns).map(VssValue::Str);
        }
    }
    // Heading only from an estimator that has it as a state (its covariance says so).
    if e.std.heading_rad.is_some() {
        out[Signal::Heading as usize] = finite(ecu::estimate::wrap_2pi(e.heading_rad).to_degrees()).map(|h| VssValue::Double(if h >= 360.0 { 0.0 } else { h }));
    }
    if let Some([sn, se, sd]) = e.std.pos_ned_m {
        out[Signal::HorizontalAccuracy as usize] = finite((sn * sn + se * se).sqrt()).map(VssValue::Double);
        out[Signal::VerticalAccuracy as usize] = finite(sd).filter(|s| *s > 0.0).map(VssValue::Double);
    }
    out[Signal::Speed as usize] = finite(e.speed_mps * 3.6).map(|s| VssValue::Float(s as f32));
    out[Signal::Yaw as usize] = v.yaw_rate_radps.and_then(finite).map(|r| VssValue::Float((-r).to_degrees() as f32));
    if let Some([ax, ay, az]) = e.accel_frd_mps2.filter(|a| a.iter().all(|x| x.is_finite())) {
        // FRD -> ISO 8855 (x forward, y left, z up)
        out[Signal::AccelLongitudinal as usize] = Some(VssValue::Float(ax as f32));
        out[Signal::AccelLateral as usize] = Some(VssValue::Float(-ay as f32));
        out[Signal::AccelVertical as usize] = Some(VssValue::Float(-az as f32));
    }
    out
}

/// Per-signal rate limit on the epoch clock: a signal is due at most once per its period, at whole
/// multiples of it (like the NMEA output's schedule), and only when it has a value.
#[derive(Debug, Clone)]
pub struct Limiter {
    period_ns: [i64; N],
    next_ns: [Option<i64>; N],
}

impl Limiter {
    /// Periods from rates, Hz (`rates[k]` for `Signal::ALL[k]`).
    pub fn new(rates_hz: [f64; N]) -> Self {
        Self { period_ns: rates_hz.map(|r| ecu::time::period_ns(r).max(1)), next_ns: [None; N] }
    }

    /// Keeps the values that are due at `t_ns` (and advances their schedule); drops the rest.
    pub fn filter(&mut self, t_ns: i64, values: &mut [Option<VssValue>; N]) {
        for (k, v) in values.iter_mut().enumerate() {
            if v.is_none() {
                continue;
            }
            if self.next_ns[k].is_some_and(|n| t_ns < n) {
                *v = None;
                continue;
            }
            self.next_ns[k] = Some((t_ns.div_euclid(self.period_ns[k]) + 1) * self.period_ns[k]);
        }
    }
}
