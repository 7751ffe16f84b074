#!/usr/bin/env python3
"""Simulates navecu_plant.fmu with FMPy (independent FMI 2.0 importer) and writes the plant outputs to
cosim/fmi/import/tests/golden/plant_fmpy.csv (every 10th communication point = 0.1 s, 17 significant digits).

    cargo run -p fmi-plant --bin build-fmu -- --out /tmp/fmu && \
    python3 cosim/fmi/scripts/make_plant_reference.py /tmp/fmu/navecu_plant.fmu [OUT.csv]

Same scenario as import/config/plant_200s.toml: 200 s, communication step 0.01 s, profile 0.
"""
import os
import sys

import numpy as np

from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

fmu = sys.argv[1]
problems = validate_fmu(fmu)
if problems:
    sys.exit("fmpy validate: " + "; ".join(problems))
res = simulate_fmu(fmu, start_time=0.0, stop_time=200.0, step_size=0.01, output_interval=0.01,
                   start_values={"profile": 0, "wheelbase_m": 2.7})
# the Float64 (Real) columns only: the Boolean output `standstill` is left out (the Rust tests compare
# the Real outputs; FMPy does not record the String output at all)
names = [n for n in res.dtype.names if res.dtype[n] == np.float64]
out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "import", "tests", "golden", "plant_fmpy.csv")
with open(out, "w") as f:
    f.write(",".join(names) + "\n")
    for i in range(0, len(res), 10):
        f.write(",".join(repr(float(res[n][i])) for n in names) + "\n")
print(f"{out}: {len(range(0, len(res), 10))} rows x {len(names)} columns")
