//! The service's clocks. Frames, NMEA chunks and the service's tick are stamped on the host's *monotonic*
//! clock (`CLOCK_MONOTONIC`, through [`std::time::Instant`]): it never steps when NTP, a GNSS time
//! correction or an operator sets the wall clock, so the filter's time (integer nanoseconds, the frame clock
//! of the pipeline) only ever goes forward at the rate of real time. The wall clock ([`wall_ns`]) is only a
//! label (logs, the persisted state's `saved_at_ns`).
//!
//! [`monotonic_ns`] counts from the first use in the process plus one second (so every stamp is positive
//! and clear of zero); it is the one time base of every live transport, so frames of several buses and the
//! NMEA source interleave on one clock.

use std::sync::OnceLock;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// Where [`monotonic_ns`] starts: 1 s.
pub const ORIGIN_NS: i64 = 1_000_000_000;

fn origin() -> Instant {
    static ORIGIN: OnceLock<Instant> = OnceLock::new();
    *ORIGIN.get_or_init(Instant::now)
}

/// Now on the monotonic clock, integer ns (see the module doc for the origin).
pub fn monotonic_ns() -> i64 {
    let d = origin().elapsed();
    ORIGIN_NS.saturating_add(i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

/// Now on the wall clock (Unix epoch, integer ns): a label only, it may step either way.
pub fn wall_ns() -> i64 {
    match SystemTime::now().duration_since(UNIX_EPOCH) {
        Ok(d) => i64::try_from(d.as_nanos()).unwrap_or(i64::MAX),
        Err(e) => -i64::try_from(e.duration().as_nanos()).unwrap_or(i64::MAX),
    }
}

/// A wall-clock stamp taken just before now (a kernel receive timestamp, `SO_TIMESTAMPNS`, which is
/// `CLOCK_REALTIME`) moved onto the monotonic clock: the stamp's age on the wall clock, subtracted from the
/// monotonic now. A stamp from before a wall-clock step would be off by the step; its age is therefore
/// bounded to [0, `max_age_ns`] (a frame is never stamped in the future, nor older than the socket could
/// have held it), so a step costs at most that much error on the frames read across it.
pub fn wall_stamp_to_monotonic(stamp_wall_ns: i64, max_age_ns: i64) -> i64 {
    let (wall, mono) = (wall_ns(), monotonic_ns());
    let age = wall.saturating_sub(stamp_wall_ns).clamp(0, max_age_ns.max(0));
    mono - age
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_goes_forward_and_stamps_keep_their_age() {
        let a = monotonic_ns();
        let b = monotonic_ns();
        assert!(a >= ORIGIN_NS && b >= a);
        // A stamp 5 ms old on the wall clock is about 5 ms before the monotonic now.
        let t = wall_stamp_to_monotonic(wall_ns() - 5_000_000, 1_000_000_000);
        let age = monotonic_ns() - t;
        assert!((5_000_000..50_000_000).contains(&age), "age {age} ns");
        // A stamp from the future (the wall clock stepped back since) is taken as now; one from long ago
        // (stepped forward) as the oldest a socket could hold.
        let now = monotonic_ns();
        assert!(wall_stamp_to_monotonic(wall_ns() + 30_000_000_000, 1_000_000_000) >= now);
        let old = wall_stamp_to_monotonic(wall_ns() - 30_000_000_000, 1_000_000_000);
        assert!(monotonic_ns() - old <= 1_100_000_000);
    }
}
