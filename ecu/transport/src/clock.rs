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

/// The wall clock's label of the monotonic instant `mono_ns` (an epoch's time): `mono_ns` plus the two
/// clocks' offset `wall - monotonic`, both read now, back to back. Labelling an epoch with the wall clock
/// read when it is *published* would add the service's processing delay to every label (under load tens of
/// ms, different for each epoch); the offset of two simultaneous reads does not depend on when it is taken,
/// until the wall clock steps.
pub fn wall_at(mono_ns: i64) -> i64 {
    let mono = monotonic_ns();
    let wall = wall_ns();
    mono_ns.saturating_add(wall.saturating_sub(mono))
}

/// Moves wall-clock stamps taken just before now (kernel receive timestamps, `SO_TIMESTAMPNS`, are
/// `CLOCK_REALTIME`) onto the monotonic clock by one constant offset, `wall - monotonic`, taken at the
/// first stamp: the stamps keep their exact spacing (a recording of the bus replays with the same
/// intervals navd saw). The offset is taken again when the wall clock has stepped: a stamp that lands
/// after now (stepped forward), before the previous stamp or more than `max_age_ns` before now (stepped
/// back). The stamp is then bounded to [now - `max_age_ns`, now] and never before the previous one, so a
/// step costs at most that error on the frames read across it and never reaches the filter.
#[derive(Debug, Clone, Copy)]
pub struct WallToMonotonic {
    offset_ns: Option<i64>,
    last_ns: i64,
    max_age_ns: i64,
    /// Times the offset was taken again (wall-clock steps seen).
    pub steps: u64,
}

/// Tolerance for a stamp that lands after now: the two clock reads of the offset are not simultaneous.
const AFTER_NOW_SLACK_NS: i64 = 1_000_000;

impl WallToMonotonic {
    /// A converter for stamps at most `max_age_ns` old when read.
    pub fn new(max_age_ns: i64) -> Self {
        Self { offset_ns: None, last_ns: i64::MIN, max_age_ns: max_age_ns.max(0), steps: 0 }
    }

    /// `stamp_wall_ns` on the monotonic clock, reading both clocks now.
    pub fn convert(&mut self, stamp_wall_ns: i64) -> i64 {
        let mono = monotonic_ns();
        let wall = wall_ns();
        self.convert_at(stamp_wall_ns, wall, mono)
    }

    /// As [`WallToMonotonic::convert`] with the clocks' readings given (for tests).
    pub fn convert_at(&mut self, stamp_wall_ns: i64, wall_now_ns: i64, mono_now_ns: i64) -> i64 {
        let off = *self.offset_ns.get_or_insert(wall_now_ns - mono_now_ns);
        let mut t = stamp_wall_ns - off;
        if t > mono_now_ns + AFTER_NOW_SLACK_NS || t < self.last_ns || t < mono_now_ns - self.max_age_ns {
            let off = wall_now_ns - mono_now_ns;
            if self.offset_ns.replace(off) != Some(off) && self.last_ns != i64::MIN {
                self.steps += 1;
            }
            t = (stamp_wall_ns - off).clamp(mono_now_ns - self.max_age_ns, mono_now_ns);
        }
        t = t.max(self.last_ns);
        self.last_ns = t;
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_goes_forward_and_stamps_keep_their_age() {
        let a = monotonic_ns();
        let b = monotonic_ns();
        assert!(a >= ORIGIN_NS && b >= a);
        // Stamps keep their exact spacing; a step of the wall clock either way is absorbed.
        let mut c = WallToMonotonic::new(1_000_000_000);
        let (wall0, mono0) = (1_700_000_000_000_000_000i64, 5_000_000_000i64);
        let at = |c: &mut WallToMonotonic, stamp_ms: i64, now_ms: i64, wall_step_ms: i64| {
            c.convert_at(wall0 + stamp_ms * 1_000_000 + wall_step_ms * 1_000_000, wall0 + now_ms * 1_000_000 + wall_step_ms * 1_000_000, mono0 + now_ms * 1_000_000)
        };
        let t: Vec<i64> = [(0, 1), (10, 11), (20, 25), (30, 31)].iter().map(|&(s, n)| at(&mut c, s, n, 0)).collect();
        assert_eq!(t.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>(), [10_000_000; 3], "exact spacing");
        assert_eq!(t[0], mono0, "read 1 ms after it was stamped: 1 ms before the monotonic now");
        // 30 s back, then 60 s forward: still 10 ms apart, the step seen twice.
        let back = at(&mut c, 40, 41, -30_000);
        let back2 = at(&mut c, 50, 51, -30_000);
        let fwd = at(&mut c, 60, 61, 30_000);
        let fwd2 = at(&mut c, 70, 71, 30_000);
        assert_eq!((back - t[3], back2 - back, fwd - back2, fwd2 - fwd), (10_000_000, 10_000_000, 10_000_000, 10_000_000));
        assert_eq!(c.steps, 2);
        // A frame that waited in the queue longer than the bound is stamped at the bound, never before
        // the previous one.
        let late = at(&mut c, 72, 5_000, 30_000);
        assert_eq!(late, mono0 + 4_000_000_000);
    }

    /// The wall-clock label of a monotonic instant: now is labelled now, and an instant 2 s ago 2 s before,
    /// however late the label is asked for (the delay between the instant and the call is not in it).
    #[test]
    fn an_instant_is_labelled_by_the_clocks_offset_not_by_when_it_is_asked() {
        let then = monotonic_ns();
        let label_now = wall_at(monotonic_ns());
        let wall = wall_ns();
        assert!((label_now - wall).abs() < 50_000_000, "now: {label_now} against {wall}");
        std::thread::sleep(std::time::Duration::from_millis(30));
        let (a, b) = (wall_at(then), wall_at(then - 2_000_000_000));
        assert!((a - b - 2_000_000_000).abs() < 5_000_000, "2 s apart: {}", a - b);
        // asked 30 ms later, the label of `then` is still before the wall clock of now by >= 30 ms
        assert!(wall_ns() - a >= 30_000_000, "the label does not move with the asking");
    }
}
