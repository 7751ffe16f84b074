//! Where the sentences go (IO). Every sink is written without waiting: the filter's loop hands a sentence
//! set to each sink and moves on, whatever the consumers do.
//!
//! - pty: a pseudo-terminal pair; the slave's path is published as a symlink (`link`), which gpsd and
//!   trackers open like a serial receiver. navd holds only the master: while no process has the slave
//!   open the master polls as hung up, and no set is written (counted as `no_reader`); when the last
//!   consumer closes, what it left unread is discarded, so the next one starts with new sets. A set the pty
//!   took only part of is finished at the next epoch; when the queue stays full (a consumer that has the
//!   pty open but does not read), the stale sentences queued there are discarded (`tcflush` of the slave's
//!   input) and the new set is written.
//! - serial: a tty device in raw mode at the configured baud rate; a full output queue is handled likewise
//!   (`tcflush` of the output: what is queued but not yet on the line).
//! - UDP: one datagram per sentence set to the target; a failed send is counted, never retried.
//! - TCP: a server; each client has its own task reading a broadcast channel that holds the last 4 sets.
//!   A slow client falls behind in its own task, loses the oldest sets (counted as `lagged`) and goes on
//!   with the newest; the filter never waits for it. More clients than `max_clients` are refused.

use std::io::Write;
use std::os::fd::AsFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use nix::fcntl::{FcntlArg, OFlag, fcntl};
use nix::sys::termios::{self, FlushArg, SetArg};
use tokio::io::AsyncWriteExt;
use tokio::sync::broadcast;

use super::config::{PtySink, SerialSink, TcpSink, UdpSink};
use crate::Error;

/// What happened to the sets given to one sink.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SinkCounters {
    /// Sets written whole.
    pub sent: u64,
    /// Times a full queue of stale sentences was discarded to make room for the newest.
    pub flushed: u64,
    /// Sets not written (queue still full, or a write error).
    pub dropped: u64,
    /// Sets not written because no process had the pty open (pty only).
    pub no_reader: u64,
}

fn io_err(what: String) -> impl FnOnce(std::io::Error) -> Error {
    move |source| Error::Io { what, source }
}

fn nix_err(what: String) -> impl FnOnce(nix::Error) -> Error {
    move |e| Error::Io { what, source: std::io::Error::from(e) }
}

fn raw_mode(fd: impl AsFd, speed: Option<termios::BaudRate>) -> nix::Result<()> {
    let mut t = termios::tcgetattr(&fd)?;
    termios::cfmakeraw(&mut t);
    if let Some(s) = speed {
        termios::cfsetspeed(&mut t, s)?;
    }
    termios::tcsetattr(&fd, SetArg::TCSANOW, &t)
}

/// A non-blocking file written one set at a time. A set the kernel took only part of (its queue nearly
/// full) is finished first at the next epoch, so sentences are not cut while the reader keeps up. When the
/// queue stays full (the reader stalled), `make_room` discards the stale queue and the newest set is
/// written instead: a reader that had already taken the first part of a cut set sees one half sentence,
/// which its framer drops (no checksum), and then whole sentences again.
#[derive(Debug)]
struct SetWriter {
    file: std::fs::File,
    /// The rest of a set the kernel took only part of.
    pending: Vec<u8>,
    counters: SinkCounters,
}

fn would_block(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::WouldBlock
}

impl SetWriter {
    fn new(file: std::fs::File) -> Self {
        Self { file, pending: Vec::with_capacity(2 * super::config::MAX_EPOCH_BYTES), counters: SinkCounters::default() }
    }

    /// Writes what it can of `bytes` now; `Ok(n)` bytes taken (0 when the queue is full).
    fn write_now(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        match self.file.write(bytes) {
            Ok(n) => Ok(n),
            Err(e) if would_block(&e) => Ok(0),
            Err(e) => Err(e),
        }
    }

    fn send(&mut self, bytes: &[u8], make_room: impl Fn(&std::fs::File) -> std::io::Result<()>) -> std::io::Result<()> {
        let result = self.send_inner(bytes, &make_room);
        if result.is_err() {
            self.counters.dropped += 1;
            self.pending.clear();
        }
        result
    }

    fn send_inner(&mut self, bytes: &[u8], make_room: &impl Fn(&std::fs::File) -> std::io::Result<()>) -> std::io::Result<()> {
        if !self.pending.is_empty() {
            let n = match self.file.write(&self.pending) {
                Ok(n) => n,
                Err(e) if would_block(&e) => 0,
                Err(e) => return Err(e),
            };
            self.pending.drain(..n);
            if !self.pending.is_empty() {
                make_room(&self.file)?;
                self.counters.flushed += 1;
                self.pending.clear();
            }
        }
        let mut n = self.write_now(bytes)?;
        if n == 0 {
            make_room(&self.file)?;
            self.counters.flushed += 1;
            n = self.write_now(bytes)?;
            if n == 0 {
                self.counters.dropped += 1;
                return Ok(());
            }
        }
        self.pending.extend_from_slice(&bytes[n..]);
        self.counters.sent += 1;
        Ok(())
    }
}

/// The pseudo-terminal sink.
#[derive(Debug)]
pub struct PtyOut {
    master: SetWriter,
    slave_path: PathBuf,
    link: PathBuf,
    /// Someone had the slave open at the last set.
    reader: bool,
}

/// Discards what is queued in the pty for its reader (the slave's input), through a short-lived fd of the
/// slave's own (TCIFLUSH acts on the slave side).
fn flush_pty_queue(slave_path: &Path) -> std::io::Result<()> {
    let f = std::fs::OpenOptions::new().read(true).write(true).custom_flags((OFlag::O_NONBLOCK | OFlag::O_NOCTTY).bits()).open(slave_path)?;
    termios::tcflush(&f, FlushArg::TCIFLUSH).map_err(std::io::Error::from)
}

/// Whether any process has the pty's slave open: with none, the master polls as hung up (POLLHUP).
fn pty_has_reader(master: &std::fs::File) -> bool {
    use nix::poll::{PollFd, PollFlags, PollTimeout, poll};
    let mut fds = [PollFd::new(master.as_fd(), PollFlags::POLLOUT)];
    match poll(&mut fds, PollTimeout::ZERO) {
        Ok(_) => !fds[0].revents().is_some_and(|r| r.contains(PollFlags::POLLHUP)),
        // Cannot tell: write, as a serial line would.
        Err(_) => true,
    }
}

impl PtyOut {
    /// Opens a pty pair (raw mode) and points `link` at its slave.
    pub fn open(cfg: &PtySink) -> Result<Self, Error> {
        let what = format!("NMEA output pty {}", cfg.link.display());
        let pair = nix::pty::openpty(None, None).map_err(nix_err(what.clone()))?;
        // Raw mode stays with the pty after this fd closes: every later opener gets raw bytes.
        raw_mode(&pair.slave, None).map_err(nix_err(what.clone()))?;
        let slave_path = nix::unistd::ttyname(&pair.slave).map_err(nix_err(what.clone()))?;
        let flags = fcntl(&pair.master, FcntlArg::F_GETFL).map_err(nix_err(what.clone()))?;
        fcntl(&pair.master, FcntlArg::F_SETFL(OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK)).map_err(nix_err(what.clone()))?;
        replace_symlink(&slave_path, &cfg.link).map_err(io_err(what))?;
        // navd does not keep the slave open: that way the master shows whether a consumer has it open.
        drop(pair.slave);
        Ok(Self { master: SetWriter::new(std::fs::File::from(pair.master)), slave_path, link: cfg.link.clone(), reader: false })
    }

    /// The pty slave's own path (`/dev/pts/N`).
    pub fn slave_path(&self) -> &Path {
        &self.slave_path
    }

    /// Writes one set without waiting; with no consumer on the pty, writes nothing (counted as
    /// `no_reader`) and discards what the last consumer left unread, so the next one starts with new sets.
    pub fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        let reader = pty_has_reader(&self.master.file);
        if !reader {
            if self.reader {
                self.master.pending.clear();
                flush_pty_queue(&self.slave_path)?;
            }
            self.reader = false;
            self.master.counters.no_reader += 1;
            return Ok(());
        }
        self.reader = true;
        let path = &self.slave_path;
        // What the master wrote is the slave's input: discard the part no one has read.
        self.master.send(bytes, |_| flush_pty_queue(path))
    }

    /// Counters.
    pub fn counters(&self) -> SinkCounters {
        self.master.counters
    }
}

impl Drop for PtyOut {
    fn drop(&mut self) {
        // Remove the link only while it still points at this pty (another navd may have taken it over).
        if std::fs::read_link(&self.link).is_ok_and(|t| t == self.slave_path) {
            let _ = std::fs::remove_file(&self.link);
        }
    }
}

/// Points `link` at `target`, replacing a symlink already there; any other file there is an error.
fn replace_symlink(target: &Path, link: &Path) -> std::io::Result<()> {
    match std::fs::symlink_metadata(link) {
        Ok(m) if m.file_type().is_symlink() => std::fs::remove_file(link)?,
        Ok(_) => return Err(std::io::Error::new(std::io::ErrorKind::AlreadyExists, "a file that is not a symlink is in the way")),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(e),
    }
    std::os::unix::fs::symlink(target, link)
}

/// The serial device sink.
#[derive(Debug)]
pub struct SerialOut {
    dev: SetWriter,
}

impl SerialOut {
    /// Opens the device (raw, configured baud rate, not as controlling terminal, non-blocking).
    pub fn open(cfg: &SerialSink) -> Result<Self, Error> {
        let what = format!("NMEA output serial {}", cfg.path.display());
        let dev = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags((OFlag::O_NONBLOCK | OFlag::O_NOCTTY).bits())
            .open(&cfg.path)
            .map_err(io_err(what.clone()))?;
        let speed = transport::nmea::baud_rate(cfg.baud);
        if speed.is_none() {
            return Err(Error::Config { key: "outputs.nmea.serial.baud".into(), reason: format!("{} is not a supported baud rate", cfg.baud) });
        }
        raw_mode(&dev, speed).map_err(nix_err(what))?;
        Ok(Self { dev: SetWriter::new(dev) })
    }

    /// Writes one set without waiting.
    pub fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        // Discard what is queued for the line but not yet transmitted.
        self.dev.send(bytes, |f| termios::tcflush(f, FlushArg::TCOFLUSH).map_err(std::io::Error::from))
    }

    /// Counters.
    pub fn counters(&self) -> SinkCounters {
        self.dev.counters
    }
}

/// The UDP sink.
#[derive(Debug)]
pub struct UdpOut {
    socket: std::net::UdpSocket,
    target: std::net::SocketAddr,
    /// Counters.
    pub counters: SinkCounters,
}

impl UdpOut {
    /// A non-blocking socket on an ephemeral port that may send to broadcast addresses.
    pub fn open(cfg: &UdpSink) -> Result<Self, Error> {
        let what = format!("NMEA output UDP to {}", cfg.target);
        let local: std::net::SocketAddr = if cfg.target.is_ipv4() { ([0, 0, 0, 0], 0).into() } else { (std::net::Ipv6Addr::UNSPECIFIED, 0).into() };
        let socket = std::net::UdpSocket::bind(local).map_err(io_err(what.clone()))?;
        socket.set_nonblocking(true).map_err(io_err(what.clone()))?;
        socket.set_broadcast(true).map_err(io_err(what))?;
        Ok(Self { socket, target: cfg.target, counters: SinkCounters::default() })
    }

    /// Sends one set as one datagram.
    pub fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        match self.socket.send_to(bytes, self.target) {
            Ok(_) => {
                self.counters.sent += 1;
                Ok(())
            }
            Err(e) => {
                self.counters.dropped += 1;
                Err(e)
            }
        }
    }
}

/// Counters the TCP tasks share.
#[derive(Debug, Default)]
pub struct TcpShared {
    /// Clients connected now.
    pub clients: AtomicUsize,
    /// Clients accepted since start.
    pub accepted: AtomicU64,
    /// Clients refused (over `max_clients`).
    pub refused: AtomicU64,
    /// Sets a slow client did not get (it fell more than the channel's depth behind).
    pub lagged: AtomicU64,
}

/// The TCP server sink.
#[derive(Debug)]
pub struct TcpOut {
    tx: broadcast::Sender<Arc<[u8]>>,
    local: std::net::SocketAddr,
    accept: tokio::task::JoinHandle<()>,
    /// Shared counters.
    pub shared: Arc<TcpShared>,
    /// Sets handed to the clients' channel.
    pub counters: SinkCounters,
}

/// Sets kept for a client that is behind.
const TCP_DEPTH: usize = 4;

impl TcpOut {
    /// Binds the listener and starts accepting (inside a tokio runtime).
    pub async fn open(cfg: &TcpSink) -> Result<Self, Error> {
        let listener = tokio::net::TcpListener::bind(cfg.bind).await.map_err(io_err(format!("NMEA output TCP server {}", cfg.bind)))?;
        let local = listener.local_addr().map_err(io_err(format!("NMEA output TCP server {}", cfg.bind)))?;
        let (tx, _) = broadcast::channel(TCP_DEPTH);
        let shared = Arc::new(TcpShared::default());
        let accept = tokio::spawn(accept_loop(listener, tx.clone(), shared.clone(), cfg.max_clients));
        Ok(Self { tx, local, accept, shared, counters: SinkCounters::default() })
    }

    /// The address the server listens on (the bound port when `bind` asked for port 0).
    pub fn local_addr(&self) -> std::net::SocketAddr {
        self.local
    }

    /// Hands one set to every client's task.
    pub fn send(&mut self, bytes: &[u8]) {
        // No client connected is not an error: the set is simply not needed.
        if self.tx.receiver_count() > 0 {
            let _ = self.tx.send(Arc::from(bytes));
            self.counters.sent += 1;
        }
    }
}

impl Drop for TcpOut {
    fn drop(&mut self) {
        self.accept.abort();
    }
}

async fn accept_loop(listener: tokio::net::TcpListener, tx: broadcast::Sender<Arc<[u8]>>, shared: Arc<TcpShared>, max_clients: usize) {
    loop {
        let (stream, peer) = match listener.accept().await {
            Ok(x) => x,
            Err(e) => {
                tracing::warn!(error = %e, "NMEA TCP accept failed");
                tokio::time::sleep(std::time::Duration::from_millis(100)).await;
                continue;
            }
        };
        if shared.clients.load(Ordering::Relaxed) >= max_clients {
            shared.refused.fetch_add(1, Ordering::Relaxed);
            tracing::warn!(peer = %peer, max_clients, "NMEA TCP client refused: too many clients");
            drop(stream);
            continue;
        }
        shared.clients.fetch_add(1, Ordering::Relaxed);
        shared.accepted.fetch_add(1, Ordering::Relaxed);
        tracing::info!(peer = %peer, "NMEA TCP client connected");
        let _ = stream.set_nodelay(true);
        tokio::spawn(serve_client(stream, peer, tx.subscribe(), shared.clone()));
    }
}

async fn serve_client(mut stream: tokio::net::TcpStream, peer: std::net::SocketAddr, mut rx: broadcast::Receiver<Arc<[u8]>>, shared: Arc<TcpShared>) {
    loop {
        match rx.recv().await {
            Ok(set) => {
                if let Err(e) = stream.write_all(&set).await {
                    tracing::info!(peer = %peer, error = %e, "NMEA TCP client gone");
                    break;
                }
            }
            Err(broadcast::error::RecvError::Lagged(n)) => {
                shared.lagged.fetch_add(n, Ordering::Relaxed);
            }
            Err(broadcast::error::RecvError::Closed) => break,
        }
    }
    shared.clients.fetch_sub(1, Ordering::Relaxed);
}
