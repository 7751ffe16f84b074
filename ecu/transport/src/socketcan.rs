//! SocketCAN through the `socketcan` crate (tokio): classic and CAN FD frames, error frames, and the
//! kernel's receive timestamp (`SO_TIMESTAMPNS`) on every frame.
//!
//! The socket is opened as a CAN FD socket so that both classic and FD frames arrive; error frames are
//! subscribed to (all error classes) so bus-off and controller problems reach the service as frames of
//! [`FrameKind::Error`]. On a kernel without CAN (`EAFNOSUPPORT`) or a missing interface, [`SocketCan::open`]
//! fails with an error naming the interface.
//!
//! Time: the kernel's receive timestamp is on the wall clock (`CLOCK_REALTIME`), which steps; the stamps
//! are moved onto the service's monotonic clock by one constant offset, taken again when the wall clock
//! steps ([`crate::clock::WallToMonotonic`], frames at most [`MAX_QUEUE_AGE_NS`] old), so their spacing
//! is exactly what candump records and a wall-clock step never reaches the filter.

use std::time::{SystemTime, UNIX_EPOCH};

use socketcan::tokio::CanFdSocket;
use socketcan::{
    CanAnyFrame, CanDataFrame, CanErrorFrame, CanFdFrame, CanRemoteFrame, EmbeddedFrame, ExtendedId, Frame as _,
    Id, SocketOptions, StandardId,
};

use crate::{Received, Transport};
use crate::Error;
use dbc::frame::{Frame, FrameKind};

/// The oldest a frame can be when read (frames wait in the socket's queue while the service is busy).
pub const MAX_QUEUE_AGE_NS: i64 = 1_000_000_000;

/// `CAN_ERR_MASK`: every error class.
const CAN_ERR_MASK: u32 = 0x1FFF_FFFF;

/// One SocketCAN interface.
#[derive(Debug)]
pub struct SocketCan {
    iface: String,
    sock: CanFdSocket,
    reopen: bool,
    clock: crate::clock::WallToMonotonic,
    /// Read errors seen (interface down, removed, bus errors at the socket).
    pub read_errors: u64,
}

impl SocketCan {
    /// Opens `iface` (e.g. `vcan0`, `can0`) for classic and FD frames with kernel receive timestamps and
    /// error frames enabled.
    pub fn open(iface: &str) -> Result<Self, Error> {
        let io = |source| Error::SocketCan { action: "opening", iface: iface.to_owned(), source };
        Ok(Self { iface: iface.to_owned(), sock: Self::socket(iface).map_err(io)?, reopen: false, clock: crate::clock::WallToMonotonic::new(MAX_QUEUE_AGE_NS), read_errors: 0 })
    }

    fn socket(iface: &str) -> std::io::Result<CanFdSocket> {
        let sock = CanFdSocket::open(iface)?;
        sock.set_recv_timestamp(true)?;
        sock.set_error_filter_accept_all()?;
        Ok(sock)
    }

    /// The interface name.
    pub fn iface(&self) -> &str {
        &self.iface
    }
}

/// The kernel timestamp (wall clock) in integer nanoseconds, truncated to the microsecond as candump -L
/// records it.
fn to_ns(t: SystemTime) -> i64 {
    let ns = match t.duration_since(UNIX_EPOCH) {
        Ok(d) => i64::try_from(d.as_nanos()).unwrap_or(i64::MAX),
        Err(e) => -i64::try_from(e.duration().as_nanos()).unwrap_or(i64::MAX),
    };
    ns - ns.rem_euclid(1000)
}

/// A socketcan frame as the project's [`Frame`].
pub fn from_socketcan(f: &CanAnyFrame) -> Option<Frame> {
    match f {
        CanAnyFrame::Normal(d) => Frame::from_parts(d.raw_id(), d.is_extended(), FrameKind::Classic, d.data(), None),
        CanAnyFrame::Remote(r) => Frame::remote(r.raw_id(), r.is_extended(), r.dlc().min(8) as u8),
        CanAnyFrame::Error(e) => Frame::from_parts(e.id_word() & CAN_ERR_MASK, true, FrameKind::Error, e.data(), None),
        CanAnyFrame::Fd(d) => {
            let kind = FrameKind::Fd { brs: d.is_brs(), esi: d.is_esi() };
            Frame::from_parts(d.raw_id(), d.is_extended(), kind, d.data(), None)
        }
    }
}

/// The project's [`Frame`] as a socketcan frame.
pub fn to_socketcan(f: &Frame) -> Option<CanAnyFrame> {
    let id: Id = if f.extended { ExtendedId::new(f.id)?.into() } else { StandardId::new(u16::try_from(f.id).ok()?)?.into() };
    Some(match f.kind {
        FrameKind::Classic => CanDataFrame::new(id, f.data())?.into(),
        FrameKind::Remote => CanRemoteFrame::new_remote(id, usize::from(f.len))?.into(),
        FrameKind::Fd { brs, esi } => {
            let mut fd = CanFdFrame::new(id, f.data())?;
            fd.set_brs(brs);
            fd.set_esi(esi);
            fd.into()
        }
        FrameKind::Error => CanErrorFrame::new_error(f.id, f.data()).ok()?.into(),
    })
}

impl Transport for SocketCan {
    /// Link loss: when the interface goes down the kernel reports `ENETDOWN` once on the socket, which stays
    /// bound and delivers frames again when the interface comes back up; when the interface is removed
    /// (`ENODEV`), the next call reopens it. Either way the error is returned (and counted) so the service
    /// can log it, and the caller simply calls again.
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        const ENODEV: i32 = 19;
        if self.reopen {
            let sock = Self::socket(&self.iface)
                .map_err(|source| Error::SocketCan { action: "reopening", iface: self.iface.clone(), source })?;
            self.sock = sock;
            self.reopen = false;
        }
        loop {
            let (frame, t) = match self.sock.read_frame_with_timestamp().await {
                Ok(x) => x,
                Err(source) => {
                    self.read_errors += 1;
                    self.reopen = source.raw_os_error() == Some(ENODEV);
                    return Err(Error::SocketCan { action: "reading", iface: self.iface.clone(), source });
                }
            };
            // A frame the kernel delivers always converts; a None here would be a socketcan invariant broken,
            // and dropping that one frame is the safe answer.
            if let Some(frame) = from_socketcan(&frame) {
                return Ok(Some(Received { t_ns: self.clock.convert(to_ns(t)), frame }));
            }
        }
    }

    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        let f = to_socketcan(frame).ok_or(Error::Unsendable { bus: self.iface.clone(), id: frame.id })?;
        self.sock
            .write_frame(&f)
            .await
            .map_err(|source| Error::SocketCan { action: "writing", iface: self.iface.clone(), source })
    }
}
