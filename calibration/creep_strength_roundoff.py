# Round-off spread of the default creep polycrystal's specimen strength (issue 10 audit,
# 2026-12-15): the quantity tests/test_creep.py::test_creep_script_default_specimen_is_the_polycrystal
# asserts (about 585 MPa, the stress at which the first bond would break, elastic estimate,
# crystal_dem.creep.run_creep) measured on the same physical scene with changes that only move
# round-off: the collider's Verlet margin (InsertionSortCollider.verletDist: it changes the order
# of the interactions in the container, hence the summation order of forces and stresses, and the
# Lanczos estimate of the time step), the bodies' order (the packing permuted, so every id
# changes) and, run in a second process with scripts/yade -j2, the OpenMP summation order.
#   scripts/yade [-j2] calibration/creep_strength_roundoff.py [--variants default,verlet0.05,...]
#        [--out results/creep_strength_roundoff_j1.json]
# Variants: default; verletX (verletDist = -X, i.e. X times the smallest radius; YADE's default
# is -0.5); permS (the packing's spheres in the order of numpy permutation seed S).
import argparse
import json
import os
import sys
import time

import numpy as np

from crystal_dem import creep, packing, reference
from crystal_dem import yadescene as ys

argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="creep_strength_roundoff.py")
ap.add_argument("--variants", default="default,verlet0.05,verlet0.2,verlet1,perm1,perm2")
ap.add_argument("--out", default=os.path.join(reference.REPO_ROOT, "results", "creep_strength_roundoff.json"))
args = ap.parse_args(argv)

P = creep.POLY_SPECIMEN
law = creep.default_law(polycrystal=True)
strength = creep.default_tensile_strength(polycrystal=True)
orig_engines, orig_packing = ys.engines, packing.random_packing
out = dict(specimen=P, bond_strength_Pa=strength, threads=int(os.environ.get("OMP_NUM_THREADS", "0") or 0), runs={})
try:
    from yade import O
    out["threads"] = O.numThreads
except Exception:
    pass
for v in args.variants.split(","):
    ys.engines, packing.random_packing = orig_engines, orig_packing
    if v.startswith("verlet"):
        margin = float(v[len("verlet"):])

        def engines(*a, _m=margin, **kw):
            e = orig_engines(*a, **kw)
            e[1].verletDist = -_m  # the collider is the second engine of ys.engines
            return e
        ys.engines = engines
    elif v.startswith("perm"):
        pseed = int(v[len("perm"):])

        def permuted(*a, _s=pseed, **kw):
            pos, radii, box = orig_packing(*a, **kw)
            p = np.random.default_rng(_s).permutation(len(pos))
            return pos[p], radii[p], box
        packing.random_packing = permuted
    elif v != "default":
        sys.exit(f"creep_strength_roundoff.py: unknown variant {v!r}")
    t0 = time.process_time()
    r = creep.run_creep(stress=160e6, law=law, mode="engineering", hours=0.5, max_strain_increment=6.4e-4,
                        tensile_strength=strength, grains=P["grains"], n=P["n"], seed=P["seed"], progress=lambda m: None)
    out["runs"][v] = dict(strength_Pa=r["tensile_strength_specimen_Pa"], dt_s=r["dt_final_s"], bonds=r["bonds"],
                          elastic_strain=r["elastic_strain"], cycles=r["cycles"], cpu_s=time.process_time() - t0)
    print(v, repr(r["tensile_strength_specimen_Pa"]), r["dt_final_s"], r["bonds"], flush=True)
ys.engines, packing.random_packing = orig_engines, orig_packing
s = np.array([x["strength_Pa"] for x in out["runs"].values()])
out["spread_rel"] = float((s.max() - s.min()) / s.mean())
out["max_dev_from_585MPa_rel"] = float(np.abs(s / 585e6 - 1).max())
print("spread", out["spread_rel"], "max |s/585 MPa - 1|", out["max_dev_from_585MPa_rel"], flush=True)
os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
json.dump(out, open(args.out, "w"), indent=1)
print("wrote", args.out)
