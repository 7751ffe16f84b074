#!/usr/bin/env python3
"""Regenerates cosim/tests/golden/charact_allan.json: allantools.oadev (data_type="freq",
taus="octave") of synthetic rate signals (white + random walk + Gauss-Markov + offset), with the input
samples so that cosim/tests/charact_allan.rs can compare without Python."""
import json
import os

import allantools
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "golden", "charact_allan.json")


def signal(rng, n, fs, offset, white, rw, gm_sigma, gm_tau):
    dt = 1.0 / fs
    y = offset + white * np.sqrt(fs) * rng.standard_normal(n)
    y += np.cumsum(rw * np.sqrt(dt) * rng.standard_normal(n))
    phi = np.exp(-dt / gm_tau)
    g = np.zeros(n)
    w = gm_sigma * np.sqrt(1 - phi * phi) * rng.standard_normal(n)
    for k in range(1, n):
        g[k] = phi * g[k - 1] + w[k]
    return y + g


def main():
    rng = np.random.default_rng(2024)
    cases = []
    for n, fs, offset, white, rw, gm_sigma, gm_tau in [
        (30001, 100.0, 0.3, 0.002, 1e-4, 0.003, 2.0),     # accelerometer-like, m/s^2
        (12345, 1000.0, -0.01, 5e-5, 1e-6, 2e-4, 0.5),    # gyro-like, rad/s
        (4100, 50.0, 9.81, 0.001, 0.0, 0.0005, 5.0),      # vertical accel with gravity offset
    ]:
        y = signal(rng, n, fs, offset, white, rw, gm_sigma, gm_tau)
        taus, adev, adeverr, ns = allantools.oadev(y, rate=fs, data_type="freq", taus="octave")
        cases.append({"sample_rate_hz": fs, "y": y.tolist(), "taus_s": list(map(float, taus)),
                      "adev": list(map(float, adev)), "n": list(map(int, ns))})
    with open(OUT, "w") as f:
        json.dump({"generator": f"allantools {allantools.__version__} oadev(data_type='freq', taus='octave')",
                   "cases": cases}, f)
    print("wrote", OUT, os.path.getsize(OUT), "bytes")


if __name__ == "__main__":
    main()
