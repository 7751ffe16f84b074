//! The running service: input transports feed the [`Pipeline`], output epochs go to the output transport.
//!
//! One task per input transport forwards its frames, tagged with the bus index, into one channel; the
//! pipeline consumes them in arrival order, so with a single input bus the order is exactly the bus's. Time
//! is what the transports stamp on frames; shutdown is a future the caller passes in (a signal in the
//! binary, a test's trigger in tests). Nothing here reads a clock.

use std::future::Future;

use tokio::sync::mpsc;

use crate::Error;
use crate::pipeline::{Epoch, Pipeline};
use crate::transport::nmea::{Chunk, NmeaStream};
use crate::transport::{Received, Transport};

/// Why [`run`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stopped {
    /// The shutdown future completed.
    Shutdown,
    /// Every input transport ended (replays, closed in-memory buses).
    InputsEnded,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunReport {
    /// Why it stopped.
    pub stopped: Stopped,
    /// Output frames sent.
    pub frames_sent: u64,
    /// Output frames the output transport refused (counted, the service goes on).
    pub send_errors: u64,
    /// Input transport errors (each ends that transport's task; the others go on).
    pub input_errors: u64,
}

/// Live-service options.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// When set, every period the pipeline gets a [`Pipeline::tick`] at `clock()`: output goes on (with
    /// the inputs reported stopped) while no frames arrive. `None` for replays and tests that must stay
    /// deterministic.
    pub tick: Option<(std::time::Duration, fn() -> i64)>,
    /// After an input transport error, wait this long before reading it again (a bus that is down).
    pub retry: std::time::Duration,
}

impl Default for Options {
    fn default() -> Self {
        Self { tick: None, retry: std::time::Duration::from_millis(100) }
    }
}

/// Runs until `shutdown` completes or every input ends. `inputs` are `(bus index, transport)`;
/// `on_epoch` sees every output epoch (for logs and persistence) before its frames are sent to `output`.
/// An input transport error is reported to `on_error` and the transport is read again after
/// `opts.retry`: a bus that goes down and comes back is read again without a restart.
pub async fn run<I, O, S>(
    pipeline: &mut Pipeline,
    inputs: Vec<(usize, I)>,
    output: Option<O>,
    shutdown: S,
    on_epoch: impl FnMut(&Epoch),
    opts: Options,
    on_error: impl FnMut(usize, &Error),
) -> Result<RunReport, Error>
where
    I: Transport + Send + 'static,
    O: Transport,
    S: Future<Output = ()>,
{
    run_with_nmea(pipeline, inputs, None, output, shutdown, on_epoch, opts, on_error).await
}

/// The bus index [`run_with_nmea`] gives `on_error` for errors of the NMEA source.
pub const NMEA_SOURCE: usize = usize::MAX;

/// As [`run`], with a GNSS receiver speaking NMEA 0183 as one more input: its byte chunks go to
/// [`Pipeline::on_nmea`] in arrival order, interleaved with the buses' frames. Its errors reach `on_error`
/// as bus [`NMEA_SOURCE`]; it is read again after `opts.retry` (it reopens itself when `reconnect` is set).
#[allow(clippy::too_many_arguments)]
pub async fn run_with_nmea<I, O, S>(
    pipeline: &mut Pipeline,
    inputs: Vec<(usize, I)>,
    nmea: Option<NmeaStream>,
    mut output: Option<O>,
    shutdown: S,
    mut on_epoch: impl FnMut(&Epoch),
    opts: Options,
    mut on_error: impl FnMut(usize, &Error),
) -> Result<RunReport, Error>
where
    I: Transport + Send + 'static,
    O: Transport,
    S: Future<Output = ()>,
{
    let (ntx, mut nrx) = mpsc::channel::<Result<Chunk, Error>>(64);
    let nmea_task = nmea.map(|mut n| {
        let retry = opts.retry;
        tokio::spawn(async move {
            loop {
                let (msg, is_err) = match n.read().await {
                    Ok(Some(c)) => (Ok(c), false),
                    Ok(None) => break,
                    Err(e) => (Err(e), true),
                };
                if ntx.send(msg).await.is_err() {
                    break;
                }
                if is_err {
                    tokio::time::sleep(retry).await;
                }
            }
        })
    });
    let (mut frames_open, mut nmea_open) = (true, nmea_task.is_some());
    let (tx, mut rx) = mpsc::channel::<Result<(usize, Received), (usize, Error)>>(4096);
    let mut tasks = Vec::with_capacity(inputs.len());
    for (bus, mut t) in inputs {
        let tx = tx.clone();
        let retry = opts.retry;
        tasks.push(tokio::spawn(async move {
            loop {
                let r = t.recv().await;
                let (msg, is_err) = match r {
                    Ok(Some(rcv)) => (Ok((bus, rcv)), false),
                    Ok(None) => break,
                    Err(e) => (Err((bus, e)), true),
                };
                if tx.send(msg).await.is_err() {
                    break;
                }
                if is_err {
                    tokio::time::sleep(retry).await;
                }
            }
        }));
    }
    drop(tx);
    let mut report = RunReport { stopped: Stopped::InputsEnded, frames_sent: 0, send_errors: 0, input_errors: 0 };
    let mut epochs: Vec<Epoch> = Vec::with_capacity(4);
    tokio::pin!(shutdown);
    let mut ticker = opts.tick.map(|(period, clock)| {
        let mut i = tokio::time::interval(period);
        i.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        (i, clock)
    });
    loop {
        let tick = async {
            match &mut ticker {
                Some((i, clock)) => {
                    i.tick().await;
                    clock()
                }
                None => std::future::pending().await,
            }
        };
        if !frames_open && !nmea_open {
            break;
        }
        let item = tokio::select! {
            biased;
            () = &mut shutdown => { report.stopped = Stopped::Shutdown; break; }
            item = rx.recv(), if frames_open => item,
            chunk = nrx.recv(), if nmea_open => {
                match chunk {
                    None => nmea_open = false,
                    Some(Err(e)) => {
                        report.input_errors += 1;
                        on_error(NMEA_SOURCE, &e);
                    }
                    Some(Ok(c)) => {
                        epochs.clear();
                        pipeline.on_nmea(c.t_ns, c.data(), &mut |e: &Epoch| epochs.push(*e));
                        send_epochs(&epochs, &mut output, &mut on_epoch, &mut report).await;
                    }
                }
                continue;
            }
            now = tick => {
                epochs.clear();
                pipeline.tick(now, &mut |e: &Epoch| epochs.push(*e));
                send_epochs(&epochs, &mut output, &mut on_epoch, &mut report).await;
                continue;
            }
        };
        let Some(item) = item else {
            frames_open = false;
            continue;
        };
        let (bus, rcv) = match item {
            Ok(x) => x,
            Err((bus, e)) => {
                report.input_errors += 1;
                on_error(bus, &e);
                continue;
            }
        };
        epochs.clear();
        pipeline.on_frame(bus, rcv.t_ns, &rcv.frame, &mut |e: &Epoch| epochs.push(*e));
        send_epochs(&epochs, &mut output, &mut on_epoch, &mut report).await;
    }
    for t in tasks.into_iter().chain(nmea_task) {
        t.abort();
    }
    Ok(report)
}

async fn send_epochs<O: Transport>(epochs: &[Epoch], output: &mut Option<O>, on_epoch: &mut impl FnMut(&Epoch), report: &mut RunReport) {
    for e in epochs {
        on_epoch(e);
        if let Some(out) = output {
            for f in &e.frames {
                match out.send(f).await {
                    Ok(()) => report.frames_sent += 1,
                    Err(_) => report.send_errors += 1,
                }
            }
        }
    }
}
