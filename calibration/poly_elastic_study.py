"""Polycrystal elasticity study (issue 9 item 2): the model (crystal_dem.network, the exact
linear relaxation of the bonded packing, = YADE to 8e-6) against the continuum of the SAME
grains: the Voigt / Reuss / Hill averages of the grain set (its own texture) and the
full-field FFT solution of its Voronoi cells (crystal_dem.polycrystal.fft_stiffness), for
random orientation sets and for the texture-free set nearest each (polycrystal.untextured).

    OMP_NUM_THREADS=1 PYTHONPATH=python /usr/bin/python3 calibration/poly_elastic_study.py \
        [--n 1000] [--grains 50] [--seeds 1,2,3,4,5] [--sets random,untextured] [--rules dominant] [--fft 32]

Writes results/poly_elastic_study-<n>-<grains>.json after every case (an interrupted study keeps
what it had) and prints one line per case: errors against the population's Hill average.
Material ni_600C (calibration/params/ni_600C_imposed.json, single crystal only).
"""
import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from crystal_dem import network, polycrystal as pc, reference  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--material", default="ni_600C")
ap.add_argument("--n", type=int, default=1000)
ap.add_argument("--grains", type=int, default=50)
ap.add_argument("--seeds", default="1,2,3,4,5")
ap.add_argument("--sets", default="random,untextured")
ap.add_argument("--rules", default="dominant")
ap.add_argument("--fft", type=int, default=32, help="voxels per cell edge of the FFT reference (0: none)")
ap.add_argument("--no-network", action="store_true", help="continuum references only")
ap.add_argument("--single", action="store_true", help="also the bulk modulus of each packing as one crystal")
ap.add_argument("--out")
a = ap.parse_args()

params = json.load(open(os.path.join(ROOT, "calibration", "params", f"{a.material}_imposed.json")))
t = np.array(reference.elastic_target(a.material)) * 1e9
hill = pc.hill_average(*t)
out_path = a.out or os.path.join(ROOT, "results", f"poly_elastic_study-{a.n}-{a.grains}.json")
res = dict(material=a.material, n=a.n, grains=a.grains, hill=hill, cases=[], date=time.strftime("%Y-%m-%d"))
if os.path.exists(out_path):
    old = json.load(open(out_path))
    res["cases"] = old.get("cases", [])
done = {(c["seed"], c["set"], c.get("rule")) for c in res["cases"]}


def err(v, k):
    return 100 * (v / hill["hill"][k] - 1)


print(f"{a.material}: Hill K {hill['hill']['K']/1e9:.2f} G {hill['hill']['G']/1e9:.3f} E {hill['hill']['E']/1e9:.2f} GPa", flush=True)
for s in [int(x) for x in a.seeds.split(",")]:
    net = None if a.no_network else network.Network(a.n, s)
    if net is None:
        from crystal_dem import packing
        pos, radii, box = packing.random_packing(a.n, seed=s, radius=1e-3)
    else:
        pos, radii, box = net.pos, net.radii, net.box
    if a.single and net is not None and (s, "one crystal", None) not in done:
        C, _ = net.stiffness(params, None)
        iso = pc.isotropic_projection(C)
        res["cases"].append(dict(seed=s, set="one crystal", rule=None, K=iso["K"]))
        print(f"seed {s} one crystal: K {err(iso['K'], 'K'):+.2f} % (the packing's own calibration error)", flush=True)
        json.dump(res, open(out_path, "w"), indent=1)
    poly = pc.voronoi_grains(pos, box, n_grains=a.grains, seed=s, radii=radii)
    w = poly.grain_volumes()
    for kind in a.sets.split(","):
        t0 = time.time()
        if kind == "random":
            gq, uinfo = poly.grain_quats, None
        else:
            gq, uinfo = pc.untextured(poly.grain_quats, w)
        quats = gq[poly.grain]
        case = dict(seed=s, set=kind, texture_index=pc.texture_index(gq, w), untextured=uinfo,
                    spheres_per_grain=a.n / a.grains,
                    boundary_bond_fraction=None if net is None else float(np.mean(poly.grain[net.pairs[:, 0]] != poly.grain[net.pairs[:, 1]])))
        b = pc.continuum_bounds(gq, w, *t)
        case["continuum"] = {k: {q: v[q] for q in ("K", "G", "E", "anisotropy")} for k, v in b.items()}
        if a.fft:
            gid = pc.voxel_grains(poly.seeds, box, a.fft)
            vw = np.bincount(gid.ravel(), minlength=a.grains).astype(float)
            C, its = pc.fft_stiffness(gid, pc.grain_stiffnesses(gq, *t), tol=1e-6)
            iso = pc.isotropic_projection(C)
            case["fft"] = dict(voxels=a.fft, iterations=its, texture_index_voxel_weights=pc.texture_index(gq, vw),
                               **{q: iso[q] for q in ("K", "G", "E", "anisotropy")})
        for rule in ([] if net is None else a.rules.split(",")):
            if (s, kind, rule) in done:
                continue
            C, Ca = net.stiffness(params, quats, rule)
            iso = pc.isotropic_projection(C)
            c = dict(case, rule=rule, model={q: iso[q] for q in ("K", "G", "E", "anisotropy")}, C6x6=C.tolist())
            res["cases"].append(c)
            f = c.get("fft", {})
            print(f"seed {s} {kind:10s} tex {case['texture_index']:.3f} {rule:8s} model K {err(iso['K'],'K'):+.2f} % "
                  f"G {err(iso['G'],'G'):+.2f} % E {err(iso['E'],'E'):+.2f} % res {100*iso['anisotropy']:.2f} % | "
                  f"continuum Hill-of-set G {err(b['hill']['G'],'G'):+.2f} % res {100*b['hill']['anisotropy']:.2f} %"
                  + (f" | FFT G {err(f['G'],'G'):+.2f} % E {err(f['E'],'E'):+.2f} % res {100*f['anisotropy']:.2f} %" if f else "")
                  + f"  [{time.time()-t0:.0f} s]", flush=True)
            json.dump(res, open(out_path, "w"), indent=1)
        if net is None:
            res["cases"].append(case)
            f = case.get("fft", {})
            print(f"seed {s} {kind:10s} tex {case['texture_index']:.3f} continuum Hill-of-set G {err(b['hill']['G'],'G'):+.2f} % "
                  f"res {100*b['hill']['anisotropy']:.2f} %" + (f" | FFT G {err(f['G'],'G'):+.2f} % E {err(f['E'],'E'):+.2f} % "
                  f"res {100*f['anisotropy']:.2f} %" if f else "") + f"  [{time.time()-t0:.0f} s]", flush=True)
            json.dump(res, open(out_path, "w"), indent=1)
print(f"wrote {out_path}")
