#!/usr/bin/python3
"""Figures for docs/validation.md from the sweep results (results/sweep/*.json).

    /usr/bin/python3 calibration/plots.py     -> docs/figures/*.png and a printed summary
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from crystal_dem import calibrate, reference  # noqa: E402

RES = os.path.join(ROOT, "results", "sweep")
FIG = os.path.join(ROOT, "docs", "figures")
KEYS = ("C11", "C12", "C44")


def load(name):
    p = os.path.join(RES, name)
    return json.load(open(p)) if os.path.exists(p) else None


def size_plot(mat="ni_600C"):
    d = load(f"size_{mat}.json")
    if not d:
        return
    ns = sorted({r["n"] for r in d})
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
    print(f"RVE size sweep ({mat}): n, mean error % (C11 C12 C44), seed std %, mean wall s")
    for k, c in zip(KEYS, "bgr"):
        m, s = [], []
        for n in ns:
            e = [100 * (r["result"][k] / r["target"][k] - 1) for r in d if r["n"] == n]
            m.append(np.mean(e))
            s.append(np.std(e))
        a1.errorbar(ns, m, yerr=s, marker="o", color=c, label=k, capsize=3)
    for n in ns:
        rows = [r for r in d if r["n"] == n]
        e = np.array([[100 * (r["result"][k] / r["target"][k] - 1) for k in KEYS] for r in rows])
        print(f"  {n:6d}  {np.round(e.mean(0), 2)}  {np.round(e.std(0), 2)}  {np.mean([r['wall_s'] for r in rows]):.1f}")
    a1.axhspan(-2, 2, color="0.9", label="2 % band")
    a1.set_xscale("log")
    a1.set_xlabel("spheres")
    a1.set_ylabel("error vs target [%] (mean, seed std)")
    a1.legend(fontsize=8)
    a2.plot(ns, [np.mean([r["wall_s"] for r in d if r["n"] == n]) for n in ns], "ko-")
    a2.set_xscale("log")
    a2.set_yscale("log")
    a2.set_xlabel("spheres")
    a2.set_ylabel("wall time, 6 strains [s]")
    fig.suptitle(f"{mat}: error and cost against RVE size (calibrated at 1000 spheres, seeds 1-3)")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, f"size_{mat}.png"), dpi=110)


def size_plot_emergent(mat="ni_600C"):
    """Emergent formulation: it cannot reach a nickel target, so the scatter and size effect
    are shown relative to the mean of the largest RVE."""
    d = load(f"size_{mat}_emergent.json")
    if not d:
        return
    ns = sorted({r["n"] for r in d})
    ref = {k: np.mean([r["result"][k] for r in d if r["n"] == ns[-1]]) for k in KEYS + ("zener",)}
    print(f"emergent size sweep: n, mean deviation from the {ns[-1]}-sphere mean % (C11 C12 C44 Zener), seed std %, wall s")
    for n in ns:
        rows = [r for r in d if r["n"] == n]
        e = np.array([[100 * (r["result"][k] / ref[k] - 1) for k in KEYS + ("zener",)] for r in rows])
        print(f"  {n:6d}  {np.round(e.mean(0), 2)}  {np.round(e.std(0), 2)}  {np.mean([r['wall_s'] for r in rows]):.1f}")


def _error_and_time(a1, a2, x, walls, xlabel, ylabel):
    """Shared layout of the (error, wall time) figure pairs against a log-scaled setting."""
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel(xlabel)
    a1.set_ylabel(ylabel)
    a1.legend(fontsize=8)
    a2.plot(x, walls, "ko-")
    a2.set_xscale("log")
    a2.set_xlabel(xlabel)
    a2.set_ylabel("wall time, 6 strains [s]")


def tol_plot(mat="ni_600C"):
    d = load(f"tol_{mat}.json")
    if not d:
        return
    d = sorted(d, key=lambda r: r["tol"])
    t = [r["tol"] for r in d]
    ref = d[0]["result"]  # tightest tolerance as the converged reference
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
    print(f"relaxation tolerance sweep ({mat}): tol, deviation from tightest % (C11 C12 C44), steps, wall s")
    for k, c in zip(KEYS, "bgr"):
        a1.plot(t, [abs(100 * (r["result"][k] / ref[k] - 1)) + 1e-6 for r in d], "o-", color=c, label=k)
    for r in d:
        print(f"  {r['tol']:8.0e}  {np.round([100 * (r['result'][k] / ref[k] - 1) for k in KEYS], 3)}  {r['steps']}  {r['wall_s']:.1f}")
    _error_and_time(a1, a2, t, [r["wall_s"] for r in d], "relaxation tolerance", "|deviation from tightest| [%]")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, f"tol_{mat}.png"), dpi=110)


def relax_plot(mat="ni_600C"):
    d = load(f"relax_{mat}.json")
    if not d:
        return
    d = sorted(d, key=lambda r: r["relax_steps"])
    x = [max(r["relax_steps"], 1) for r in d]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.4))
    print(f"relaxation budget sweep ({mat}): steps per strain, error vs target % (C11 C12 C44), wall s")
    for k, c in zip(KEYS, "bgr"):
        a1.plot(x, [abs(100 * (r["result"][k] / r["target"][k] - 1)) for r in d], "o-", color=c, label=k)
    for r in d:
        print(f"  {r['relax_steps']:6d}  {np.round([100 * (r['result'][k] / r['target'][k] - 1) for k in KEYS], 2)}  {r['wall_s']:.1f}")
    a1.axhline(2, color="0.5", ls="--", lw=0.8)
    a1.axhline(1, color="0.5", ls=":", lw=0.8)
    _error_and_time(a1, a2, x, [r["wall_s"] for r in d], "relaxation steps per strain (1 = affine)", "|error vs target| [%]")
    fig.suptitle(f"{mat}, 1000 spheres: error against relaxation budget")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, f"relax_{mat}.png"), dpi=110)


def map_plot():
    fig, ax = plt.subplots(figsize=(6, 4.5))
    rng = np.random.default_rng(0)
    # dense affine clouds from the predictor (pairwise bonds only, lambda_v = 0)
    zs = np.exp(rng.uniform(np.log(0.2), np.log(20), 3000))
    nu = rng.uniform(-0.45, 0.9, 3000)
    cloud = []
    for z, v in zip(zs, nu):
        c = calibrate.affine_imposed([1.0, v, z * (1 - v) / 2], 1.0)
        if calibrate.born_margin([1.0, v, z * (1 - v) / 2]) > 0:
            cloud.append((2 * c[2] / (c[0] - c[1]), c[1] / c[0]))
    cloud = np.array(cloud)
    ax.scatter(cloud[:, 0], cloud[:, 1], s=2, color="tab:blue", alpha=0.25, label="imposed, affine (predictor)")
    em = []
    for an in np.exp(rng.uniform(np.log(0.05), np.log(20), 250)):
        a_s = np.exp(rng.uniform(np.log(0.05), np.log(20)))
        ks = np.exp(rng.uniform(np.log(0.1), np.log(3)))
        c = calibrate.affine_general(dict(formulation="emergent", C11=1.0, C44=ks, aspectN=an, aspectS=a_s), 1.0,
                                     dirs=calibrate.fibonacci_sphere(1500))
        em.append((2 * c[2] / (c[0] - c[1]), c[1] / c[0]))
    em = np.array(em)
    ax.scatter(em[:, 0], em[:, 1], s=4, color="tab:orange", alpha=0.5, label="emergent, affine (predictor)")
    for f, mk, col in (("imposed", "s", "navy"), ("emergent", "^", "darkred")):
        d = load(f"map_{f}.json")
        if d:
            z = [r["dem"]["zener"] for r in d]
            v = [r["dem"]["C12"] / r["dem"]["C11"] for r in d]
            ax.scatter(z, v, marker=mk, s=25, color=col, edgecolor="k", label=f"{f}, DEM relaxed (500 spheres)")
    for name, mk in (("ni_600C", "*"), ("ni_rt", "P"), ("ni20cr_dft_0K", "X"), ("seed_model_2016", "o")):
        c11, c12, c44 = reference.elastic_target(name)
        ax.scatter([2 * c44 / (c11 - c12)], [c12 / c11], marker=mk, s=120, color="gold", edgecolor="k", zorder=5)
        ax.annotate(name, (2 * c44 / (c11 - c12), c12 / c11), textcoords="offset points", xytext=(6, 4), fontsize=7)
    ax.axhline(1 / 3, color="0.5", lw=0.8, ls="--")
    ax.set_xscale("log")
    ax.set_xlabel("Zener ratio A = 2 C44 / (C11 - C12)")
    ax.set_ylabel("C12 / C11")
    ax.set_title("Accessible region of pairwise bonds (no volumetric term)")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, "accessible_region.png"), dpi=110)
    # predictor validation: affine x mean correction against DEM (leave-one-out)
    d = load("map_imposed.json")
    if d:
        ratios = np.array([[r["dem"][k] / r["affine_pred"][i] for i, k in enumerate(KEYS)] for r in d])
        errs = []
        for i in range(len(d)):
            corr = np.delete(ratios, i, axis=0).mean(axis=0)
            pred = np.array(d[i]["affine_pred"]) * corr
            errs.append([pred[j] / d[i]["dem"][k] - 1 for j, k in enumerate(KEYS)])
        errs = 100 * np.abs(np.array(errs))
        print(f"imposed predictor (affine x leave-one-out mean correction) on {len(d)} held-out DEM points: "
              f"median |error| {np.round(np.median(errs, 0), 2)} %, max {np.round(errs.max(0), 2)} %; "
              f"correction range {np.round(ratios.min(0), 3)}-{np.round(ratios.max(0), 3)}")


if __name__ == "__main__":
    os.makedirs(FIG, exist_ok=True)
    size_plot()
    size_plot_emergent()
    tol_plot()
    relax_plot()
    map_plot()
    print(f"figures in {FIG}")
