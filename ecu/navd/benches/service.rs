//! Service benchmarks, as a bench binary (`cargo bench -p navd --bench service`):
//! - frame-in to frame-out latency through the in-memory bus over the demo drive looped `NAVD_BENCH_LAPS`
//!   times (default 20: 2000 epochs; p50/p99/max), next to the pipeline's own time for the same frames
//!   called directly (the baseline, measured in the same run); the service loop on a current-thread runtime
//!   of its own thread (as `navd run` runs it), the same with the frames forwarded to the loop by a task (the
//!   path before #14, still that of every bus but the first), and as a task on the bench's 2-worker runtime;
//!   each split at the loop's `on_epoch`, which runs after the epoch's frames are handed to the output bus,
//!   into inward (send -> `on_epoch`: the service thread's wake-up, the hop to the loop, the pipeline, the
//!   output send and its wake-up of the bench's thread) and outward (-> the bench has read the sixth frame:
//!   what is left of the bench thread's read, often nothing: it has them before the send returns; the
//!   stages below take the path apart at seven points);
//! - the same with the persisted state saved at every epoch, once on the event loop (`persist::save` in
//!   `on_epoch`, as navd did before; one lap) and once through `navd::service::StateSaver` (its own
//!   thread, what navd does now), to show the event loop no longer waits for the fsync;
//! - the direct call taken apart (`direct`): its p50 next to a fixed reference kernel timed after each
//!   epoch-completing frame (RATIO direct / reference: comparable between runs and commits on a shared
//!   machine, whose speed changes the absolute figure by 1.5x), and the p50 of its pieces (sample stage,
//!   `estimate()`, `calibration()`, health, output encode, the estimator step per sample kind) as RATIOs to
//!   it; `NAVD_BENCH_DIRECT_ONLY=1` runs only the direct call and the reference (for profiling, or to
//!   compare commits);
//! - `NAVD_BENCH_STAGES=1` runs only the stages of the one-frame-at-a-time path (`stages`: seven stamps
//!   per epoch from the bench's send to its read of the sixth frame, p50/p90/p99/p99.9) for navd beside a
//!   minimal tokio echo and an OS-thread echo over the same buses (the floors), `NAVD_BENCH_ROUNDS` rounds;
//! - heap allocations per frame in steady state, counted by the shared counting global allocator (tests/alloc-count);
//! - peak RSS of `navd replay` (GNU time), next to `/bin/true` as the baseline.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::{Duration, Instant};

#[path = "../tests/common/mod.rs"]
mod common;
mod direct;
mod stages;

use common::{demo_frames, here};
use dbc::Frame;
use navd::config::Config;
use navd::persist::{self, PersistedState};
use navd::pipeline::{Epoch, Pipeline};
use navd::service::{LiveStatus, Options, StateSaver, run};
use transport::Transport;
use transport::memory::MemoryBus;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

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
    /// As `OwnThread`, with the frames forwarded by a task through a channel to the loop (the path of every
    /// bus but the first, and before #14 of every bus): an idle bus is given first, so the loop reads it
    /// itself and the drive's bus goes through a forwarding task. The same run thus measures the old path.
    Forwarded,
    /// As `OwnThread`, with [`Options::busy_poll`] set: the loop polls its bus this long before parking.
    Busy(Duration),
    /// As `Busy`, and the bench reads its six frames by polling its bus without parking either: no thread
    /// wake-up on the path at all (what is left is navd's own time and the machine's preemptions).
    BusyBoth(Duration),
    /// As `OwnThread` (parked while it waits, navd's default), the bench reading its six frames by polling:
    /// the one wake-up on the path is navd's, as on a car, where a frame's arrival wakes navd and its
    /// output is a socket write that wakes no thread on the path.
    ParkedPolled,
}

/// Latencies of one run of [`bus_latency`]: send to sixth output frame (`total`), split at the moment the
/// service loop calls `on_epoch` (after the pipeline and after the output transport took the frames):
/// `inward` is send -> on_epoch (the wake-up of the service thread, the hops to the loop, the pipeline, the
/// send with its wake-up of the bench's thread), `outward` is on_epoch -> the sixth frame received (0 when
/// the bench's thread read the frames before the send returned).
struct Lat {
    total: Vec<Duration>,
    inward: Vec<Duration>,
    outward: Vec<Duration>,
}

/// Send-to-sixth-output-frame latency of every epoch-completing frame (`triggers`) through the service
/// loop on in-memory buses, with `on_epoch` run for every epoch.
async fn bus_latency(cfg: &Config, frames: &[(i64, Frame)], triggers: &[usize], on_epoch: Box<dyn FnMut(&Epoch) + Send>, where_: Loop) -> Lat {
    bus_latency_settled(cfg, frames, triggers, on_epoch, where_, Duration::ZERO).await
}

/// As [`bus_latency`]; with a non-zero `settle` the bench waits that long before it sends each
/// epoch-completing frame, so the loop has worked through the frames before it (about 30 per epoch, sent
/// back to back) and waits for the next one, as it does on a car's bus, where frames come spaced out in
/// time. Without it the inward time includes that backlog.
async fn bus_latency_settled(cfg: &Config, frames: &[(i64, Frame)], triggers: &[usize], mut on_epoch: Box<dyn FnMut(&Epoch) + Send>, where_: Loop, settle: Duration) -> Lat {
    let (mut feeder, navd_in) = MemoryBus::pair(16);
    let (navd_out, mut out) = MemoryBus::pair(64);
    let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
    // When the loop handed each epoch over (room reserved up front: no allocation while measuring).
    let stamps = std::sync::Arc::new(std::sync::Mutex::new(Vec::<Instant>::with_capacity(triggers.len() + 16)));
    let st = stamps.clone();
    let stamped = move |e: &Epoch| {
        st.lock().unwrap().push(Instant::now());
        on_epoch(e);
    };
    // An input bus that never sends (its other end is held until the run ends).
    let (idle_peer, idle) = MemoryBus::pair(1);
    let inputs = if where_ == Loop::Forwarded { vec![(1, idle), (0, navd_in)] } else { vec![(0, navd_in)] };
    let service = async move {
        let busy_poll = match where_ {
            Loop::Busy(d) | Loop::BusyBoth(d) => d,
            _ => Duration::ZERO,
        };
        run(&mut pipe, inputs, Some(navd_out), std::future::pending(), stamped, Options { busy_poll, ..Options::default() }, |_, _| {}).await
    };
    let (svc, thread) = match where_ {
        Loop::Spawned => (Some(tokio::spawn(service)), None),
        Loop::OwnThread | Loop::Forwarded | Loop::Busy(_) | Loop::BusyBoth(_) | Loop::ParkedPolled => {
            let t = std::thread::spawn(move || tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(service));
            (None, Some(t))
        }
    };
    // (sent, sixth frame read) per trigger; the loop's stamps are matched by index after the run (one epoch
    // per trigger, no tick), so the bench never waits on the service's stamps while measuring.
    let mut sends: Vec<(Instant, Instant)> = Vec::with_capacity(triggers.len());
    let mut lat = Lat { total: Vec::with_capacity(triggers.len()), inward: Vec::with_capacity(triggers.len()), outward: Vec::with_capacity(triggers.len()) };
    let mut next = 0;
    for (i, (t, f)) in frames.iter().enumerate() {
        if !settle.is_zero() && next < triggers.len() && triggers[next] == i {
            std::thread::sleep(settle);
        }
        let t0 = Instant::now();
        feeder.send_at(*t, f).await.unwrap();
        if next < triggers.len() && triggers[next] == i {
            for _ in 0..6 {
                if matches!(where_, Loop::BusyBoth(_) | Loop::ParkedPolled) {
                    spin_recv(&mut out);
                } else {
                    out.recv().await.unwrap().unwrap();
                }
            }
            sends.push((t0, Instant::now()));
            next += 1;
        }
    }
    drop(feeder);
    drop(idle_peer);
    if let Some(s) = svc {
        let _ = s.await;
    }
    if let Some(t) = thread {
        let _ = t.join();
    }
    let handed = stamps.lock().unwrap();
    for (k, &(t0, t2)) in sends.iter().enumerate() {
        lat.total.push(t2 - t0);
        lat.inward.push(handed[k].saturating_duration_since(t0));
        lat.outward.push(t2.saturating_duration_since(handed[k]));
    }
    drop(handed);
    lat
}

/// One frame from `bus` without parking the bench's thread: its `recv` polled without a waker until it is
/// ready (`navd::service::spin`, what the loop's `busy_poll` does, with no time limit).
fn spin_recv(bus: &mut MemoryBus) {
    let read = std::pin::pin!(bus.recv());
    navd::service::spin(read, Duration::MAX).unwrap().unwrap().unwrap();
}

/// CPU time of the whole process so far (user + system, every thread), from /proc/self/stat in clock
/// ticks (USER_HZ, 100 on Linux), as seconds; `None` where /proc is not there.
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name in parentheses: state is field 3, utime 14 and stime 15.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, s): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + s) / 100.0)
}

/// The demo drive `laps` times over, each lap shifted in time to follow the previous one (so the filter sees
/// one long drive with a GNSS jump back to the start at each seam), for p99 over thousands of epochs
/// instead of the 100 of one lap.
fn looped(frames: &[(i64, Frame)], laps: usize) -> Vec<(i64, Frame)> {
    let lap = frames.last().unwrap().0 - frames[0].0 + 10_000_000;
    (0..laps).flat_map(|k| frames.iter().map(move |(t, f)| (t + k as i64 * lap, *f))).collect()
}

/// Prints one run's figures (total, and split into inward/outward) with the ratios to the direct call;
/// returns the total's p99.
fn report_lat(name: &str, mut l: Lat, d50: Duration, d99: Duration) -> Duration {
    let n = l.total.len();
    let (t50, t99) = (pct(&mut l.total, 0.5), pct(&mut l.total, 0.99));
    let tmax = *l.total.last().unwrap();
    let (i50, i99) = (pct(&mut l.inward, 0.5), pct(&mut l.inward, 0.99));
    let (o50, o99) = (pct(&mut l.outward, 0.5), pct(&mut l.outward, 0.99));
    println!(
        "frame-in to frame-out through the in-memory bus, {name}, {n} epochs: p50 {t50:?}, p99 {t99:?}, max {tmax:?}; RATIO to the direct call p50 {:.1}x, p99 {:.1}x",
        t50.as_secs_f64() / d50.as_secs_f64(),
        t99.as_secs_f64() / d99.as_secs_f64()
    );
    println!("  inward (send -> on_epoch, after the output send) p50 {i50:?}, p99 {i99:?}; outward (-> sixth frame received by the bench) p50 {o50:?}, p99 {o99:?}");
    t99
}

/// `NAVD_BENCH_STAGES=1`: the stages of the one-frame-at-a-time path (benches/stages) for the thread echo,
/// the tokio echo and navd (unticked as the bench's other cases; ticked with the live status as `navd run`;
/// the same with the state saved by `StateSaver` at every epoch), interleaved over `NAVD_BENCH_ROUNDS`
/// rounds (default 3), with the load average before and after.
fn staged_cases(cfg: &Config, long: &[(i64, Frame)], triggers: &[usize], mut direct: Vec<Duration>) {
    let rounds: usize = std::env::var("NAVD_BENCH_ROUNDS").ok().and_then(|v| v.parse().ok()).unwrap_or(3);
    let settle = Duration::from_micros(1000);
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let dir = std::env::temp_dir().join(format!("navd-bench-stages-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let reply: [Frame; 6] = std::array::from_fn(|k| Frame::new(0x400 + k as u32, false, &[k as u8; 8], false).unwrap());
    let mask = std::sync::Arc::new(stages::trigger_mask(long.len(), triggers));
    let state = |e: &Epoch| PersistedState { version: persist::VERSION, total_distance_m: e.total_distance_m, calibration: e.calibration, saved_at_ns: e.t_ns };
    let navd_case = |ticked: bool, saver: Option<std::sync::Arc<StateSaver>>| {
        let mut pipe = Pipeline::new(cfg, 10.0).unwrap();
        move |(input, output, probe): stages::Ends| async move {
            let on_epoch = move |e: &Epoch| {
                probe.handed();
                if let Some(s) = &saver {
                    s.save(state(e));
                }
            };
            let live = Options { tick: Some((Duration::from_millis(100), stages::bench_clock)), live: Some(LiveStatus::default()), ..Options::default() };
            let opts = if ticked { live } else { Options::default() };
            run(&mut pipe, vec![(0, input)], Some(output), std::future::pending(), on_epoch, opts, |_, _| {}).await.unwrap();
        }
    };
    let names = ["thread echo (OS threads, std channel: the kernel's floor)", "tokio echo (the runtime's floor)", "navd, no tick", "navd as `navd run` (tick 100 ms, live status)", "navd as `navd run`, state saved by StateSaver at every epoch"];
    let mut runs: Vec<Vec<stages::Stamps>> = vec![Vec::new(); names.len()];
    let load0 = stages::loadavg();
    for _ in 0..rounds {
        runs[0].push(stages::thread_echo(long, triggers, settle, reply));
        let m = mask.clone();
        runs[1].push(rt.block_on(stages::staged(long, triggers, settle, move |ends| stages::echo(ends, m, reply))));
        runs[2].push(rt.block_on(stages::staged(long, triggers, settle, navd_case(false, None))));
        runs[3].push(rt.block_on(stages::staged(long, triggers, settle, navd_case(true, None))));
        let saver = std::sync::Arc::new(StateSaver::start(dir.join("state.json"), LiveStatus::default()).unwrap());
        runs[4].push(rt.block_on(stages::staged(long, triggers, settle, navd_case(true, Some(saver)))));
    }
    let (d50, d99) = (pct(&mut direct, 0.5), pct(&mut direct, 0.99));
    println!("load average before {load0}, after {}; one frame at a time ({settle:?} before each epoch-completing frame)", stages::loadavg());
    println!("baseline, the pipeline called directly for the same {} epoch-completing frames: p50 {d50:?}, p99 {d99:?}", direct.len());
    for (name, r) in names.iter().zip(&runs) {
        stages::report(name, &r.iter().collect::<Vec<_>>());
    }
    let p99 = |k: usize| stages::stage_pcts(&runs[k].iter().collect::<Vec<_>>(), 0, 6)[2] as f64;
    println!("RATIO total p99 to the tokio echo's: navd no tick {:.2}x, as navd run {:.2}x, with saves {:.2}x; tokio echo to thread echo {:.2}x", p99(2) / p99(1), p99(3) / p99(1), p99(4) / p99(1), p99(1) / p99(0));
    let _ = std::fs::remove_dir_all(&dir);
}

fn main() {
    let cfg = Config::load(&here().join("config/demo.toml")).unwrap();
    let frames = demo_frames();

    // The latency runs go over the drive LAPS times (time-shifted laps: LAPS x 100 epochs), so the p99 is one
    // of thousands of epochs rather than the second largest of 100.
    let laps: usize = std::env::var("NAVD_BENCH_LAPS").ok().and_then(|v| v.parse().ok()).unwrap_or(20);
    let long = looped(&frames, laps);
    // Which input frames complete an output epoch (offline), and the pipeline's own time for each of them.
    let (triggers, mut direct) = direct::timed_calls(&cfg, &long, |_| {});
    let (one_lap, _) = direct::timed_calls(&cfg, &frames, |_| {});
    if std::env::var_os("NAVD_BENCH_DIRECT_ONLY").is_some() {
        let (d50, d99) = (pct(&mut direct, 0.5), pct(&mut direct, 0.99));
        println!("baseline, the pipeline called directly for the same {} epoch-completing frames: p50 {d50:?}, p99 {d99:?} (NAVD_BENCH_DIRECT_ONLY: nothing else run)", direct.len());
        direct::direct_with_reference(&cfg, &long);
        return;
    }
    if std::env::var_os("NAVD_BENCH_STAGES").is_some() {
        staged_cases(&cfg, &long, &triggers, direct);
        return;
    }
    direct::breakdown(&cfg, &long);

    // Allocations per frame in steady state: a second pass over the drive with a warmed-up pipeline.
    let mut p2 = Pipeline::new(&cfg, 10.0).unwrap();
    let mut sink = 0u64;
    for (t, f) in &frames {
        p2.on_frame(0, *t, f, &mut |e| sink += e.frames.len() as u64);
    }
    let lap = frames.last().unwrap().0 - frames[0].0 + 10_000_000;
    let before = alloc_count::allocations();
    for (t, f) in &frames {
        p2.on_frame(0, t + lap, f, &mut |e| sink += e.frames.len() as u64);
    }
    let allocs = alloc_count::allocations() - before;
    println!("steady state: {allocs} heap allocations over {} frames = {:.4} per frame (goal 0)", frames.len(), allocs as f64 / frames.len() as f64);

    // Through the in-memory bus: the feeder sends frames; after each epoch-completing frame it waits for that
    // epoch's six output frames and records the time from send to the sixth.
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let dir = std::env::temp_dir().join(format!("navd-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let state = |e: &Epoch| PersistedState { version: persist::VERSION, total_distance_m: e.total_distance_m, calibration: e.calibration, saved_at_ns: e.t_ns };
    let quiet = || Box::new(|_: &Epoch| {}) as Box<dyn FnMut(&Epoch) + Send>;
    let spawned = rt.block_on(bus_latency(&cfg, &long, &triggers, quiet(), Loop::Spawned));
    let own = rt.block_on(bus_latency(&cfg, &long, &triggers, quiet(), Loop::OwnThread));
    let forwarded = rt.block_on(bus_latency(&cfg, &long, &triggers, quiet(), Loop::Forwarded));
    // One frame at a time: the bench lets the loop catch up (SETTLE) before each epoch-completing frame, the
    // loop parked as it waits, or busy polling for longer than SETTLE; with the CPU time of each run.
    let settle = Duration::from_micros(1000);
    let busy_for = Duration::from_micros(2000);
    let (c0, w0) = (cpu_s(), Instant::now());
    let parked_settled = rt.block_on(bus_latency_settled(&cfg, &long, &triggers, quiet(), Loop::OwnThread, settle));
    let (c1, w1) = (cpu_s(), Instant::now());
    let busy = rt.block_on(bus_latency_settled(&cfg, &long, &triggers, quiet(), Loop::Busy(busy_for), settle));
    let (c2, w2) = (cpu_s(), Instant::now());
    let busy_both = rt.block_on(bus_latency_settled(&cfg, &long, &triggers, quiet(), Loop::BusyBoth(busy_for), settle));
    let parked_polled = rt.block_on(bus_latency_settled(&cfg, &long, &triggers, quiet(), Loop::ParkedPolled, settle));
    // Saving on the event loop waits for an fsync per epoch: one lap only (it is the "before" figure).
    let inline_path = dir.join("inline.json");
    let inline = rt.block_on(bus_latency(&cfg, &frames, &one_lap, Box::new(move |e: &Epoch| persist::save(&inline_path, &state(e)).unwrap()), Loop::OwnThread));
    let saver = std::sync::Arc::new(StateSaver::start(dir.join("thread.json"), LiveStatus::default()).unwrap());
    let s2 = saver.clone();
    let thread = rt.block_on(bus_latency(&cfg, &long, &triggers, Box::new(move |e: &Epoch| s2.save(state(e))), Loop::OwnThread));
    drop(saver);
    let (d50, d99) = (pct(&mut direct, 0.5), pct(&mut direct, 0.99));
    let dmax = *direct.last().unwrap();
    println!("baseline, the pipeline called directly for the same {} epoch-completing frames: p50 {d50:?}, p99 {d99:?}, max {dmax:?}", direct.len());
    let own_p99 = report_lat("the service on its own current-thread runtime as navd runs it (goal p99 <= 50us)", own, d50, d99);
    let fwd_p99 = report_lat("the service on its own thread, the frames forwarded to the loop by a task (the path before #14)", forwarded, d50, d99);
    println!("  RATIO read by the loop itself / forwarded p99 {:.2}x", own_p99.as_secs_f64() / fwd_p99.as_secs_f64());
    report_lat("the service spawned on the bench's 2-worker runtime", spawned, d50, d99);
    let parked_p99 = report_lat(&format!("one frame at a time ({settle:?} to catch up before each epoch-completing frame), the loop parked while it waits, as navd runs by default"), parked_settled, d50, d99);
    let busy_p99 = report_lat(&format!("one frame at a time, the loop busy polling its bus {busy_for:?} before it parks (`busy_poll`; goal p99 <= 50us)"), busy, d50, d99);
    println!("  RATIO busy / parked p99 {:.2}x", busy_p99.as_secs_f64() / parked_p99.as_secs_f64());
    let both_p99 = report_lat(&format!("one frame at a time, the loop busy polling {busy_for:?} and the bench reading without parking (no wake-up on the path)"), busy_both, d50, d99);
    println!("  RATIO both busy / parked p99 {:.2}x", both_p99.as_secs_f64() / parked_p99.as_secs_f64());
    let pp_p99 = report_lat("one frame at a time, the loop parked (default) and the bench reading without parking (navd's wake-up only, as on a car; goal p99 <= 50us)", parked_polled, d50, d99);
    println!("  RATIO navd's wake-up only / parked p99 {:.2}x", pp_p99.as_secs_f64() / parked_p99.as_secs_f64());
    if let (Some(c0), Some(c1), Some(c2)) = (c0, c1, c2) {
        let (cp, cb) = (c1 - c0, c2 - c1);
        let (wp, wb) = ((w1 - w0).as_secs_f64(), (w2 - w1).as_secs_f64());
        println!(
            "  CPU of the whole process (bench thread included): parked {cp:.2} s in {wp:.2} s wall, busy {cb:.2} s in {wb:.2} s wall; RATIO busy / parked CPU {:.2}x",
            cb / cp.max(0.01)
        );
    }
    for (name, lat) in [("with the state saved on the event loop at every epoch (before; one lap)", inline), ("with the state saved by StateSaver's thread at every epoch (now)", thread)] {
        let p99 = report_lat(name, lat, d50, d99);
        println!("  RATIO to no saves p99 {:.1}x", p99.as_secs_f64() / own_p99.as_secs_f64());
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
