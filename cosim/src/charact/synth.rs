//! Seeded synthetic inertial noise with known IEEE Std 952 terms, for testing the identification.
//!
//! Rate-domain signal `y[k]` at `fs` (unit u, e.g. m/s^2 or rad/s), sum of:
//! - white noise of density N (u/sqrt(Hz)): per-sample sigma `N sqrt(fs)`; AVAR `N^2/tau`;
//! - random walk K (u/s/sqrt(Hz)): `b[k+1] = b[k] + K sqrt(dt) w`; AVAR `K^2 tau/3`;
//! - first-order Gauss-Markov of std sigma and correlation time T: exact discretisation
//!   `g[k+1] = e^{-dt/T} g[k] + sigma sqrt(1 - e^{-2dt/T}) w`;
//! - flicker ("bias instability") B (u): Kasdin-Walter 1/f filter `h_0 = 1,
//!   h_k = h_{k-1} (k - 1/2)/k` applied (FFT convolution) to white noise of variance `B^2`, which
//!   gives AVAR `(2 ln 2/pi) B^2` for tau >> tau0 (one-sided PSD `B^2/(pi f)`);
//! - quantisation Q (u s), in the IEEE 952 model of a well-dithered quantiser: white noise on the
//!   integral (angle/velocity), uniform with variance `Q^2` (steps of `Q sqrt(12)`), differenced;
//!   AVAR `3 Q^2/tau^2`. (Rounding a slowly varying integral would not give white phase noise.)
//!
//! A ChaCha8 generator with the given seed makes it reproducible.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Known noise terms of a synthetic signal (zero means absent).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SynthNoise {
    /// Constant bias, u.
    pub bias: f64,
    /// White noise density N, u/sqrt(Hz).
    pub white_n: f64,
    /// Flicker (bias instability) B, u.
    pub bias_instability_b: f64,
    /// Random walk K, u/s/sqrt(Hz).
    pub random_walk_k: f64,
    /// Gauss-Markov standard deviation, u.
    pub gm_sigma: f64,
    /// Gauss-Markov correlation time, s.
    pub gm_tau_s: f64,
    /// Quantisation Q, u*s.
    pub quantization_q: f64,
}

/// In-place iterative radix-2 FFT of (re, im); `inverse` includes the 1/n scaling.
fn fft(re: &mut [f64], im: &mut [f64], inverse: bool) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let sign = if inverse { 1.0 } else { -1.0 };
    let mut len = 2;
    while len <= n {
        let ang = sign * 2.0 * std::f64::consts::PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
    if inverse {
        for v in re.iter_mut().chain(im.iter_mut()) {
            *v /= n as f64;
        }
    }
}

/// Kasdin-Walter flicker (alpha = 1) of `n` samples driven by white noise of std `b`.
fn flicker(rng: &mut ChaCha8Rng, n: usize, b: f64) -> Vec<f64> {
    let size = (2 * n).next_power_of_two();
    let mut hr = vec![0.0; size];
    let mut hi = vec![0.0; size];
    hr[0] = 1.0;
    for k in 1..n {
        hr[k] = hr[k - 1] * (k as f64 - 0.5) / k as f64;
    }
    let mut wr = vec![0.0; size];
    let mut wi = vec![0.0; size];
    for v in wr.iter_mut().take(n) {
        let z: f64 = StandardNormal.sample(rng);
        *v = b * z;
    }
    fft(&mut hr, &mut hi, false);
    fft(&mut wr, &mut wi, false);
    for k in 0..size {
        let (a, c) = (hr[k], hi[k]);
        let (x, y) = (wr[k], wi[k]);
        wr[k] = a * x - c * y;
        wi[k] = a * y + c * x;
    }
    fft(&mut wr, &mut wi, true);
    wr.truncate(n);
    wr
}

/// Generates `n` rate samples at `fs` with the given terms.
pub fn generate(noise: &SynthNoise, n: usize, fs: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dt = 1.0 / fs;
    let mut out = vec![noise.bias; n];
    let mut rw = 0.0;
    let mut gm = 0.0;
    let phi = if noise.gm_tau_s > 0.0 { (-dt / noise.gm_tau_s).exp() } else { 0.0 };
    let gm_w = noise.gm_sigma * (1.0 - phi * phi).sqrt();
    if noise.gm_sigma > 0.0 {
        let z: f64 = StandardNormal.sample(&mut rng);
        gm = noise.gm_sigma * z;
    }
    for v in out.iter_mut() {
        let z1: f64 = StandardNormal.sample(&mut rng);
        let z2: f64 = StandardNormal.sample(&mut rng);
        let z3: f64 = StandardNormal.sample(&mut rng);
        *v += noise.white_n * fs.sqrt() * z1 + rw + gm;
        rw += noise.random_walk_k * dt.sqrt() * z2;
        gm = phi * gm + gm_w * z3;
    }
    if noise.bias_instability_b > 0.0 {
        for (v, f) in out.iter_mut().zip(flicker(&mut rng, n, noise.bias_instability_b)) {
            *v += f;
        }
    }
    if noise.quantization_q > 0.0 {
        // white phase noise e[k], uniform in +-Q sqrt(3) (variance Q^2), differenced
        let half = noise.quantization_q * 3f64.sqrt();
        let uniform = rand_distr::Uniform::new_inclusive(-half, half);
        if let Ok(uniform) = uniform {
            let mut prev = uniform.sample(&mut rng);
            for v in out.iter_mut() {
                let e = uniform.sample(&mut rng);
                *v += (e - prev) / dt;
                prev = e;
            }
        }
    }
    out
}
