//! Per-input health: a sensor that stops, goes out of range or repeats itself is seen here and reported in
//! NAV_STATUS (and, by the service, in its logs). Time is the frames' own clock: an input is *stopped* when
//! no sample came within its timeout before `now_ns`.
//!
//! Rules (each input, independently):
//! - timeout: from the configuration (`timeout_ms`), else 5 x the message's `GenMsgCycleTime`, else a
//!   default per input (IMU 0.1 s, GNSS 3 s, others 0.5 s);
//! - out of range: any component beyond a physical bound (|specific force| per axis > 160 m/s^2, |rate| >
//!   35 rad/s, wheel or vehicle speed outside [-30, 100] m/s, |yaw rate| > 5 rad/s, |B| > 1 mT, latitude
//!   beyond +-90 deg, non-finite values) marks the input implausible until a plausible sample arrives;
//! - frozen: the IMU, magnetometer or GNSS position repeating bit-identical values 50 times in a row (a live
//!   MEMS sensor is never that quiet; wheel speeds and yaw rate legitimately repeat zero when parked);
//! - stale: a sample completed by a message whose rolling counter repeated (see [`crate::rolling`]) marks
//!   the input implausible until its next good sample (counter jumps, lost frames, are counted only).

use ecu::sample::{Sample, Stream};

use crate::output::{Health, HealthBits};

const FROZEN_REPEATS: u32 = 50;

#[derive(Debug, Clone, Copy, Default)]
struct Input {
    configured: bool,
    timeout_ns: i64,
    last_t: Option<i64>,
    last_bits: u64,
    repeats: u32,
    implausible: bool,
}

/// Health of all inputs; every array is indexed by [`Stream`] (`s as usize`), as [`HealthBits`] is.
#[derive(Debug, Clone, Default)]
pub struct HealthMonitor {
    inputs: [Input; Stream::COUNT],
    /// Times an input went from healthy to not healthy, per input (for logs and tests).
    pub transitions: [u64; Stream::COUNT],
    last_reported: HealthBits,
}

/// A fingerprint of a sample's values for the frozen check (FNV-1a over the bit patterns).
fn fingerprint(vals: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in vals {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn plausible(s: &Sample) -> bool {
    let fin = |v: &[f64]| v.iter().all(|x| x.is_finite());
    match s {
        Sample::Imu(i) => {
            fin(&i.accel_frd_mps2)
                && fin(&i.gyro_frd_radps)
                && i.accel_frd_mps2.iter().all(|a| a.abs() <= 160.0)
                && i.gyro_frd_radps.iter().all(|g| g.abs() <= 35.0)
        }
        Sample::Gnss(g) => {
            fin(&[g.lat_rad, g.lon_rad, g.alt_m])
                && g.lat_rad.abs() <= std::f64::consts::FRAC_PI_2
                && g.lon_rad.abs() <= 2.0 * std::f64::consts::PI
                && (-1000.0..=20_000.0).contains(&g.alt_m)
        }
        Sample::WheelSpeed(w) => fin(&w.wheels_mps) && w.wheels_mps.iter().all(|v| (-30.0..=100.0).contains(v)),
        Sample::VehicleSpeed(v) => v.speed_mps.is_finite() && (-30.0..=100.0).contains(&v.speed_mps),
        Sample::YawRate(y) => y.yaw_rate_radps.is_finite() && y.yaw_rate_radps.abs() <= 5.0,
        Sample::Mag(m) => fin(&m.mag_frd_t) && m.mag_frd_t.iter().map(|b| b * b).sum::<f64>().sqrt() <= 1e-3,
    }
}

/// The values the frozen check looks at, or `None` for inputs that may legitimately repeat.
fn frozen_values(s: &Sample) -> Option<[f64; 6]> {
    match s {
        Sample::Imu(i) => {
            let (a, g) = (i.accel_frd_mps2, i.gyro_frd_radps);
            Some([a[0], a[1], a[2], g[0], g[1], g[2]])
        }
        Sample::Mag(m) => Some([m.mag_frd_t[0], m.mag_frd_t[1], m.mag_frd_t[2], 0.0, 0.0, 0.0]),
        Sample::Gnss(g) => Some([g.lat_rad, g.lon_rad, g.alt_m, 0.0, 0.0, 0.0]),
        _ => None,
    }
}

impl HealthMonitor {
    /// A monitor for the inputs with `Some(timeout_ns)` (indexed by [`Stream`]); `None` means not configured.
    pub fn new(timeouts_ns: [Option<i64>; Stream::COUNT]) -> Self {
        let mut m = Self::default();
        for (inp, t) in m.inputs.iter_mut().zip(timeouts_ns) {
            inp.configured = t.is_some();
            inp.timeout_ns = t.unwrap_or(0);
        }
        m.last_reported = m.status(i64::MIN);
        m
    }

    /// One mapped sample.
    pub fn on_sample(&mut self, s: &Sample) {
        let inp = &mut self.inputs[s.stream() as usize];
        inp.last_t = Some(s.t_ns());
        inp.implausible = !plausible(s);
        if let Some(v) = frozen_values(s) {
            let f = fingerprint(&v);
            if f == inp.last_bits {
                inp.repeats = inp.repeats.saturating_add(1);
            } else {
                inp.repeats = 0;
                inp.last_bits = f;
            }
        }
    }

    /// The sample just seen came in a message whose rolling counter repeated (stale data sent again): the
    /// input is implausible until its next good sample.
    pub fn mark_stale(&mut self, s: &Sample) {
        self.inputs[s.stream() as usize].implausible = true;
    }

    /// Health of every input at `now_ns`.
    pub fn status(&self, now_ns: i64) -> HealthBits {
        self.inputs.map(|i| {
            if !i.configured {
                Health::NotConfigured
            } else if i.last_t.is_none_or(|t| now_ns.saturating_sub(t) > i.timeout_ns) {
                Health::Stopped
            } else if i.implausible || i.repeats >= FROZEN_REPEATS {
                Health::Implausible
            } else {
                Health::Ok
            }
        })
    }

    /// Health at `now_ns`, and which inputs changed since the last call (for the service's logs).
    pub fn update(&mut self, now_ns: i64) -> (HealthBits, [bool; Stream::COUNT]) {
        let now = self.status(now_ns);
        let mut changed = [false; Stream::COUNT];
        for k in 0..Stream::COUNT {
            changed[k] = now[k] != self.last_reported[k];
            if changed[k] && self.last_reported[k] == Health::Ok {
                self.transitions[k] += 1;
            }
        }
        self.last_reported = now;
        (now, changed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ecu::sample::{ImuSample, YawRateSample};

    fn imu(t_ns: i64, ax: f64) -> Sample {
        Sample::Imu(ImuSample { t_ns, accel_frd_mps2: [ax, 0.0, -9.8], gyro_frd_radps: [0.0; 3] })
    }

    #[test]
    fn stops_goes_implausible_freezes_and_recovers() {
        let (i_imu, i_gnss, i_yaw) = (Stream::Imu as usize, Stream::Gnss as usize, Stream::YawRate as usize);
        let mut timeouts = [None; Stream::COUNT];
        timeouts[i_imu] = Some(100_000_000);
        timeouts[i_yaw] = Some(500_000_000);
        let mut h = HealthMonitor::new(timeouts);
        assert_eq!(h.status(0)[i_imu], Health::Stopped, "nothing received yet");
        assert_eq!(h.status(0)[i_gnss], Health::NotConfigured);
        h.on_sample(&imu(0, 0.01));
        assert_eq!(h.status(50_000_000)[i_imu], Health::Ok);
        assert_eq!(h.status(150_000_000)[i_imu], Health::Stopped, "timeout passed");
        h.on_sample(&imu(200_000_000, 1e6));
        assert_eq!(h.status(200_000_000)[i_imu], Health::Implausible);
        h.on_sample(&imu(210_000_000, f64::NAN));
        assert_eq!(h.status(210_000_000)[i_imu], Health::Implausible);
        h.on_sample(&imu(220_000_000, 0.02));
        assert_eq!(h.status(220_000_000)[i_imu], Health::Ok);
        for k in 0..=FROZEN_REPEATS {
            h.on_sample(&imu(230_000_000 + i64::from(k), 0.5));
        }
        assert_eq!(h.status(230_000_100)[i_imu], Health::Implausible, "frozen");
        h.on_sample(&imu(240_000_000, 0.51));
        assert_eq!(h.status(240_000_000)[i_imu], Health::Ok);
        // Yaw rate at zero for a long time is a parked car, not a fault.
        for k in 0..200 {
            h.on_sample(&Sample::YawRate(YawRateSample { t_ns: 240_000_000 + k, yaw_rate_radps: 0.0 }));
        }
        assert_eq!(h.status(240_000_200)[i_yaw], Health::Ok);
        let (_, changed) = h.update(240_000_200);
        assert!(changed[i_imu] && changed[i_yaw] && !changed[i_gnss]);
        assert_eq!(h.transitions[i_imu], 0, "first report after start is not a transition from ok");
    }
}
