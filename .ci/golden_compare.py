#!/usr/bin/env python3
"""Compare a committed golden file with the one its reference script makes now, numbers within a tolerance.

Usage: golden_compare.py COMMITTED NEW [--rel R] [--floor F] [--name NAME]

The reference implementations (numpy's BLAS, libm) round differently on different CPUs: on an AMD EPYC
machine filterpy's UKF covariances after 10,000 steps move by up to 1.5e-6 relative on entries near 1e-9,
and pymap3d's geodesy moves in the last digit (-36.338978390114875 becomes -36.33897839011488). A byte
comparison then fails although the reference says the same thing. So numbers are compared with
`|a - b| <= rel * max(|a|, |b|, floor)`; everything else (keys, array lengths, strings, the count of
numbers) must be equal.

Formats, chosen by file name:
- `*.json`, `*.json.gz`: JSON, walked structurally;
- `*.bin` under a `golden` folder of filterpy files (`filterpy_*.bin`): little-endian f64 arrays;
- `*.csv`: comma-separated rows, the same count of rows and cells; a cell that parses as a number on both
  sides is compared as a number, any other cell as text (the FMPy references of the FMUs);
- anything else: compared byte for byte.
Exit status: 0 equal within tolerance, 1 different (the first differences are printed), 2 usage error.
"""
import argparse
import gzip
import json
import math
import os
import sys


def load_bytes(path):
    with open(path, "rb") as f:
        data = f.read()
    return gzip.decompress(data) if path.endswith(".gz") else data


def kind(path):
    name = os.path.basename(path)
    if name.endswith(".json") or name.endswith(".json.gz"):
        return "json"
    if name.startswith("filterpy_") and name.endswith(".bin"):
        return "f64"
    if name.endswith(".csv"):
        return "csv"
    return "bytes"


class Diff:
    def __init__(self, rel, floor):
        self.rel, self.floor = rel, floor
        self.problems = []
        self.numbers = 0
        self.worst = 0.0

    def number(self, a, b, where):
        self.numbers += 1
        if a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)):
            return
        scale = max(abs(a), abs(b), self.floor)
        ratio = abs(a - b) / scale
        self.worst = max(self.worst, ratio)
        if not ratio <= self.rel:
            self.problems.append(f"{where}: {a!r} vs {b!r} (difference {abs(a - b):.3e}, {ratio:.3e} of scale)")

    def csv(self, a, b):
        ra, rb = a.decode().splitlines(), b.decode().splitlines()
        if len(ra) != len(rb):
            self.problems.append(f"{len(ra)} rows vs {len(rb)}")
        for i, (la, lb) in enumerate(zip(ra, rb)):
            ca, cb = la.split(","), lb.split(",")
            if len(ca) != len(cb):
                self.problems.append(f"row {i + 1}: {len(ca)} cells vs {len(cb)}")
                continue
            for j, (x, y) in enumerate(zip(ca, cb)):
                try:
                    fx, fy = float(x), float(y)
                except ValueError:
                    if x != y:
                        self.problems.append(f"row {i + 1}, cell {j + 1}: {x!r} vs {y!r}")
                    continue
                self.number(fx, fy, f"row {i + 1}, cell {j + 1}")

    def walk(self, a, b, where):
        if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
            if a != b:
                self.problems.append(f"{where}: {a!r} vs {b!r}")
        elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
            self.number(float(a), float(b), where)
        elif isinstance(a, dict) and isinstance(b, dict):
            if a.keys() != b.keys():
                self.problems.append(f"{where}: keys {sorted(a.keys() ^ b.keys())} in only one file")
            for k in a.keys() & b.keys():
                self.walk(a[k], b[k], f"{where}/{k}")
        elif isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                self.problems.append(f"{where}: {len(a)} entries vs {len(b)}")
            for i, (x, y) in enumerate(zip(a, b)):
                self.walk(x, y, f"{where}[{i}]")
        else:
            self.problems.append(f"{where}: {type(a).__name__} vs {type(b).__name__}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("committed")
    ap.add_argument("new")
    ap.add_argument("--rel", type=float, default=1e-9, help="relative tolerance (default 1e-9)")
    ap.add_argument("--name", help="name to print for the file (default: COMMITTED)")
    ap.add_argument("--floor", type=float, default=1e-12,
                    help="absolute scale below which a number is compared as if it were this large (default 1e-12)")
    args = ap.parse_args()
    try:
        a, b = load_bytes(args.committed), load_bytes(args.new)
    except OSError as e:
        print(f"golden_compare: {e}", file=sys.stderr)
        return 2
    name = args.name or args.committed
    d = Diff(args.rel, args.floor)
    k = kind(args.committed)
    if k == "bytes":
        if a != b:
            d.problems.append(f"bytes differ ({len(a)} vs {len(b)} bytes)")
    elif k == "f64":
        if len(a) % 8 or len(b) % 8 or len(a) != len(b):
            d.problems.append(f"{len(a)} vs {len(b)} bytes (not the same count of f64)")
        else:
            import struct
            n = len(a) // 8
            xa, xb = struct.unpack(f"<{n}d", a), struct.unpack(f"<{n}d", b)
            for i, (x, y) in enumerate(zip(xa, xb)):
                d.number(x, y, f"value {i}")
    elif k == "csv":
        d.csv(a, b)
    else:
        try:
            ja, jb = json.loads(a), json.loads(b)
        except ValueError as e:
            print(f"golden_compare: {args.committed} or {args.new}: not JSON: {e}", file=sys.stderr)
            return 2
        d.walk(ja, jb, "")
    if d.problems:
        print(f"{name}: {len(d.problems)} difference(s) beyond rel {args.rel:g} (floor {args.floor:g}):",
              file=sys.stderr)
        for p in d.problems[:10]:
            print(f"  {p}", file=sys.stderr)
        return 1
    if k != "bytes":
        print(f"{name}: {d.numbers} numbers equal within rel {args.rel:g}, worst {d.worst:.2e} of scale")
    return 0


if __name__ == "__main__":
    sys.exit(main())
