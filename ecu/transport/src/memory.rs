//! An in-memory bus for tests and offline replays: frames pushed in one end come out of the other, in order.
//!
//! The channel between the ends carries *messages* of up to [`FRAMES_PER_MESSAGE`] frames: a run of frames
//! sent together ([`Transport::send_all`], [`MemoryBus::send_many_at`]) goes as one message per eight
//! frames, so the peer is woken once for the six frames of an epoch, not once per frame. On a machine where
//! waking a parked thread costs the waker several microseconds (a virtual machine's inter-processor
//! interrupt), one wake-up per frame was most of navd's frame-in to frame-out time: the reader woke at the
//! first frame, took it, parked again, and was woken again by the next (docs/deployment.md, "Latency and soak").
//! The receiving end takes what is queued in one go (`recv_many`) and hands it out frame by frame. Order
//! and content are the same as frame-by-frame sending.

use tokio::sync::mpsc;

use crate::{Received, Transport};
use crate::Error;
use dbc::Frame;

/// Most frames in one channel message: an output epoch (six frames) and its event frames fit in one or two.
pub const FRAMES_PER_MESSAGE: usize = 8;

/// Frames that travel together: `frames[..len]`.
#[derive(Debug, Clone, Copy)]
struct Message {
    len: usize,
    frames: [Received; FRAMES_PER_MESSAGE],
}

impl Message {
    /// Frames `frame(i)` for `i` in `run` (1..=[`FRAMES_PER_MESSAGE`] indices) as one message; the slots
    /// past `run.len()` hold copies of the first frame and are never read.
    fn new(run: std::ops::Range<usize>, frame: &impl Fn(usize) -> Received) -> Self {
        let mut frames = [frame(run.start); FRAMES_PER_MESSAGE];
        for (slot, i) in frames.iter_mut().zip(run.clone()) {
            *slot = frame(i);
        }
        Self { len: run.len(), frames }
    }
}

/// One end of an in-memory bus. Frames sent here arrive at the peer; `recv` yields what the peer sent.
#[derive(Debug)]
pub struct MemoryBus {
    tx: mpsc::Sender<Message>,
    rx: mpsc::Receiver<Message>,
    /// Messages taken off the channel in one go; frame `next_frame` of `pending[next]` is returned next.
    pending: Vec<Message>,
    next: usize,
    next_frame: usize,
    /// Most messages taken off the channel at once (the capacity).
    batch: usize,
    clock_ns: i64,
}

impl MemoryBus {
    /// A connected pair with room for `capacity` messages in flight each way (a frame sent alone is one
    /// message, a run of frames sent together one per [`FRAMES_PER_MESSAGE`]; senders wait when it is full,
    /// as a CAN controller's queue would).
    pub fn pair(capacity: usize) -> (Self, Self) {
        let cap = capacity.max(1);
        let (a_tx, b_rx) = mpsc::channel(cap);
        let (b_tx, a_rx) = mpsc::channel(cap);
        let end = |tx, rx| Self { tx, rx, pending: Vec::new(), next: 0, next_frame: 0, batch: cap, clock_ns: 0 };
        (end(a_tx, a_rx), end(b_tx, b_rx))
    }

    /// Sets the time stamped on frames this end sends next (in-memory buses have no clock of their own).
    pub fn set_time_ns(&mut self, t_ns: i64) {
        self.clock_ns = t_ns;
    }

    /// Sends a frame with an explicit receive time for the peer.
    pub async fn send_at(&mut self, t_ns: i64, frame: &Frame) -> Result<(), Error> {
        self.send_many_at(&[(t_ns, *frame)]).await
    }

    /// Sends `frames` (receive time, frame) in order, one message (and so at most one wake-up of the peer)
    /// per [`FRAMES_PER_MESSAGE`] frames, waiting once per run of free queue slots. The peer sees exactly
    /// what a `send_at` per frame would give it.
    pub async fn send_many_at(&mut self, frames: &[(i64, Frame)]) -> Result<(), Error> {
        let sent = self.send_runs(frames.len(), |i| Received { t_ns: frames[i].0, frame: frames[i].1 }).await;
        if sent == frames.len() { Ok(()) } else { Err(Error::BusClosed { bus: "memory".into() }) }
    }

    /// Sends `n` frames (`frame(i)` for `i` in `0..n`) as messages of up to [`FRAMES_PER_MESSAGE`]; returns
    /// how many were sent before the peer was found gone.
    async fn send_runs(&mut self, n: usize, frame: impl Fn(usize) -> Received) -> usize {
        let messages = n.div_ceil(FRAMES_PER_MESSAGE);
        let mut done = 0;
        while done < messages {
            // Take the slots free now (at least one, waiting for it when the queue is full).
            let k = (messages - done).min(self.tx.capacity().max(1));
            let Ok(permits) = self.tx.reserve_many(k).await else {
                return done * FRAMES_PER_MESSAGE;
            };
            for (p, m) in permits.zip(done..done + k) {
                p.send(Message::new(m * FRAMES_PER_MESSAGE..((m + 1) * FRAMES_PER_MESSAGE).min(n), &frame));
            }
            done += k;
        }
        n
    }
}

impl Transport for MemoryBus {
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        if self.next == self.pending.len() {
            self.pending.clear();
            (self.next, self.next_frame) = (0, 0);
            // Waits for at least one message (cancel-safe); 0 means the peer is gone and the queue is drained.
            if self.rx.recv_many(&mut self.pending, self.batch).await == 0 {
                return Ok(None);
            }
        }
        let m = &self.pending[self.next];
        let r = m.frames[self.next_frame];
        self.next_frame += 1;
        if self.next_frame == m.len {
            (self.next, self.next_frame) = (self.next + 1, 0);
        }
        Ok(Some(r))
    }

    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        let t = self.clock_ns;
        self.send_at(t, frame).await
    }

    /// One message, and so at most one wake-up of the peer, per [`FRAMES_PER_MESSAGE`] of `frames`.
    async fn send_all(&mut self, frames: &[Frame]) -> (u64, u64) {
        let t_ns = self.clock_ns;
        let sent = self.send_runs(frames.len(), |i| Received { t_ns, frame: frames[i] }).await;
        (sent as u64, (frames.len() - sent) as u64)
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
    async fn an_epoch_sent_together_is_one_message() {
        // Room for one message: the six frames of an epoch and two event frames fit in it, so the send
        // completes with nobody reading, and the peer takes all of them in one wake-up; a ninth frame needs
        // a second message and waits for the reader.
        let (mut a, mut b) = MemoryBus::pair(1);
        a.set_time_ns(5);
        let run: Vec<Frame> = (0..9u32).map(|i| Frame::new(0x400 + i, false, &[i as u8], false).unwrap()).collect();
        let fits = tokio::time::timeout(std::time::Duration::from_secs(5), a.send_all(&run[..FRAMES_PER_MESSAGE])).await;
        assert_eq!(fits.ok(), Some((8, 0)));
        let second = tokio::time::timeout(std::time::Duration::from_millis(50), a.send_all(&run[8..])).await;
        assert!(second.is_err(), "a second message must wait while the queue holds the first");
        for i in 0..8u32 {
            let r = b.recv().await.unwrap().unwrap();
            assert_eq!((r.t_ns, r.frame.id), (5, 0x400 + i));
        }
        assert_eq!(a.send_all(&run[8..]).await, (1, 0));
        assert_eq!(b.recv().await.unwrap().unwrap().frame.id, 0x408);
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
