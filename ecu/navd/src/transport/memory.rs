//! An in-memory bus for tests and offline replays: frames pushed in one end come out of the other, in order.

use tokio::sync::mpsc;

use super::{Received, Transport};
use crate::Error;
use dbc::Frame;

/// One end of an in-memory bus. Frames sent here arrive at the peer; `recv` yields what the peer sent.
#[derive(Debug)]
pub struct MemoryBus {
    tx: mpsc::Sender<Received>,
    rx: mpsc::Receiver<Received>,
    clock_ns: i64,
}

impl MemoryBus {
    /// A connected pair with room for `capacity` frames in flight each way (senders wait when it is full,
    /// as a CAN controller's queue would).
    pub fn pair(capacity: usize) -> (Self, Self) {
        let (a_tx, b_rx) = mpsc::channel(capacity.max(1));
        let (b_tx, a_rx) = mpsc::channel(capacity.max(1));
        (Self { tx: a_tx, rx: a_rx, clock_ns: 0 }, Self { tx: b_tx, rx: b_rx, clock_ns: 0 })
    }

    /// Sets the time stamped on frames this end sends next (in-memory buses have no clock of their own).
    pub fn set_time_ns(&mut self, t_ns: i64) {
        self.clock_ns = t_ns;
    }

    /// Sends a frame with an explicit receive time for the peer.
    pub async fn send_at(&mut self, t_ns: i64, frame: &Frame) -> Result<(), Error> {
        self.tx.send(Received { t_ns, frame: *frame }).await.map_err(|_| Error::BusClosed { bus: "memory".into() })
    }
}

impl Transport for MemoryBus {
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        Ok(self.rx.recv().await)
    }

    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        let t = self.clock_ns;
        self.send_at(t, frame).await
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn frames_arrive_in_order_with_their_times() {
        let (mut a, mut b) = MemoryBus::pair(4);
        for i in 0..3u32 {
            a.set_time_ns(i64::from(i) * 10);
            a.send(&Frame::new(0x100 + i, false, &[i as u8], false).unwrap()).await.unwrap();
        }
        for i in 0..3u32 {
            let r = b.recv().await.unwrap().unwrap();
            assert_eq!((r.t_ns, r.frame.id, r.frame.data()), (i64::from(i) * 10, 0x100 + i, &[i as u8][..]));
        }
        drop(a);
        assert_eq!(b.recv().await.unwrap(), None);
        assert!(b.send(&Frame::new(1, false, &[], false).unwrap()).await.is_err());
    }
}
