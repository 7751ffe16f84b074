#!/usr/bin/env python3
"""Golden decodes of random frames for every DBC in ../shared/dbc/opendbc, by cantools 45.1.

For each message, N_RANDOM payloads of the message's length from a seeded generator (the payloads are
random bytes, not data from ../shared), decoded with decode_choices=False, strict=False.

cantools 45.1 refuses three of the files over lines that do not affect decoding; for cantools only, the
text is cleaned first (our Rust loader reads the original files):
- honda_common.dbc: `CM_ SG_ <id> "..."` comments without a signal name -> dropped;
- hyundai_can.dbc: `CM_ <id> "..."` message comments without `BO_` -> dropped;
- gm_global_a_powertrain.dbc: `VAL_` entries for signals that do not exist ("unused VAL_ entries") -> dropped.

Output: dbc/tests/golden/opendbc_random.json.gz =
{file: {"messages": {name: [signal names]}, "frames": [[name, hex payload, [values] | "error: ..."]]}}
with null for a signal that is absent (multiplexed out). tests/opendbc_golden.rs compares the frames;
tests/real_dbcs.rs compares the "messages" part (message count, names, signal names per message).
"""
import gzip
import json
import os
import random
import re
import sys

import cantools

N_RANDOM = 12
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
shared = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "..", "shared")
out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(root, "dbc", "tests", "golden", "opendbc_random.json.gz")
assert cantools.__version__ == "45.1.0", cantools.__version__


def cleaned(text):
    text = re.sub(r'^CM_ SG_ \d+ "[^"]*";\s*$', "", text, flags=re.M)
    text = re.sub(r'^CM_ \d+ "[^"]*";\s*$', "", text, flags=re.M)
    # VAL_ lines naming a signal no message of that id defines.
    defined = set()
    cur = None
    for line in text.splitlines():
        m = re.match(r"^BO_ (\d+) ", line)
        if m:
            cur = m.group(1)
        m = re.match(r"^\s+SG_ (\w+)", line)
        if m and cur is not None:
            defined.add((cur, m.group(1)))
    def keep(m):
        return m.group(0) if (m.group(1), m.group(2)) in defined else ""
    return re.sub(r"^VAL_ (\d+) (\w+) [^;]*;\s*$", keep, text, flags=re.M)


result = {}
ddir = os.path.join(shared, "dbc", "opendbc")
for name in sorted(os.listdir(ddir)):
    if not name.endswith(".dbc"):
        continue
    with open(os.path.join(ddir, name), encoding="cp1252") as f:
        db = cantools.database.load_string(cleaned(f.read()), "dbc", strict=False)
    rng = random.Random(name)
    messages, frames = {}, []
    for msg in db.messages:
        names = [s.name for s in msg.signals]
        messages[msg.name] = names
        for _ in range(N_RANDOM):
            payload = bytes(rng.getrandbits(8) for _ in range(msg.length))
            try:
                dec = msg.decode(payload, decode_choices=False)
                frames.append([msg.name, payload.hex(), [dec.get(n) for n in names]])
            except Exception as e:
                frames.append([msg.name, payload.hex(), "error: " + str(e)])
    result[name] = {"messages": messages, "frames": frames}
    errors = sum(1 for f in frames if isinstance(f[2], str))
    print(f"{name}: {len(db.messages)} messages, {len(frames)} frames, {errors} cantools decode errors")

with gzip.GzipFile(out, "wb", mtime=0) as g:
    g.write(json.dumps(result, separators=(",", ":")).encode())
print(f"{out}: {os.path.getsize(out)} bytes")
