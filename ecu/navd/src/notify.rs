//! systemd's notification protocol (`sd_notify`), spoken directly: datagrams to `$NOTIFY_SOCKET`.
//!
//! `READY=1` once the buses are open (for `Type=notify` units), `WATCHDOG=1` at half the period systemd asks
//! for in `$WATCHDOG_USEC` (for `WatchdogSec=`), `STOPPING=1` on shutdown, and `STATUS=...` lines for
//! `systemctl status`. Outside systemd (`$NOTIFY_SOCKET` unset) every call does nothing.

use std::os::unix::net::UnixDatagram;
use std::time::Duration;

/// A connection to the service manager, or nothing.
#[derive(Debug)]
pub struct Notifier {
    sock: Option<(UnixDatagram, std::os::unix::net::SocketAddr)>,
}

impl Notifier {
    /// From the environment (`$NOTIFY_SOCKET`: a path, or `@name` for the abstract namespace).
    pub fn from_env() -> Self {
        let Some(path) = std::env::var_os("NOTIFY_SOCKET") else { return Self { sock: None } };
        let addr = match path.to_str().and_then(|p| p.strip_prefix('@')) {
            Some(abs) => {
                use std::os::linux::net::SocketAddrExt;
                std::os::unix::net::SocketAddr::from_abstract_name(abs.as_bytes())
            }
            None => std::os::unix::net::SocketAddr::from_pathname(&path),
        };
        match (UnixDatagram::unbound(), addr) {
            (Ok(s), Ok(a)) => Self { sock: Some((s, a)) },
            _ => Self { sock: None },
        }
    }

    /// Whether a service manager listens.
    pub fn active(&self) -> bool {
        self.sock.is_some()
    }

    /// Sends one notification (`READY=1`, `WATCHDOG=1`, `STATUS=...`); errors are ignored, as sd_notify does.
    pub fn notify(&self, state: &str) {
        if let Some((s, a)) = &self.sock {
            let _ = s.send_to_addr(state.as_bytes(), a);
        }
    }

    /// Half the watchdog period systemd asks for, when it asks (`$WATCHDOG_USEC`, for this process).
    pub fn watchdog_interval() -> Option<Duration> {
        let usec: u64 = std::env::var("WATCHDOG_USEC").ok()?.parse().ok()?;
        if let Some(pid) = std::env::var("WATCHDOG_PID").ok().and_then(|p| p.parse::<u32>().ok()) {
            if pid != std::process::id() {
                return None;
            }
        }
        (usec > 0).then(|| Duration::from_micros(usec / 2))
    }
}
