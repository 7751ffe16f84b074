//! Service benchmarks, as a bench binary (`cargo bench -p navd --bench service`):
//! - frame-in to frame-out latency through the in-memory bus over the whole demo drive (p50/p99/max), next to
//!   the pipeline's own time for the same frame called directly (the baseline, measured in the same run);
//!   the service loop on a current-thread runtime of its own thread (as `navd run` runs it), and also as a
//!   task on the bench's 2-worker runtime (the original set-up);
//! - the same with the persisted state saved at every epoch, once on the event loop (`persist::save` in
//!   `on_epoch`, as navd did before) and once through `navd::service::StateSaver` (its own thread, what
//!   navd does now), to show the event loop no longer waits for the fsync;
//! - heap allocations per frame in steady state, counted by a global allocator wrapper;
//! - peak RSS of `navd replay` (GNU time), next to `/bin/true` as the baseline.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

#[path = "../tests/common/mod.rs"]
mod common;

use common::{demo_frames, here};
use dbc::Frame;
use navd::config::Config;
use navd::persist::{self, PersistedState};
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{LiveStatus, Options, StateSaver, run};
use navd::transport::Transport;
use navd::transport::memory::MemoryBus;

/// Counts every allocation; otherwise the system allocator.
struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards every call unchanged to the system allocator; only a counter is added.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn pct(v: &mut [Duration], p: f64) -> Duration {
    v.sort();
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// Where the service loop runs in [`bus_latency`].
#[derive(Clone, Copy, PartialEq, Eq)]
enum Loop {
    /// A task on the bench's 2-worker multi-thread runtime (the bench's original set-up).
    Spawned,
    /// A current-thread runtime on a thread of its own: how `navd run` runs it.
    OwnThread,
}

/// Send-to-sixth-output-frame latency of every epoch-completing frame (`triggers`) through the service
/// loop on in-memory buses, with `on_epoch` run for every epoch.
async fn bus_latency(cfg: &Config, frames: &[(i64, Frame)], triggers: &[usize], on_epoch: Box<dyn FnMut(&Epoch) + Send>, where_: Loop) -> Vec<Duration> {
    let (mut feeder, navd_in) = MemoryBus::pair(16);
    let (navd_out, mut out) = MemoryBus::pair(64);
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
    let service = async move {
        run(&mut pipe, vec![(0, navd_in)], Some(navd_out), std::future::pending(), on_epoch, Options::default(), |_, _| {}).await
    };
    let (svc, thread) = match where_ {
        Loop::Spawned => (Some(tokio::spawn(service)), None),
        Loop::OwnThread => {
            let t = std::thread::spawn(move || tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(service));
            (None, Some(t))
        }
    };
    let mut lat = Vec::with_capacity(triggers.len());
    let mut next = 0;
    for (i, (t, f)) in frames.iter().enumerate() {
        let t0 = Instant::now();
        feeder.send_at(*t, f).await.unwrap();
        if next < triggers.len() && triggers[next] == i {
            for _ in 0..6 {
                out.recv().await.unwrap().unwrap();
            }
            lat.push(t0.elapsed());
            next += 1;
        }
    }
    drop(feeder);
    if let Some(s) = svc {
        let _ = s.await;
    }
    if let Some(t) = thread {
        let _ = t.join();
    }
    lat
}

fn main() {
    let cfg = Config::load(&here().join("config/demo.toml")).unwrap();
    let frames = demo_frames();

    // Which input frames complete an output epoch (offline), and the pipeline's own time for each of them.
    let mut p = Pipeline::new(&cfg, 10.0).unwrap();
    let mut triggers = Vec::new();
    let mut direct = Vec::new();
    for (i, (t, f)) in frames.iter().enumerate() {
        let mut fired = false;
        let t0 = Instant::now();
        p.on_frame(0, *t, f, &mut |_| fired = true);
        let dt = t0.elapsed();
        if fired {
            triggers.push(i);
            direct.push(dt);
        }
    }

    // Allocations per frame in steady state: a second pass over the drive with a warmed-up pipeline.
    let mut p2 = Pipeline::new(&cfg, 10.0).unwrap();
    let mut sink = 0u64;
    for (t, f) in &frames {
        p2.on_frame(0, *t, f, &mut |e| sink += e.frames.len() as u64);
    }
    let lap = frames.last().unwrap().0 - frames[0].0 + 10_000_000;
    let before = ALLOCS.load(Ordering::Relaxed);
    for (t, f) in &frames {
        p2.on_frame(0, t + lap, f, &mut |e| sink += e.frames.len() as u64);
    }
    let allocs = ALLOCS.load(Ordering::Relaxed) - before;
    println!("steady state: {allocs} heap allocations over {} frames = {:.4} per frame (goal 0)", frames.len(), allocs as f64 / frames.len() as f64);

    // Through the in-memory bus: the feeder sends frames; after each epoch-completing frame it waits for that
    // epoch's six output frames and records the time from send to the sixth.
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let dir = std::env::temp_dir().join(format!("navd-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let state = |e: &Epoch| PersistedState { version: persist::VERSION, total_distance_m: e.total_distance_m, calibration: e.calibration, saved_at_ns: e.t_ns };
    let mut spawned_lat = rt.block_on(bus_latency(&cfg, &frames, &triggers, Box::new(|_: &Epoch| {}), Loop::Spawned));
    let mut bus_lat = rt.block_on(bus_latency(&cfg, &frames, &triggers, Box::new(|_: &Epoch| {}), Loop::OwnThread));
    let inline_path = dir.join("inline.json");
    let mut inline_lat = rt.block_on(bus_latency(
        &cfg,
        &frames,
        &triggers,
        Box::new(move |e: &Epoch| persist::save(&inline_path, &state(e)).unwrap()),
        Loop::OwnThread,
    ));
    let saver = std::sync::Arc::new(StateSaver::start(dir.join("thread.json"), LiveStatus::default()).unwrap());
    let s2 = saver.clone();
    let mut thread_lat = rt.block_on(bus_latency(&cfg, &frames, &triggers, Box::new(move |e: &Epoch| s2.save(state(e))), Loop::OwnThread));
    drop(saver);
    let (s50, s99) = (pct(&mut spawned_lat, 0.5), pct(&mut spawned_lat, 0.99));
    println!("through the in-memory bus, the service spawned on the bench's multi-thread runtime: p50 {s50:?}, p99 {s99:?}, max {:?}", *spawned_lat.last().unwrap());
    let n = bus_lat.len();
    let (b50, b99) = (pct(&mut bus_lat, 0.5), pct(&mut bus_lat, 0.99));
    let bmax = *bus_lat.last().unwrap();
    let (d50, d99) = (pct(&mut direct, 0.5), pct(&mut direct, 0.99));
    let dmax = *direct.last().unwrap();
    println!("frame-in to frame-out through the in-memory bus ({n} epochs), the service on its own current-thread runtime as navd runs it: p50 {b50:?}, p99 {b99:?}, max {bmax:?} (goal p99 <= 50us)");
    println!(
        "baseline, the pipeline called directly for the same frames: p50 {d50:?}, p99 {d99:?}, max {dmax:?}; RATIO bus/direct p50 {:.1}x, p99 {:.1}x",
        b50.as_secs_f64() / d50.as_secs_f64(),
        b99.as_secs_f64() / d99.as_secs_f64()
    );
    for (name, lat) in [("saved on the event loop (before)", &mut inline_lat), ("saved by StateSaver's thread (now)", &mut thread_lat)] {
        let (p50, p99) = (pct(lat, 0.5), pct(lat, 0.99));
        println!(
            "with the state {name} at every epoch: p50 {p50:?}, p99 {p99:?}, max {:?}; RATIO to no saves p99 {:.1}x",
            *lat.last().unwrap(),
            p99.as_secs_f64() / b99.as_secs_f64()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);

    // Peak RSS of `navd replay` of the embedded demo drive, and of /bin/true as the floor.
    let navd = env!("CARGO_MANIFEST_DIR").to_owned() + "/../../target/release/navd";
    // NAVD_BIN relative to the workspace root (as `NAVD_BIN=target/release/navd cargo bench` is typed there;
    // cargo runs the bench in the package directory).
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let exe = std::env::var("NAVD_BIN").map_or(navd, |b| if std::path::Path::new(&b).is_relative() { root.join(b).display().to_string() } else { b });
    let rss = |args: &[&str]| -> Option<u64> {
        let o = std::process::Command::new("/usr/bin/time").args(["-f", "%M"]).args(args).output().ok()?;
        // A command that did not run (not found) measures nothing.
        if !o.status.success() {
            return None;
        }
        String::from_utf8_lossy(&o.stderr).lines().last()?.trim().parse().ok()
    };
    match (rss(&[&exe, "replay"]), rss(&["/bin/true"])) {
        (Some(a), Some(b)) => println!("peak RSS: navd replay {a} KiB ({:.1} MB; goal < 10 MB), /bin/true {b} KiB", a as f64 / 1024.0),
        _ => println!("SKIPPED: peak RSS (needs GNU time at /usr/bin/time and a release navd at {exe}; set NAVD_BIN)"),
    }
    std::hint::black_box(sink);
}
