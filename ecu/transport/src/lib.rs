//! `transport`: where CAN frames and NMEA bytes come from and go to, behind one small trait; the IO half of
//! the ECU, used by the `navd` service and by the `hil` tools (which do not depend on the service).
//!
//! Every transport delivers [`Received`] frames stamped with a receive time in integer nanoseconds on the
//! host's monotonic clock ([`clock`]; for SocketCAN the kernel's receive timestamp, `SO_TIMESTAMPNS`, moved
//! onto it), so the navigation core never reads a clock itself and a wall-clock step never reaches it. A transport carries one bus; the service runs one per configured bus.

pub mod any;
pub mod cannelloni;
pub mod clock;
pub mod error;
pub mod memory;
pub mod nmea;
pub mod socketcan;
pub mod udp;

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use dbc::Frame;

pub use error::Error;

/// One frame as a transport delivers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Received {
    /// Receive time, integer nanoseconds (the monotonic clock, [`clock`], for live buses; the log's clock for
    /// replays; the sender's choice for in-memory buses).
    pub t_ns: i64,
    /// The frame.
    pub frame: Frame,
}

/// What a transport dropped before any frame reached the pipeline (datagrams that did not decode, gaps in a
/// sender's sequence numbers, datagrams from an address that is not the peer), shared between the
/// transport's task and the service, which logs them and sums them up in NAV_STATUS.
#[derive(Debug, Default)]
pub struct LinkStats {
    datagrams: AtomicU64,
    bad_datagrams: AtomicU64,
    seq_gaps: AtomicU64,
    foreign: AtomicU64,
}

/// A snapshot of [`LinkStats`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkCounters {
    /// Datagrams accepted from the peer.
    pub datagrams: u64,
    /// Datagrams from the peer that did not fully decode (truncated, wrong version, trailing bytes...);
    /// the frames before the fault are still delivered.
    pub bad_datagrams: u64,
    /// Gaps in the peer's sequence numbers (datagrams lost or reordered on the way).
    pub seq_gaps: u64,
    /// Datagrams from any other address or port than the configured peer: refused unread.
    pub foreign_datagrams: u64,
}

impl LinkCounters {
    /// Everything dropped or lost at the link (the accepted datagrams are not counted).
    pub fn dropped(&self) -> u64 {
        self.bad_datagrams + self.seq_gaps + self.foreign_datagrams
    }
}

impl LinkStats {
    /// Counts one accepted datagram.
    pub fn datagram(&self) {
        self.datagrams.fetch_add(1, Ordering::Relaxed);
    }
    /// Counts one datagram that did not decode.
    pub fn bad_datagram(&self) {
        self.bad_datagrams.fetch_add(1, Ordering::Relaxed);
    }
    /// Counts one sequence gap.
    pub fn seq_gap(&self) {
        self.seq_gaps.fetch_add(1, Ordering::Relaxed);
    }
    /// Counts one datagram from an address that is not the peer.
    pub fn foreign(&self) {
        self.foreign.fetch_add(1, Ordering::Relaxed);
    }
    /// The counts now.
    pub fn snapshot(&self) -> LinkCounters {
        LinkCounters {
            datagrams: self.datagrams.load(Ordering::Relaxed),
            bad_datagrams: self.bad_datagrams.load(Ordering::Relaxed),
            seq_gaps: self.seq_gaps.load(Ordering::Relaxed),
            foreign_datagrams: self.foreign.load(Ordering::Relaxed),
        }
    }
}

/// A CAN bus as the service sees it (moved into its own task: `Send`).
pub trait Transport: Send {
    /// The next frame; `Ok(None)` when the source has ended (a replay at its end, a closed in-memory bus).
    /// Must be cancel-safe: the service loop polls it inside a `select!` and drops the future whenever
    /// another branch is ready first, so a frame may only leave the transport in the poll that returns it
    /// (every transport here waits at one socket or channel read and keeps what it decoded in itself).
    fn recv(&mut self) -> impl Future<Output = Result<Option<Received>, Error>> + Send;
    /// Sends one frame.
    fn send(&mut self, frame: &Frame) -> impl Future<Output = Result<(), Error>> + Send;
    /// Sends `frames` in order (the six frames of an output epoch); returns how many were sent and how many
    /// refused. A transport that can hand a run of frames over at once overrides it (the in-memory bus:
    /// one wake-up of its receiver instead of one per frame).
    fn send_all(&mut self, frames: &[Frame]) -> impl Future<Output = (u64, u64)> + Send {
        async move {
            let (mut sent, mut refused) = (0, 0);
            for f in frames {
                match self.send(f).await {
                    Ok(()) => sent += 1,
                    Err(_) => refused += 1,
                }
            }
            (sent, refused)
        }
    }
    /// The link counters of a transport that keeps them (cannelloni UDP), for the service's health log and
    /// NAV_STATUS; `None` for transports that drop nothing before the pipeline.
    fn link_stats(&self) -> Option<Arc<LinkStats>> {
        None
    }
}
