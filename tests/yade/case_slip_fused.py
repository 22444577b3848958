# The fused slip step (AnisoBondSlip.fused, FusedSlip.hpp) against the default order, in one
# process: two copies of one scene (a periodic FCC single crystal, 108 spheres, random
# orientation, positions perturbed by 2 % of R before bonding; slip with linear hardening and
# re-forming, re-forming keeping its pairs; sheared by the cell, undamped, O.trackEnergy), one
# with fused = True, stepped alternately in blocks of O.run(k, True), k = 2, 3, 5, 7, 11 (in
# every block the steps but the last are deferred: the law runs each bond's slip step of the
# step before, then its force). After every block written: the largest difference between the
# two copies of the positions, velocities, every bond's force, moment, d_p, Gamma, tau_c,
# re-forming count, the engine's counters and O.energy (bit for bit expected: the same slip step
# on the same inputs). Then the state between steps: the fused copy is paused inside a long
# O.run by a PyRunner (its slip state then lags one step), compared with the default copy one step earlier and
# at the same step before and after AnisoBondSlip.flush(); a second pause is flushed by O.save.
# Arguments: "steps=N" (blocks until about N steps; default 300), "j2" (for -j2: the blocks only,
# with a second copy in the default order, since -j2 runs differ from run to run).
import os
import sys
import tempfile
import time

import numpy as np
from common import *
from yade import AnisoBondSlip, Matrix3, PyRunner

args = dict(a.split("=", 1) if "=" in a else (a, "1") for a in sys.argv[1:])
STEPS = int(args.get("steps", 300))
TAU0, REFORM = 60e6, 0.02
a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4.0 / 3.0 * np.pi * R ** 3)


def build(fused):
    mat, spheres = perturbed_fcc_crystal(TAU0, REFORM, a0)
    for b in O.bodies:
        b.state.pos = Vector3(*spheres[b.id][0])
    slip = AnisoBondSlip(volumeFactor=vf, label="slip")
    slip.fused = fused
    O.engines = ys.engines(detection=1.05, extra=[slip])
    O.dt = 1e-12
    nb = ys.bond_now()
    ys.guard().estimate = "gershgorin"
    ys.set_critical_dt(0.5)
    O.trackEnergy = True
    O.cell.velGrad = Matrix3(0, 0.6 / (3000 * O.dt), 0, 0, 0, 0, 0, 0, 0)  # gamma_xy = 0.6 in 3000 steps
    return nb, slip


def engine():
    return next(e for e in O.engines if isinstance(e, AnisoBondSlip))


def state():
    """Everything the two copies must share, as arrays (bonds sorted by ids)."""
    bonds = sorted((i.id1, i.id2, i.phys) for i in O.interactions if i.isReal and getattr(i.phys, "bonded", False))
    e = engine()
    return {
        "pos": np.array([list(b.state.pos) for b in O.bodies]),
        "vel": np.array([list(b.state.vel) for b in O.bodies]),
        "angVel": np.array([list(b.state.angVel) for b in O.bodies]),
        "pairs": np.array([(a, b) for a, b, _ in bonds]),
        "force": np.array([list(p.normalForce + p.shearForce) for _, _, p in bonds]),
        "moment": np.array([list(p.moment) for _, _, p in bonds]),
        "plasticDisp": np.array([list(p.plasticDisp) for _, _, p in bonds]),
        "slipGamma": np.array([p.slipGamma for _, _, p in bonds]),
        "tauC": np.array([p.tauC for _, _, p in bonds]),
        "reformCount": np.array([p.reformCount for _, _, p in bonds]),
        "counters": np.array([e.slippingCount, e.reformedCount]),
        "energy": np.array([O.energy[k] for k in sorted(O.energy.keys()) if k != "reformDissip"]),
        # booked by the slip step: in the engine's bond order (default) or the law's (fused)
        "reformDissip": np.array([O.energy["reformDissip"] if "reformDissip" in O.energy.keys() else 0.0]),
    }


def diff(a, b):
    """Largest |a - b| per quantity, relative to the largest |a| (inf when the shapes differ)."""
    out = {}
    for k in a:
        if a[k].shape != b[k].shape:
            out[k] = float("inf")
            continue
        scale = float(np.abs(a[k]).max()) if a[k].size else 0.0
        d = float(np.abs(a[k] - b[k]).max()) if a[k].size else 0.0
        out[k] = d / scale if scale > 0 else d
    return out


scenes = {}
if "j2" not in args:
    for k, fused in enumerate((False, True)):
        sc = 0 if k == 0 else O.addScene()
        O.switchToScene(sc)
        nb, _ = build(fused)
        scenes[fused] = sc
else:
    # -j2 runs differ from run to run (the InteractionLoop's guided schedule sums the forces of
    # each thread's share of the interactions), and this undamped crystal amplifies round-off
    # about 1e7-fold in 40 steps: the copies start from one saved state taken once bonds
    # re-form (warm=N steps in the default order), and a second default copy shows the noise
    nb, _ = build(False)
    O.run(int(args.get("warm", 240)), True)
    saved = os.path.join(tempfile.mkdtemp(), "warm.yade.gz")
    O.save(saved)
    reformed0 = engine().reformedCount
    for k, fused in enumerate((False, True, "again")):
        sc = 0 if k == 0 else O.addScene()
        O.switchToScene(sc)
        O.load(saved)
        engine().fused = fused is True
        scenes[fused] = sc

blocks, pattern, done = [], (2, 3, 5, 7, 11), 0
while done < STEPS:
    n = pattern[len(blocks) % len(pattern)]
    st = {}
    for fused, sc in scenes.items():
        O.switchToScene(sc)
        it0 = O.iter
        O.run(n, True)
        assert O.iter == it0 + n, (O.iter, it0, n)
        st[fused] = state()
    done += n
    blocks.append({"steps": done, "diff": diff(st[False], st[True])})
    if "again" in st:
        blocks[-1]["noise"] = diff(st[False], st["again"])
O.switchToScene(scenes[True])
fusedEngine = engine()
if "j2" in args:
    res0 = {"reformed_in_blocks": int(st[True]["counters"][1]) - reformed0}
else:
    res0 = {}
res = {**res0, "bonds": nb, "blocks": blocks, "deferred": fusedEngine.deferredCount, "iter": O.iter,
       "reformed": int(st[True]["counters"][1]), "slipping_last": int(st[True]["counters"][0]),
       "slipGamma_max": float(st[True]["slipGamma"].max()), "energy_keys": sorted(O.energy.keys())}


def pause_inside_run(n):
    """O.run(n) without waiting, paused by a PyRunner after a third of it: the iteration it
    stopped at. The PyRunner sits between the InteractionLoop and AnisoBondSlip, where it sees
    the same state in both orders, so it does not stop the deferral; O.pause() inside a step lets
    that step finish (O.iter is incremented last) and starts no other."""
    eng = list(O.engines)
    k = next(i for i, e in enumerate(eng) if isinstance(e, AnisoBondSlip))
    stop = O.iter + n // 3
    O.engines = eng[:k] + [PyRunner(iterPeriod=1, command=f"O.pause() if O.iter == {stop} else None")] + eng[k:]
    O.run(n)
    t0 = time.time()
    while O.iter < stop + 1 and time.time() - t0 < 600:
        time.sleep(0.002)
    time.sleep(0.1)
    assert O.iter == stop + 1, (O.iter, stop)
    O.engines = eng
    return O.iter


if "j2" not in args:
    for how in ("flush", "save"):
        O.switchToScene(scenes[True])
        d0 = fusedEngine.deferredCount
        m = pause_inside_run(450)
        stale = state()
        if how == "flush":
            fusedEngine.flush()
        else:
            O.save(os.path.join(tempfile.mkdtemp(), "fused.yade.gz"))
        flushed = state()
        deferred = fusedEngine.deferredCount - d0
        O.switchToScene(scenes[False])
        O.run(m - 1 - O.iter, True)
        before = state()
        O.run(1, True)
        same = state()
        res[how] = {"iter": m, "deferred": deferred, "stale_vs_step_before": diff(before, stale), "stale_vs_same_step": diff(same, stale),
                    "flushed_vs_same_step": diff(same, flushed)}
        # both continue from here as usual
        n = 13
        for fused in (False, True):
            O.switchToScene(scenes[fused])
            O.run(n, True)
            st[fused] = state()
        res[how]["after"] = diff(st[False], st[True])
write(res)
