#!/usr/bin/env python3
"""Golden decodes of multiplexed messages by cantools 45.1: what a multiplexer value that selects no signal
does. dbc/tests/dbc/mux_edges.dbc has simple multiplexing (unsigned, signed, scaled, Motorola switches, a
switch without children, switch values named only in the value table, some of them negative) and extended
multiplexing (SG_MUL_VAL_).

cantools' rule (Message._decode in 45.1): a switch with children or a value table accepts the values its
children are multiplexed on plus its value-table keys; with such a value, the switch, the plain signals and
the selected children decode (a value named only in the value table selects no child, and still decodes);
with any other value the whole decode is an error ("expected multiplexer id ..., but got N"). A switch with
neither children nor value table takes any value.

For every message, every value of the switch is
decoded from 256 payloads: byte 0 (where every switch lies) = 0..255, the other bytes fixed
(11 22 33 44 55 66 77), decode_choices=False.

Output: dbc/tests/golden/mux_edges.json =
{"messages": {name: [signal names]}, "frames": [[name, hex payload, [values] | "error: ..."]]}
with null for a signal that is absent (multiplexed out).

Usage: make_golden_mux.py [OUT]
"""
import json
import os
import sys

import cantools

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "dbc", "tests", "golden", "mux_edges.json")
assert cantools.__version__ == "45.1.0", cantools.__version__

db = cantools.database.load_file(os.path.join(root, "dbc", "tests", "dbc", "mux_edges.dbc"), strict=False)
messages, frames = {}, []
for msg in db.messages:
    names = [s.name for s in msg.signals]
    messages[msg.name] = names
    for b0 in range(256):
        payload = bytes([b0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77])
        try:
            dec = msg.decode(payload, decode_choices=False)
            frames.append([msg.name, payload.hex(), [dec.get(n) for n in names]])
        except cantools.database.DecodeError as e:
            frames.append([msg.name, payload.hex(), "error: " + str(e)])
errors = sum(1 for f in frames if isinstance(f[2], str))
with open(out, "w") as f:
    json.dump({"messages": messages, "frames": frames}, f, separators=(",", ":"))
    f.write("\n")
print(f"{out}: {len(messages)} messages, {len(frames)} frames, {errors} cantools decode errors")
