//! CAN over UDP in the cannelloni format (see [`crate::cannelloni`]), so a remote rig, a `cannelloni`
//! instance bridging a real or virtual CAN interface, or a host without kernel CAN can reach `navd`.
//!
//! It binds loopback unless configured otherwise (a non-loopback bind needs `allow_remote = true` in the
//! configuration). Only datagrams from the configured peer, address *and* port, are read: anything else
//! (another local process, another host) is counted as foreign and dropped unread, so nobody but the peer
//! can inject frames. Frames are stamped with the host's monotonic clock ([`crate::clock`]) when the
//! datagram arrives (cannelloni carries no timestamps). A datagram that does not decode is counted and its
//! good frames are still delivered; it never stops the transport. The counters ([`LinkCounters`]) are
//! shared with the service, which logs them and sums them up in NAV_STATUS.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::Arc;

use tokio::net::UdpSocket;

use crate::{LinkCounters, LinkStats, Received, Transport};
use crate::Error;
use crate::cannelloni;
use dbc::Frame;

/// Largest datagram accepted (cannelloni's own buffers are smaller).
const MAX_DATAGRAM: usize = 65_535;

/// A cannelloni UDP endpoint.
#[derive(Debug)]
pub struct Cannelloni {
    sock: Arc<UdpSocket>,
    peer: SocketAddr,
    buf: Vec<u8>,
    pending: VecDeque<Received>,
    tx_seq: u8,
    rx_seq: Option<u8>,
    stats: Arc<LinkStats>,
}

/// Whether a datagram from `from` is the peer's. A peer port of 0 (only in code: the configuration refuses
/// it) stands for "any port of the peer's address", for in-process rigs whose port is not known yet.
fn is_peer(from: SocketAddr, peer: SocketAddr) -> bool {
    from.ip() == peer.ip() && (peer.port() == 0 || from.port() == peer.port())
}

impl Cannelloni {
    /// Binds `bind` and sends to `peer`; only datagrams from `peer` (address and port) are accepted.
    pub async fn bind(bind: SocketAddr, peer: SocketAddr) -> Result<Self, Error> {
        let sock = UdpSocket::bind(bind).await.map_err(|source| Error::Udp { action: "binding", addr: bind, source })?;
        Ok(Self { sock: Arc::new(sock), peer, buf: vec![0; MAX_DATAGRAM], pending: VecDeque::with_capacity(256), tx_seq: 0, rx_seq: None, stats: Arc::default() })
    }

    /// A second handle on the same socket, for sending (the service reads with one and writes with the
    /// other); its own sequence numbers start at 0, its counters are its own (it receives nothing).
    pub fn sender(&self) -> Self {
        Self { sock: Arc::clone(&self.sock), peer: self.peer, buf: Vec::new(), pending: VecDeque::new(), tx_seq: 0, rx_seq: None, stats: Arc::default() }
    }

    /// Changes the peer (a test rig that binds its own socket after this one).
    pub fn set_peer(&mut self, peer: SocketAddr) {
        self.peer = peer;
    }

    /// The bound address (useful with port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, Error> {
        self.sock.local_addr().map_err(|source| Error::Udp { action: "reading the local address of the socket talking to", addr: self.peer, source })
    }

    /// The counters now.
    pub fn counters(&self) -> LinkCounters {
        self.stats.snapshot()
    }
}

impl Transport for Cannelloni {
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        loop {
            if let Some(r) = self.pending.pop_front() {
                return Ok(Some(r));
            }
            let (n, from) = self
                .sock
                .recv_from(&mut self.buf)
                .await
                .map_err(|source| Error::Udp { action: "receiving from", addr: self.peer, source })?;
            if !is_peer(from, self.peer) {
                self.stats.foreign();
                continue;
            }
            self.stats.datagram();
            let t_ns = crate::clock::monotonic_ns();
            let pending = &mut self.pending;
            match cannelloni::decode(&self.buf[..n], |frame| pending.push_back(Received { t_ns, frame })) {
                Ok(h) => {
                    if let Some(prev) = self.rx_seq {
                        if h.seq != prev.wrapping_add(1) {
                            self.stats.seq_gap();
                        }
                    }
                    self.rx_seq = Some(h.seq);
                }
                Err(_) => self.stats.bad_datagram(),
            }
        }
    }

    fn link_stats(&self) -> Option<Arc<LinkStats>> {
        Some(Arc::clone(&self.stats))
    }

    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        let mut out = [0u8; 80];
        let (n, k) = cannelloni::encode(self.tx_seq, std::slice::from_ref(frame), &mut out);
        if k != 1 {
            return Err(Error::Unsendable { bus: format!("udp {}", self.peer), id: frame.id });
        }
        self.tx_seq = self.tx_seq.wrapping_add(1);
        self.sock
            .send_to(&out[..n], self.peer)
            .await
            .map(|_| ())
            .map_err(|source| Error::Udp { action: "sending to", addr: self.peer, source })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn frames_cross_loopback_bad_datagrams_are_counted_and_only_the_peer_is_read() {
        let loopback: SocketAddr = "127.0.0.1:0".parse().unwrap();
        let mut a = Cannelloni::bind(loopback, loopback).await.unwrap();
        let mut b = Cannelloni::bind(loopback, a.local_addr().unwrap()).await.unwrap();
        a.set_peer(b.local_addr().unwrap());
        let to_b = b.local_addr().unwrap();
        let frames: Vec<Frame> = (0..5).map(|i| Frame::new(0x100 + i, false, &[i as u8; 3], false).unwrap()).collect();
        for f in &frames {
            a.send(f).await.unwrap();
        }
        // A truncated datagram and garbage from the peer's own socket: counted, the transport goes on.
        a.sock.send_to(&[2, 0, 9, 0, 2, 0, 0, 1], to_b).await.unwrap();
        a.sock.send_to(b"hello", to_b).await.unwrap();
        // A well-formed datagram from another port of the peer's address: foreign, never delivered.
        let intruder = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut buf = [0u8; 64];
        let (n, _) = cannelloni::encode(0, &[Frame::new(0x666, false, &[6; 8], false).unwrap()], &mut buf);
        intruder.send_to(&buf[..n], to_b).unwrap();
        a.send(&frames[0]).await.unwrap();
        let mut got = Vec::new();
        for _ in 0..6 {
            got.push(b.recv().await.unwrap().unwrap().frame);
        }
        assert_eq!(&got[..5], &frames[..]);
        assert_eq!(got[5], frames[0]);
        let c = b.counters();
        assert_eq!((c.bad_datagrams, c.datagrams, c.seq_gaps, c.foreign_datagrams), (2, 8, 0, 1), "{c:?}");
        assert_eq!(c.dropped(), 3);
        assert_eq!(b.link_stats().unwrap().snapshot(), c, "the service sees the same counts");
    }
}
