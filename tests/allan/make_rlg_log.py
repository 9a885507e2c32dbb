#!/usr/bin/env python3
"""make_rlg_log.py OUT.csv DURATION_S [--no-dither-residual]: a static log (rins CSV) of a
navigation-grade ring-laser-gyro IMU like PSINS's public record: 100 Hz, gyro angle quanta 0.1″
(the counter's quantization error randomized by a randomly modulated dither angle, stripped
exactly), ARW 0.002 deg/√h, accelerometer velocity quanta 125 µg·s, VRW 10 µg/√Hz, the Earth
rate at 40° N and gravity on z; gyro_x carries a residual dither rate of 1 deg/h at 2 Hz (its
Allan deviation peaks at τ = 1.1656/(2π) s = 0.186 s) unless --no-dither-residual."""
import math
import random
import sys

out, duration = sys.argv[1], float(sys.argv[2])
residual = "--no-dither-residual" not in sys.argv[3:]
rate_hz = 100.0
dt = 1.0 / rate_hz
deg_h = math.pi / 180.0 / 3600.0  # rad/s per deg/h
ug = 9.80665e-6  # m/s² per µg
q_gyro = 0.1 / 3600.0 * math.pi / 180.0  # rad
q_acc = 125.0 * ug  # m/s
arw = 0.002 * 60.0 * deg_h  # rad/√s
vrw = 10.0 * ug  # m/s/√s
lat = math.radians(40.0)
w_ie = 7.292115e-5
rates = [0.0, w_ie * math.cos(lat), w_ie * math.sin(lat)]  # rad/s, x east, y north, z up
forces = [0.0, 0.0, 9.80]  # m/s²
rng = random.Random(20260)
theta = [0.0] * 6  # true accumulated angle (rad) and velocity (m/s)
counted_prev = [0.0] * 6
dither_hz = 100.0 * (4.0 + 0.5 * (math.sqrt(5.0) - 1.0))
w_res = 2.0 * math.pi * 2.0
n = int(round(duration * rate_hz))
with open(out, "w") as f:
    f.write("t,dtheta_x,dtheta_y,dtheta_z,dvel_x,dvel_y,dvel_z,enc_x,enc_z\n")
    for k in range(n + 1):
        t = k * dt
        counted = []
        for i in range(6):
            q = q_gyro if i < 3 else q_acc
            d = 1000.0 * q * rng.uniform(0.8, 1.2) * math.sin(2.0 * math.pi * dither_hz * t + i)
            counted.append(q * round((theta[i] + d) / q) - d)
        if k == 0:
            f.write("0,0,0,0,0,0,0,0,0\n")
        else:
            inc = [counted[i] - counted_prev[i] for i in range(6)]
            f.write(f"{t:.2f}," + ",".join(f"{v:.17g}" for v in inc) + ",0,0\n")
        counted_prev = counted
        for i in range(3):
            theta[i] += rates[i] * dt + arw * math.sqrt(dt) * rng.gauss(0.0, 1.0)
            theta[i + 3] += forces[i] * dt + vrw * math.sqrt(dt) * rng.gauss(0.0, 1.0)
        if residual:
            theta[0] += 1.0 * deg_h / w_res * (math.cos(w_res * t) - math.cos(w_res * (t + dt)))
