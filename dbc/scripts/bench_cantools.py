#!/usr/bin/env python3
"""Baseline for dbc/benches/decode.rs: the same work as the Rust bench with cantools 45.1 -- parse every
candump line of the RAV4 log, look the id up, pad short payloads to the DBC length, decode
(decode_choices=False). Prints one JSON line: {"frames": lines parsed, "decoded": n, "seconds": best of
REPEATS loop times (DBC loading excluded)}.

Usage: bench_cantools.py SHARED_DIR [REPEATS]
"""
import json
import os
import sys
import time

import cantools

shared = sys.argv[1]
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
db = cantools.database.load_file(os.path.join(shared, "dbc", "opendbc", "toyota_2017.dbc"), strict=False)
by_id = {(m.frame_id, m.is_extended_frame): m for m in db.messages}
with open(os.path.join(shared, "drives", "comma2k19-rav4-seg40", "vehicle_can.log")) as f:
    lines = f.readlines()

best = None
for _ in range(repeats):
    t0 = time.perf_counter()
    frames = decoded = 0
    for line in lines:
        parts = line.split()
        if len(parts) < 3:
            continue
        frames += 1
        ident, data = parts[2].split("#", 1)
        msg = by_id.get((int(ident, 16), len(ident) > 3))
        if msg is None:
            continue
        payload = bytes.fromhex(data).ljust(msg.length, b"\0")
        try:
            msg.decode(payload, decode_choices=False)
            decoded += 1
        except Exception:
            pass
    dt = time.perf_counter() - t0
    best = dt if best is None else min(best, dt)
print(json.dumps({"frames": frames, "decoded": decoded, "seconds": best}))
