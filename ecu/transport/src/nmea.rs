//! NMEA 0183 byte streams: a TCP stream (a receiver's network port, `gpsd`'s raw NMEA relay, a rig), a
//! serial device (`/dev/ttyUSB0`, `/dev/ttyACM0`) or a pseudo-terminal. Each read is one [`Chunk`] of bytes
//! stamped with the host's monotonic clock on arrival ([`crate::clock`]); the sans-IO NMEA decoder of the
//! frames layer (`frames::nmea::NmeaDecoder`, in the service's pipeline) turns chunks into GNSS samples.
//! The stream is named by an [`Endpoint`], this crate's own small type: the service's configuration
//! (`[inputs.nmea] source`, checked there) is turned into one, so this crate knows nothing of it.
//!
//! A tty is opened non-blocking without becoming the controlling terminal, switched to raw mode (no line
//! editing, no echo, no CR/LF translation, 8 data bits) at the configured baud rate, and read through the
//! tokio reactor. A stream that ends or fails is reopened after `retry` when `reconnect` is set (a receiver
//! unplugged and plugged back, a TCP server restarted).

use std::io::Read;
use std::net::SocketAddr;
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;
use std::time::Duration;

use nix::fcntl::OFlag;
use nix::sys::termios::{self, BaudRate, SetArg};
use tokio::io::AsyncReadExt;
use tokio::io::unix::AsyncFd;
use tokio::net::TcpStream;

use crate::Error;

/// Where an NMEA byte stream is read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// A TCP server that sends NMEA (a receiver's network port, a relay).
    Tcp(SocketAddr),
    /// A serial device or pseudo-terminal, opened in raw mode at `baud` (one of [`baud_rate`]'s).
    Tty {
        /// Device path (`/dev/ttyUSB0`, `/dev/ttyACM0`, `/dev/pts/3`).
        path: PathBuf,
        /// Baud rate.
        baud: u32,
    },
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Tcp(addr) => write!(f, "TCP {addr}"),
            Self::Tty { path, baud } => write!(f, "tty {} at {baud} baud", path.display()),
        }
    }
}

/// Bytes per chunk (a few sentences).
pub const CHUNK: usize = 512;

/// Bytes read at once, and when they arrived.
#[derive(Debug, Clone, Copy)]
pub struct Chunk {
    /// Receive time, integer ns (the host's monotonic clock, [`crate::clock`]).
    pub t_ns: i64,
    /// How many of `bytes` are valid.
    pub len: usize,
    /// The bytes.
    pub bytes: [u8; CHUNK],
}

impl Chunk {
    /// The valid bytes.
    pub fn data(&self) -> &[u8] {
        &self.bytes[..self.len.min(CHUNK)]
    }
}

#[derive(Debug)]
enum Stream {
    Tcp(TcpStream),
    Tty(AsyncFd<std::fs::File>),
}

/// One NMEA source.
#[derive(Debug)]
pub struct NmeaStream {
    endpoint: Endpoint,
    stream: Option<Stream>,
    /// Reopen after an error or the end of the stream (live service); `false` ends at the first.
    pub reconnect: bool,
    /// Wait before reopening.
    pub retry: Duration,
    /// Times the stream was (re)opened after the first time.
    pub reopened: u64,
}

fn now_ns() -> i64 {
    crate::clock::monotonic_ns()
}

/// The termios speed for a baud rate (the ones serial GNSS receivers use).
pub fn baud_rate(baud: u32) -> Option<BaudRate> {
    Some(match baud {
        4800 => BaudRate::B4800,
        9600 => BaudRate::B9600,
        19200 => BaudRate::B19200,
        38400 => BaudRate::B38400,
        57600 => BaudRate::B57600,
        115_200 => BaudRate::B115200,
        230_400 => BaudRate::B230400,
        460_800 => BaudRate::B460800,
        921_600 => BaudRate::B921600,
        _ => return None,
    })
}

fn open_tty(path: &std::path::Path, baud: u32) -> std::io::Result<AsyncFd<std::fs::File>> {
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags((OFlag::O_NONBLOCK | OFlag::O_NOCTTY).bits())
        .open(path)?;
    let speed = baud_rate(baud).ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, format!("unsupported baud rate {baud}")))?;
    let mut t = termios::tcgetattr(&f)?;
    termios::cfmakeraw(&mut t);
    termios::cfsetspeed(&mut t, speed)?;
    termios::tcsetattr(&f, SetArg::TCSANOW, &t)?;
    // `AsyncFd::new` is deprecated because a caller could close the fd while it is registered; here the
    // AsyncFd owns the File, so the fd lives exactly as long as the registration (the sound use).
    #[allow(deprecated)]
    AsyncFd::new(f)
}

impl NmeaStream {
    /// Opens the stream now (an error names it).
    pub async fn open(endpoint: &Endpoint) -> Result<Self, Error> {
        let mut s = Self { endpoint: endpoint.clone(), stream: None, reconnect: false, retry: Duration::from_millis(500), reopened: 0 };
        s.stream = Some(s.connect().await?);
        Ok(s)
    }

    async fn connect(&self) -> Result<Stream, Error> {
        let opened = match &self.endpoint {
            Endpoint::Tcp(addr) => TcpStream::connect(addr).await.map(Stream::Tcp),
            Endpoint::Tty { path, baud } => open_tty(path, *baud).map(Stream::Tty),
        };
        opened.map_err(|source| self.error(source))
    }

    fn error(&self, source: std::io::Error) -> Error {
        Error::Nmea { endpoint: self.endpoint.to_string(), source }
    }

    /// Where the stream is read from.
    pub fn endpoint(&self) -> &Endpoint {
        &self.endpoint
    }

    /// The next chunk; `Ok(None)` when the stream ended and `reconnect` is off. With `reconnect` on, an
    /// end or an error closes the stream; the next call waits `retry` and reopens it.
    pub async fn read(&mut self) -> Result<Option<Chunk>, Error> {
        let mut chunk = Chunk { t_ns: 0, len: 0, bytes: [0; CHUNK] };
        loop {
            let stream = match &mut self.stream {
                Some(s) => s,
                None => {
                    tokio::time::sleep(self.retry).await;
                    self.stream = Some(self.connect().await?);
                    self.reopened += 1;
                    continue;
                }
            };
            let r = match stream {
                Stream::Tcp(t) => t.read(&mut chunk.bytes).await,
                Stream::Tty(fd) => loop {
                    let mut guard = match fd.readable().await {
                        Ok(g) => g,
                        Err(e) => break Err(e),
                    };
                    match guard.try_io(|inner| inner.get_ref().read(&mut chunk.bytes)) {
                        Ok(r) => break r,
                        Err(_would_block) => continue,
                    }
                },
            };
            match r {
                Ok(0) => {
                    // The peer closed (TCP) or the line hung up.
                    self.stream = None;
                    if !self.reconnect {
                        return Ok(None);
                    }
                }
                Ok(n) => {
                    chunk.t_ns = now_ns();
                    chunk.len = n;
                    return Ok(Some(chunk));
                }
                // A pty whose other side closed reads EIO: the end of that stream.
                Err(e) if e.raw_os_error() == Some(nix::libc::EIO) && !self.reconnect => {
                    self.stream = None;
                    return Ok(None);
                }
                Err(source) => {
                    self.stream = None;
                    return Err(self.error(source));
                }
            }
        }
    }
}
