#!/usr/bin/env python3
"""Compares orient's conversions with scipy's Rotation (offline, not in CI).

Usage: ORIENT_SCIPY_DIR=DIR cargo test --test conversions scipy_dump -- --ignored
       python3 scripts/scipy_check_reps.py DIR
Needs numpy and scipy. Exits 1 if any difference exceeds its tolerance.
"""
import sys
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

warnings.simplefilter("ignore")  # scipy warns at gimbal lock
d = sys.argv[1]


def load(name):
    return np.load(f"{d}/{name}.npy")


def wrapped(a, b):
    """Largest angle difference, with -pi and pi the same angle."""
    return float(np.max(np.abs((a - b + np.pi) % (2 * np.pi) - np.pi)))


def angle(a, b):
    return float(np.max((a.inv() * b).magnitude()))


r = Rotation.from_quat(load("q"))
worst = {}
seqs = "xyz xzy yxz yzx zxy zyx xyx xzx yxy yzy zxz zyz".split()
for s in seqs + [x.upper() for x in seqs]:
    e, ref = load(f"e_{s}"), r.as_euler(s)
    worst.setdefault("as_euler recomposed (angle)", []).append(angle(r, Rotation.from_euler(s, e)))
    # Angles must match except within a hair of the lock threshold, where a
    # 1-ulp difference may decide which of two equivalent triples is written.
    lock = ref[:, 1] if s[0].lower() == s[2].lower() else ref[:, 1] - np.pi / 2
    far = np.minimum(np.abs(lock), np.abs(np.abs(lock) - np.pi)) > 1e-6
    worst.setdefault("as_euler (radians)", []).append(wrapped(e[far], ref[far]))
    g = Rotation.from_euler(s, load(f"gin_{s}"))
    worst.setdefault("from_euler at gimbal lock (angle)", []).append(angle(g, Rotation.from_quat(load(f"gq_{s}"))))
    worst.setdefault("as_euler at gimbal lock (radians)", []).append(wrapped(g.as_euler(s), load(f"ge_{s}")))
worst["as_rotvec"] = [np.abs(load("rv") - r.as_rotvec()).max()]
aa = load("aa")
worst["axis-angle vs as_rotvec"] = [np.abs(aa[:, :3] * aa[:, 3:] - r.as_rotvec()).max()]
worst["as_matrix"] = [np.abs(load("m") - r.as_matrix()).max()]
worst["from_matrix, non-orthogonal (angle)"] = [angle(Rotation.from_matrix(load("mn")), Rotation.from_quat(load("mnq")))]
# Recomposition includes rotations 1e-7 from gimbal lock, where zeroing the
# third angle (scipy's rule too) moves the rotation by up to ~1.5e-7 x 1.5.
tolerance = {"as_euler recomposed (angle)": 3e-7}
bad = False
for k, v in worst.items():
    m = float(np.max(v))
    bad |= m > tolerance.get(k, 1e-9)
    print(f"{k:40s} {m:.2e}")
sys.exit(1 if bad else 0)
