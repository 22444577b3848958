# Benchmark (prints figures; not a pass/fail test): cost per bond-step of our anisotropic
# bond law, both formulations, against YADE's own Law2_ScGeom6D_CohFrictPhys_CohesionMoment
# on the same bonded packing, measured in the same run.
#   scripts/yade [-j1|-j2] scripts/bench_law.py [--n 10000] [--steps 300] [--repeat 3]
# Times reported: the InteractionLoop (geometry + physics dispatch + law; the geometry part
# is identical for both laws) and the whole step, per bond per step, best of --repeat runs.
import argparse
import json
import os
import sys
import time

import numpy as np
from yade import (O, utils, CohFrictMat, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                  Law2_ScGeom6D_CohFrictPhys_CohesionMoment, InteractionLoop, ForceResetter,
                  InsertionSortCollider, Bo1_Sphere_Aabb, Ig2_Sphere_Sphere_ScGeom6D, NewtonIntegrator)

from crystal_dem import packing, reference
from crystal_dem import yadescene as ys

argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=10000)
ap.add_argument("--steps", type=int, default=300)
ap.add_argument("--repeat", type=int, default=3)
ap.add_argument("--out", default=os.path.join(reference.REPO_ROOT, "results", "bench_law.json"))
args = ap.parse_args(argv)

t0 = time.time()
pos, radii, box = packing.random_packing(args.n, seed=11)
print(f"packing of {args.n} spheres: {time.time() - t0:.1f} s (cached after the first run)")
GAP = 1.05


def scene(kind):
    O.reset()
    O.periodic = True
    O.cell.setBox(box, box, box)
    if kind == "cohfrict":
        mat = O.materials.append(CohFrictMat(young=200e9, poisson=0.3, density=8400, isCohesive=True,
                                             normalCohesion=1e12, shearCohesion=1e12, momentRotationLaw=True,
                                             alphaKr=0.25, alphaKtw=0.5))
        O.engines = [ForceResetter(),
                     InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=GAP)]),
                     InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=GAP)],
                                     [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, label="cip2")],
                                     [Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
                     NewtonIntegrator(damping=0.0)]
    else:
        mat = O.materials.append(ys.material(46e9, 0, 141e9, formulation=kind, aspectN=2.0, aspectS=0.5))
        O.engines = ys.engines(detection=GAP)
    for p, r in zip(pos, radii):
        O.bodies.append(utils.sphere(tuple(p), r, material=mat))
    O.dt = 1e-12
    if kind != "cohfrict":
        ys.bond_now()
    else:
        O.step()
    nb = sum(1 for i in O.interactions if i.isReal)
    O.dt = 1e-9  # small enough for both (checked by the guard for ours)
    # perturb so that forces are non-trivial
    rng = np.random.default_rng(0)
    for b in O.bodies:
        b.state.vel = tuple(1e-3 * rng.normal(size=3))
    O.run(20, True)  # warm-up
    return nb


def timed(kind):
    best_loop = best_step = np.inf
    nb = scene(kind)
    loop = next(e for e in O.engines if isinstance(e, InteractionLoop))
    for _ in range(args.repeat):
        O.timingEnabled = True
        loop.execTime = 0
        t = time.perf_counter()
        O.run(args.steps, True)
        wall = time.perf_counter() - t
        O.timingEnabled = False
        best_loop = min(best_loop, loop.execTime * 1e-9 / args.steps)
        best_step = min(best_step, wall / args.steps)
    return nb, best_loop, best_step


res = {}
for kind in ("cohfrict", "imposed", "emergent"):
    nb, tl, ts = timed(kind)
    res[kind] = dict(bonds=nb, loop_ns_per_bond=1e9 * tl / nb, step_ns_per_bond=1e9 * ts / nb, step_ms=1e3 * ts)
    print(f"{kind:9s} bonds {nb:7d}  InteractionLoop {1e9*tl/nb:7.1f} ns/bond-step  whole step {1e3*ts:7.2f} ms "
          f"({1e9*ts/nb:6.1f} ns/bond-step)")
base = res["cohfrict"]
for kind in ("imposed", "emergent"):
    r = res[kind]
    r["loop_ratio"] = r["loop_ns_per_bond"] / base["loop_ns_per_bond"]
    r["step_ratio"] = r["step_ns_per_bond"] / base["step_ns_per_bond"]
    print(f"{kind:9s} / CohFrict: InteractionLoop x{r['loop_ratio']:.2f}, whole step x{r['step_ratio']:.2f}  (goal <= 1.3)")
res["threads"] = int(os.environ.get("OMP_NUM_THREADS", "0") or 0)
os.makedirs(os.path.dirname(args.out), exist_ok=True)
json.dump(res, open(args.out, "w"), indent=1)
