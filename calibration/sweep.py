#!/usr/bin/python3
"""Sweeps of contact parameters -> assembly constants, run as DEM virtual tests.

    /usr/bin/python3 calibration/sweep.py map --formulation imposed|emergent [--n 500] [--workers 2]
    /usr/bin/python3 calibration/sweep.py size [--sizes 500,1000,2000,4000] [--seeds 1,2,3]
    /usr/bin/python3 calibration/sweep.py tol  [--tols 1e-2,3e-3,1e-3,1e-4,1e-5]
    /usr/bin/python3 calibration/sweep.py relax [--relax 0,10,100,1000]   (fixed relaxation budget)
    /usr/bin/python3 calibration/sweep.py plot

Each point is one `scripts/yade scripts/elasticity.py` run with its own JSON output under
results/sweep/<sweep>/; a point whose output exists is not run again, so an interrupted
sweep resumes where it stopped. Points run through a concurrent.futures executor: a local
process pool by default, or a Dask distributed cluster with --dask tcp://scheduler:8786
(dask.distributed's Client is itself a concurrent.futures executor).
"""
import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from crystal_dem import calibrate  # noqa: E402
from crystal_dem.sweeps import execute, key  # noqa: E402,F401

RESULTS = os.environ.get("CRYSTAL_DEM_SWEEP_DIR", os.path.join(ROOT, "results", "sweep"))


def map_jobs(formulation, n, tol):
    """Parameter points covering the accessible region of a formulation."""
    pts = []
    if formulation == "imposed":
        for zs in (0.5, 1.0, 2.0, 4.0, 8.0):        # contact-level Zener ratio
            for nu in (-0.2, 0.0, 0.2, 0.35):         # contact-level C12*/C11*
                C11 = 100e9
                C12 = nu * C11
                C44 = zs * (C11 - C12) / 2
                pts.append(dict(C11=C11, C12=C12, C44=C44, formulation="imposed"))
    else:
        for an in (0.2, 1.0, 5.0):
            for as_ in (0.2, 1.0, 5.0):
                for ks in (0.3, 1.0):
                    pts.append(dict(C11=100e9, C12=0.0, C44=ks * 100e9, aspectN=an, aspectS=as_, formulation="emergent"))
    return [dict(params=p, n=n, seed=1, tol=tol, material="ni_600C",
                 out=os.path.join(RESULTS, f"map_{formulation}", key([p, n, tol]) + ".json")) for p in pts]


def cmd_map(a):
    res = execute(map_jobs(a.formulation, a.n, a.tol), a.workers, a.dask)
    summary = []
    for r in res:
        pred = calibrate.affine_general(r["params"], r["rho"])
        summary.append(dict(params=r["params"], dem=r["result"], affine_dem=r["affine"], affine_pred=pred.tolist(),
                            wall_s=r["wall_s"]))
    json.dump(summary, open(os.path.join(RESULTS, f"map_{a.formulation}.json"), "w"), indent=1)
    print(f"wrote {os.path.join(RESULTS, f'map_{a.formulation}.json')}")


def sweep_params(a):
    """Contact parameters of a size/tol/relax sweep: --params FILE, else the calibrated file."""
    path = a.params or os.path.join(ROOT, "calibration", "params", f"{a.material}_imposed.json")
    p = json.load(open(path))
    keys = ("C11", "C12", "C44", "lambdaV", "formulation", "aspectN", "aspectS", "bendingFactor", "twistingFactor")
    return {k: p[k] for k in keys if k in p}


def cmd_size(a):
    p = sweep_params(a)
    jobs = [dict(params=p, n=n, seed=s, tol=a.tol, material=a.material,
                 out=os.path.join(RESULTS, "size", f"{a.material}_n{n}_s{s}_{key([p, a.tol])}.json"))
            for n in [int(x) for x in a.sizes.split(",")] for s in [int(x) for x in a.seeds.split(",")]]
    res = execute(jobs, a.workers, a.dask)
    json.dump([dict(n=r["n"], seed=r["seed"], result=r["result"], target=r["target"], wall_s=r.get("run_s", r["wall_s"]),
                    setup_s=r["setup_s"], steps=r["steps"]) for r in res],
              open(os.path.join(RESULTS, f"size_{a.material}{a.tag}.json"), "w"), indent=1)


def cmd_tol(a):
    p = sweep_params(a)
    jobs = [dict(params=p, n=a.n, seed=1, tol=t, material=a.material,
                 out=os.path.join(RESULTS, "tol", f"{a.material}_n{a.n}_t{t}_{key(p)}.json"))
            for t in [float(x) for x in a.tols.split(",")]]
    res = execute(jobs, a.workers, a.dask)
    json.dump([dict(tol=r["tol"], result=r["result"], target=r["target"], wall_s=r.get("run_s", r["wall_s"]), steps=r["steps"],
                    setup_s=r["setup_s"]) for r in res],
              open(os.path.join(RESULTS, f"tol_{a.material}.json"), "w"), indent=1)


def cmd_relax(a):
    p = sweep_params(a)
    jobs = [dict(params=p, n=a.n, seed=1, tol=1e-4, material=a.material, relax_steps=k,
                 out=os.path.join(RESULTS, "relax", f"{a.material}_n{a.n}_r{k}_{key(p)}.json"))
            for k in [int(x) for x in a.relax.split(",")]]
    res = execute(jobs, a.workers, a.dask)
    json.dump([dict(relax_steps=j["relax_steps"], result=r["result"], target=r["target"], wall_s=r.get("run_s", r["wall_s"]),
                    steps=r["steps"]) for j, r in zip(jobs, res)],
              open(os.path.join(RESULTS, f"relax_{a.material}.json"), "w"), indent=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["map", "size", "tol", "relax"])
    ap.add_argument("--relax", default="0,5,10,20,50,100,200,400,1000")
    ap.add_argument("--formulation", default="imposed", choices=["imposed", "emergent"])
    ap.add_argument("--material", default="ni_600C")
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--sizes", default="250,500,1000,2000,4000")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--tols", default="1e-1,1e-2,1e-3,1e-4,1e-5")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--params", help="parameter JSON for size/tol/relax (default: the calibrated imposed file)")
    ap.add_argument("--tag", default="", help="suffix of the summary file (e.g. _emergent)")
    ap.add_argument("--dask", help="address of a Dask scheduler; default: local process pool")
    a = ap.parse_args()
    os.makedirs(RESULTS, exist_ok=True)
    {"map": cmd_map, "size": cmd_size, "tol": cmd_tol, "relax": cmd_relax}[a.what](a)


if __name__ == "__main__":
    main()
