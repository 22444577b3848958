# Creep sweeps (issue 10): a stress sweep at fixed T gives the Norton exponent n (log-log fit
# of the minimum creep rate against stress, with its standard error), a temperature sweep at
# fixed stress the apparent activation energy Q (fit of ln rate against 1/T). On a single
# crystal whose bonds all carry the same law every bond sees the applied stress, so the sweep
# must recover the law's own n = m p/(m+p) and Q (the analytic limit; tests/test_creep.py).
#   scripts/yade calibration/creep_sweep.py [--stresses 120,160,200] [--temperatures 848.15,873.15,898.15]
#        [--stress 160] [--T 873.15] [--cells 2] [--max-strain-increment 1.6e-4] [--max-strain 0.012]
#        [--out results/creep_sweep.json]
#   polycrystal (as scripts/creep.py --grains, its calibrated rate constant and bond strength):
#   scripts/yade calibration/creep_sweep.py --grains 30 --n 500 --stresses 130,145,160,180 --temperatures ""
#        --max-strain 0.01 --max-strain-increment 1.6e-4 --out results/creep_sweep_poly.json
# Resumable and parallel: finished points are kept in the JSON and not run again; each point is
# merged into the file as it finishes, so two processes with different --stresses can share it
# (--fit-only then fits all the points in the file).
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
ap.add_argument("--grains", type=int, default=None, help="polycrystal of --n spheres in this many Voronoi grains")
ap.add_argument("--n", type=int, default=500)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--tensile-strength", type=float, default=None,
                help="bond tensile strength [MPa] (default: crystal_dem.creep.default_tensile_strength of the specimen)")
ap.add_argument("--fit-only", action="store_true", help="fit the points already in --out at --stresses / --temperatures")
ap.add_argument("--plot", default=None, help="PNG of the stress sweep (rate against stress, log-log, with the fit; and the curves)")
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
               grain_boundary_rule=run.get("grain_boundary_rule", "series"), bonds_broken=run.get("bonds_broken"),
               T_K=law["T"], date=datetime.date.today().isoformat(),
               note="in-sample: the factor is fitted to this run's minimum rate; the target rate is NOT certified data")
    path = os.path.join(ROOT, creep.POLY_CALIBRATION)
    cal = json.load(open(path)) if os.path.exists(path) else {}  # keep the other entries (the bond strength)
    cal.update(out)
    json.dump(cal, open(path, "w"), indent=1)
    print(f"polycrystal minimum rate {measured:.4e} 1/s against {target:.4e}: gamma0Dot factor {factor:.5g} "
          f"(the run had {out['factor_of_the_run']:.5g}); wrote {path}")
    sys.exit(0)

poly = args.grains is not None


def load_points():
    return json.load(open(args.out)).get("points", {}) if os.path.exists(args.out) else {}


points = load_points()


def steadiness(r):
    """relative change of the creep rate between the last two tenths of the run's time: how far
    the last rate still is from the steady state (under a constant true stress the rate falls
    monotonically to it)"""
    t, e = (np.asarray(v, float) for v in r["curve"])
    tg = np.linspace(0.8 * t[-1], t[-1], 3)
    eg = np.interp(tg, t, e)
    r1, r2 = (eg[1] - eg[0]) / (tg[1] - tg[0]), (eg[2] - eg[1]) / (tg[2] - tg[1])
    return float(r2 / r1 - 1)


def point(sig, T):
    global points
    key = f"{sig:g}MPa_{T:g}K"
    if key not in points:
        if args.fit_only:
            sys.exit(f"creep_sweep.py --fit-only: no point {key} in {args.out}")
        law = creep.default_law(T=T, polycrystal=poly)
        kw = dict(grains=args.grains, n=args.n, seed=args.seed) if poly else dict(cells=args.cells)
        if args.tensile_strength is not None:
            kw["tensile_strength"] = args.tensile_strength * 1e6
        elif poly:
            kw["tensile_strength"] = creep.default_tensile_strength(polycrystal=True)
        r = creep.run_creep(stress=sig * 1e6, law=law, mode="true", hours=1e12, max_strain=args.max_strain,
                            max_strain_increment=args.max_strain_increment, progress=lambda m: None, **kw)
        points = load_points()  # another process may have added points meanwhile
        points[key] = dict(stress_MPa=sig, T_K=T, min_rate=r["min_rate_per_s"], closed_form=r["closed_form_min_rate_per_s"],
                           cycles=r["cycles"], wall_s=r["wall_s"], steadiness=steadiness(r), bonds=r["bonds"],
                           bonds_broken=r.get("bonds_broken"), final_strain=r["final_strain"],
                           min_rate_time_s=r["min_rate_time_s"], end_of_primary_s=r["end_of_primary_s"],
                           inelastic_min_rate=r["inelastic"]["min_rate_per_s"], servo_error_max=r["servo_error_max"],
                           specimen="polycrystal" if poly else "single crystal", first_break_s=r.get("first_break_s"),
                           tensile_strength_Pa=kw.get("tensile_strength", 270e6),
                           curve=[r["curve"][0][::2], r["curve"][1][::2]] if poly else None,
                           **(dict(grains=args.grains, n=args.n, seed=args.seed) if poly else dict(cells=args.cells)))
        cf = r["closed_form_min_rate_per_s"]
        print(f"{key}: min rate {r['min_rate_per_s']:.5e} 1/s" + (f" (closed form {cf:.5e})" if cf else "") +
              f", rate change over the last tenth {points[key]['steadiness']:+.2e}, {r['cycles']} cycles, {r['wall_s']:.1f} s",
              flush=True)
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        json.dump(dict(points=points), open(args.out, "w"), indent=1)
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


S = [float(v) for v in args.stresses.split(",") if v.strip()]
Ts = [float(v) for v in args.temperatures.split(",") if v.strip()]
rs = [point(s, args.T) for s in S]
rT = [point(args.stress, T) for T in Ts]
law = creep.default_law(polycrystal=poly)
res = dict(points=load_points(), law_n=law["m"] * law["p"] / (law["m"] + law["p"]), law_Q=law["Q"], specimen="polycrystal" if poly else "single crystal")
n = n_se = Q = Q_se = None
if len(S) >= 2:
    n, n_se = fit(np.log(S), np.log(rs))
    # a rate still falling by `steadiness` over the last tenth sits above its steady value by
    # about that much: its effect on n, from the spread of the points' steadiness
    st = np.array([res["points"][f"{s:g}MPa_{args.T:g}K"]["steadiness"] for s in S])
    n_lo, _ = fit(np.log(S), np.log(rs) + st)
    res.update(n=n, n_stderr=n_se, n_steadiness_shift=float(n_lo - n), stresses_MPa=S, rates=rs)
if len(Ts) >= 2:
    b, b_se = fit(1.0 / np.array(Ts), np.log(rT))
    Q, Q_se = -b * creep.R_GAS, None if b_se is None else b_se * creep.R_GAS
    res.update(Q_J_per_mol=Q, Q_stderr=Q_se, temperatures_K=Ts, rates_T=rT)
json.dump(res, open(args.out, "w"), indent=1)
if args.plot and n is not None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ss = np.array(S)
    a1.loglog(ss, rs, "ko", label="minimum creep rate")
    a, _ = np.polyfit(np.log(ss), np.log(rs), 1)
    xs = np.linspace(ss.min() * 0.95, ss.max() * 1.05, 50)
    c = np.mean(np.log(rs) - n * np.log(ss))
    a1.loglog(xs, np.exp(c) * xs ** n, "b-", label=f"fit: n = {n:.3f} +- {n_se or float('nan'):.1g} (standard error)")
    a1.loglog(xs, np.exp(np.mean(np.log(rs) - 5 * np.log(ss))) * xs ** 5, "r--", label="n = 5 ([creep.norton])")
    # other points of the file at this temperature: not in the fit (held out), drawn apart
    ho = [(p["stress_MPa"], p["min_rate"]) for p in res["points"].values() if p["T_K"] == args.T and p["stress_MPa"] not in S]
    if ho:
        hs, hr = zip(*ho)
        a1.loglog(hs, hr, "gs", mfc="none", ms=9, label="held out (not in the fit)")
        xs = np.linspace(ss.min() * 0.95, max(ss.max(), max(hs)) * 1.05, 50)
        a1.loglog(xs, np.exp(c) * xs ** n, "b:", lw=1)
    a1.set_xlabel("true stress [MPa]")
    a1.set_ylabel("minimum creep rate [1/s]")
    a1.legend()
    a1.set_title(f"{res['specimen']}, {args.T - 273.15:.0f} C")
    for s_ in S:
        pt = res["points"][f"{s_:g}MPa_{args.T:g}K"]
        if pt.get("curve"):
            a2.plot(np.array(pt["curve"][0]) / 3600, np.array(pt["curve"][1]) * 100, label=f"{s_:g} MPa")
    a2.set_xlabel("time [h]")
    a2.set_ylabel("creep strain [%]")
    a2.legend()
    fig.tight_layout()
    fig.savefig(args.plot, dpi=110)
    print(f"wrote {args.plot}")
if n is not None:
    print(f"Norton n = {n:.4f} +- {n_se if n_se is not None else float('nan'):.2g} (standard error of the fit; rates not quite "
          f"steady shift it by {res['n_steadiness_shift']:+.2g}) (law {res['law_n']:g})")
if Q is not None:
    print(f"Q = {Q / 1e3:.2f} +- {(Q_se or float('nan')) / 1e3:.2g} kJ/mol (law {law['Q'] / 1e3:g})")
print(f"wrote {args.out}")
