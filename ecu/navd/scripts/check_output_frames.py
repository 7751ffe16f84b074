#!/usr/bin/env python3
"""Checks navd's output frames with tools nobody here wrote: cantools decodes every frame with the output
DBC, and crccheck's Crc8SaeJ1850 recomputes byte 0 over the message id (two little-endian bytes) and bytes
1 to 7, as docs/output-frames.md specifies.

usage: check_output_frames.py OUTPUT_DBC FRAMES_LOG   (FRAMES_LOG: candump -L, as `navd replay --frames-out`)

Prints one JSON object: {"frames", "crc_bad", "counter_jumps", "epoch_counter_mismatch", "messages":
{name: {"frames", "first": {signal: value}, "last": {signal: value}}}}. A counter jump is a message whose
COUNTER did not advance by exactly one (mod 16) from its previous frame; an epoch counter mismatch is a
timestamp whose periodic frames (GenMsgCycleTime > 0) do not all carry the same COUNTER; a record counter
mismatch is a position where the event messages (GenMsgCycleTime 0: NAV_EVENT and NAV_EVENT_DETAIL, one
pair per event record with one COUNTER) disagree. A periodic message with a longer GenMsgCycleTime than the
epoch's (NAV_CALIB, 1000 ms) is sent with some epochs, with a COUNTER of its own (checked for steps of one
like the others, not against the epoch's), and must share the timestamp of an every-epoch frame
("sparse_without_epoch" counts those that do not). Per message, "max_gap_s" is the longest time between two of its frames and "sources" (for
NAV_CALIB) the SOURCE values in the order they first appear, with the RELEARNS of each frame in "relearns".
Exit 0 when every frame decoded, else 1.
"""
import json
import sys

import cantools
from crccheck.crc import Crc8SaeJ1850


def main() -> int:
    db = cantools.database.load_file(sys.argv[1], strict=True)
    out = {"frames": 0, "crc_bad": 0, "counter_jumps": 0, "epoch_counter_mismatch": 0, "record_counter_mismatch": 0,
           "sparse_without_epoch": 0, "messages": {}}
    last_counter, epoch, records = {}, {}, {}
    epoch_ms = min(m.cycle_time for m in db.messages if m.cycle_time)
    sparse_stamps, every_stamps, last_t = [], set(), {}
    with open(sys.argv[2], encoding="ascii") as f:
        for line in f:
            stamp, _iface, frame = line.split()
            can_id, data = frame.split("#")
            can_id, data = int(can_id, 16), bytes.fromhex(data)
            msg = db.get_message_by_frame_id(can_id)
            sig = msg.decode(data, decode_choices=False)
            out["frames"] += 1
            if Crc8SaeJ1850.calc(bytes([can_id & 0xFF, can_id >> 8]) + data[1:8]) != data[0]:
                out["crc_bad"] += 1
            c = sig["COUNTER"]
            sparse = msg.cycle_time and msg.cycle_time > epoch_ms
            if msg.name in last_counter and c != (last_counter[msg.name] + 1) % 16:
                out["counter_jumps"] += 1
            last_counter[msg.name] = c
            if sparse:
                sparse_stamps.append(stamp)
            elif msg.cycle_time:
                epoch.setdefault(stamp, set()).add(c)
                every_stamps.add(stamp)
            else:
                records.setdefault(msg.name, []).append(c)
            m = out["messages"].setdefault(msg.name, {"frames": 0, "first": sig, "max_gap_s": 0.0})
            m["frames"] += 1
            m["last"] = sig
            t = float(stamp.strip("()"))
            if msg.name in last_t:
                m["max_gap_s"] = max(m["max_gap_s"], t - last_t[msg.name])
            last_t[msg.name] = t
            if "SOURCE" in sig:
                if sig["SOURCE"] not in m.setdefault("sources", []):
                    m["sources"].append(sig["SOURCE"])
                m.setdefault("relearns", []).append(sig["RELEARNS"])
    out["epoch_counter_mismatch"] = sum(1 for cs in epoch.values() if len(cs) > 1)
    out["sparse_without_epoch"] = sum(1 for st in sparse_stamps if st not in every_stamps)
    seqs = list(records.values())
    out["record_counter_mismatch"] = sum(
        sum(1 for a, b in zip(s, seqs[0]) if a != b) + abs(len(s) - len(seqs[0])) for s in seqs[1:])
    json.dump(out, sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
