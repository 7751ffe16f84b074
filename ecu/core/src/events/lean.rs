//! The still body's attitude history for the cabin detector: block means of the low-passed specific
//! force over the last [`HISTORY_S`] (fixed-size ring, no allocation), each block marked loud when one
//! of its samples was part of a transient. [`LeanHistory::quiet_mean`] is the mean of the quiet blocks
//! inside a time window: the resting specific force there, i.e. gravity in the body's attitude on its
//! suspension.

/// Length of one block, s.
pub(super) const BLOCK_S: f64 = 0.25;
/// Blocks kept.
const BLOCKS: usize = 48;
/// Time the history spans, s (the look-back plus the window must fit in it: `config` validates).
pub(super) const HISTORY_S: f64 = BLOCK_S * BLOCKS as f64;

#[derive(Debug, Clone, Copy, Default)]
struct Block {
    first_ns: i64,
    last_ns: i64,
    sum: [f64; 3],
    n: u32,
    loud: bool,
}

/// The quiet part of a window of the history.
#[derive(Debug, Clone, Copy)]
pub(super) struct Window {
    /// Mean low-passed specific force, m/s^2 (per axis).
    pub(super) mean: [f64; 3],
    /// Sum over the blocks and the three axes of the squared deviation of the block mean from `mean`,
    /// (m/s^2)^2.
    pub(super) sq_dev: f64,
    /// Quiet blocks in the window.
    pub(super) blocks: u32,
}

/// `a - b` of two attitude means (per axis, m/s^2).
pub(super) fn diff(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Magnitude of a per-axis difference, m/s^2: the size of an attitude step.
pub(super) fn norm(d: &[f64; 3]) -> f64 {
    d.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[derive(Debug, Clone)]
pub(super) struct LeanHistory {
    blocks: [Block; BLOCKS],
    /// Index of the block being filled.
    head: usize,
    /// Blocks holding samples (up to `BLOCKS`).
    len: usize,
}

impl LeanHistory {
    pub(super) fn new() -> Self {
        Self {
            blocks: [Block::default(); BLOCKS],
            head: 0,
            len: 0,
        }
    }

    /// Forget everything (the vehicle moved).
    pub(super) fn clear(&mut self) {
        self.len = 0;
    }

    /// One low-passed sample; `loud`: part of a transient. True when the sample opened a new block (the
    /// blocks before it are complete).
    pub(super) fn push(&mut self, t_ns: i64, f: &[f64; 3], loud: bool) -> bool {
        let block_ns = crate::time::s_to_ns(BLOCK_S);
        let cur = &self.blocks[self.head];
        let opened = self.len == 0 || t_ns - cur.first_ns >= block_ns;
        if opened {
            if self.len > 0 {
                self.head = (self.head + 1) % BLOCKS;
            }
            self.len = (self.len + 1).min(BLOCKS);
            self.blocks[self.head] = Block {
                first_ns: t_ns,
                ..Block::default()
            };
        }
        let b = &mut self.blocks[self.head];
        b.last_ns = t_ns;
        b.n += 1;
        b.loud |= loud;
        for (s, x) in b.sum.iter_mut().zip(f) {
            *s += x;
        }
        opened
    }

    /// The quiet blocks lying wholly in `[from_ns, to_ns]`, oldest first: (first and last sample time,
    /// mean low-passed specific force).
    pub(super) fn quiet_blocks(&self, from_ns: i64, to_ns: i64) -> impl Iterator<Item = (i64, i64, [f64; 3])> + '_ {
        (0..self.len).rev().filter_map(move |k| {
            let b = &self.blocks[(self.head + BLOCKS - k) % BLOCKS];
            let inside = !b.loud && b.n > 0 && b.first_ns >= from_ns && b.last_ns <= to_ns;
            inside.then(|| (b.first_ns, b.last_ns, b.sum.map(|s| s / f64::from(b.n))))
        })
    }

    /// The quiet blocks of a window: their mean and the scatter of the block means about it.
    pub(super) fn quiet_window(&self, from_ns: i64, to_ns: i64) -> Option<Window> {
        let mean = self.quiet_mean(from_ns, to_ns)?;
        let mut w = Window { mean, sq_dev: 0.0, blocks: 0 };
        for (_, _, m) in self.quiet_blocks(from_ns, to_ns) {
            w.blocks += 1;
            w.sq_dev += (0..3).map(|k| (m[k] - mean[k]).powi(2)).sum::<f64>();
        }
        Some(w)
    }

    /// Mean of the quiet blocks lying wholly in `[from_ns, to_ns]`; None when there is none.
    pub(super) fn quiet_mean(&self, from_ns: i64, to_ns: i64) -> Option<[f64; 3]> {
        let mut sum = [0.0; 3];
        let mut n = 0u32;
        for k in 0..self.len {
            let b = &self.blocks[(self.head + BLOCKS - k) % BLOCKS];
            if b.loud || b.first_ns < from_ns || b.last_ns > to_ns {
                continue;
            }
            n += b.n;
            for (s, x) in sum.iter_mut().zip(&b.sum) {
                *s += x;
            }
        }
        (n > 0).then(|| sum.map(|s| s / f64::from(n)))
    }
}
