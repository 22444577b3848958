"""tauSat on Rm calibrated on the MEAN of several RVEs, checked on held-out RVEs (issue 9: the
600 C held-out Rm; docs/validation.md "tauSat on the mean of two seeds").

    /usr/bin/python3 calibration/tensile_rm_seeds.py --material ni_600C --tauSat 311 --in-sample 1,2 --held-out 3
    /usr/bin/python3 calibration/tensile_rm_seeds.py --material ni_rt --tauSat 389 --in-sample 1,2 --held-out 3,4

Every run is scripts/tensile.py on 500 spheres, 50 Voronoi grains (packing and grain seed S),
rule dominant, re-forming 0.1 with the volumetric term, new neighbours off, to 45 % at dstrain
1.6e-5 with the Gershgorin step (the configuration of the Rm calibrations of docs/validation.md,
so the numbers compare), the parameter file's tau0 and h0, and --tauSat. Runs are cached in
results/t600/ by material, tauSat and seed.

With two or more --tauSat values the in-sample mean Rm is interpolated (secant through the two
nearest) to the target (ni_rt: BCR-661's 750 MPa; ni_600C: the centre, 585 MPa, of the estimated
550-620 MPa band) and the step printed; with one it reports the means and the held-out seeds.
Why the mean: one 500-sphere RVE's Rm scatters by 3-5 % (the fixed network's late rise), as
much as the bands; fitting one seed puts that seed's noise into tauSat.
"""
import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from crystal_dem import reference  # noqa: E402
from crystal_dem.sweeps import run_tensile_cached  # noqa: E402

sys.path.insert(0, os.path.join(ROOT, "calibration"))
from tensile_considere import considere_point  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--material", default="ni_600C", choices=["ni_rt", "ni_600C"])
ap.add_argument("--tauSat", required=True, help="comma-separated Voce saturation stresses [MPa]")
ap.add_argument("--in-sample", default="1,2")
ap.add_argument("--held-out", default="", help="seeds checked at the last --tauSat (or --check)")
ap.add_argument("--check", type=float, help="tauSat [MPa] of the held-out runs (default: the last --tauSat)")
ap.add_argument("--dstrain", type=float, default=1.6e-5)
ap.add_argument("--damping", type=float, default=0.2,
                help="NewtonIntegrator local damping (0.2 before 2026-12-15 seventh session; docs/validation.md "
                     "'The tensile test at a converged rate')")
ap.add_argument("--strain", type=float, default=0.45, help="final engineering strain of the runs")
ap.add_argument("--run", action="store_true", help="run missing cases (else only the cached ones are read)")
ap.add_argument("--png", help="figure: the engineering curves of every run read, with the band")
a = ap.parse_args()
CACHE = os.path.join(ROOT, "results", "t600")
os.makedirs(CACHE, exist_ok=True)
ref = reference.load()["tensile"]
if a.material == "ni_rt":
    c = ref["nimonic75_rt_bcr661"]
    target, band = c["Rm"], (0.95 * c["Rm"], 1.05 * c["Rm"])
else:
    band = tuple(ref["nimonic75_600C"]["Rm_range"])
    target = 0.5 * (band[0] + band[1])


def case(ts, seed):
    tag = (f"{a.material}_ts{ts:g}_s{seed}" + ("" if a.dstrain == 1.6e-5 else f"_d{a.dstrain:g}")
           + ("" if a.damping == 0.2 else f"_g{a.damping:g}") + ("" if a.strain == 0.45 else f"_e{a.strain:g}"))
    out = os.path.join(CACHE, tag + ".json")
    if not os.path.exists(out) and not a.run:
        return None
    opts = ["--material", a.material, "--grains", "50", "--n", "500", "--seed", str(seed), "--reform", "0.1",
            "--tauSat", f"{ts:g}", "--strain", f"{a.strain:g}", "--dstrain", f"{a.dstrain:g}", "--damping", f"{a.damping:g}",
            "--dstrain-late", "0", "--dt-estimate", "gershgorin"]
    d = run_tensile_cached(opts, out)
    c = d["curve"]
    cp = considere_point(c["eps_true"], c["sigma_true"], half_width=0.025)  # the first maximum (theta = sigma)
    return dict(first_max=cp["sigma"] * np.exp(-cp["eps"]) / 1e6 if cp else None,
                first_max_at=float(np.expm1(cp["eps"])) if cp else None, cpu_s=d.get("cpu_s"),tauSat=ts, seed=seed, Rm=d["Rm"] / 1e6, at=d["uniform_elongation"], at_end=d["Rm_at_end"],
                Rp02=d["Rp02"] / 1e6, Rp05=(d["Rp05"] or float("nan")) / 1e6, wall_s=d["wall_s"], steps=d["steps"],
                file=os.path.relpath(out, ROOT))


def line(r, label):
    inside = band[0] <= r["Rm"] <= band[1]
    return (f"  seed {r['seed']} ({label}): Rp0.2 {r['Rp02']:.1f}  Rp0.5 {r['Rp05']:.1f}  Rm {r['Rm']:.1f} MPa at "
            f"{100 * r['at']:.1f} %{' (end)' if r['at_end'] else ' (Considere maximum)'}  {100 * (r['Rm'] / target - 1):+.1f} % "
            f"of {target:.0f}: {'inside' if inside else 'OUTSIDE'} {band[0]:.0f}-{band[1]:.0f}; first maximum "
            + (f"{r['first_max']:.1f} MPa at {100 * r['first_max_at']:.1f} %" if r["first_max"] else "none")
            + f"  [{r['wall_s']:.0f} s wall" + (f", {r['cpu_s']:.0f} s CPU]" if r.get("cpu_s") else "]"))


ins = [int(s) for s in a.in_sample.split(",") if s]
held = [int(s) for s in a.held_out.split(",") if s]
tss = [float(t) for t in a.tauSat.split(",")]
means = []
summary = dict(material=a.material, target=target, band=band, in_sample=ins, held_out=held, levels=[])
for ts in tss:
    rows = [case(ts, s) for s in ins]
    if any(r is None for r in rows):
        print(f"tauSat {ts:g}: in-sample runs missing (use --run)")
        continue
    m = float(np.mean([r["Rm"] for r in rows]))
    sd = float(np.std([r["Rm"] for r in rows], ddof=1)) if len(rows) > 1 else 0.0
    means.append((ts, m))
    print(f"tauSat {ts:g} MPa: in-sample mean Rm {m:.1f} MPa (sd {sd:.1f}, {100 * sd / m:.1f} %), {100 * (m / target - 1):+.1f} % "
          f"of {target:.0f}")
    for r in rows:
        print(line(r, "in-sample"))
    summary["levels"].append(dict(tauSat=ts, mean_Rm=m, sd_Rm=sd, runs=rows))
if len(means) >= 2:
    means.sort(key=lambda x: abs(x[1] - target))
    (t1, m1), (t2, m2) = means[:2]
    step = t1 + (target - m1) * (t2 - t1) / (m2 - m1)
    print(f"secant on the in-sample mean: tauSat {step:.1f} MPa for {target:.0f} MPa (dRm/dtauSat {(m2 - m1) / (t2 - t1):.2f})")
    summary["secant_tauSat"] = step
tc = a.check if a.check is not None else tss[-1]
if held:
    rows = [case(tc, s) for s in held]
    print(f"held out at tauSat {tc:g} MPa:")
    for r in rows:
        if r is None:
            print("  (missing: use --run)")
        else:
            print(line(r, "held out"))
    summary["held_out_runs"] = [r for r in rows if r]
    allr = [r["Rm"] for r in summary["held_out_runs"]] + [x["Rm"] for lv in summary["levels"] if lv["tauSat"] == tc
                                                          for x in lv["runs"]]
    if len(allr) > 1:
        print(f"all seeds at tauSat {tc:g}: Rm {np.mean(allr):.1f} +/- {np.std(allr, ddof=1):.1f} MPa "
              f"({100 * np.std(allr, ddof=1) / np.mean(allr):.1f} % seed scatter, {len(allr)} RVEs)")
        summary["all_seeds"] = dict(mean=float(np.mean(allr)), sd=float(np.std(allr, ddof=1)), n=len(allr))
if a.png:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    runs = [(r, "in-sample") for lv in summary["levels"] for r in lv["runs"]] + [(r, "held out") for r in summary.get("held_out_runs", [])]
    for r, lab in runs:
        d = json.load(open(os.path.join(ROOT, r["file"])))
        c = d["curve"]
        ln, = ax.plot(100 * np.array(c["e_eng"]), np.array(c["s_eng"]) / 1e6, "-" if lab == "in-sample" else "--",
                      label=f"seed {r['seed']} ({lab}), tauSat {r['tauSat']:g}: Rm {r['Rm']:.0f} MPa")
        ax.plot(100 * r["at"], r["Rm"], "^", color=ln.get_color())
    ax.axhspan(band[0], band[1], alpha=0.15, color="C3", label=f"Rm band {band[0]:.0f}-{band[1]:.0f} MPa")
    ax.set_xlabel("engineering strain (%)")
    ax.set_ylabel("engineering stress (MPa)")
    ax.set_title(f"{a.material}: tauSat on the mean of seeds {a.in_sample}", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    print(f"wrote {a.png}")
out = os.path.join(ROOT, "results", f"tensile_rm_seeds-{a.material}.json")
json.dump(summary, open(out, "w"), indent=1)
print(f"wrote {os.path.relpath(out, ROOT)}")
