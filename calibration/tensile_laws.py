"""Linear against Voce bond hardening calibrated to the same Rp0.2 and Rm (issue 9 item 5, the
seeds' "insensitivity to hardening laws").

    # 1. the Voce reference: a large-strain run of scripts/tensile.py (any options), e.g.
    scripts/yade scripts/tensile.py --material ni_rt --grains 50 --n 500 --seed 1 --reform 0.1 \\
        --strain 0.45 --dstrain 1.6e-5 --out results/laws/voce.json
    # 2. calibrate the linear law (tau0, h) to that run's Rp0.2 and Rm, in the same RVE and settings
    /usr/bin/python3 calibration/tensile_laws.py calibrate --reference results/laws/voce.json [--tau0 134 --h 205]
    # 3. compare two curves (largest difference along the curve, at Rp0.5, at uniform elongation; plot)
    /usr/bin/python3 calibration/tensile_laws.py compare results/laws/voce.json results/laws/linear-<key>.json \\
        --png docs/figures/tensile_linear_vs_voce.png

calibrate: every trial is one run of scripts/tensile.py with the reference's RVE, material,
re-forming, new-neighbour distance, rate and strain, and --hardening linear --tau0 --h0; runs
are cached in results/laws/ by their arguments (an interrupted calibration resumes). Update:
Rp0.2 scales with tau0 at a nearly constant aggregate factor (tensile_calibrate.py), so
tau0 <- tau0 Rp0.2_ref / Rp0.2; Rm is set by h at large strain, moved by a secant step on the
trials so far (first step: dRm/dh = M Gamma_end / (1 + e_end), the Taylor estimate, with
M = Rp0.2 / tau0 and Gamma_end the run's mean accumulated slip at the end). Stops when both
are within --tol (relative, default 0.5 %) of the reference; the reference's own rate error
is the same in both (same settings), so it cancels in the comparison.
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
ap.add_argument("mode", choices=["calibrate", "compare"])
ap.add_argument("files", nargs="*", help="compare: reference JSON, other JSON")
ap.add_argument("--reference", help="calibrate: the Voce run (a scripts/tensile.py JSON)")
ap.add_argument("--tau0", type=float, help="first guess [MPa] (default: the reference's tau0)")
ap.add_argument("--h", type=float, help="first guess of the linear modulus [MPa] (default: from the reference's end point)")
ap.add_argument("--iterations", type=int, default=3)
ap.add_argument("--tol", type=float, default=5e-3)
ap.add_argument("--png", help="compare: figure to write")
a = ap.parse_args()
CACHE = os.path.join(ROOT, "results", "laws")
os.makedirs(CACHE, exist_ok=True)


def opts_of(d):
    """scripts/tensile.py options that rebuild the reference's RVE and settings (not its law)."""
    p = d["plastic"]
    o = ["--material", d["material"], "--n", str(d["n"]), "--seed", str(d["seed"]), "--strain", f"{d['curve']['e_eng'][-1]:.4g}",
         "--dstrain", f"{d['dstrain']:g}", "--damping", f"{d['damping']:g}",
         "--dstrain-late", f"{(d.get('late') or {}).get('dstrain', 0):g}", "--late-from", f"{(d.get('late') or {}).get('from_strain', 0.01):g}", "--reform", f"{p.get('reformDistance', 0):g}",
         "--neighbours", f"{d.get('neighbour_distance', 0):g}", "--gb-rule", d["grain_boundary_rule"]]
    # the reference's volumetric term and time-step estimate: re-forming runs made before 2026-12-15
    # ran without the term (lambdaV 0 in their JSON's contact); --reform alone now keeps it on
    if (d.get("contact") or {}).get("lambdaV", 0) == 0:
        o += ["--no-volumetric"]
    if d.get("dt_estimate"):
        o += ["--dt-estimate", d["dt_estimate"]]
    poly = d.get("polycrystal") or {}
    o += ["--grains", str(poly.get("grains"))] + (["--untextured"] if poly.get("untextured") else [])
    if poly.get("grain_seed") is not None:
        o += ["--grain-seed", str(poly["grain_seed"])]
    return o


def run(base, tau0, h):
    opts = base + ["--hardening", "linear", "--tau0", f"{tau0:.3f}", "--h0", f"{h:.3f}"]
    name = hashlib.sha1(" ".join(opts).encode()).hexdigest()[:12]
    out = os.path.join(CACHE, f"linear-{name}.json")
    d = run_tensile_cached(opts, out)
    return dict(tau0=tau0, h=h, Rp02=d["Rp02"] / 1e6, Rm=d["Rm"] / 1e6, Rm_at_end=d["Rm_at_end"],
                uniform_elongation=d["uniform_elongation"], gamma_end=d["curve"]["counts"]["gamma_mean"][-1],
                e_end=d["curve"]["e_eng"][-1], wall_s=d["wall_s"], file=os.path.relpath(out, ROOT))


def curves(d):
    c = d["curve"]
    return np.array(c["e_eng"]), np.array(c["s_eng"]) / 1e6, np.array(c["eps_true"]), np.array(c["sigma_true"]) / 1e6


def compare(fa, fb, png=None):
    da, db = json.load(open(fa)), json.load(open(fb))
    ea, sa, _, _ = curves(da)
    eb, sb, _, _ = curves(db)
    # common grid from past the elastic range (0.3 %) to the shorter curve's end
    grid = np.linspace(0.003, min(ea[-1], eb[-1]), 2000)
    ia, ib = np.interp(grid, ea, sa), np.interp(grid, eb, sb)
    diff = ib - ia
    k = int(np.argmax(np.abs(diff)))
    res = dict(reference=os.path.relpath(fa, ROOT), other=os.path.relpath(fb, ROOT),
               laws=[da["plastic"].get("hardening"), db["plastic"].get("hardening")],
               max_abs_diff_MPa=float(diff[k]), at_strain=float(grid[k]), max_rel_diff=float(diff[k] / ia[k]),
               rms_rel_diff=float(np.sqrt(np.mean((diff / ia) ** 2))))
    for key in ("Rp02", "Rp05", "Rm", "uniform_elongation"):
        va, vb = da[key], db[key]
        scale = 1 if key == "uniform_elongation" else 1e-6
        res[key] = [va * scale if va is not None else None, vb * scale if vb is not None else None]
    res["Rm_at_end"] = [da["Rm_at_end"], db["Rm_at_end"]]
    for name, lo, hi in (("5 %", 0.04, 0.06), ("10 %", 0.09, 0.11), ("20 %", 0.19, 0.21), ("30 %", 0.29, 0.31)):
        m = (grid >= lo) & (grid <= hi)
        if m.any():
            res[f"rel_diff_at_{name}"] = float(np.mean(diff[m] / ia[m]))
    print(f"{res['laws'][0]} ({res['reference']}) against {res['laws'][1]} ({res['other']}):")
    for key in ("Rp02", "Rp05", "Rm"):
        va, vb = res[key]
        print(f"  {key:5s} {va:8.1f}  {vb:8.1f} MPa  ({100 * (vb / va - 1):+.2f} %)" if va and vb else f"  {key} {va} {vb}")
    ua, ub = res["uniform_elongation"]
    print(f"  uniform elongation {ua:.4f}  {ub:.4f}" + ("  (maximum at the end of a run)" if any(res["Rm_at_end"]) else ""))
    print(f"  largest difference along the engineering curve: {res['max_abs_diff_MPa']:+.1f} MPa "
          f"({100 * res['max_rel_diff']:+.2f} %) at strain {res['at_strain']:.4f}; rms {100 * res['rms_rel_diff']:.2f} %")
    for name in ("5 %", "10 %", "20 %", "30 %"):
        if f"rel_diff_at_{name}" in res:
            print(f"  at {name:4s}: {100 * res[f'rel_diff_at_{name}']:+.2f} %")
    if png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
        for d, lab, st in ((da, res["laws"][0], "-"), (db, res["laws"][1], "--")):
            e, s, et, stt = curves(d)
            p = d["plastic"]
            desc = (f"tau0 {p['tau0'] / 1e6:.1f}, h0 {p.get('h0', 0) / 1e6:.0f}"
                    + (f", tauSat {p['tauSat'] / 1e6:.0f} MPa" if p.get("hardening") == "voce" else " MPa"))
            ln, = ax.plot(100 * e, s, st, label=f"{lab} ({desc}), engineering")
            ax.plot(100 * et, stt, st, lw=0.8, color=ln.get_color(), alpha=0.6, label=f"{lab}, true")
            ax.plot(100 * d["uniform_elongation"], d["Rm"] / 1e6, "^", color=ln.get_color())
        ax.set_xlabel("strain (%)")
        ax.set_ylabel("stress (MPa)")
        ax.legend(fontsize=7)
        ax.set_title(f"{da['material']}, {da['n']} spheres, {(da.get('polycrystal') or {}).get('grains')} grains", fontsize=9)
        ax2.plot(100 * grid, 100 * diff / ia)
        ax2.axhline(0, color="gray", lw=0.5)
        ax2.set_xlabel("engineering strain (%)")
        ax2.set_ylabel(f"{res['laws'][1]} - {res['laws'][0]} (% of {res['laws'][0]})")
        fig.tight_layout()
        fig.savefig(png, dpi=110)
        print(f"wrote {png}")
    return res


if a.mode == "compare":
    if len(a.files) != 2:
        sys.exit("compare needs two JSON files: reference, other")
    res = compare(*a.files, png=a.png)
    out = os.path.join(CACHE, "compare.json")
    json.dump(res, open(out, "w"), indent=1)
    print(f"wrote {os.path.relpath(out, ROOT)}")
    sys.exit(0)

if not a.reference:
    sys.exit("calibrate needs --reference (the Voce run's JSON)")
ref = json.load(open(a.reference))
target = dict(Rp02=ref["Rp02"] / 1e6, Rm=ref["Rm"] / 1e6)
base = opts_of(ref)
tau0 = a.tau0 or ref["plastic"]["tau0"] / 1e6
if a.h:
    h = a.h
else:  # the linear law through the reference's end point: tau0 + h Gamma_end = tau_voce(Gamma_end)
    p = ref["plastic"]
    g = ref["curve"]["counts"]["gamma_mean"][-1]
    ts, t0, h0 = p["tauSat"] / 1e6, p["tau0"] / 1e6, p["h0"] / 1e6
    h = (ts - (ts - t0) * np.exp(-h0 * g / (ts - t0)) - tau0) / g
print(f"targets (the reference run {a.reference}): Rp0.2 {target['Rp02']:.1f}, Rm {target['Rm']:.1f} MPa", flush=True)
hist = []
for it in range(a.iterations):
    r = run(base, tau0, h)
    hist.append(r)
    err = {k: r[k] / target[k] - 1 for k in target}
    print(f"iteration {it}: tau0 {tau0:.2f}, h {h:.1f} MPa -> Rp0.2 {r['Rp02']:.1f} ({100 * err['Rp02']:+.2f} %), "
          f"Rm {r['Rm']:.1f} MPa ({100 * err['Rm']:+.2f} %) at {r['uniform_elongation']:.3f}", flush=True)
    if all(abs(v) <= a.tol for v in err.values()):
        break
    if len(hist) >= 2 and hist[-1]["h"] != hist[-2]["h"]:
        slope = (hist[-1]["Rm"] - hist[-2]["Rm"]) / (hist[-1]["h"] - hist[-2]["h"])
    else:
        slope = (r["Rp02"] / tau0) * r["gamma_end"] / (1 + r["e_end"])
    tau0, h = tau0 * target["Rp02"] / r["Rp02"], max(0.0, h + (target["Rm"] - r["Rm"]) / slope)
best = min(hist, key=lambda r: sum(abs(r[k] / target[k] - 1) for k in target))
out = os.path.join(CACHE, "linear_calibration.json")
json.dump(dict(reference=a.reference, target=target, history=hist, best=best, date=time.strftime("%Y-%m-%d %H:%M")),
          open(out, "w"), indent=1)
print(f"best: tau0 {best['tau0']:.2f}, h {best['h']:.1f} MPa ({best['file']}); wrote {os.path.relpath(out, ROOT)}")
