#!/usr/bin/env python3
"""Writes demo_drive.log: 10 s of a car that stands still for 3 s, then accelerates at 1.5 m/s^2 due north,
encoded with navecu_sensors.dbc (IMU at 100 Hz, GNSS at 1 Hz, wheels and vehicle motion at 50 Hz, magnetometer
at 10 Hz) by cantools. The IMU and magnetometer carry small seeded white noise (a live sensor never repeats
itself exactly; a frozen one is reported by navd's health monitor).

It exists so the README's first command has a small log the project itself made (data from ../shared may not
be committed); the decoder's output on it is also a cantools-encoded cross-check. Deterministic: the noise is seeded.
Run: python3 dbc/data/make_demo_drive.py  (from the repository root)
"""
import math
import os
import random

import cantools

HERE = os.path.dirname(os.path.abspath(__file__))
db = cantools.database.load_file(os.path.join(HERE, "navecu_sensors.dbc"))
G = 9.80665
T0 = 1_700_000_000.0  # the log's clock: an arbitrary epoch in seconds
LAT0, LON0, ALT0 = 56.9496, 24.1052, 10.0  # Riga
R_EARTH = 6_378_137.0

lines = []


def emit(t, name, **sig):
    msg = db.get_message_by_name(name)
    data = msg.encode(sig)
    us = round(t * 1e6)
    lines.append((us, f"({us // 1_000_000:010d}.{us % 1_000_000:06d}) can1 {msg.frame_id:03X}#{data.hex().upper()}"))


def speed_at(t):
    return 0.0 if t < 3.0 else 1.5 * (t - 3.0)


def north_at(t):
    return 0.0 if t < 3.0 else 0.75 * (t - 3.0) ** 2


rng = random.Random(20140627)
MAG_NED_UT = (17.0, 1.5, 47.0)  # Riga: horizontal ~17 uT north, ~47 uT down
counter = 0
for i in range(1000):
    t = i * 0.01
    ax = 0.0 if t < 3.0 else 1.5
    # IMU mounted aligned with the vehicle (FRD): a still, level IMU reads (0, 0, -g).
    n = lambda s: rng.gauss(0.0, s)
    emit(T0 + t, "IMU_ACCEL", ACCEL_X=ax + n(0.02), ACCEL_Y=n(0.02), ACCEL_Z=-G + n(0.02), COUNTER=counter)
    emit(T0 + t + 0.0001, "IMU_GYRO", GYRO_X=n(0.002), GYRO_Y=n(0.002), GYRO_Z=n(0.002), COUNTER=counter)
    counter = (counter + 1) % 16
    if i % 2 == 0:
        v = speed_at(t)
        emit(T0 + t + 0.0002, "WHEEL_SPEEDS", WHEEL_FL=v, WHEEL_FR=v, WHEEL_RL=v, WHEEL_RR=v)
        emit(T0 + t + 0.0007, "VEHICLE_MOTION", SPEED=v, YAW_RATE=0.0, GEAR=1 if t < 3.0 else 4, COUNTER=(i // 2) % 16)
    if i % 10 == 0:
        emit(T0 + t + 0.0008, "MAGNETOMETER", MAG_X=MAG_NED_UT[0] + n(0.1), MAG_Y=MAG_NED_UT[1] + n(0.1), MAG_Z=MAG_NED_UT[2] + n(0.1), COUNTER=(i // 10) % 16)
    if i % 100 == 0:
        n = north_at(t)
        lat = LAT0 + math.degrees(n / R_EARTH)
        tow = 400_000.0 + t
        emit(T0 + t + 0.0003, "GNSS_TIME", GPS_TOW=tow, GPS_WEEK=2290, LEAP_SECONDS=18, COUNTER=(i // 100) % 16)
        emit(T0 + t + 0.0004, "GNSS_LAT_LON", LATITUDE=lat, LONGITUDE=LON0)
        emit(T0 + t + 0.0005, "GNSS_ALT_QUALITY", ALTITUDE=ALT0, FIX_TYPE=1, NUM_SATS=12, VEL_VALID=1, H_ACC=1.5, V_ACC=3.0)
        emit(T0 + t + 0.0006, "GNSS_VEL_NED", VEL_N=speed_at(t), VEL_E=0.0, VEL_D=0.0, COUNTER=(i // 100) % 16)

lines.sort(key=lambda x: x[0])
with open(os.path.join(HERE, "demo_drive.log"), "w") as f:
    f.write("".join(l + "\n" for _, l in lines))
print(f"wrote {len(lines)} frames")
