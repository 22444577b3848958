# Creep sweeps (issue 10): a stress sweep at fixed T gives the Norton exponent n (log-log fit
# of the minimum creep rate against stress, with its standard error), a temperature sweep at
# fixed stress the apparent activation energy Q (fit of ln rate against 1/T). On a single
# crystal whose bonds all carry the same law every bond sees the applied stress, so the sweep
# must recover the law's own n = m p/(m+p) and Q (the analytic limit; tests/test_creep.py).
#   scripts/yade calibration/creep_sweep.py [--stresses 120,160,200] [--temperatures 848.15,873.15,898.15]
#        [--stress 160] [--T 873.15] [--cells 2] [--max-strain-increment 1.6e-4] [--max-strain 0.012]
#        [--out results/creep_sweep.json]
# Resumable: finished points are kept in the JSON and not run again.
import argparse
import json
import os
import sys

import numpy as np

from crystal_dem import creep, reference

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="creep_sweep.py")
ap.add_argument("--stresses", default="120,160,200", help="MPa, at --T")
ap.add_argument("--temperatures", default="848.15,873.15,898.15", help="K, at --stress")
ap.add_argument("--stress", type=float, default=160.0)
ap.add_argument("--T", type=float, default=873.15)
ap.add_argument("--cells", type=int, default=2)
ap.add_argument("--max-strain-increment", type=float, default=1.6e-4)
ap.add_argument("--max-strain", type=float, default=0.012)
ap.add_argument("--out", default=os.path.join(ROOT, "results", "creep_sweep.json"))
ap.add_argument("--calibrate-polycrystal", metavar="RUN.json",
                help="instead of the sweeps: from a polycrystal run of scripts/creep.py --grains (its JSON), the factor on "
                     "gamma0Dot that brings its minimum rate to --target-rate (default [creep.target_600C_160MPa]), written "
                     "to calibration/params/creep_polycrystal.json")
ap.add_argument("--target-rate", type=float, default=None)
args = ap.parse_args(argv)

if args.calibrate_polycrystal:
    # at steady state every bond creeps at (r/h)(s_ss/s0)^p with s_ss^(m+p) proportional to
    # gamma0Dot: all rates scale as gamma0Dot^(p/(m+p)) at an unchanged stress field, so one
    # measured run gives the factor in closed form (exact for bonds above their floor s0)
    import datetime
    run = json.load(open(args.calibrate_polycrystal))
    if not run.get("grains"):
        sys.exit("creep_sweep.py: --calibrate-polycrystal needs the JSON of a scripts/creep.py --grains run")
    ref = reference.load()["creep"]["target_600C_160MPa"]
    target = float(ref["min_creep_rate_per_s"]) if args.target_rate is None else args.target_rate
    law = run["law"]
    single = creep.default_law(T=law["T"], target_rate=args.target_rate)["gamma0Dot"]
    measured = run["min_rate_per_s"]
    factor = law["gamma0Dot"] / single * (target / measured) ** ((law["m"] + law["p"]) / law["p"])
    out = dict(gamma0_factor=factor, measured_min_rate_per_s=measured, target_min_rate_per_s=target,
               factor_of_the_run=law["gamma0Dot"] / single, run=os.path.relpath(os.path.abspath(args.calibrate_polycrystal), ROOT),
               spheres=run["spheres"], grains=run["grains"], seed=run["seed"], stress_MPa=run["stress_Pa"] / 1e6, mode=run["mode"],
               T_K=law["T"], date=datetime.date.today().isoformat(),
               note="in-sample: the factor is fitted to this run's minimum rate; the target rate is NOT certified data")
    path = os.path.join(ROOT, creep.POLY_CALIBRATION)
    json.dump(out, open(path, "w"), indent=1)
    print(f"polycrystal minimum rate {measured:.4e} 1/s against {target:.4e}: gamma0Dot factor {factor:.5g} "
          f"(the run had {out['factor_of_the_run']:.5g}); wrote {path}")
    sys.exit(0)

done = json.load(open(args.out)) if os.path.exists(args.out) else {}
points = done.get("points", {})


def point(sig, T):
    key = f"{sig:g}MPa_{T:g}K"
    if key not in points:
        law = creep.default_law(T=T)
        r = creep.run_creep(stress=sig * 1e6, law=law, cells=args.cells, mode="true", hours=1e12, max_strain=args.max_strain,
                            max_strain_increment=args.max_strain_increment, progress=lambda m: None)
        points[key] = dict(stress_MPa=sig, T_K=T, min_rate=r["min_rate_per_s"], closed_form=r["closed_form_min_rate_per_s"],
                           cycles=r["cycles"], wall_s=r["wall_s"])
        print(f"{key}: min rate {r['min_rate_per_s']:.5e} 1/s (closed form {r['closed_form_min_rate_per_s']:.5e}), "
              f"{r['cycles']} cycles, {r['wall_s']:.1f} s", flush=True)
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        json.dump(dict(done, points=points), open(args.out, "w"), indent=1)
    return points[key]["min_rate"]


def fit(x, y):
    """least-squares line y = a + b x; returns b and its standard error (None for 2 points)"""
    x, y = np.asarray(x), np.asarray(y)
    A = np.vstack([np.ones_like(x), x]).T
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    if len(x) > 2:
        s2 = float(np.sum((y - A @ coef) ** 2)) / (len(x) - 2)
        se = float(np.sqrt(s2 * np.linalg.inv(A.T @ A)[1, 1]))
    else:
        se = None
    return float(coef[1]), se


S = [float(v) for v in args.stresses.split(",")]
Ts = [float(v) for v in args.temperatures.split(",")]
rs = [point(s, args.T) for s in S]
rT = [point(args.stress, T) for T in Ts]
n, n_se = fit(np.log(S), np.log(rs))
b, b_se = fit(1.0 / np.array(Ts), np.log(rT))
law = creep.default_law()
res = dict(points=points, n=n, n_stderr=n_se, Q_J_per_mol=-b * creep.R_GAS, Q_stderr=None if b_se is None else b_se * creep.R_GAS,
           law_n=law["m"] * law["p"] / (law["m"] + law["p"]), law_Q=law["Q"])
json.dump(res, open(args.out, "w"), indent=1)
print(f"Norton n = {n:.4f} +- {n_se if n_se is not None else float('nan'):.2g} (law {res['law_n']:g}); "
      f"Q = {res['Q_J_per_mol'] / 1e3:.2f} +- {(res['Q_stderr'] or float('nan')) / 1e3:.2g} kJ/mol (law {law['Q'] / 1e3:g})")
print(f"wrote {args.out}")
