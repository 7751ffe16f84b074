//! CAN over UDP in the cannelloni format (see [`crate::cannelloni`]), so a remote rig, a `cannelloni`
//! instance bridging a real or virtual CAN interface, or a host without kernel CAN can reach `navd`.
//!
//! It binds loopback unless configured otherwise. Frames are stamped with the host's clock when the
//! datagram arrives (cannelloni carries no timestamps). A datagram that does not decode is counted and its
//! good frames are still delivered; it never stops the transport.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use tokio::net::UdpSocket;

use super::{Received, Transport};
use crate::Error;
use crate::cannelloni;
use dbc::Frame;

/// Largest datagram accepted (cannelloni's own buffers are smaller).
const MAX_DATAGRAM: usize = 65_535;

/// Counters of a UDP transport.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UdpCounters {
    /// Datagrams received.
    pub datagrams: u64,
    /// Datagrams that did not fully decode (truncated, wrong version, trailing bytes...).
    pub bad_datagrams: u64,
    /// Gaps in the peer's sequence numbers (datagrams lost or reordered).
    pub seq_gaps: u64,
}

/// A cannelloni UDP endpoint.
#[derive(Debug)]
pub struct Cannelloni {
    sock: Arc<UdpSocket>,
    peer: SocketAddr,
    buf: Vec<u8>,
    pending: VecDeque<Received>,
    tx_seq: u8,
    rx_seq: Option<u8>,
    /// Counters.
    pub counters: UdpCounters,
}

impl Cannelloni {
    /// Binds `bind` and sends to `peer`; only datagrams from `peer`'s address are accepted.
    pub async fn bind(bind: SocketAddr, peer: SocketAddr) -> Result<Self, Error> {
        let sock = UdpSocket::bind(bind).await.map_err(|source| Error::Io { what: format!("binding UDP {bind}"), source })?;
        Ok(Self { sock: Arc::new(sock), peer, buf: vec![0; MAX_DATAGRAM], pending: VecDeque::with_capacity(256), tx_seq: 0, rx_seq: None, counters: UdpCounters::default() })
    }

    /// A second handle on the same socket, for sending (the service reads with one and writes with the
    /// other); its own sequence numbers start at 0.
    pub fn sender(&self) -> Self {
        Self {
            sock: Arc::clone(&self.sock),
            peer: self.peer,
            buf: Vec::new(),
            pending: VecDeque::new(),
            tx_seq: 0,
            rx_seq: None,
            counters: UdpCounters::default(),
        }
    }

    /// The bound address (useful with port 0).
    pub fn local_addr(&self) -> Result<SocketAddr, Error> {
        self.sock.local_addr().map_err(|source| Error::Io { what: "UDP local address".into(), source })
    }
}

fn now_ns() -> i64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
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
                .map_err(|source| Error::Io { what: "receiving UDP".into(), source })?;
            if from.ip() != self.peer.ip() {
                continue;
            }
            self.counters.datagrams += 1;
            let t_ns = now_ns();
            let pending = &mut self.pending;
            match cannelloni::decode(&self.buf[..n], |frame| pending.push_back(Received { t_ns, frame })) {
                Ok(h) => {
                    if let Some(prev) = self.rx_seq {
                        if h.seq != prev.wrapping_add(1) {
                            self.counters.seq_gaps += 1;
                        }
                    }
                    self.rx_seq = Some(h.seq);
                }
                Err(_) => self.counters.bad_datagrams += 1,
            }
        }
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
            .map_err(|source| Error::Io { what: format!("sending UDP to {}", self.peer), source })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn frames_cross_loopback_and_bad_datagrams_are_counted() {
        let loopback: SocketAddr = "127.0.0.1:0".parse().unwrap();
        let mut a = Cannelloni::bind(loopback, loopback).await.unwrap();
        let mut b = Cannelloni::bind(loopback, a.local_addr().unwrap()).await.unwrap();
        a.peer = b.local_addr().unwrap();
        let frames: Vec<Frame> = (0..5).map(|i| Frame::new(0x100 + i, false, &[i as u8; 3], false).unwrap()).collect();
        for f in &frames {
            a.send(f).await.unwrap();
        }
        // A truncated datagram and garbage from the peer's address: counted, the transport goes on.
        let raw = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
        raw.send_to(&[2, 0, 9, 0, 2, 0, 0, 1], b.local_addr().unwrap()).unwrap();
        raw.send_to(b"hello", b.local_addr().unwrap()).unwrap();
        a.send(&frames[0]).await.unwrap();
        let mut got = Vec::new();
        for _ in 0..6 {
            got.push(b.recv().await.unwrap().unwrap().frame);
        }
        assert_eq!(&got[..5], &frames[..]);
        assert_eq!(got[5], frames[0]);
        assert_eq!(b.counters.bad_datagrams, 2);
        assert_eq!(b.counters.datagrams, 8);
        assert_eq!(b.counters.seq_gaps, 0);
    }
}
