#!/usr/bin/env python3
"""Parses every sentence of a navd NMEA output capture with pynmea2 (a reader nobody here wrote).

Usage: check_nmea_out.py CAPTURE [--talker GN]

Checks, for every line: it is `$...*HH` ending in CR LF, pynmea2 parses it with its checksum check on,
the talker is the configured one, the type is one navd sends (GGA, RMC, VTG, GST, ZDA). Across the
sentences of one time stamp: GGA and RMC give the same position (to 1e-7 minute), RMC knots and VTG
knots and km/h agree (1 kn = 1.852 km/h), GGA quality 6 goes with mode indicator E, quality 1 with A,
quality 0 with RMC status V. Prints one line of counts; exits 1 on the first failure, naming the line.
"""

import sys

import pynmea2

KINDS = {"GGA", "RMC", "VTG", "GST", "ZDA"}


def fail(n, line, why):
    print(f"check_nmea_out: line {n}: {why}: {line!r}")
    sys.exit(1)


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        sys.exit(2)
    talker = "GN"
    if "--talker" in args:
        talker = args[args.index("--talker") + 1]
    data = open(args[0], "rb").read()
    # A capture may start or end in the middle of a sentence (a reader that connected mid-set).
    lines = data.split(b"\r\n")
    first = 1 if not data.startswith(b"$") else 0
    lines = lines[first:-1]
    counts = {k: 0 for k in KINDS}
    by_time = {}
    modes = {"A": 0, "E": 0, "N": 0}
    for n, raw in enumerate(lines, start=1 + first):
        line = raw.decode("ascii")
        if not line.startswith("$") or line[-3] != "*":
            fail(n, line, "not $...*HH")
        try:
            msg = pynmea2.parse(line, check=True)
        except pynmea2.ParseError as e:
            fail(n, line, f"pynmea2 refuses it ({e})")
        if msg.talker != talker:
            fail(n, line, f"talker {msg.talker}, expected {talker}")
        if msg.sentence_type not in KINDS:
            fail(n, line, f"unexpected type {msg.sentence_type}")
        counts[msg.sentence_type] += 1
        key = msg.timestamp.isoformat() if getattr(msg, "timestamp", None) else None
        if key is not None:
            by_time.setdefault(key, {})[msg.sentence_type] = (n, line, msg)
        if msg.sentence_type == "RMC":
            modes[msg.mode_indicator] = modes.get(msg.mode_indicator, 0) + 1
    for key, s in by_time.items():
        gga, rmc, vtg = s.get("GGA"), s.get("RMC"), s.get("VTG")
        if gga and rmc and gga[2].gps_qual != 0:
            g, r = gga[2], rmc[2]
            if abs(g.latitude - r.latitude) > 1e-9 or abs(g.longitude - r.longitude) > 1e-9:
                fail(rmc[0], rmc[1], f"position differs from GGA at {key}")
            expected = {1: "A", 6: "E"}.get(g.gps_qual)
            if expected != r.mode_indicator:
                fail(rmc[0], rmc[1], f"mode {r.mode_indicator} with GGA quality {g.gps_qual}")
        if gga and rmc and gga[2].gps_qual == 0 and rmc[2].status != "V":
            fail(rmc[0], rmc[1], "status A without a fix")
        if rmc and vtg and rmc[2].spd_over_grnd is not None:
            kn, kmh = float(vtg[2].spd_over_grnd_kts), float(vtg[2].spd_over_grnd_kmph)
            if abs(kn - float(rmc[2].spd_over_grnd)) > 1e-9 or abs(kmh - kn * 1.852) > 0.002:
                fail(vtg[0], vtg[1], "speed differs from RMC or km/h is not 1.852 x knots")
    total = sum(counts.values())
    if total == 0:
        fail(0, "", "no sentence")
    print(f"check_nmea_out: {total} sentences parsed by pynmea2 {pynmea2.version}: "
          + ", ".join(f"{k} {counts[k]}" for k in sorted(KINDS))
          + f"; RMC modes A {modes.get('A', 0)}, E {modes.get('E', 0)}, N {modes.get('N', 0)}; {len(by_time)} time stamps")


if __name__ == "__main__":
    main()
