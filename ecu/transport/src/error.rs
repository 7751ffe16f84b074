//! The one error type of the `transport` crate: every variant names the interface, address or device it
//! is about, so a log line says what to check without the call site adding anything.

use std::net::SocketAddr;

/// What can go wrong at a transport.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A SocketCAN call failed: opening, reading or writing an interface.
    #[error("{action} SocketCAN interface {iface}: {source}")]
    SocketCan {
        /// What was being done (`opening`, `reopening`, `reading`, `writing`).
        action: &'static str,
        /// The interface (`can0`, `vcan0`).
        iface: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A UDP socket call failed.
    #[error("{action} UDP {addr}: {source}")]
    Udp {
        /// What was being done (`binding`, `receiving on`, `sending to`, `reading the address of`).
        action: &'static str,
        /// The address it was about: the bind address, or the peer when sending.
        addr: SocketAddr,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An NMEA byte stream could not be opened or read.
    #[error("NMEA {endpoint}: {source}")]
    Nmea {
        /// The stream, in words (`TCP 192.168.1.5:5017`, `tty /dev/ttyACM0 at 115200 baud`).
        endpoint: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The peer of a bus has gone away.
    #[error("bus {bus} is closed")]
    BusClosed {
        /// The bus.
        bus: String,
    },
    /// A frame that the transport cannot represent (for example an id out of range).
    #[error("bus {bus}: frame 0x{id:X} cannot be sent")]
    Unsendable {
        /// The bus.
        bus: String,
        /// Its id.
        id: u32,
    },
    /// A cannelloni datagram that does not decode.
    #[error("cannelloni datagram ({}, frame {frame_index}, byte {offset}): {reason}", seq.map_or("header incomplete".to_owned(), |s| format!("seq {s}")))]
    Cannelloni {
        /// Sequence number from the header, when the header was complete.
        seq: Option<u8>,
        /// Index of the frame being decoded when the error was found.
        frame_index: u16,
        /// Byte offset into the datagram.
        offset: usize,
        /// What is wrong.
        reason: &'static str,
    },
}

#[cfg(test)]
mod tests {
    use crate::Transport as _;

    /// Each failure names what it was about, so the log line says what to check.
    #[tokio::test]
    async fn errors_name_the_interface_the_address_and_the_device() {
        // No such interface (or no CAN in this kernel): either way the interface is named.
        let Err(e) = crate::socketcan::SocketCan::open("navnone0") else { panic!("navnone0 opened") };
        assert!(e.to_string().starts_with("opening SocketCAN interface navnone0: "), "{e}");
        // 192.0.2.1 (TEST-NET-1) is no address of this host: the bind fails, naming it.
        let addr: std::net::SocketAddr = "192.0.2.1:0".parse().unwrap_or_else(|_| unreachable!());
        let Err(e) = crate::udp::Cannelloni::bind(addr, addr).await else { panic!("bound {addr}") };
        assert!(e.to_string().starts_with("binding UDP 192.0.2.1:0: "), "{e}");
        let tty = crate::nmea::Endpoint::Tty { path: "/nonexistent/ttyNAV0".into(), baud: 115_200 };
        let Err(e) = crate::nmea::NmeaStream::open(&tty).await else { panic!("opened {tty}") };
        assert!(e.to_string().starts_with("NMEA tty /nonexistent/ttyNAV0 at 115200 baud: "), "{e}");
        // A closed in-memory bus, and a datagram cut inside its header.
        let (mut a, b) = crate::memory::MemoryBus::pair(1);
        drop(b);
        let frame = dbc::Frame::new(0x123, false, &[1], false).unwrap_or_else(|| unreachable!());
        let Err(e) = a.send(&frame).await else { panic!("sent to a closed bus") };
        assert_eq!(e.to_string(), "bus memory is closed");
        let Err(e) = crate::cannelloni::decode(&[2, 0, 9], |_| {}) else { panic!("3 bytes decoded") };
        assert_eq!(e.to_string(), "cannelloni datagram (header incomplete, frame 0, byte 3): datagram shorter than the 5-byte header");
        let Err(e) = crate::cannelloni::decode(&[2, 0, 9, 0, 1], |_| {}) else { panic!("a missing frame decoded") };
        assert_eq!(e.to_string(), "cannelloni datagram (seq 9, frame 0, byte 5): datagram ends inside a frame header");
    }
}
