#!/usr/bin/env python3
"""Golden reference for navd's NMEA decoder, from an independent implementation (pynmea2 1.19).

Writes a seeded NMEA byte stream (tests/golden/nmea_stream.bin: epochs of RMC, VTG, GST, GSA, GGA with
checksums computed by pynmea2, varied fixes, hemispheres, empty courses, invalid RMC status, and garbage:
bad checksums, half sentences, binary noise) and what a decoder must make of it
(tests/golden/nmea_expected.json): one sample per epoch with a valid fix, its values taken from pynmea2's
parse of the same sentences, and the drop counts by reason.

    pip install pynmea2==1.19.0 && python3 ecu/navd/scripts/make_golden_nmea.py
"""
import json
import math
import os
import random

import pynmea2

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "golden")
KNOT = 1852.0 / 3600.0
FIX = {1: "fix3d", 2: "dgnss", 3: "fix3d", 4: "rtk-fixed", 5: "rtk-float"}


def ddmm(deg, width):
    a = abs(deg)
    d = int(a)
    return f"{d:0{width}d}{(a - d) * 60:09.6f}"


def make(talker, kind, fields):
    return getattr(pynmea2, kind)(talker, kind, tuple(fields))


def main():
    rng = random.Random(6)
    stream = bytearray()
    expected = []
    counts = dict(bad_checksum=0, half=0, noise_bytes=0, unsupported=0, invalid_fix=0, samples=0)
    for k in range(200):
        t = f"{10 + k // 3600:02d}{k // 60 % 60:02d}{k % 60:02d}.00"
        lat = rng.uniform(-80, 80)
        lon = rng.uniform(-179, 179)
        alt = round(rng.uniform(-50, 3000), 1)
        sep = round(rng.uniform(-100, 80), 1)
        qual = rng.choice([1, 1, 1, 2, 2, 3, 4, 5, 0, 6])
        sats = rng.randint(4, 30)
        hdop = round(rng.uniform(0.5, 9.9), 2)
        sog_kn = round(rng.uniform(0, 60), 3)
        cog = "" if rng.random() < 0.15 else f"{rng.uniform(0, 359.99):.2f}"
        rmc_ok = rng.random() < 0.8
        sd_lat, sd_lon = round(rng.uniform(0.2, 5), 2), round(rng.uniform(0.2, 5), 2)
        la, ns = ddmm(lat, 2), "N" if lat >= 0 else "S"
        lo, ew = ddmm(lon, 3), "E" if lon >= 0 else "W"
        rmc = make("GP", "RMC", [t, "A" if rmc_ok else "V", la, ns, lo, ew, f"{sog_kn:.3f}", cog, "131226", "", "", "A"])
        vtg = make("GP", "VTG", [cog, "T", "", "M", f"{sog_kn:.3f}", "N", f"{sog_kn * 1.852:.3f}", "K", "A"])
        gst = make("GP", "GST", [t, "1.1", "2.0", "1.0", "30.0", f"{sd_lat}", f"{sd_lon}", "3.0"])
        gsa = make("GP", "GSA", ["A", "3", "01", "02", "03", "04", "", "", "", "", "", "", "", "", "1.5", f"{hdop}", "1.2"])
        if qual == 0:
            gga = make("GP", "GGA", [t, "", "", "", "", "0", "00", "99.99", "", "M", "", "M", "", ""])
        else:
            gga = make("GP", "GGA", [t, la, ns, lo, ew, str(qual), f"{sats:02d}", f"{hdop}", f"{alt}", "M", f"{sep}", "M", "", ""])
        for m in (rmc, vtg, gst, gsa, gga):
            stream += (str(m) + "\r\n").encode()
        counts["unsupported"] += 1
        # What the decoder must make of the epoch, from pynmea2's own parse of the sentences.
        p_gga, p_rmc, p_vtg, p_gst = (pynmea2.parse(str(m)) for m in (gga, rmc, vtg, gst))
        if qual not in FIX:
            counts["invalid_fix"] += 1
        else:
            src = p_rmc if p_rmc.status == "A" else p_vtg
            sog = float(src.spd_over_grnd if src is p_rmc else p_vtg.spd_over_grnd_kts) * KNOT
            course = src.true_course if src is p_rmc else p_vtg.true_track
            if course is None or course == "":
                vel = [0.0, 0.0, 0.0] if sog < 0.05 else None
            else:
                c = math.radians(float(course))
                vel = [sog * math.cos(c), sog * math.sin(c), 0.0]
            expected.append(dict(
                lat_deg=p_gga.latitude, lon_deg=p_gga.longitude, alt_m=float(p_gga.altitude) + float(p_gga.geo_sep),
                fix=FIX[qual], num_sats=int(p_gga.num_sats), hdop=float(p_gga.horizontal_dil),
                h_acc_m=math.hypot(float(p_gst.std_dev_latitude), float(p_gst.std_dev_longitude)), vel_ned_mps=vel))
            counts["samples"] += 1
        # Garbage after some epochs (not after the last: a half sentence there is never ended).
        g = k % 7 if k < 199 else 0
        if g == 1:
            bad = str(make("GP", "GGA", [t, la, ns, lo, ew, "1", "08", "1.0", "1.0", "M", "1.0", "M", "", ""]))
            good_sum = bad[-2:]
            bad = bad[:-2] + ("00" if good_sum != "00" else "11")
            stream += (bad + "\r\n").encode()
            counts["bad_checksum"] += 1
        elif g == 3:
            stream += str(rmc)[:25].encode()  # cut: the next `$` ends it
            counts["half"] += 1
        elif g == 5:
            noise = bytes(rng.choice([0xB5, 0x62, 0x01, 0x07, 0xFF, 0x00, 0x41]) for _ in range(9))
            stream += b"\r\n" + noise + b"\r\n"
            counts["noise_bytes"] += len(noise)
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "nmea_stream.bin"), "wb") as f:
        f.write(bytes(stream))
    with open(os.path.join(OUT, "nmea_expected.json"), "w") as f:
        json.dump(dict(generator="pynmea2 " + pynmea2.version, trigger="gga", counts=counts, samples=expected), f, indent=1)
    print(f"{len(stream)} bytes, {len(expected)} samples, {counts}")


if __name__ == "__main__":
    main()
