# Calibrate contact parameters (C11*, C12*, C44*, lambda_v) of the imposed formulation so
# that the relaxed DEM assembly reproduces a target (C11, C12, C44).
#   scripts/yade calibration/calibrate.py [--material ni_600C] [--n 1000] [--seeds 1,2,3]
# Method: predictor = correction * affine(C*, lambda_v) (crystal_dem.calibrate); invert it
# for the target (scipy), run the DEM on each seed, update the per-constant correction
# C_DEM / affine, repeat until the seed-averaged DEM constants are within --tol of the
# target. Writes calibration/params/<material>_imposed.json (read by scripts/elasticity.py).
import argparse
import json
import os
import sys
import time

import numpy as np

from crystal_dem import calibrate, packing, reference, rve

argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="calibrate.py")
ap.add_argument("--material", default="ni_600C")
ap.add_argument("--n", type=int, default=1000)
ap.add_argument("--seeds", default="1,2,3")
ap.add_argument("--tol", type=float, default=0.002, help="stop when every seed-averaged constant is this close")
ap.add_argument("--iters", type=int, default=6)
ap.add_argument("--relax-tol", type=float, default=1e-4)
ap.add_argument("--out", help="parameter file (default calibration/params/<material>_imposed.json)")
args = ap.parse_args(argv)

target = np.array(reference.elastic_target(args.material)) * 1e9
seeds = [int(s) for s in args.seeds.split(",")]
out = args.out or os.path.join(reference.REPO_ROOT, "calibration", "params", f"{args.material}_imposed.json")
corr = np.ones(3)
rho = None
history = []
t0 = time.time()
print(f"calibrating {args.material} target {np.round(target / 1e9, 1)} GPa on {args.n} spheres, seeds {seeds}")
for it in range(args.iters):
    if rho is None:  # rho = sum A L / V is a packing property: measure it on the first seed
        probe = rve.RVE(dict(C11=1e11, C12=0.0, C44=1e11), n=args.n, seed=seeds[0], log=lambda *a: None)
        rho = rve.ys.bond_density()
    cs, lam = calibrate.solve_imposed(target, rho, corr)
    params = dict(C11=float(cs[0]), C12=float(cs[1]), C44=float(cs[2]), lambdaV=float(lam), formulation="imposed")
    res = []
    for s in seeds:
        r = rve.RVE(params, n=args.n, seed=s, log=lambda *a: None)
        C, Ca, steps = r.stiffness(tol=args.relax_tol, progress=False)
        c = r.crystal_constants(C)
        res.append([c["C11"], c["C12"], c["C44"], c["noncubic"]])
    res = np.array(res)
    mean = res[:, :3].mean(axis=0)
    err = mean / target - 1
    pred = calibrate.affine_imposed(cs, rho, lam)
    history.append(dict(iteration=it, params=params, correction=corr.tolist(), dem_mean=mean.tolist(),
                        dem_seeds=res.tolist(), error=err.tolist()))
    print(f"iter {it}: C*=({cs[0]/1e9:.1f}, {cs[1]/1e9:.1f}, {cs[2]/1e9:.1f}) lambda_v={lam/1e9:.1f} GPa -> DEM "
          f"{np.round(mean/1e9, 2)} GPa, error {np.round(100*err, 2)} %, seed scatter "
          f"{np.round(100*res[:, :3].std(axis=0)/mean, 2)} %  ({time.time()-t0:.0f} s)")
    if np.abs(err).max() < args.tol:
        break
    corr = mean / pred
os.makedirs(os.path.dirname(out), exist_ok=True)
best = min(history, key=lambda h: np.abs(h["error"]).max())
doc = dict(best["params"], material=args.material, n=args.n, seeds=seeds, packing=packing.ALGORITHM, rho=rho,
           correction=best["correction"],
           dem_mean=best["dem_mean"], error=best["error"], history=history,
           note="written by calibration/calibrate.py; constants in Pa")
json.dump(doc, open(out, "w"), indent=1)
print(f"wrote {out}; max error {100*np.abs(best['error']).max():.2f} %")
