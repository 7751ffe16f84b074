#!/usr/bin/env python3
"""Golden decodes and encodes for dbc/tests/bit_layouts.rs by cantools 45.1 (strict=False): the payloads and
values that test's hand-written cases expect, on dbc/tests/dbc/layouts.dbc (Motorola signals across bytes,
signed and sign-magnitude values, IEEE float and double, extended multiplexing, a J1939 29-bit id).

- "decode": [message, hex payload, {signal: value} | "error: ..."] (decode_choices=False);
- "encode": [message, {signal: value}, hex payload | "error: ..."] with every signal of the message given
  (cantools requires them; the multiplexed message gives only the selected branch);
- "start_values": {message: {signal: raw}} for the signals with an explicit GenSigStartValue (cantools'
  raw_initial; it ignores the BA_DEF_DEF_ default, which our loader applies);
- "cycle_time_ms": {message: GenMsgCycleTime or null}.

Output: dbc/tests/golden/bit_layouts.json.  Usage: make_golden_layouts.py [OUT]
"""
import json
import os
import sys

import cantools

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "dbc", "tests", "golden", "bit_layouts.json")
assert cantools.__version__ == "45.1.0", cantools.__version__
db = cantools.database.load_file(os.path.join(root, "dbc", "tests", "dbc", "layouts.dbc"), strict=False)

DECODE = [
    ("MOTO", "A5C3000000000000"),
    ("MOTO", "00000180FF1F0000"),
    ("MOTO", "0000C0000000C540"),
    ("MOTO", "05C3FF4000FF1F65"),
    ("FLOATS", "D00F4940C04F1D2F1A9FBE7700000000"),
    ("EXTMUX", "0011000000000009"),
    ("EXTMUX", "0121000000000009"),
    ("EXTMUX", "4122330000000009"),
    ("EXTMUX", "5122330000000009"),
    ("EXTMUX", "0201000000000009"),
    ("EXTMUX", "A100000000000009"),
    ("J1939_EEC1", "000000401F000000"),
]
MOTO0 = {"CROSS12": 0, "NEG10": 0, "INTEL_SIGNED": 0, "MAG": 0, "MAG_SIGN": 0}
ENCODE = [
    ("MOTO", {"CROSS12": 1475, "NEG10": -2.5, "INTEL_SIGNED": -0.1, "MAG": 0.37, "MAG_SIGN": 1}),
    ("FLOATS", {"F32": 3.14159, "F64M": -123.456}),
    ("EXTMUX", {"MUX_A": 1, "MUX_B": 4, "SIG_B_HIGH": 51, "ALWAYS": 9}),
    # Python's round, half to even: raw 0, 2, 2.
    ("MOTO", dict(MOTO0, CROSS12=0.5)),
    ("MOTO", dict(MOTO0, CROSS12=1.5)),
    ("MOTO", dict(MOTO0, CROSS12=2.5)),
    # Above [min|max]; beyond the 13-bit signed raw range (no min/max): errors. The raw range's low end: fine.
    ("MOTO", dict(MOTO0, CROSS12=5000)),
    ("MOTO", dict(MOTO0, INTEL_SIGNED=409.6)),
    ("MOTO", dict(MOTO0, INTEL_SIGNED=-409.6)),
]

decode = []
for name, hexdata in DECODE:
    try:
        decode.append([name, hexdata, dict(db.get_message_by_name(name).decode(bytes.fromhex(hexdata), decode_choices=False))])
    except cantools.database.DecodeError as e:
        decode.append([name, hexdata, "error: " + str(e)])
encode = []
for name, values in ENCODE:
    try:
        encode.append([name, values, db.get_message_by_name(name).encode(values).hex().upper()])
    except (cantools.database.EncodeError, OverflowError) as e:
        encode.append([name, values, "error: " + str(e)])
start_values = {
    m.name: {s.name: s.raw_initial for s in m.signals if s.raw_initial is not None}
    for m in db.messages
    if any(s.raw_initial is not None for s in m.signals)
}
cycle = {m.name: m.cycle_time for m in db.messages}
with open(out, "w") as f:
    json.dump({"decode": decode, "encode": encode, "start_values": start_values, "cycle_time_ms": cycle}, f, indent=1)
    f.write("\n")
print(f"{out}: {len(decode)} decodes, {len(encode)} encodes")
