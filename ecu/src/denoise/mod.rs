//! Denoising front ends (thesis Sections 2.5 and 3.2): Chebyshev type II low-pass and wavelet decomposition (work in progress).
