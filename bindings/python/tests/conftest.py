import math
import os
import random
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

# Earth field in NED, µT.
B_NED = (20.0, 0.0, 45.0)


def matmul(a, b):
    return [sum(a[3 * i + k] * b[3 * k + j] for k in range(3)) for i in range(3) for j in range(3)]


def paper_mounting():
    """Table I written out independently of the library: R_k = Ry(45°)·Rz(γ_k),
    γ = 180°, -60°, +60°."""
    def ry(d):
        c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
        return [c, 0, s, 0, 1, 0, -s, 0, c]

    def rz(d):
        c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
        return [c, -s, 0, s, c, 0, 0, 0, 1]

    return [matmul(ry(45.0), rz(g)) for g in (180.0, -60.0, 60.0)]


def sensor_fields(mounting, heading_deg):
    """What each sensor reads on a level platform at `heading_deg`:
    R_kᵀ · Rz(ψ)ᵀ · B_ned."""
    p = math.radians(heading_deg)
    b = (B_NED[0] * math.cos(p), -B_NED[0] * math.sin(p), B_NED[2])
    return [[sum(r[3 * i + j] * b[i] for i in range(3)) for j in range(3)] for r in mounting]


def write_rotating_log(path, rows=300, deg_per_step=1.2, noise_ut=0.0, seed=1):
    rng = random.Random(seed)
    m = paper_mounting()
    with open(path, "w") as f:
        f.write("# generator: bindings/python/tests/conftest.py\n# rate_hz: 100\n")
        f.write("t," + ",".join("m%d%s" % (k, a) for k in range(3) for a in "xyz") + ",heading_ref,extra\n")
        for i in range(rows):
            h = (i * deg_per_step) % 360.0
            vals = [v + rng.gauss(0.0, noise_ut) for s in sensor_fields(m, h) for v in s]
            f.write("%.3f,%s,%.6f,ignored\n" % (i * 0.01, ",".join("%.6f" % v for v in vals), h))
    return path
