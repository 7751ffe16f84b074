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

/// Runs until `shutdown` completes or every input ends. `inputs` are `(bus index, transport)`;
/// `on_epoch` sees every output epoch (for logs and persistence) before its frames are sent to `output`.
pub async fn run<I, O, S>(
    pipeline: &mut Pipeline,
    inputs: Vec<(usize, I)>,
    mut output: Option<O>,
    shutdown: S,
    mut on_epoch: impl FnMut(&Epoch),
) -> Result<RunReport, Error>
where
    I: Transport + Send + 'static,
    O: Transport,
    S: Future<Output = ()>,
{
    let (tx, mut rx) = mpsc::channel::<Result<(usize, Received), Error>>(4096);
    let mut tasks = Vec::with_capacity(inputs.len());
    for (bus, mut t) in inputs {
        let tx = tx.clone();
        tasks.push(tokio::spawn(async move {
            loop {
                let r = t.recv().await;
                let msg = match r {
                    Ok(Some(rcv)) => Ok((bus, rcv)),
                    Ok(None) => break,
                    Err(e) => Err(e),
                };
                let is_err = msg.is_err();
                if tx.send(msg).await.is_err() || is_err {
                    break;
                }
            }
        }));
    }
    drop(tx);
    let mut report = RunReport { stopped: Stopped::InputsEnded, frames_sent: 0, send_errors: 0, input_errors: 0 };
    let mut epochs: Vec<Epoch> = Vec::with_capacity(4);
    tokio::pin!(shutdown);
    loop {
        let item = tokio::select! {
            biased;
            () = &mut shutdown => { report.stopped = Stopped::Shutdown; break; }
            item = rx.recv() => item,
        };
        let Some(item) = item else { break };
        let (bus, rcv) = match item {
            Ok(x) => x,
            Err(_) => {
                report.input_errors += 1;
                continue;
            }
        };
        epochs.clear();
        pipeline.on_frame(bus, rcv.t_ns, &rcv.frame, &mut |e: &Epoch| epochs.push(*e));
        for e in &epochs {
            on_epoch(e);
            if let Some(out) = &mut output {
                for f in &e.frames {
                    match out.send(f).await {
                        Ok(()) => report.frames_sent += 1,
                        Err(_) => report.send_errors += 1,
                    }
                }
            }
        }
    }
    for t in tasks {
        t.abort();
    }
    Ok(report)
}
