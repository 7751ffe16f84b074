//! Frame-in to frame-out matching, sans-IO: timestamped stimulus and response frames in, latencies out.
//!
//! `navd` emits an output epoch (six frames back to back) while it handles the input frame whose time
//! reaches the next output instant. Seen from the bus, each stimulus frame (one `hil latency` injected)
//! opens a window that the next stimulus closes; the first response frame in the window is the answer to
//! that stimulus (its latency: response time - stimulus time), the last one in the window ends the epoch.
//! A stimulus whose window holds no response did not fall on an output instant (with 100 Hz input and
//! 10 Hz output, nine in ten); a response before any stimulus is unsolicited (output from the service's
//! clock tick while its inputs were silent).
//!
//! The attribution is exact while a latency is shorter than the gap to the next stimulus; a response that
//! comes later is counted against the later stimulus (a shorter, wrong latency). [`Matched::max_gap_share`]
//! reports the largest latency as a share of its window so a report can say when that limit was reached.
//!
//! A stimulus can also land inside an epoch (navd still sending its six frames): the frames after it are
//! not an answer to it. The caller marks every output frame that continues the epoch of the frame before
//! it ([`Event::Continuation`]; navd sends an epoch's frames in ascending id order): such a frame extends
//! the epoch it belongs to and never answers the stimulus that interrupted it ([`Matched::split_epochs`]).
//!
//! Both kinds of frames must be stamped by the same clock: the kernel's receive timestamps of one listener
//! (SocketCAN `SO_TIMESTAMPNS`), which on vcan and on a real controller are the times the frames were on
//! the bus as every socket on the host sees them.

/// One observed frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Event {
    /// An injected frame at this time, ns.
    Stimulus(i64),
    /// An output frame of the device under test at this time, ns: the first of an epoch.
    Response(i64),
    /// An output frame that continues the epoch of the output frame before it, ns.
    Continuation(i64),
}

impl Event {
    fn t(&self) -> i64 {
        match *self {
            Self::Stimulus(t) | Self::Response(t) | Self::Continuation(t) => t,
        }
    }
}

/// The matching of one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Matched {
    /// Stimulus to first response frame, ns, one per answered stimulus, in time order.
    pub first_ns: Vec<i64>,
    /// Stimulus to the last response frame in its window (the epoch complete), ns.
    pub last_ns: Vec<i64>,
    /// Stimulus to the next stimulus, ns, per answered stimulus (`None` for the last): an epoch is split
    /// exactly when its `last_ns` exceeds this.
    pub next_gap_ns: Vec<Option<i64>>,
    /// Stimuli seen.
    pub stimuli: u64,
    /// Stimuli with no response in their window.
    pub unanswered: u64,
    /// Response frames seen.
    pub responses: u64,
    /// Response frames before any stimulus.
    pub unsolicited: u64,
    /// Largest `first latency / gap to the next stimulus` (1.0 would be a response at the next stimulus).
    pub max_gap_share: f64,
    /// Stimuli that came while an epoch was being sent (its continuation frames after them).
    pub split_epochs: u64,
}

/// Matches `events` (any order; sorted here by time, a stimulus before a response at the same time).
pub fn match_events(events: &mut [Event]) -> Matched {
    events.sort_by_key(|e| (e.t(), !matches!(e, Event::Stimulus(_))));
    let mut m = Matched::default();
    // The open window: stimulus time, first and last response in it.
    let mut open: Option<(i64, Option<i64>, i64)> = None;
    // Stimulus time of the last answered window (whose epoch a continuation may extend).
    let mut answered: Option<i64> = None;
    // Whether the open window's stimulus has been counted as splitting an epoch.
    let mut split = false;
    let close = |m: &mut Matched, w: Option<(i64, Option<i64>, i64)>, next: Option<i64>, answered: &mut Option<i64>| {
        if let Some((ts, first, last)) = w {
            match first {
                Some(f) => {
                    *answered = Some(ts);
                    m.first_ns.push(f - ts);
                    m.last_ns.push(last - ts);
                    m.next_gap_ns.push(next.map(|n| n - ts));
                    if let Some(n) = next
                        && n > ts
                    {
                        m.max_gap_share = m.max_gap_share.max((f - ts) as f64 / (n - ts) as f64);
                    }
                }
                None => m.unanswered += 1,
            }
        }
    };
    for e in events.iter() {
        match *e {
            Event::Stimulus(t) => {
                m.stimuli += 1;
                close(&mut m, open.take(), Some(t), &mut answered);
                open = Some((t, None, t));
                split = false;
            }
            Event::Continuation(t) => {
                m.responses += 1;
                match &mut open {
                    None => m.unsolicited += 1,
                    Some((_, Some(_), last)) => *last = t,
                    // The epoch began before this window's stimulus: it completes the last answered one.
                    Some((_, None, _)) => match (answered, m.last_ns.last_mut()) {
                        (Some(ts), Some(l)) => {
                            *l = t - ts;
                            if !split {
                                m.split_epochs += 1;
                                split = true;
                            }
                        }
                        _ => m.unsolicited += 1,
                    },
                }
            }
            Event::Response(t) => {
                m.responses += 1;
                match &mut open {
                    None => m.unsolicited += 1,
                    Some((_, first, last)) => {
                        first.get_or_insert(t);
                        *last = t;
                    }
                }
            }
        }
    }
    close(&mut m, open.take(), None, &mut answered);
    m
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn one_epoch_in_ten() {
        // Stimuli every 10 ms; every tenth answered by a six-frame epoch 150 us later, 20 us apart.
        let mut ev = Vec::new();
        for k in 0..100i64 {
            let t = 1_000_000_000 + k * 10_000_000;
            ev.push(Event::Stimulus(t));
            if k % 10 == 3 {
                for j in 0..6 {
                    ev.push(Event::Response(t + 150_000 + j * 20_000));
                }
            }
        }
        ev.insert(0, Event::Response(5));
        ev.reverse();
        let m = match_events(&mut ev);
        assert_eq!((m.stimuli, m.responses, m.unsolicited, m.unanswered), (100, 61, 1, 90));
        assert_eq!(m.first_ns, vec![150_000; 10]);
        assert_eq!(m.last_ns, vec![250_000; 10]);
        assert!((m.max_gap_share - 0.015).abs() < 1e-12);
    }

    #[test]
    fn tie_goes_to_the_stimulus() {
        let m = match_events(&mut [Event::Response(10), Event::Stimulus(10)]);
        assert_eq!(m.first_ns, vec![0]);
        assert_eq!(m.unsolicited, 0);
    }

    #[test]
    fn a_stimulus_inside_an_epoch_does_not_take_its_tail() {
        // Epoch of six frames starting 1 ms after stimulus A; stimulus B lands after its second frame.
        let mut ev = vec![Event::Stimulus(0), Event::Response(1_000), Event::Continuation(1_100), Event::Stimulus(1_150)];
        for j in 2..6 {
            ev.push(Event::Continuation(1_000 + j * 100));
        }
        ev.push(Event::Stimulus(10_000));
        let m = match_events(&mut ev);
        assert_eq!(m.first_ns, vec![1_000]);
        assert_eq!(m.last_ns, vec![1_500]);
        assert_eq!(m.next_gap_ns, vec![Some(1_150)]);
        assert_eq!((m.stimuli, m.unanswered, m.responses, m.split_epochs, m.unsolicited), (3, 2, 6, 1, 0));
        // A continuation with nothing before it is unsolicited.
        let m = match_events(&mut [Event::Continuation(5), Event::Stimulus(10)]);
        assert_eq!((m.unsolicited, m.responses, m.split_epochs), (1, 1, 0));
    }

    proptest! {
        /// With every latency shorter than the gap to the next stimulus, the matcher recovers the latencies
        /// exactly, whatever the order the events are handed in.
        #[test]
        fn recovers_latencies_shorter_than_the_gap(
            gaps in prop::collection::vec(1_000i64..50_000_000, 1..100),
            lat in prop::collection::vec(prop::option::of(0.0f64..0.999), 100),
            burst in 1usize..7,
            cont in any::<bool>(),
            seed in any::<u64>(),
        ) {
            let mut t = 0i64;
            let mut ev = Vec::new();
            let mut want = Vec::new();
            for (i, g) in gaps.iter().enumerate() {
                ev.push(Event::Stimulus(t));
                if let Some(share) = lat[i] {
                    let l = (share * (*g as f64)) as i64;
                    // The burst stays inside the window: frames 1 ns apart from the first.
                    let l = l.min(g - burst as i64);
                    // The epoch's later frames as continuations (what hil latency marks) or not: the same.
                    for j in 0..burst as i64 {
                        ev.push(if cont && j > 0 { Event::Continuation(t + l + j) } else { Event::Response(t + l + j) });
                    }
                    want.push(l);
                }
                t += g;
            }
            // A deterministic shuffle.
            let n = ev.len();
            for i in 0..n { let j = ((seed.wrapping_mul(6364136223846793005).wrapping_add(i as u64)) % n as u64) as usize; ev.swap(i, j); }
            let m = match_events(&mut ev);
            prop_assert_eq!(&m.first_ns, &want);
            prop_assert_eq!(m.last_ns.iter().zip(&m.first_ns).all(|(l, f)| l - f == burst as i64 - 1), true);
            prop_assert_eq!(m.unanswered as usize, gaps.len() - want.len());
            prop_assert_eq!(m.unsolicited, 0);
            prop_assert_eq!(m.split_epochs, 0);
            prop_assert!(m.last_ns.iter().zip(&m.next_gap_ns).all(|(l, g)| g.is_none_or(|g| *l < g)));
            prop_assert!(m.max_gap_share < 1.0);
        }
    }
}
