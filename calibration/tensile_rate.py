"""Quasi-static convergence of the tensile test at large strain, cheaply (issue 9 item 5):
strain per step (dstrain) x NewtonIntegrator local damping, on the 600 C polycrystal to 20 %
(the range of its first maximum; docs/validation.md "The tensile test at a converged rate").

    nice -n 10 /usr/bin/python3 calibration/tensile_rate.py run --cases 1.6e-5:0.8,8e-6:0.8 [--jobs 2]
    /usr/bin/python3 calibration/tensile_rate.py table [--png docs/figures/tensile_rate_damping.png]

Every run is scripts/tensile.py on 500 spheres, 50 Voronoi grains (seed 1, in-sample), ni_600C,
tau0/h0 of the parameter file, tauSat --tauSat (311), re-forming 0.1 with the volumetric term,
rule dominant, new neighbours off, the Gershgorin time step 0.5 x critical (the configuration of
the sixth session's rate study, so the numbers compare). The guard's critical step includes the
damping (dt ~ 1/sqrt(1 + damping)), so at one dstrain per step a larger damping is a faster
physical rate: the cost of a run is its number of steps, ln(1 + strain) / dstrain, whatever the
damping, and that is what the table compares. Runs are cached in results/rate/.

Why damping should help: the rate error is the network not having relaxed between increments
(elastic waves and the slip transients of the bonds ringing on); non-viscous local damping
removes a fixed fraction of the fluctuating motion's energy per cycle, so the transients die in
fewer steps. It has no effect on a static equilibrium (it only acts on moving particles), so the
slow limit must not depend on it: checked by Richardson extrapolation at two dampings.

'table' prints, per run: Rp0.2, Rp0.5, the engineering stress at 10/15/20 %, the first
(Considere) maximum theta = sigma (calibration/tensile_considere.py, half window 0.025 of true
strain) and the largest engineering stress to 20 %, steps and CPU, and the errors against the
slow limit (Richardson through the three slowest rates of the reference damping; --limit-from).
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
sys.path.insert(0, os.path.join(ROOT, "calibration"))
from crystal_dem.sweeps import run_tensile_cached  # noqa: E402
from tensile_considere import considere_point  # noqa: E402

CACHE = os.path.join(ROOT, "results", "rate")
QUANTITIES = ("Rp02", "Rp05", "s10", "s15", "s20", "first_max", "largest")
CRITERION = ("Rp02", "Rp05", "s10", "s15", "first_max", "largest")
LABELS = dict(Rp02="Rp0.2", Rp05="Rp0.5", s10="s at 10 %", s15="s at 15 %", s20="s at 20 %",
              first_max="first max (theta = sigma)", largest="largest to end")


# The sixth session's runs of the same RVE (seed 1, ni_600C, tauSat 311, damping 0.2, Gershgorin step;
# docs/validation.md "tauSat on the mean of two seeds ..." item 3): their JSONs were not kept
# (results/ is not committed), so their printed figures stand in for them (CPU with two threads).
DOCUMENTED = [
    dict(damping=0.2, dstrain=8e-6, Rp02=207.7, Rp05=228.7, s10=485.1, s15=491.7, s20=482.5, first_max=498.9,
         first_max_at=0.129, largest=502.5, largest_at=0.127, steps=22791, cpu_s=146.0, wall_s=271.0, dt=2.8618e-08,
         rate=8e-6 / 2.8618e-08, file="docs/validation.md (sixth session, -j2)"),
    dict(damping=0.2, dstrain=4e-6, Rp02=205.5, Rp05=227.3, s10=483.4, s15=482.4, s20=459.9, first_max=491.2,
         first_max_at=0.128, largest=494.9, largest_at=0.135, steps=45581, cpu_s=268.0, wall_s=417.0, dt=2.8618e-08,
         rate=4e-6 / 2.8618e-08, file="docs/validation.md (sixth session, -j2)"),
]


def options(a, dstrain, damping, seed=None, tauSat=None, strain=None):
    return ["--material", a.material, "--grains", "50", "--n", "500", "--seed", str(seed or a.seed), "--reform", "0.1",
            "--tauSat", f"{tauSat or a.tauSat:g}", "--strain", f"{strain or a.strain:g}", "--dstrain", f"{dstrain:g}",
            "--damping", f"{damping:g}", "--dstrain-late", "0", "--dt-estimate", a.dt_estimate, "--no-plot"]


def out_path(a, dstrain, damping, seed=None, tauSat=None, strain=None):
    tag = (f"{a.material}_ts{tauSat or a.tauSat:g}_s{seed or a.seed}_d{dstrain:g}_g{damping:g}_e{strain or a.strain:g}"
           + ("" if a.dt_estimate == "gershgorin" else f"_{a.dt_estimate}"))
    return os.path.join(CACHE, tag + ".json")


def parse_cases(s):
    out = []
    for c in s.split(","):
        d, g = c.split(":")
        out.append((float(d), float(g)))
    return out


def measures(d, half_width=0.025):
    """The table's numbers of one run (MPa; strains engineering)."""
    c = d["curve"]
    e = np.array(c["e_eng"])
    s = np.array(c["s_eng"]) / 1e6
    eps = np.array(c["eps_true"])
    sig = np.array(c["sigma_true"])
    at = {f"s{int(round(100 * x))}": float(np.interp(x, e, s)) if e[-1] >= x - 1e-3 else None for x in (0.10, 0.15, 0.20)}
    cp = considere_point(eps, sig, half_width=half_width)
    k = int(np.argmax(s))
    m = dict(Rp02=(d["Rp02"] or 0) / 1e6, Rp05=(d["Rp05"] or 0) / 1e6, **at,
             first_max=cp["sigma"] * math.exp(-cp["eps"]) / 1e6 if cp else None,
             first_max_at=math.expm1(cp["eps"]) if cp else None,
             largest=float(s[k]), largest_at=float(e[k]), steps=d["steps"], cpu_s=d.get("cpu_s"), wall_s=d["wall_s"],
             dt=d["dt"], dstrain=d["dstrain"], damping=d["damping"], rate=d["rate"])
    return m


def richardson(f1, f2, f3):
    """Slow limit from three runs at dstrain 4h, 2h, h: the observed ratio r = (f1 - f2)/(f2 - f3)
    (r = 2 is first order) and f3 - (f2 - f3) / (r - 1); with r <= 1.2 (no clear convergence) the
    first-order estimate is returned and flagged."""
    if f2 == f3:
        return f3, float("inf"), True
    r = (f1 - f2) / (f2 - f3)
    if not r > 1.2:
        return f3 - (f2 - f3), r, False
    return f3 - (f2 - f3) / (r - 1), r, True


def load_all(a):
    rows = []
    if not os.path.isdir(CACHE):
        return rows
    for f in sorted(os.listdir(CACHE)):
        if not f.endswith(".json"):
            continue
        d = json.load(open(os.path.join(CACHE, f)))
        if d.get("material") != a.material or d.get("seed") != a.seed or abs(d["plastic"]["tauSat"] / 1e6 - a.tauSat) > 1e-6:
            continue
        if abs(d["curve"]["e_eng"][-1] - a.strain) > 1e-3 or d.get("dt_estimate") != a.dt_estimate:
            continue
        m = measures(d)
        m["file"] = os.path.relpath(os.path.join(CACHE, f), ROOT)
        rows.append(m)
    if a.seed == 1 and a.material == "ni_600C" and a.tauSat == 311 and a.strain == 0.2 and a.dt_estimate == "gershgorin":
        for doc in DOCUMENTED:
            if not any(r["damping"] == doc["damping"] and r["dstrain"] == doc["dstrain"] for r in rows):
                rows.append(dict(doc))
    rows.sort(key=lambda r: (r["damping"], -r["dstrain"]))
    return rows


def limits(rows, damping):
    """Richardson slow limits of every quantity at one damping (needs dstrain 4h, 2h, h)."""
    rr = sorted([r for r in rows if abs(r["damping"] - damping) < 1e-9], key=lambda r: -r["dstrain"])
    if len(rr) < 3:
        return None
    r1, r2, r3 = rr[-3:]
    if not (abs(r1["dstrain"] / r2["dstrain"] - 2) < 1e-6 and abs(r2["dstrain"] / r3["dstrain"] - 2) < 1e-6):
        return None
    out = {}
    for q in QUANTITIES:
        if None in (r1[q], r2[q], r3[q]):
            continue
        out[q] = richardson(r1[q], r2[q], r3[q])
    return out


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["run", "table"])
    ap.add_argument("--cases", default="1.6e-5:0.2,8e-6:0.2,4e-6:0.2", help="dstrain:damping,...")
    ap.add_argument("--material", default="ni_600C")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tauSat", type=float, default=311.0)
    ap.add_argument("--strain", type=float, default=0.2)
    ap.add_argument("--dt-estimate", default="gershgorin", choices=["gershgorin", "lanczos"])
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time (at most 2 on the shared machine)")
    ap.add_argument("--limit-from", type=float, default=0.2, help="damping whose Richardson limit is the reference")
    ap.add_argument("--json", help="write the table as JSON")
    ap.add_argument("--png", help="figure: error of the largest stress and of s at 15 %% against steps and CPU")
    a = ap.parse_args(argv)
    if a.mode == "run":
        os.makedirs(CACHE, exist_ok=True)
        cases = parse_cases(a.cases)
        with cf.ThreadPoolExecutor(max_workers=max(1, min(a.jobs, 2))) as ex:
            futs = {ex.submit(run_tensile_cached, options(a, d, g), out_path(a, d, g)): (d, g) for d, g in cases}
            for f in cf.as_completed(futs):
                d, g = futs[f]
                m = measures(f.result())
                print(f"done dstrain {d:g} damping {g:g}: " + ", ".join(
                    f"{q} {m[q]:.1f}" for q in QUANTITIES if m[q] is not None) + f", {m['steps']} steps, "
                      f"{m['cpu_s'] or float('nan'):.0f} s CPU", flush=True)
        return
    rows = load_all(a)
    if not rows:
        raise SystemExit(f"no runs in {CACHE} for these settings")
    ref = limits(rows, a.limit_from)
    if ref is None:
        raise SystemExit(f"no three halving rates at damping {a.limit_from} for the slow limit")
    print(f"slow limit (Richardson at damping {a.limit_from}, observed ratio per halving in brackets):")
    print("  " + ", ".join(f"{LABELS[q]} {v:.1f} MPa [{r:.2f}{'' if ok else ', first order'}]"
                           for q, (v, r, ok) in ref.items()))
    dampings = sorted({r["damping"] for r in rows})
    for g in dampings:
        lim = limits(rows, g)
        if lim is not None and g != a.limit_from:
            print(f"slow limit at damping {g:g}: " + ", ".join(
                f"{LABELS[q]} {v:.1f} ({100 * (v / ref[q][0] - 1):+.2f} % against damping {a.limit_from:g}) "
                f"[{r:.2f}{'' if ok else ', first order'}]" for q, (v, r, ok) in lim.items() if q in ref))
    hdr = ("| damping | dstrain | dt (s) | rate (1/s) | steps | CPU (s) | " + " | ".join(LABELS[q] for q in QUANTITIES)
           + " | first max at | worst error up to the first maximum |")
    print("\n" + hdr)
    print("|" + "---|" * (hdr.count("|") - 1))
    table = []
    for r in rows:
        errs = {q: 100 * (r[q] / ref[q][0] - 1) for q in QUANTITIES if q in ref and r[q] is not None}
        # the criterion: the quantities up to and at the first maximum (what decides Rm as the first
        # Considere point); the stress at 20 % lies past the maximum, on the softening branch, and
        # converges only at first order: reported, not in the criterion
        crit = [v for q, v in errs.items() if q in CRITERION]
        worst = max(crit, key=abs) if crit else float("nan")
        cells = [f"{r[q]:.1f} ({errs[q]:+.1f} %)" if q in errs else ("n/a" if r[q] is None else f"{r[q]:.1f}")
                 for q in QUANTITIES]
        print(f"| {r['damping']:g} | {r['dstrain']:g} | {r['dt']:.3e} | {r['rate']:.0f} | {r['steps']} | "
              f"{r['cpu_s'] if r['cpu_s'] is not None else float('nan'):.0f} | " + " | ".join(cells)
              + (f" | {100 * r['first_max_at']:.1f} % |" if r["first_max_at"] else " | n/a |"), end="")
        print(f" {worst:+.2f} % |")
        table.append(dict(r, errors_percent=errs, worst_error_percent=worst))
    if a.json:
        json.dump(dict(slow_limit={q: dict(value=v, ratio=rr, richardson=ok) for q, (v, rr, ok) in ref.items()},
                       limit_damping=a.limit_from, runs=table), open(a.json, "w"), indent=1)
        print(f"wrote {a.json}")
    if a.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axs = plt.subplots(1, 4, figsize=(18, 4.2))
        panels = ((axs[0], "steps", lambda t: t["errors_percent"].get("largest"), "|error| of the first maximum (largest to 20 %) (%)"),
                  (axs[1], "steps", lambda t: t["worst_error_percent"], "largest |error| up to the first maximum (%)"),
                  (axs[2], "cpu_s", lambda t: t["worst_error_percent"], "largest |error| up to the first maximum (%)"))
        for ax, x, f, ylab in panels:
            for g in dampings:
                rr = [t for t in table if t["damping"] == g and f(t) is not None and t[x]]
                ax.plot([t[x] for t in rr], [abs(f(t)) for t in rr], "o-", color=f"C{dampings.index(g)}", label=f"damping {g:g}")
                for t in rr:
                    ax.annotate(f"{t['dstrain']:g}", (t[x], abs(f(t))), fontsize=6, xytext=(3, 3), textcoords="offset points")
            ax.axhline(1.0, color="gray", lw=0.8, ls="--")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("steps to 20 %" if x == "steps" else "CPU to 20 % (s, one core, shared machine)")
            ax.set_ylabel(ylab, fontsize=8)
            ax.legend(fontsize=7)
        ax = axs[3]
        styles = {}
        for t in table:
            if not t["file"].endswith(".json"):
                continue  # a documented run without its curve
            d = json.load(open(os.path.join(ROOT, t["file"])))
            ls = styles.setdefault(t["dstrain"], ["-", "--", ":", "-."][len(styles) % 4])
            ax.plot(100 * np.array(d["curve"]["e_eng"]), np.array(d["curve"]["s_eng"]) / 1e6, ls,
                    color=f"C{dampings.index(t['damping'])}", lw=1,
                    label=f"damping {t['damping']:g}, dstrain {t['dstrain']:g}")
        ax.axhline(ref["largest"][0], color="gray", lw=0.8, ls="--", label="slow limit of the largest stress")
        ax.set_xlabel("engineering strain (%)")
        ax.set_ylabel("engineering stress (MPa)")
        ax.set_ylim(bottom=150)
        ax.legend(fontsize=7)
        fig.suptitle(f"{a.material}, 500 spheres, 50 grains, seed {a.seed} (in-sample), tauSat {a.tauSat:g} MPa: "
                     f"error against the slow limit (damping {a.limit_from:g}, Richardson)", fontsize=9)
        fig.tight_layout()
        fig.savefig(a.png, dpi=110)
        print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
