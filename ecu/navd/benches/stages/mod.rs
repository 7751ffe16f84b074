//! Where the frame-in to frame-out time goes (part of `benches/service.rs`, `NAVD_BENCH_STAGES=1`): every
//! epoch-completing frame is timed at seven stamps, one frame at a time (the bench waits `settle` before
//! each, so the loop has caught up with the frames before it and is parked, as on a car):
//!
//! - A: the bench calls `send_at` on its end of the input bus;
//! - B: `send_at` returned (the frame is in the channel and the loop's runtime has been woken);
//! - C: the server's input transport returned the frame (the loop's thread is awake and polled its bus);
//! - D: the server has the epoch (navd: `on_epoch` is called; the echo: at once, before its send);
//! - E: the server's output transport was asked to send the six frames (`send_all` entered);
//! - F: `send_all` returned (the frames are in the channel and the bench's thread has been woken);
//! - G: the bench has read the sixth frame.
//!
//! C, E and F are stamped by [`Probed`], a transport that wraps each end of the server's in-memory buses
//! (the loop's code is the same; only its transport type is the wrapper), D by the server's `on_epoch`.
//! Every stamp is [`Instant`] (CLOCK_MONOTONIC, one clock for all threads) as nanoseconds since the run's
//! start; the stages are differences of stamps taken on two threads, so a stage that crosses threads can
//! be negative by a few hundred nanoseconds (B after C: the woken thread ran before the waking call
//! returned), and the figures are signed.
//!
//! The same bench runs a **minimal tokio echo** over the same buses in the same set-up (a current-thread
//! runtime on a thread of its own, reading its input bus and answering each epoch-completing frame with six
//! fixed frames through `send_all`, nothing else): the floor the runtime and the machine give, against which
//! navd's own share shows; and a **thread echo** (two OS threads, std's channel, no runtime), the floor
//! of the kernel's wake-ups alone.

use std::future::Future;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dbc::Frame;
use navd::output::FRAMES_PER_EPOCH;
use transport::memory::MemoryBus;
use transport::{Error, Received, Transport};

/// The stamps the server's side takes, shared between its transports, its `on_epoch` and the bench.
#[derive(Debug)]
pub struct Probe {
    base: Instant,
    /// C of the frame the input transport returned last.
    last_recv: AtomicU64,
    /// D per epoch.
    handed: Mutex<Vec<u64>>,
    /// (C, E, F) per epoch: C as it was when `send_all` was entered.
    sent: Mutex<Vec<[u64; 3]>>,
}

impl Probe {
    fn new(base: Instant, epochs: usize) -> Arc<Self> {
        // Room reserved up front: no allocation while measuring.
        Arc::new(Self { base, last_recv: AtomicU64::new(0), handed: Mutex::new(Vec::with_capacity(epochs + 16)), sent: Mutex::new(Vec::with_capacity(epochs + 16)) })
    }

    fn now(&self) -> u64 {
        self.base.elapsed().as_nanos() as u64
    }

    /// Stamps D (the server has the epoch).
    pub fn handed(&self) {
        let t = self.now();
        self.handed.lock().unwrap().push(t);
    }
}

/// A transport that stamps what passes through it into a [`Probe`]: C when `recv` returns a frame, E and F
/// around a `send_all` of one epoch's six frames.
#[derive(Debug)]
pub struct Probed<T> {
    inner: T,
    probe: Arc<Probe>,
}

impl<T: Transport> Transport for Probed<T> {
    async fn recv(&mut self) -> Result<Option<Received>, Error> {
        let r = self.inner.recv().await;
        if let Ok(Some(_)) = &r {
            self.probe.last_recv.store(self.probe.now(), Ordering::Relaxed);
        }
        r
    }

    async fn send(&mut self, frame: &Frame) -> Result<(), Error> {
        self.inner.send(frame).await
    }

    async fn send_all(&mut self, frames: &[Frame]) -> (u64, u64) {
        let e = self.probe.now();
        let r = self.inner.send_all(frames).await;
        let f = self.probe.now();
        if frames.len() == FRAMES_PER_EPOCH {
            let c = self.probe.last_recv.load(Ordering::Relaxed);
            self.probe.sent.lock().unwrap().push([c, e, f]);
        }
        r
    }
}

/// The clock the bench gives a ticking service loop (`Options::tick` takes a plain `fn`): the time of the
/// frame the bench sends next, so the tick runs (status, health) but never finds the inputs silent.
static BENCH_NOW: AtomicI64 = AtomicI64::new(0);

/// [`BENCH_NOW`] as a tick clock.
pub fn bench_clock() -> i64 {
    BENCH_NOW.load(Ordering::Relaxed)
}

/// The stamps of one run, per epoch-completing frame, in ns since the run's start.
#[derive(Debug, Default, Clone)]
pub struct Stamps {
    /// (A, B, C, D, E, F, G).
    pub epochs: Vec<[u64; 7]>,
}

/// The server's ends: the input bus it reads and the output bus it writes, both probed.
pub type Ends = (Probed<MemoryBus>, Probed<MemoryBus>, Arc<Probe>);

/// Runs `server` (made from its ends, run on a current-thread runtime of its own thread, as `navd run`
/// runs its loop) and feeds it `frames` from the calling task, waiting `settle` before each
/// epoch-completing frame (`triggers`, indices into `frames`) and then for its six output frames.
pub async fn staged<F, Fut>(frames: &[(i64, Frame)], triggers: &[usize], settle: Duration, server: F) -> Stamps
where
    F: FnOnce(Ends) -> Fut,
    Fut: Future + Send + 'static,
{
    let (mut feeder, navd_in) = MemoryBus::pair(16);
    let (navd_out, mut out) = MemoryBus::pair(64);
    let base = Instant::now();
    let probe = Probe::new(base, triggers.len());
    BENCH_NOW.store(frames[0].0, Ordering::Relaxed);
    let ends = (Probed { inner: navd_in, probe: probe.clone() }, Probed { inner: navd_out, probe: probe.clone() }, probe.clone());
    let fut = server(ends);
    let thread = std::thread::spawn(move || {
        tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(fut);
    });
    let ns = |t: Instant| (t - base).as_nanos() as u64;
    let mut bench: Vec<[u64; 3]> = Vec::with_capacity(triggers.len());
    let mut next = 0;
    for (i, (t, f)) in frames.iter().enumerate() {
        let is_trigger = next < triggers.len() && triggers[next] == i;
        if is_trigger {
            std::thread::sleep(settle);
        }
        BENCH_NOW.store(*t, Ordering::Relaxed);
        let a = Instant::now();
        feeder.send_at(*t, f).await.unwrap();
        let b = Instant::now();
        if is_trigger {
            for _ in 0..FRAMES_PER_EPOCH {
                out.recv().await.unwrap().unwrap();
            }
            bench.push([ns(a), ns(b), ns(Instant::now())]);
            next += 1;
        }
    }
    drop(feeder);
    thread.join().unwrap();
    let handed = probe.handed.lock().unwrap();
    let sent = probe.sent.lock().unwrap();
    assert_eq!((handed.len(), sent.len()), (bench.len(), bench.len()), "one epoch per epoch-completing frame");
    let epochs = bench.iter().zip(handed.iter().zip(sent.iter())).map(|(&[a, b, g], (&d, &[c, e, f]))| [a, b, c, d, e, f, g]).collect();
    Stamps { epochs }
}

/// The minimal tokio echo: reads its input bus and answers every epoch-completing frame (`is_trigger`, by
/// the frame's index) with `reply` through `send_all`; the floor of [`staged`] without navd.
pub async fn echo((mut input, mut output, probe): Ends, is_trigger: Arc<Vec<bool>>, reply: [Frame; FRAMES_PER_EPOCH]) {
    let mut i = 0;
    while let Ok(Some(_)) = input.recv().await {
        if is_trigger[i] {
            probe.handed();
            output.send_all(&reply).await;
        }
        i += 1;
    }
}

/// The thread echo: the same exchange between two OS threads over std's channels (a futex wake-up each
/// way, no runtime, no eventfd), with the bench's and the echo's stamps placed as in [`staged`] (B = A:
/// std's `send` does not wait; D = C; E = F = the reply sent, as one message of six frames).
pub fn thread_echo(frames: &[(i64, Frame)], triggers: &[usize], settle: Duration, reply: [Frame; FRAMES_PER_EPOCH]) -> Stamps {
    let base = Instant::now();
    let ns = move |t: Instant| (t - base).as_nanos() as u64;
    let (tx, rx) = std::sync::mpsc::sync_channel::<(usize, Received)>(16);
    let (rtx, rrx) = std::sync::mpsc::sync_channel::<[Frame; FRAMES_PER_EPOCH]>(4);
    let is_trigger = trigger_mask(frames.len(), triggers);
    let echo = std::thread::spawn(move || {
        let mut server = Vec::with_capacity(is_trigger.len() / 16);
        while let Ok((i, _)) = rx.recv() {
            if is_trigger[i] {
                let c = ns(Instant::now());
                rtx.send(reply).unwrap();
                server.push([c, ns(Instant::now())]);
            }
        }
        server
    });
    let mut bench = Vec::with_capacity(triggers.len());
    let mut next = 0;
    for (i, &(t_ns, frame)) in frames.iter().enumerate() {
        let is_trigger = next < triggers.len() && triggers[next] == i;
        if is_trigger {
            std::thread::sleep(settle);
        }
        let a = ns(Instant::now());
        tx.send((i, Received { t_ns, frame })).unwrap();
        if is_trigger {
            std::hint::black_box(rrx.recv().unwrap());
            bench.push([a, ns(Instant::now())]);
            next += 1;
        }
    }
    drop(tx);
    let server = echo.join().unwrap();
    Stamps { epochs: bench.iter().zip(&server).map(|(&[a, g], &[c, f])| [a, a, c, c, f, f, g]).collect() }
}

/// `is_trigger[i]`: frame `i` completes an epoch.
pub fn trigger_mask(n: usize, triggers: &[usize]) -> Vec<bool> {
    let mut m = vec![false; n];
    for &i in triggers {
        m[i] = true;
    }
    m
}

/// The stages printed, as (name, from stamp, to stamp) over A..G = 0..6.
/// C->E is all the loop does between having the frame and handing the frames over (the pipeline, and
/// `on_epoch` where it runs before the send); F->D says where `on_epoch` ran (negative: before the send).
const STAGES: [(&str, usize, usize); 9] = [
    ("A->B send_at (bench)", 0, 1),
    ("A->C loop has the frame", 0, 2),
    ("C->D on_epoch called", 2, 3),
    ("C->E frame to send_all", 2, 4),
    ("E->F send_all", 4, 5),
    ("F->D send_all to on_epoch", 5, 3),
    ("E->G bench has 6th frame", 4, 6),
    ("A->G total", 0, 6),
    ("C->F loop's own time", 2, 5),
];

/// Percentile `p` of sorted `v`.
fn pct(v: &[i64], p: f64) -> i64 {
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// p50 / p90 / p99 / p99.9 of one stage over `runs`, in ns.
pub fn stage_pcts(runs: &[&Stamps], from: usize, to: usize) -> [i64; 4] {
    let mut v: Vec<i64> = runs.iter().flat_map(|s| s.epochs.iter().map(move |e| e[to] as i64 - e[from] as i64)).collect();
    v.sort_unstable();
    [0.5, 0.9, 0.99, 0.999].map(|p| pct(&v, p))
}

/// Prints one case's stages (pooled over `runs`) as a table row per stage, in microseconds.
pub fn report(name: &str, runs: &[&Stamps]) {
    let n: usize = runs.iter().map(|s| s.epochs.len()).sum();
    println!("stages, {name}: {n} epochs in {} runs (us: p50 / p90 / p99 / p99.9)", runs.len());
    for (stage, from, to) in STAGES {
        let [a, b, c, d] = stage_pcts(runs, from, to).map(|x| x as f64 / 1000.0);
        println!("  {stage:<26} {a:8.1} {b:8.1} {c:8.1} {d:8.1}");
    }
    let per_run: Vec<String> = runs.iter().map(|s| format!("{:.1}", stage_pcts(&[*s], 0, 6)[2] as f64 / 1000.0)).collect();
    println!("  total p99 per run: {} us", per_run.join(", "));
}

/// The load average now (/proc/loadavg's first three fields), for the printout.
pub fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg").map_or_else(|_| "unknown".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}
