#!/usr/bin/env python3
"""Golden decodes for the project's own DBCs (dbc/data/*.dbc) by cantools 45.1, in strict mode (our own
files must pass cantools' consistency checks): needs nothing from ../shared.

- "demo": every frame of dbc/data/demo_drive.log decoded with navecu_sensors.dbc (decode_choices=False),
  as [log line number, message name, [values]] with the signal names in "messages";
- "random": for each dbc/data/*.dbc, 16 seeded random payloads per message: [name, hex, [values] | "error: ..."].

Output: dbc/tests/golden/project.json.gz.  Usage: make_golden_project.py [OUT]
"""
import glob
import gzip
import json
import os
import random
import sys

import cantools

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
data = os.path.join(root, "dbc", "data")
out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "dbc", "tests", "golden", "project.json.gz")
assert cantools.__version__ == "45.1.0", cantools.__version__

sensors = cantools.database.load_file(os.path.join(data, "navecu_sensors.dbc"))
by_id = {(m.frame_id, m.is_extended_frame): m for m in sensors.messages}
messages, frames = {}, []
with open(os.path.join(data, "demo_drive.log")) as f:
    for lineno, line in enumerate(f, 1):
        parts = line.split()
        if len(parts) < 3 or "#" not in parts[2]:
            continue
        ident, hexdata = parts[2].split("#", 1)
        msg = by_id.get((int(ident, 16), len(ident) > 3))
        if msg is None:
            continue
        dec = msg.decode(bytes.fromhex(hexdata).ljust(msg.length, b"\0"), decode_choices=False)
        names = messages.setdefault(msg.name, [s.name for s in msg.signals])
        frames.append([lineno, msg.name, [dec.get(n) for n in names]])

rand = {}
for path in sorted(glob.glob(os.path.join(data, "*.dbc"))):
    name = os.path.basename(path)
    db = cantools.database.load_file(path)
    rng = random.Random(name)
    rmsgs, rframes = {}, []
    for msg in db.messages:
        names = [s.name for s in msg.signals]
        rmsgs[msg.name] = names
        for _ in range(16):
            payload = bytes(rng.getrandbits(8) for _ in range(msg.length))
            try:
                dec = msg.decode(payload, decode_choices=False)
                rframes.append([msg.name, payload.hex(), [dec.get(n) for n in names]])
            except Exception as e:
                rframes.append([msg.name, payload.hex(), "error: " + str(e)])
    rand[name] = {"messages": rmsgs, "frames": rframes}

with gzip.GzipFile(out, "wb", mtime=0) as g:
    g.write(json.dumps({"demo": {"messages": messages, "frames": frames}, "random": rand}, separators=(",", ":")).encode())
print(f"{out}: {len(frames)} demo frames, {sum(len(r['frames']) for r in rand.values())} random frames, {os.path.getsize(out)} bytes")
