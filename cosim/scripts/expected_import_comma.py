#!/usr/bin/env python3
"""Prints the expected values cosim/tests/import_real.rs asserts for the comma2k19 truth's first row,
computed with pymap3d (independent of cosim/src/geo.rs): ECEF position -> geodetic (ecef2geodetic, WGS-84)
and ECEF velocity -> NED at that point (ecef2nedv), from the first row of gt_pose_ecef.csv.
Usage: python3 cosim/scripts/expected_import_comma.py [../shared/drives/comma2k19-rav4-seg40]
"""
import csv
import os
import sys

import pymap3d as pm

src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../../../shared/drives/comma2k19-rav4-seg40")
with open(os.path.join(src, "gt_pose_ecef.csv"), encoding="ascii") as f:
    r = next(csv.DictReader(f))
v = {k: float(r[k]) for k in r}
lat, lon, h = pm.ecef2geodetic(v["x_ecef_m"], v["y_ecef_m"], v["z_ecef_m"])
n, e, d = pm.ecef2nedv(v["vx_ecef_mps"], v["vy_ecef_mps"], v["vz_ecef_mps"], lat, lon)
print(f"pymap3d {pm.__version__}: lat_deg {float(lat)!r} lon_deg {float(lon)!r} alt_m {float(h)!r}")
print(f"vel_ned_mps [{float(n)!r}, {float(e)!r}, {float(d)!r}]")
