//! Transports: where frames come from and go to, behind one small trait.
//!
//! Every transport delivers [`Received`] frames stamped with a receive time in integer nanoseconds on the
//! host's clock (for SocketCAN: the kernel's receive timestamp, `SO_TIMESTAMPNS`), so the navigation core
//! never reads a clock itself. A transport carries one bus; the service runs one per configured bus.

pub mod any;
pub mod memory;
pub mod nmea;
pub mod socketcan;
pub mod udp;

use std::future::Future;

use dbc::Frame;

/// One frame as a transport delivers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Received {
    /// Receive time, integer nanoseconds (Unix epoch for live buses; the log's clock for replays).
    pub t_ns: i64,
    /// The frame.
    pub frame: Frame,
}

/// A CAN bus as the service sees it.
pub trait Transport {
    /// The next frame; `Ok(None)` when the source has ended (a replay at its end, a closed in-memory bus).
    fn recv(&mut self) -> impl Future<Output = Result<Option<Received>, crate::Error>> + Send;
    /// Sends one frame.
    fn send(&mut self, frame: &Frame) -> impl Future<Output = Result<(), crate::Error>> + Send;
}
