#!/usr/bin/env python3
"""Golden values for the RAV4 drive: every frame of vehicle_can.log that toyota_2017.dbc defines,
decoded by cantools 45.1 (decode_choices=False, strict=False because cantools' strict mode rejects the
file for overlapping signals; short frames padded with zero bytes to the DBC length, long ones cut as
cantools' allow_excess does).

Output (gzip JSON, no raw payloads): {"messages": {name: [signal names in the order of the values]},
"frames": [[log line number (1-based), message name, [values...]] | [line, name, "error: ..."]]};
a value is null when the signal is absent (multiplexed out).

Usage: make_golden_rav4.py [SHARED_DIR] [OUT]  (defaults: ../shared, dbc/tests/golden/rav4_toyota_2017.json.gz)
"""
import gzip
import json
import os
import sys

import cantools

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
shared = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "..", "shared")
out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(root, "dbc", "tests", "golden", "rav4_toyota_2017.json.gz")

assert cantools.__version__ == "45.1.0", cantools.__version__
db = cantools.database.load_file(os.path.join(shared, "dbc", "opendbc", "toyota_2017.dbc"), strict=False)
by_id = {(m.frame_id, m.is_extended_frame): m for m in db.messages}

messages = {}
frames = []
with open(os.path.join(shared, "drives", "comma2k19-rav4-seg40", "vehicle_can.log")) as f:
    for lineno, line in enumerate(f, 1):
        parts = line.split()
        if len(parts) < 3 or "#" not in parts[2]:
            continue
        ident, data = parts[2].split("#", 1)
        ext = len(ident) > 3
        msg = by_id.get((int(ident, 16), ext))
        if msg is None:
            continue
        payload = bytes.fromhex(data)
        payload = payload.ljust(msg.length, b"\0")
        try:
            dec = msg.decode(payload, decode_choices=False)
        except Exception as e:  # cantools DecodeError: the Rust side must fail too
            frames.append([lineno, msg.name, "error: " + str(e)])
            continue
        names = messages.setdefault(msg.name, [s.name for s in msg.signals])
        frames.append([lineno, msg.name, [dec.get(n) for n in names]])

os.makedirs(os.path.dirname(out), exist_ok=True)
with gzip.GzipFile(out, "wb", mtime=0) as g:
    g.write(json.dumps({"messages": messages, "frames": frames}, separators=(",", ":")).encode())
print(f"{out}: {len(frames)} frames of {len(messages)} messages, {os.path.getsize(out)} bytes")
