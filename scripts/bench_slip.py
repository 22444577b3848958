# Cost of crystallographic slip per bond-step in YADE (issue 8 speed goal: a scene with slip
# active on most bonds at most 1.3x the elastic law). Three scenes of the same periodic FCC
# crystal (6^3 cells, 864 spheres, 5184 bonds) in one process, stepped block by block in
# rotation so that machine noise cancels out of the ratios:
#   elastic : no slip parameters, no AnisoBondSlip (what an elastic scene pays)
#   check   : tau0 far above the stress: AnisoBondSlip runs, every bond stays elastic
#   active  : tau0 = 1 MPa, strained into the plastic range: most bonds slip every step, in
#             the default order (AnisoBondSlip.fused = False, set explicitly: fused is the
#             default since 2026-12-15; check runs the default order too)
#   fused   : the active scene with AnisoBondSlip.fused = True (the slip step of each bond run
#             in the law's next force pass; the same forces bit for bit), unless --no-fused
# Each block is one O.run(block, True) (in fused mode all its steps but the last are deferred).
# Printed: median ns per bond-step of each, and the ratios to the elastic scene (median and
# min-max over the rounds), from wall time and from the process' CPU time (on a shared
# machine the CPU time leaves out the time the process waited for a core; with -j2 it is the
# sum over both threads, so its ratios still compare the scenes' work). Figures, not a test.
#     scripts/yade -j1 scripts/bench_slip.py [--rounds 8] [--block 100] [--no-fused] [--out file.json]
import argparse
import json
import time

import numpy as np
from yade import O, Matrix3, AnisoBondSlip
from crystal_dem import yadescene as ys

ap = argparse.ArgumentParser()
ap.add_argument("--rounds", type=int, default=8)
ap.add_argument("--block", type=int, default=100)
ap.add_argument("--cells", type=int, default=6)
ap.add_argument("--no-fused", action="store_true", help="leave out the fused active scene (for builds without AnisoBondSlip.fused)")
ap.add_argument("--out")
a = ap.parse_args()

R = 1e-3
A0 = 2 * np.sqrt(2) * R
NI600 = (221e9, 145e9, 102e9)


def build(tau0, fused=False):
    O.periodic = True
    O.cell.setBox(a.cells * A0, a.cells * A0, a.cells * A0)
    mat = O.materials.append(ys.material(*NI600, **({"tau0": tau0} if tau0 else {})))
    ys.fcc_lattice(a.cells, A0, R, mat)
    extra = [AnisoBondSlip(volumeFactor=(A0 ** 3 / 4) / (4 / 3 * np.pi * R ** 3), label="slip")] if tau0 else []
    if extra and hasattr(extra[0], "fused"):  # each scene's order explicit (fused is the default since 2026-12-15)
        extra[0].fused = fused
    O.engines = ys.engines(detection=1.01, extra=extra)
    O.dt = 1e-12
    nb = ys.bond_now()
    ys.set_critical_dt(0.5)
    O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 2e-3 / (1000 * O.dt))  # 0.2 % strain in 1000 steps
    O.run(1000, True)
    O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 1e-5 / (1000 * O.dt))  # keep loading slowly
    return nb


scenes, nbonds = {}, {}
cases = [("elastic", 0, False), ("check", 1e12, False), ("active", 1e6, False)] + ([] if a.no_fused else [("fused", 1e6, True)])
for k, (name, tau0, fused) in enumerate(cases):
    sc = 0 if k == 0 else O.addScene()
    O.switchToScene(sc)
    nbonds[name] = build(tau0, fused)
    scenes[name] = sc

times = {n: [] for n in scenes}
cpu = {n: [] for n in scenes}
slipping = {}
for r in range(a.rounds):
    for name, sc in scenes.items():
        O.switchToScene(sc)
        O.run(1, True)  # untimed: caches after the switch
        t0, c0 = time.perf_counter(), time.process_time()
        O.run(a.block, True)
        times[name].append((time.perf_counter() - t0) / a.block / nbonds[name] * 1e9)
        cpu[name].append((time.process_time() - c0) / a.block / nbonds[name] * 1e9)
        if name != "elastic":
            slipping[name] = next(e for e in O.engines if isinstance(e, AnisoBondSlip)).slippingCount
    print(f"round {r + 1}/{a.rounds}: " + ", ".join(f"{n} {times[n][-1]:.0f} (cpu {cpu[n][-1]:.0f})" for n in scenes) + " ns/bond-step", flush=True)

with open("/proc/loadavg") as f:
    load = f.read().split()[:3]
res = {"bonds": nbonds, "slipping_last_step": slipping, "loadavg_at_end": load,
       "ns_per_bond_step": {n: float(np.median(t)) for n, t in times.items()},
       "cpu_ns_per_bond_step": {n: float(np.median(t)) for n, t in cpu.items()}}
if "fused" in scenes:
    O.switchToScene(scenes["fused"])
    res["fused_deferred_steps"] = next(e for e in O.engines if isinstance(e, AnisoBondSlip)).deferredCount
for n in [c[0] for c in cases[1:]]:
    for key, src in (("ratio", times), ("cpu_ratio", cpu)):
        rat = np.array(src[n]) / np.array(src["elastic"])
        res[f"{key}_{n}"] = {"median": float(np.median(rat)), "q25": float(np.percentile(rat, 25)), "q75": float(np.percentile(rat, 75)),
                             "min": float(rat.min()), "max": float(rat.max())}
if "fused" in scenes:  # fused against the default order, round by round
    for key, src in (("ratio", times), ("cpu_ratio", cpu)):
        rat = np.array(src["fused"]) / np.array(src["active"])
        res[f"{key}_fused_to_active"] = {"median": float(np.median(rat)), "q25": float(np.percentile(rat, 25)),
                                         "q75": float(np.percentile(rat, 75)), "min": float(rat.min()), "max": float(rat.max())}
print(json.dumps(res, indent=1))
if a.out:
    with open(a.out, "w") as f:
        json.dump(res, f, indent=1)
