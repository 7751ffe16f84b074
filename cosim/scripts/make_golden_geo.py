#!/usr/bin/env python3
"""Regenerate cosim/tests/golden/geo_pymap3d.json with pymap3d (the independent implementation of the
geodesy in cosim/src/geo.rs): geodetic -> ECEF, ECEF -> geodetic, the NED offset of a point from a
reference ~40 km away (cosim's LocalLevel), and an ECEF vector rotated to NED (ecef2nedv).
Usage: python3 cosim/scripts/make_golden_geo.py
"""
import json, os
import numpy as np
import pymap3d as pm

rng = np.random.default_rng(4)
pts = []
cases = [(56.9496, 24.1052, 12.0), (40.0966268, -105.1474483, 1601.474), (37.721, -122.4723, 31.6), (0.0, 0.0, 0.0),
         (-89.99, 45.0, 100.0)]
for _ in range(60):
    cases.append((rng.uniform(-85, 85), rng.uniform(-180, 180), rng.uniform(-400, 9000)))
for lat, lon, h in cases:
    x, y, z = pm.geodetic2ecef(lat, lon, h)
    ex, ey, ez = x + rng.uniform(-3e4, 3e4), y + rng.uniform(-3e4, 3e4), z + rng.uniform(-3e4, 3e4)
    blat, blon, bh = pm.ecef2geodetic(ex, ey, ez)
    rlat, rlon, rh = float(np.clip(lat + rng.uniform(-0.3, 0.3), -89.99, 89.99)), lon + rng.uniform(-0.3, 0.3), h + rng.uniform(-50, 50)
    n, e, d = pm.geodetic2ned(lat, lon, h, rlat, rlon, rh)
    v = rng.uniform(-30, 30, 3)
    vn, ve, vd = pm.ecef2nedv(v[0], v[1], v[2], lat, lon)
    pts.append(dict(lla=[lat, lon, h], ecef=[x, y, z], ecef2=[ex, ey, ez], lla2=[float(blat), float(blon), float(bh)],
                    ref=[rlat, rlon, rh], ned=[n, e, d], v_ecef=list(v), v_ned=[vn, ve, vd]))
out = os.path.join(os.path.dirname(__file__), "..", "tests", "golden", "geo_pymap3d.json")
with open(out, "w") as f:
    json.dump(dict(generator="pymap3d " + pm.__version__, points=pts), f, indent=0)
print("wrote", out, len(pts))
