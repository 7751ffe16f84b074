//! A configured transport of any kind, so the service can run a mix of buses.

use crate::memory::MemoryBus;
use crate::socketcan::SocketCan;
use crate::udp::Cannelloni;
use crate::{LinkStats, Received, Transport};
use crate::Error;
use dbc::Frame;

/// Any transport.
#[derive(Debug)]
pub enum AnyTransport {
    /// SocketCAN.
    SocketCan(SocketCan),
    /// cannelloni over UDP.
    Cannelloni(Cannelloni),
    /// In-memory.
    Memory(MemoryBus),
}

impl Transport for AnyTransport {
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        match self {
            Self::SocketCan(t) => t.recv().await,
            Self::Cannelloni(t) => t.recv().await,
            Self::Memory(t) => t.recv().await,
        }
    }

    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        match self {
            Self::SocketCan(t) => t.send(frame).await,
            Self::Cannelloni(t) => t.send(frame).await,
            Self::Memory(t) => t.send(frame).await,
        }
    }

    async fn send_all(&mut self, frames: &[Frame]) -> (u64, u64) {
        match self {
            Self::SocketCan(t) => t.send_all(frames).await,
            Self::Cannelloni(t) => t.send_all(frames).await,
            Self::Memory(t) => t.send_all(frames).await,
        }
    }

    fn link_stats(&self) -> Option<std::sync::Arc<LinkStats>> {
        match self {
            Self::SocketCan(t) => t.link_stats(),
            Self::Cannelloni(t) => t.link_stats(),
            Self::Memory(t) => t.link_stats(),
        }
    }
}
