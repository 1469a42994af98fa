#!/usr/bin/env python3
"""Offline cross-check of orient's interpolation against scipy (not part of
the test suite, which needs no Python): slerp, power, euler-lerp in all 24
sequences and keyframe sampling. Usage: scripts/scipy_check_interp.py [ORIENT_BIN]"""
import itertools, os, subprocess, sys, tempfile
import numpy as np
from scipy.spatial.transform import Rotation as R, Slerp

orient = sys.argv[1] if len(sys.argv) > 1 else "target/debug/orient"
d = tempfile.mkdtemp()
p = lambda f: os.path.join(d, f)
def run(*args):
    subprocess.run([orient, *args, "--quiet", "--force"], check=True)
def updown(x, y):
    return np.minimum(abs(x - y).max(-1), abs(x + y).max(-1)).max()

n = 500
a = R.random(n, random_state=1).as_quat(); b = R.random(n, random_state=2).as_quat()
t = np.random.default_rng(3).random(n)
for f, v in [("a", a), ("b", b), ("t", t)]:
    np.save(p(f + ".npy"), v)
run("interpolate", "-a", p("a.npy"), "-b", p("b.npy"), "--t", p("t.npy"), "-o", p("s.npy"))
ref = np.array([Slerp([0, 1], R.from_quat([a[i], b[i]]))(t[i]).as_quat() for i in range(n)])
print("slerp vs scipy Slerp:        %.1e" % updown(np.load(p("s.npy")), ref))
run("power", "-i", p("a.npy"), "--t", "0.3", "-o", p("pw.npy"))
print("power vs scipy __pow__:      %.1e" % updown(np.load(p("pw.npy")), (R.from_quat(a) ** 0.3).as_quat()))
worst = 0.0
for axes in itertools.product("xyz", repeat=3):
    if axes[0] == axes[1] or axes[1] == axes[2]:
        continue
    for seq in ["".join(axes), "".join(axes).upper()]:
        run("interpolate", "-a", p("a.npy"), "-b", p("b.npy"), "--t", "0.5",
            "--method", "euler-lerp:" + seq, "-o", p("e.npy"))
        ea, eb = R.from_quat(a).as_euler(seq), R.from_quat(b).as_euler(seq)
        want = R.from_euler(seq, (ea + eb) / 2).as_quat()
        worst = max(worst, updown(np.load(p("e.npy")), want))
print("euler-lerp, 24 sequences:    %.1e" % worst)
T, K, M = 20, 8, 50
rng = np.random.default_rng(4)
kt = np.sort(rng.random((T, K)) * 5, axis=1)
kq = R.random(T * K, random_state=5).as_quat().reshape(T, K, 4)
s = rng.random((T, M)) * 5
for f, v in [("kt", kt), ("kq", kq), ("at", s)]:
    np.save(p(f + ".npy"), v)
run("sample", "--times", p("kt.npy"), "--keys", p("kq.npy"), "--at", p("at.npy"), "-o", p("o.npy"))
o = np.load(p("o.npy")); worst = 0.0
for k in range(T):
    inside = (s[k] >= kt[k, 0]) & (s[k] <= kt[k, -1])
    worst = max(worst, updown(o[k][inside], Slerp(kt[k], R.from_quat(kq[k]))(s[k][inside]).as_quat()))
print("sample slerp vs scipy Slerp: %.1e" % worst)
