"""Tensile speed-against-error studies (issue 9 item 5): Rp0.2, Rp0.5 and Rm of the polycrystal
against the strain rate (quasi-static convergence) and over packing/grain seeds.

    /usr/bin/python3 calibration/tensile_study.py rate  --dstrains 3.2e-5,1.6e-5,8e-6,4e-6,2e-6 [--strain 0.008]
    /usr/bin/python3 calibration/tensile_study.py seeds --seeds 1,2,3,4,5 --dstrain 8e-6 [--strain 0.01]
    /usr/bin/python3 calibration/tensile_study.py hardening --json results/tensile.json   # large-strain run: who hardens
    /usr/bin/python3 calibration/tensile_study.py curves --jsons a.json,b.json --labels A,B --png fig.png   # overlay runs

'hardening' splits the true stress of a large-strain run into the bonds' Voce resolved
shear strength at their mean accumulated slip, tau(Gamma_mean), and the aggregate factor
M = sigma_true / tau(Gamma_mean): a rising M at saturated tau is hardening from the bond
network's geometry (no Considere maximum), not from the law.

Each case is one run of scripts/tensile.py (ni_rt by default, --n 500 spheres, --grains 50,
the 'dominant' grain-boundary rule, the parameter files' plastic parameters unless --tau0 etc.
are given, which are passed through). Runs are cached under results/tensile_study/ by their
arguments; the table goes to results/tensile_study-<mode>.json. The slowest rate is the
reference: the recommended rate is the fastest whose Rp0.2 (and Rm, with --strain large) lies
within 1 % of it.
"""
import argparse
import hashlib
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from crystal_dem.sweeps import run_tensile_cached  # noqa: E402
ap = argparse.ArgumentParser()
ap.add_argument("mode", choices=["rate", "seeds", "hardening", "curves"])
ap.add_argument("--jsons", help="curves: comma-separated scripts/tensile.py JSONs")
ap.add_argument("--labels", help="curves: comma-separated labels")
ap.add_argument("--png", help="curves: figure to write")
ap.add_argument("--json", help="hardening: a scripts/tensile.py JSON to analyse (no run)")
ap.add_argument("--material", default="ni_rt")
ap.add_argument("--n", type=int, default=500)
ap.add_argument("--grains", default="50")
ap.add_argument("--strain", type=float, default=0.008)
ap.add_argument("--dstrains", default="3.2e-5,1.6e-5,8e-6,4e-6,2e-6")
ap.add_argument("--dstrain", type=float, default=8e-6)
ap.add_argument("--seeds", default="1,2,3,4,5")
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--extra", default="", help="further scripts/tensile.py options, e.g. '--reform 0.1 --untextured'")
a = ap.parse_args()
CACHE = os.path.join(ROOT, "results", "tensile_study")
os.makedirs(CACHE, exist_ok=True)


def run(seed, dstrain):
    opts = ["--material", a.material, "--n", str(a.n), "--grains", a.grains, "--seed", str(seed), "--strain", str(a.strain),
            "--dstrain", f"{dstrain:g}", "--damping", "0.2", "--dstrain-late", "0"] + a.extra.split()  # the documented configuration
    # the key holds the plastic parameter file's content too: a recalibration must not reuse old runs
    pfile = os.path.join(ROOT, "calibration", "params", f"{a.material}_plastic.json")
    pkey = hashlib.sha1(open(pfile, "rb").read()).hexdigest()[:8] if os.path.exists(pfile) else ""
    # "+vol": since 2026-12-15 --reform keeps the volumetric term on (before, it turned it off), so
    # runs cached before must not be reused for the same options
    name = hashlib.sha1((" ".join(opts) + pkey + ("+vol" if "--reform" in opts and "--no-volumetric" not in opts else "")).encode()).hexdigest()[:12]
    out = os.path.join(CACHE, f"{a.material}-{name}.json")
    d = run_tensile_cached(opts, out, extra=["--no-plot"])
    return dict(seed=seed, dstrain=dstrain, rate=d["rate"], steps=d["steps"], wall_s=d["wall_s"], E=d["E"] / 1e9,
                Rp02=(d["Rp02"] or float("nan")) / 1e6, Rp05=(d["Rp05"] or float("nan")) / 1e6, Rm=d["Rm"] / 1e6,
                Rm_at_end=d["Rm_at_end"], uniform_elongation=d["uniform_elongation"], file=os.path.relpath(out, ROOT),
                grain_boundary_rule=d.get("grain_boundary_rule"), plastic=d["plastic"])


rows = []
if a.mode == "curves":
    # engineering curves, coordination and the aggregate factor M of several large-strain runs
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = a.jsons.split(",")
    labels = a.labels.split(",") if a.labels else files
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for f, lab in zip(files, labels):
        d = json.load(open(f))
        c = d["curve"]
        ln, = ax.plot(100 * np.array(c["e_eng"]), np.array(c["s_eng"]) / 1e6, label=f"{lab}: Rm {d['Rm'] / 1e6:.0f} MPa")
        ax.plot(100 * d["uniform_elongation"], d["Rm"] / 1e6, "^", color=ln.get_color())
        ax2.plot(100 * np.array(c["counts"]["e_eng"]), c["counts"]["coordination"], color=ln.get_color(), label=lab)
        rows.append(dict(file=f, label=lab, Rm=d["Rm"] / 1e6, uniform_elongation=d["uniform_elongation"]))
    ax.axhspan(0.95 * 750, 1.05 * 750, alpha=0.15, color="C3", label="BCR-661 Rm 750 +/- 5 %")
    ax.set_xlabel("engineering strain (%)")
    ax.set_ylabel("engineering stress (MPa)")
    ax.legend(fontsize=7)
    ax2.set_xlabel("engineering strain (%)")
    ax2.set_ylabel("bonded coordination number")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    print(f"wrote {a.png}")
    summary = {}
elif a.mode == "hardening":
    import math
    d = json.load(open(a.json))
    p, c, cur = d["plastic"], d["curve"]["counts"], d["curve"]
    t0, ts, h0 = p["tau0"], p.get("tauSat", p["tau0"]), p.get("h0", 0.0)

    def tau(g):
        if p.get("hardening") == "voce":
            return ts - (ts - t0) * math.exp(-h0 * g / (ts - t0))
        return t0 + h0 * g if p.get("hardening") == "linear" else t0
    e_all, s_all, se_all = np.array(cur["e_eng"]), np.array(cur["sigma_true"]), np.array(cur["s_eng"])
    print(f"{'e_eng':>7s} {'sigma_true':>10s} {'s_eng':>7s} {'Gamma_mean':>10s} {'tau MPa':>8s} {'M':>6s} {'re-formed':>9s} {'coord':>6s}"
          f" {'intact':>6s} {'new':>5s} {'released':>8s}")
    nb = c.get("new_bonds", [0] * len(c["e_eng"]))  # new-neighbour counts (JSONs of 2026-12-15 and later)
    rl = c.get("released", [0] * len(c["e_eng"]))
    for e, g, rf, co, ni, nn, nr in zip(c["e_eng"], c["gamma_mean"], c["reformed"], c["coordination"], c["intact"], nb, rl):
        st = float(np.interp(e, e_all, s_all))
        r = dict(e_eng=e, sigma_true=st / 1e6, s_eng=float(np.interp(e, e_all, se_all)) / 1e6, gamma_mean=g, tau=tau(g) / 1e6, M=st / tau(g),
                 reformed=rf, coordination=co, intact=ni, new_bonds=nn, released=nr)
        rows.append(r)
        print(f"{e:7.4f} {r['sigma_true']:10.1f} {r['s_eng']:7.1f} {g:10.4f} {r['tau']:8.1f} {r['M']:6.3f} {rf:9d} {co:6.2f}"
              f" {ni:6d} {nn:5d} {nr:8d}")
    summary = dict(Rm=d["Rm"] / 1e6, Rm_at_end=d["Rm_at_end"], uniform_elongation=d["uniform_elongation"])
elif a.mode == "rate":
    for ds in sorted((float(x) for x in a.dstrains.split(",")), reverse=True):
        rows.append(run(a.seed, ds))
    ref = min(rows, key=lambda r: r["dstrain"])
    print(f"\n{'dstrain':>9s} {'rate 1/s':>9s} {'steps':>7s} {'wall s':>7s} {'E GPa':>7s} {'Rp0.2':>7s} {'err %':>6s} "
          f"{'Rp0.5':>7s} {'err %':>6s} {'Rm':>7s} {'err %':>6s}")
    for r in rows:
        for k in ("Rp02", "Rp05", "Rm"):
            r[f"{k}_vs_slowest"] = r[k] / ref[k] - 1
        print(f"{r['dstrain']:9.2g} {r['rate']:9.3g} {r['steps']:7d} {r['wall_s']:7.0f} {r['E']:7.1f} {r['Rp02']:7.1f} "
              f"{100*r['Rp02_vs_slowest']:+6.2f} {r['Rp05']:7.1f} {100*r['Rp05_vs_slowest']:+6.2f} {r['Rm']:7.1f} "
              f"{100*r['Rm_vs_slowest']:+6.2f}" + (" (Rm at end)" if r["Rm_at_end"] else ""))
    ok = [r for r in rows if all(abs(r[f"{k}_vs_slowest"]) <= 0.01 for k in ("Rp02", "Rp05", "Rm"))]
    best = max(ok, key=lambda r: r["dstrain"])
    print(f"fastest within 1 % of the slowest ({ref['dstrain']:g}): dstrain {best['dstrain']:g}")
    summary = dict(recommended_dstrain=best["dstrain"], reference_dstrain=ref["dstrain"])
else:
    for s in (int(x) for x in a.seeds.split(",")):
        rows.append(run(s, a.dstrain))
    summary = {}
    for k in ("E", "Rp02", "Rp05", "Rm"):
        v = np.array([r[k] for r in rows])
        summary[k] = dict(mean=float(np.mean(v)), sd=float(np.std(v, ddof=1)) if len(v) > 1 else 0.0,
                          min=float(v.min()), max=float(v.max()))
    for r in rows:
        print(f"seed {r['seed']}: E {r['E']:.1f} GPa  Rp0.2 {r['Rp02']:.1f}  Rp0.5 {r['Rp05']:.1f}  Rm {r['Rm']:.1f} MPa  "
              f"({r['steps']} steps, {r['wall_s']:.0f} s)")
    for k, v in summary.items():
        print(f"{k}: mean {v['mean']:.1f}, sd {v['sd']:.2f} ({100*v['sd']/v['mean']:.2f} %), range {v['min']:.1f}-{v['max']:.1f}")
out = os.path.join(ROOT, "results", f"tensile_study-{a.mode}.json" if a.mode != "hardening" else
                   f"tensile_study-hardening-{os.path.splitext(os.path.basename(a.json))[0]}.json")
json.dump(dict(args=vars(a), rows=rows, summary=summary, date=time.strftime("%Y-%m-%d %H:%M")), open(out, "w"), indent=1)
print(f"wrote {os.path.relpath(out, ROOT)}")
