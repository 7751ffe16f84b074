//! VSS provider: navd publishes its estimates to the Eclipse Kuksa databroker (`kuksa.val.v2` gRPC API) as
//! COVESA VSS signals, so in-vehicle applications read `Vehicle.Speed` or `Vehicle.CurrentLocation.*` from
//! the broker instead of decoding navd's CAN frames.
//!
//! - [`map`] (sans-IO) turns each pipeline [`Epoch`] into VSS values in the configured release's datatypes
//!   and units, leaving out what the filter does not know, and rate-limits each signal on the epoch clock.
//! - The filter loop hands the due values to a shared slot of one entry per signal ([`VssOut::on_epoch`]):
//!   a value not yet sent is overwritten by the newer one (newest wins, counted as `overwritten`), so the
//!   loop never waits and the queue never grows.
//! - [`client`] is a tokio task that publishes the slot with `PublishValue`, one call per signal, and on a
//!   lost or absent broker logs it, marks the link down ([`VssOut::link`]) and reconnects with backoff
//!   (0.25 s doubling to 10 s). A signal the broker refuses (not in its catalogue, wrong type, no
//!   permission) is counted and logged once per connection; the others go on.
//! - [`events`] (sans-IO): with `vss.events = true`, every vehicle event record of an epoch
//!   (`Epoch::events`) becomes one update of the private branch `Vehicle.Private.Navecu.Event` (the
//!   overlay `ecu/navd/vss/navecu_events.json`). Records are not rate-limited and never overwritten: they
//!   wait in order in a bounded queue ([`EVENT_QUEUE`] records; when it is full the oldest is dropped and
//!   counted, and `Count` jumps) and the task publishes them before the estimate's values.

pub mod client;
pub mod config;
pub mod events;
pub mod map;
pub mod proto;
#[cfg(test)]
mod tests;

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU8, AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex, MutexGuard};

pub use config::VssConfig;
pub use events::{EventRecord, EventSignal};
pub use map::{EpochView, Limiter, Signal, VssRelease, VssValue};

use crate::Error;
use crate::pipeline::Epoch;
use map::N;

/// The state of the link to the databroker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkState {
    /// Connecting (at start or after a failure's backoff).
    Connecting,
    /// Connected: values are being published.
    Up,
    /// Not connected; waiting to try again.
    Down,
}

impl LinkState {
    /// In words, for logs and status lines.
    pub fn words(self) -> &'static str {
        match self {
            Self::Connecting => "connecting",
            Self::Up => "up",
            Self::Down => "down",
        }
    }
}

type Slot = [Option<(i64, VssValue)>; N];

/// Event records waiting for the task, at most (about 50 bytes each plus their strings).
pub const EVENT_QUEUE: usize = 256;

/// What the filter loop and the gRPC task share.
#[derive(Debug, Default)]
pub struct Shared {
    pending: Mutex<Slot>,
    /// Event records not yet sent, oldest first.
    events: Mutex<VecDeque<EventRecord>>,
    wake: tokio::sync::Notify,
    link: AtomicU8,
    /// Values the broker accepted, per signal.
    pub published: [AtomicU64; N],
    /// Values the broker refused, per signal.
    pub refused: [AtomicU64; N],
    /// Values replaced by a newer one before they were sent, per signal.
    pub overwritten: [AtomicU64; N],
    /// Successful connections.
    pub connects: AtomicU64,
    /// Connections lost.
    pub losses: AtomicU64,
    /// Event records whose every leaf the broker accepted.
    pub events_published: AtomicU64,
    /// Event records with a leaf the broker refused.
    pub events_refused: AtomicU64,
    /// Event records dropped from a full queue (broker slow or absent).
    pub events_dropped: AtomicU64,
    /// Where link changes go as systemd `STATUS=` lines, with the service's own status before them.
    status: Mutex<Option<(Arc<crate::notify::Notifier>, String)>>,
    /// The link state last reported there (up or down; `u8::MAX`: none yet).
    reported: AtomicU8,
}

impl Shared {
    fn lock_pending(&self) -> MutexGuard<'_, Slot> {
        // Nothing panics while holding it; a poisoned lock still holds a valid slot.
        self.pending.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
    fn lock_events(&self) -> MutexGuard<'_, VecDeque<EventRecord>> {
        // As above: the queue stays valid.
        self.events.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
    fn set_link(&self, s: LinkState) {
        self.link.store(s as u8, Relaxed);
        // Up and down go to the service manager's status line (connecting is a moment between them).
        if s == LinkState::Connecting || self.reported.swap(s as u8, Relaxed) == s as u8 {
            return;
        }
        let status = self.status.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((n, base)) = status.as_ref() {
            n.notify(&format!("STATUS={base}; VSS databroker link {}", s.words()));
        }
    }
    /// The link now.
    pub fn link(&self) -> LinkState {
        match self.link.load(Relaxed) {
            0 => LinkState::Connecting,
            1 => LinkState::Up,
            _ => LinkState::Down,
        }
    }
}

/// Totals over all signals.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VssCounters {
    /// Epochs that had at least one value due.
    pub epochs: u64,
    /// Values handed to the task.
    pub queued: u64,
    /// Values the broker accepted.
    pub published: u64,
    /// Values the broker refused.
    pub refused: u64,
    /// Values replaced by a newer one before they were sent (broker slow or absent).
    pub overwritten: u64,
    /// Successful connections.
    pub connects: u64,
    /// Connections lost.
    pub losses: u64,
    /// Event records handed to the task.
    pub events_queued: u64,
    /// Event records the broker accepted whole.
    pub events_published: u64,
    /// Event records with a refused leaf.
    pub events_refused: u64,
    /// Event records dropped from a full queue.
    pub events_dropped: u64,
}

/// The VSS provider; disabled (does nothing) without `[vss]`.
#[derive(Debug, Default)]
pub struct VssOut {
    inner: Option<Active>,
}

#[derive(Debug)]
struct Active {
    release: VssRelease,
    limiter: Limiter,
    gnss_seen: bool,
    epochs: u64,
    queued: u64,
    /// Publish the event records (`vss.events`).
    events_on: bool,
    /// Records numbered so far (the last `Count`).
    event_count: u32,
    events_queued: u64,
    shared: Arc<Shared>,
    task: Option<tokio::task::JoinHandle<()>>,
}

impl Drop for Active {
    fn drop(&mut self) {
        if let Some(t) = &self.task {
            t.abort();
        }
    }
}

impl VssOut {
    /// Starts the provider's task on the current tokio runtime; `None` is disabled. Fails only on a bad
    /// configuration or an unreadable token file, never because the broker is absent.
    pub fn open(cfg: Option<&VssConfig>, estimate_rate_hz: f64) -> Result<Self, Error> {
        let Some(c) = cfg else { return Ok(Self::default()) };
        let mut out = Self::detached(c, estimate_rate_hz)?;
        c.check_token()?;
        if let Some(a) = &mut out.inner {
            tracing::info!(broker = %c.broker, release = c.release.name(), rate_hz = c.rate_hz, events = c.events, "VSS provider on");
            a.task = Some(tokio::spawn(client::run(c.broker.clone(), c.token_file.clone(), a.shared.clone())));
        }
        Ok(out)
    }

    /// The provider without its gRPC task (values stay in the slot): for tests and benchmarks.
    pub fn detached(c: &VssConfig, estimate_rate_hz: f64) -> Result<Self, Error> {
        c.validate(estimate_rate_hz)?;
        let events = Mutex::new(VecDeque::with_capacity(if c.events { EVENT_QUEUE } else { 0 }));
        let shared = Arc::new(Shared { reported: AtomicU8::new(u8::MAX), events, ..Shared::default() });
        let inner = Active {
            release: c.release,
            limiter: Limiter::new(c.rates_hz()),
            gnss_seen: false,
            epochs: 0,
            queued: 0,
            events_on: c.events,
            event_count: 0,
            events_queued: 0,
            shared,
            task: None,
        };
        Ok(Self { inner: Some(inner) })
    }

    /// One pipeline epoch: maps, rate-limits and queues the due values. Never waits for the broker.
    pub fn on_epoch(&mut self, e: &Epoch) {
        let v = EpochView::from(e);
        self.on_view(&v);
        self.on_events(e.events.iter().map(|(ev, _)| ev), v.t_ns, v.utc_ns);
    }

    /// [`Self::on_epoch`] with the epoch labelled `utc_ns` (the wall clock's label of the epoch's instant,
    /// Unix ns, `transport::clock::wall_at`: the live service's epochs are on the monotonic clock) until
    /// the receiver's UTC is known.
    pub fn on_epoch_at(&mut self, e: &Epoch, utc_ns: i64) {
        // the receiver's UTC wins once known (Epoch::utc_ns); the wall clock labels the epochs before it
        let v = EpochView { utc_ns: e.utc_ns.unwrap_or(utc_ns), ..EpochView::from(e) };
        self.on_view(&v);
        self.on_events(e.events.iter().map(|(ev, _)| ev), v.t_ns, v.utc_ns);
    }

    /// The event records of the epoch at `t_ns` (pipeline clock) labelled `utc_ns`, in order: numbered and
    /// queued for the task (after [`Self::on_view`] of the same epoch, which learns whether UTC is known).
    pub fn on_events<'e>(&mut self, records: impl Iterator<Item = &'e ecu::events::Event>, t_ns: i64, utc_ns: i64) {
        let Some(a) = &mut self.inner else { return };
        if !a.events_on {
            return;
        }
        let mut any = false;
        {
            let mut q = a.shared.lock_events();
            for ev in records {
                a.event_count = a.event_count.wrapping_add(1);
                if q.len() == EVENT_QUEUE {
                    q.pop_front();
                    a.shared.events_dropped.fetch_add(1, Relaxed);
                }
                q.push_back(events::record(ev, a.event_count, t_ns, utc_ns, a.gnss_seen));
                a.events_queued += 1;
                any = true;
            }
        }
        if any {
            a.shared.wake.notify_one();
        }
    }

    /// The event records waiting to be sent, taken out of the queue: for tests of a detached provider.
    pub fn take_events(&self) -> Vec<EventRecord> {
        let Some(a) = &self.inner else { return Vec::new() };
        a.shared.lock_events().drain(..).collect()
    }

    /// [`Self::on_epoch`] on what the mapping reads.
    pub fn on_view(&mut self, v: &EpochView<'_>) {
        let Some(a) = &mut self.inner else { return };
        a.gnss_seen |= matches!(v.estimate.mode, ecu::estimate::Mode::GnssAided);
        let mut values = map::map(v, a.release, a.gnss_seen);
        a.limiter.filter(v.t_ns, &mut values);
        if values.iter().all(Option::is_none) {
            return;
        }
        a.epochs += 1;
        {
            let mut slot = a.shared.lock_pending();
            for (k, val) in values.into_iter().enumerate() {
                if let Some(val) = val {
                    if slot[k].is_some() {
                        a.shared.overwritten[k].fetch_add(1, Relaxed);
                    }
                    slot[k] = Some((v.utc_ns, val));
                    a.queued += 1;
                }
            }
        }
        a.shared.wake.notify_one();
    }

    /// The values waiting to be sent (newest per signal), taken out of the slot: for tests of a detached
    /// provider.
    pub fn take_pending(&self) -> Vec<(Signal, i64, VssValue)> {
        let Some(a) = &self.inner else { return Vec::new() };
        let slot = std::mem::take(&mut *a.shared.lock_pending());
        slot.into_iter().enumerate().filter_map(|(k, e)| e.map(|(t, v)| (Signal::ALL[k], t, v))).collect()
    }

    /// From now on, every change of the link between up and down is also sent to the service manager as
    /// `STATUS=<base>; VSS databroker link up|down` (what `systemctl status navd` shows).
    pub fn report_status(&self, notifier: Arc<crate::notify::Notifier>, base: String) {
        if let Some(a) = &self.inner {
            *a.shared.status.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some((notifier, base));
        }
    }

    /// The link to the broker (`None`: the provider is off).
    pub fn link(&self) -> Option<LinkState> {
        self.inner.as_ref().map(|a| a.shared.link())
    }

    /// The counters (all zero when off).
    pub fn counters(&self) -> VssCounters {
        let Some(a) = &self.inner else { return VssCounters::default() };
        let s = &a.shared;
        let sum = |x: &[AtomicU64; N]| x.iter().map(|c| c.load(Relaxed)).sum();
        VssCounters {
            epochs: a.epochs,
            queued: a.queued,
            published: sum(&s.published),
            refused: sum(&s.refused),
            overwritten: sum(&s.overwritten),
            connects: s.connects.load(Relaxed),
            losses: s.losses.load(Relaxed),
            events_queued: a.events_queued,
            events_published: s.events_published.load(Relaxed),
            events_refused: s.events_refused.load(Relaxed),
            events_dropped: s.events_dropped.load(Relaxed),
        }
    }

    /// Logs the counters and the link (at shutdown).
    pub fn log_summary(&self) {
        let Some(a) = &self.inner else { return };
        let c = self.counters();
        tracing::info!(
            link = a.shared.link().words(),
            epochs = c.epochs,
            queued = c.queued,
            published = c.published,
            refused = c.refused,
            overwritten = c.overwritten,
            connects = c.connects,
            losses = c.losses,
            events_queued = c.events_queued,
            events_published = c.events_published,
            events_refused = c.events_refused,
            events_dropped = c.events_dropped,
            "VSS provider stopped"
        );
    }
}
