"""Why the 2000-sphere, 50-grain RVE of seed 1 misses issue 9's K bar (within 1 % of the crystal's
bulk modulus), and whether the packing's own single-crystal calibration closes it.

    OMP_NUM_THREADS=1 PYTHONPATH=python /usr/bin/python3 calibration/tensile_bulk_seed.py --n 2000 --seed 1 --grains 50

Exact linear relaxation (crystal_dem.network, equal to the YADE relaxation to 8e-6), rule
dominant, the 50 Voronoi grains of the seed with the texture removed (polycrystal.untextured,
the recipe of docs/validation.md), parameters calibration/params/<material>_imposed.json.

The split (docs/validation.md, "Single RVEs at 2000 spheres"): the polycrystal's K error =
the packing's own single-crystal K error (the contact constants were calibrated on 1000-sphere
packings, seeds 1 and 2) + what the grain boundaries take off. The volumetric term adds to the
bulk modulus only (lambda_v (tr dF)^2: no orientation in it, no shear), so the single-crystal
part can be removed by calibrating lambda_v on the single crystal OF THIS PACKING (still a
single-crystal calibration, as the bar asks): K(lambda_v) of the one crystal at two values,
the secant to the target K, then the polycrystal at that lambda_v. Each solve of 2000 spheres
is 2-6 min of one core. Writes results/tensile_bulk_seed-<n>-<seed>.json.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from crystal_dem import network, reference  # noqa: E402
from crystal_dem import polycrystal as pc  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--material", default="ni_600C")
ap.add_argument("--n", type=int, default=2000)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--grains", type=int, default=50)
ap.add_argument("--skip-poly-before", action="store_true", help="do not re-solve the polycrystal at the file's lambda_v")
a = ap.parse_args()
params = json.load(open(os.path.join(ROOT, "calibration", "params", f"{a.material}_imposed.json")))
t = np.array(reference.elastic_target(a.material)) * 1e9
hill = pc.hill_average(*t)["hill"]
net = network.Network(a.n, a.seed)
poly = pc.voronoi_grains(net.pos, net.box, n_grains=a.grains, seed=a.seed, radii=net.radii)
gq, _ = pc.untextured(poly.grain_quats, poly.grain_volumes())
quats = gq[poly.grain]
lam0 = params["lambdaV"]
out = dict(material=a.material, n=a.n, seed=a.seed, grains=a.grains, lambdaV_file=lam0, hill=hill, solves=[],
           date=time.strftime("%Y-%m-%d %H:%M"))
path = os.path.join(ROOT, "results", f"tensile_bulk_seed-{a.n}-{a.seed}.json")
os.makedirs(os.path.dirname(path), exist_ok=True)


def solve(lam, poly_set):
    t0 = time.time()
    C, _ = net.stiffness(dict(params, lambdaV=lam), quats if poly_set else None, "dominant")
    iso = pc.isotropic_projection(C)
    r = dict(lambdaV=lam, what="polycrystal (untextured)" if poly_set else "one crystal",
             **{k: float(iso[k]) for k in ("K", "G", "E", "anisotropy")},
             K_err=float(iso["K"] / hill["K"] - 1), G_err=float(iso["G"] / hill["G"] - 1),
             E_err=float(iso["E"] / hill["E"] - 1), seconds=time.time() - t0)
    out["solves"].append(r)
    json.dump(out, open(path, "w"), indent=1)
    print(f"  lambda_v {lam / 1e9:8.3f} GPa  {r['what']:26s} K {100 * r['K_err']:+.2f} %"
          + (f"  G {100 * r['G_err']:+.2f} %  E {100 * r['E_err']:+.2f} %  residual {100 * r['anisotropy']:.2f} %" if poly_set else "")
          + f"  [{r['seconds']:.0f} s]", flush=True)
    return r


print(f"{a.material}: Hill K {hill['K'] / 1e9:.2f} G {hill['G'] / 1e9:.2f} E {hill['E'] / 1e9:.2f} GPa; {a.n} spheres seed {a.seed}, "
      f"{a.grains} grains, lambda_v of the file {lam0 / 1e9:.3f} GPa", flush=True)
s0 = solve(lam0, False)
s1 = solve(1.2 * lam0, False)
lam_star = lam0 + (hill["K"] - s0["K"]) * (0.2 * lam0) / (s1["K"] - s0["K"])
out["lambdaV_packing"] = lam_star
print(f"  secant: lambda_v {lam_star / 1e9:.3f} GPa makes this packing's single crystal K exact "
      f"(dK/dlambda_v {(s1['K'] - s0['K']) / (0.2 * lam0):.4f})", flush=True)
if not a.skip_poly_before:
    p0 = solve(lam0, True)
p1 = solve(lam_star, True)
s2 = solve(lam_star, False)
print(f"wrote {os.path.relpath(path, ROOT)}")
