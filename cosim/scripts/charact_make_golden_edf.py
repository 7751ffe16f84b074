#!/usr/bin/env python3
"""Regenerates cosim/tests/golden/charact_edf.json: allantools.edf_simple and
allantools.confidence_interval (scipy chi2.ppf) for a grid of N, m and noise types. Read by
cosim/tests/charact_allan.rs."""
import json
import os

import allantools

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "golden", "charact_edf.json")


def main():
    rows = []
    for n_phase in [101, 1001, 30002, 3600001]:
        m = 1
        while 4 * m < n_phase:
            for alpha in [2, 1, 0, -1, -2]:
                edf = float(allantools.edf_simple(n_phase, m, alpha))
                if edf > 0.5:
                    lo, hi = allantools.confidence_interval(1.0, edf, ci=allantools.ci.ONE_SIGMA_CI)
                    rows.append({"n_phase": n_phase, "m": m, "alpha": alpha, "edf": edf, "lo": float(lo), "hi": float(hi)})
            m *= 4
    with open(OUT, "w") as f:
        json.dump({"generator": f"allantools {allantools.__version__} edf_simple + confidence_interval",
                   "ci": allantools.ci.ONE_SIGMA_CI, "rows": rows}, f)
    print("wrote", OUT, len(rows), "rows")


if __name__ == "__main__":
    main()
