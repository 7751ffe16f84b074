//! An in-memory bus for tests and offline replays: frames pushed in one end come out of the other, in order.
//!
//! The receiving end takes what is queued in one go (`recv_many`) and hands it out frame by frame, and
//! [`MemoryBus::send_many_at`] queues a run of frames with one wait, so a fast replay does not pay a
//! channel wake-up per frame. Order and content are the same as frame-by-frame sending.

use tokio::sync::mpsc;

use crate::{Received, Transport};
use crate::Error;
use dbc::Frame;

/// One end of an in-memory bus. Frames sent here arrive at the peer; `recv` yields what the peer sent.
#[derive(Debug)]
pub struct MemoryBus {
    tx: mpsc::Sender<Received>,
    rx: mpsc::Receiver<Received>,
    /// Frames taken off the channel in one go; `pending[next..]` are not yet returned by `recv`.
    pending: Vec<Received>,
    next: usize,
    /// Most frames taken off the channel at once (the capacity).
    batch: usize,
    clock_ns: i64,
}

impl MemoryBus {
    /// A connected pair with room for `capacity` frames in flight each way (senders wait when it is full,
    /// as a CAN controller's queue would).
    pub fn pair(capacity: usize) -> (Self, Self) {
        let cap = capacity.max(1);
        let (a_tx, b_rx) = mpsc::channel(cap);
        let (b_tx, a_rx) = mpsc::channel(cap);
        let end = |tx, rx| Self { tx, rx, pending: Vec::new(), next: 0, batch: cap, clock_ns: 0 };
        (end(a_tx, a_rx), end(b_tx, b_rx))
    }

    /// Sets the time stamped on frames this end sends next (in-memory buses have no clock of their own).
    pub fn set_time_ns(&mut self, t_ns: i64) {
        self.clock_ns = t_ns;
    }

    /// Sends a frame with an explicit receive time for the peer.
    pub async fn send_at(&mut self, t_ns: i64, frame: &Frame) -> Result<(), Error> {
        self.tx.send(Received { t_ns, frame: *frame }).await.map_err(|_| Error::BusClosed { bus: "memory".into() })
    }

    /// Sends `frames` (receive time, frame) in order, waiting once per run of free queue slots instead
    /// of once per frame. The peer sees exactly what a `send_at` per frame would give it.
    pub async fn send_many_at(&mut self, frames: &[(i64, Frame)]) -> Result<(), Error> {
        let closed = || Error::BusClosed { bus: "memory".into() };
        let mut rest = frames;
        while !rest.is_empty() {
            // Take the slots free now (at least one, waiting for it when the queue is full).
            let n = rest.len().min(self.tx.capacity().max(1));
            let permits = self.tx.reserve_many(n).await.map_err(|_| closed())?;
            let (now, later) = rest.split_at(n);
            for (p, &(t_ns, frame)) in permits.zip(now) {
                p.send(Received { t_ns, frame });
            }
            rest = later;
        }
        Ok(())
    }
}

impl Transport for MemoryBus {
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        if self.next == self.pending.len() {
            self.pending.clear();
            self.next = 0;
            // Waits for at least one frame (cancel-safe); 0 means the peer is gone and the queue is drained.
            if self.rx.recv_many(&mut self.pending, self.batch).await == 0 {
                return Ok(None);
            }
        }
        let r = self.pending.get(self.next).copied();
        self.next += 1;
        Ok(r)
    }

    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        let t = self.clock_ns;
        self.send_at(t, frame).await
    }

    /// One wait per run of free queue slots, and so one wake-up of the peer, for all of `frames`.
    async fn send_all(&mut self, frames: &[Frame]) -> (u64, u64) {
        let t_ns = self.clock_ns;
        let mut rest = frames;
        let mut sent = 0u64;
        while !rest.is_empty() {
            let n = rest.len().min(self.tx.capacity().max(1));
            let Ok(permits) = self.tx.reserve_many(n).await else {
                return (sent, rest.len() as u64);
            };
            let (now, later) = rest.split_at(n);
            for (p, frame) in permits.zip(now) {
                p.send(Received { t_ns, frame: *frame });
            }
            sent += n as u64;
            rest = later;
        }
        (sent, 0)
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
        // A run of frames at once: all of them, in order, at this end's time.
        a.set_time_ns(77);
        let run: Vec<Frame> = (0..5u32).map(|i| Frame::new(0x300 + i, false, &[i as u8], false).unwrap()).collect();
        let feeder = tokio::spawn(async move { (a.send_all(&run).await, a) });
        for i in 0..5u32 {
            let r = b.recv().await.unwrap().unwrap();
            assert_eq!((r.t_ns, r.frame.id), (77, 0x300 + i));
        }
        let (counts, a) = feeder.await.unwrap();
        assert_eq!(counts, (5, 0));
        drop(a);
        assert_eq!(b.recv().await.unwrap(), None);
        assert!(b.send(&Frame::new(1, false, &[], false).unwrap()).await.is_err());
    }

    #[tokio::test]
    async fn batches_through_a_small_queue_arrive_whole_and_in_order() {
        let (mut a, mut b) = MemoryBus::pair(3);
        let frames: Vec<(i64, Frame)> = (0..10u32).map(|i| (i64::from(i) * 7, Frame::new(0x200 + i, false, &[i as u8; 3], false).unwrap())).collect();
        let sent = frames.clone();
        let feeder = tokio::spawn(async move {
            a.send_many_at(&sent).await.unwrap();
            a.send_at(99, &sent[0].1).await.unwrap();
        });
        let mut got = Vec::new();
        while let Some(r) = b.recv().await.unwrap() {
            got.push((r.t_ns, r.frame));
        }
        feeder.await.unwrap();
        let mut want = frames;
        want.push((99, want[0].1));
        assert_eq!(got, want);
    }
}
