#!/usr/bin/env python3
"""Simulates the filter FMU (navecu_filter.fmu, FMI 2.0 or 3.0) with FMPy (an independent importer) on an
input CSV made by `filter-inputs` from a drive, and writes the FMU's outputs as a golden CSV that
cosim/fmi/import/tests/filter_fmpy.rs compares with the core's own replay of the same drive (1e-9).

    make_filter_reference.py FMU INPUTS.csv OUT.csv --estimator 8 --every-s 2.0

Communication points: FMPy steps to every input event (a change of a discrete input = a sample time)
and to the output grid (--step-s). The golden keeps the first row at or after each multiple of
--every-s, and the last row. Every output column is kept, including n_samples (samples delivered so far), which the Rust
test uses to replay exactly the same number of samples.
"""
import argparse
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

ap = argparse.ArgumentParser()
ap.add_argument("fmu")
ap.add_argument("inputs")
ap.add_argument("out")
ap.add_argument("--estimator", type=int, default=8)
ap.add_argument("--every-s", type=float, default=2.0)
ap.add_argument("--step-s", type=float, default=0.01)
a = ap.parse_args()

problems = validate_fmu(a.fmu)
if problems:
    sys.exit("fmpy validate: " + "; ".join(problems))
md = read_model_description(a.fmu)
outputs = [v.name for v in md.modelVariables if v.causality == "output"]
signals = read_csv(a.inputs)
stop = float(signals["time"][-1]) + 2 * a.step_s
res = simulate_fmu(a.fmu, start_time=0.0, stop_time=stop, step_size=a.step_s, output_interval=a.step_s,
                   input=signals, output=outputs, start_values={"estimator": a.estimator})
names = list(res.dtype.names)
keep, next_t = [], 0.0
for i, t in enumerate(res["time"]):
    if t >= next_t - 1e-9:
        keep.append(i)
        next_t = (np.floor(t / a.every_s + 1e-9) + 1) * a.every_s
if keep[-1] != len(res) - 1:
    keep.append(len(res) - 1)  # the end: every sample delivered
with open(a.out, "w") as f:
    f.write(",".join(names) + "\n")
    for i in keep:
        f.write(",".join(repr(float(res[n][i])) if res[n].dtype.kind == "f" else str(int(res[n][i])) for n in names) + "\n")
print(f"{a.out}: {len(keep)} of {len(res)} rows x {len(names)} columns; n_samples at the end {int(res['n_samples'][-1])}")
