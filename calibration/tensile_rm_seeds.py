"""tauSat on Rm calibrated on the MEAN of several RVEs, checked on held-out RVEs (issue 9: the
600 C held-out Rm; docs/validation.md "tauSat on the mean of two seeds").

    /usr/bin/python3 calibration/tensile_rm_seeds.py --material ni_600C --tauSat 311 --in-sample 1,2 --held-out 3
    /usr/bin/python3 calibration/tensile_rm_seeds.py --material ni_rt --tauSat 389 --in-sample 1,2 --held-out 3,4
    # at a converged rate, on the first Considere maximum, with other tau0 / h0 (2026-12-15, eighth session):
    /usr/bin/python3 calibration/tensile_rm_seeds.py --material ni_rt --tau0 126.75 --h0 1250 --tauSat 430,470 \
        --dstrain 4e-6 --dstrain-late 8e-6 --damping 0.8 --strain 0.4 --target first --in-sample 1,2 --held-out 3 --run

Every run is scripts/tensile.py on 500 spheres, 50 Voronoi grains (packing and grain seed S),
rule dominant, re-forming 0.1 with the volumetric term, new neighbours off, to 45 % at dstrain
1.6e-5 with the Gershgorin step (the configuration of the Rm calibrations of docs/validation.md,
so the numbers compare), the parameter file's tau0 and h0, and --tauSat. Runs are cached in
results/t600/ by material, tauSat and seed.

--target first (the model's Rm since the seventh session: the first Considere maximum, theta =
sigma, tensile_considere.first_maximum) or largest (the largest engineering stress to the end,
the target of the calibrations before it). With two or more --tauSat values the in-sample mean Rm is interpolated (secant through the two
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
from tensile_considere import first_maximum  # noqa: E402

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
ap.add_argument("--tau0", type=float, help="Voce tau0 [MPa] (default: the parameter file's)")
ap.add_argument("--h0", type=float, help="Voce h0 [MPa] (default: the parameter file's)")
ap.add_argument("--dstrain-late", type=float, default=0.0,
                help="two-rate setting: strain per step from --late-from on (0 = --dstrain throughout)")
ap.add_argument("--late-from", type=float, default=0.01)
ap.add_argument("--target", choices=["first", "largest"], default="largest",
                help="what Rm is: the first Considere maximum or the largest stress to the end (default: largest, "
                     "the earlier tables)")
ap.add_argument("--run", action="store_true", help="run missing cases (else only the cached ones are read)")
ap.add_argument("--png", help="figure: the engineering curves of every run read, with the band")
a = ap.parse_args()
CACHE = os.path.join(ROOT, "results", "t600")
os.makedirs(CACHE, exist_ok=True)
ref = reference.load()["tensile"]
if a.material == "ni_rt":
    c_ref = c = ref["nimonic75_rt_bcr661"]
    target, band = c["Rm"], (0.95 * c["Rm"], 1.05 * c["Rm"])
else:
    band = tuple(ref["nimonic75_600C"]["Rm_range"])
    target = 0.5 * (band[0] + band[1])


def case(ts, seed):
    tag = (f"{a.material}_ts{ts:g}_s{seed}" + ("" if a.dstrain == 1.6e-5 else f"_d{a.dstrain:g}")
           + ("" if a.damping == 0.2 else f"_g{a.damping:g}") + ("" if a.strain == 0.45 else f"_e{a.strain:g}")
           + (f"_L{a.dstrain_late:g}" + ("" if a.late_from == 0.01 else f"at{a.late_from:g}") if a.dstrain_late else "")
           + (f"_t{a.tau0:g}" if a.tau0 is not None else "") + (f"_h{a.h0:g}" if a.h0 is not None else ""))
    out = os.path.join(CACHE, tag + ".json")
    if not os.path.exists(out) and not a.run:
        return None
    opts = ["--material", a.material, "--grains", "50", "--n", "500", "--seed", str(seed), "--reform", "0.1",
            "--tauSat", f"{ts:g}", "--strain", f"{a.strain:g}", "--dstrain", f"{a.dstrain:g}", "--damping", f"{a.damping:g}",
            "--dstrain-late", f"{a.dstrain_late:g}", "--late-from", f"{a.late_from:g}", "--dt-estimate", "gershgorin"]
    opts += (["--tau0", f"{a.tau0:g}"] if a.tau0 is not None else []) + (["--h0", f"{a.h0:g}"] if a.h0 is not None else [])
    d = run_tensile_cached(opts, out)
    c = d["curve"]
    fm = first_maximum(c["eps_true"], c["sigma_true"])  # the first maximum (theta = sigma, +/-0.025)
    largest = d["Rm"] / 1e6
    first = fm["Rm_first"] / 1e6 if fm["Rm_first"] else None
    return dict(Rm=first if a.target == "first" else largest, largest=largest, first_max=first,
                at=fm["Rm_first_at"] if a.target == "first" else d["uniform_elongation"],
                first_max_at=fm["Rm_first_at"], cpu_s=d.get("cpu_s"),tauSat=ts, seed=seed, at_end=d["Rm_at_end"] and a.target == "largest",
                tau0=d["plastic"]["tau0"] / 1e6, h0=d["plastic"]["h0"] / 1e6,
                Rp02=d["Rp02"] / 1e6, Rp05=(d["Rp05"] or float("nan")) / 1e6, wall_s=d["wall_s"], steps=d["steps"],
                file=os.path.relpath(out, ROOT))


def line(r, label):
    if r["Rm"] is None:
        return (f"  seed {r['seed']} ({label}): Rp0.2 {r['Rp02']:.1f}  Rp0.5 {r['Rp05']:.1f}  NO first Considere maximum "
                f"to {100 * a.strain:.0f} %; largest {r['largest']:.1f} MPa ({100 * (r['largest'] / target - 1):+.1f} %)"
                + f"  [{r['wall_s']:.0f} s wall" + (f", {r['cpu_s']:.0f} s CPU]" if r.get("cpu_s") else "]"))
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
    if any(r["Rm"] is None for r in rows):
        print(f"tauSat {ts:g} MPa: no mean (a seed has no first maximum)")
        for r in rows:
            print(line(r, "in-sample"))
        summary["levels"].append(dict(tauSat=ts, mean_Rm=None, runs=rows))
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
    allr = [x for x in allr if x is not None]
    if len(allr) > 1:
        print(f"all seeds at tauSat {tc:g}: Rm {np.mean(allr):.1f} +/- {np.std(allr, ddof=1):.1f} MPa "
              f"({100 * np.std(allr, ddof=1) / np.mean(allr):.1f} % seed scatter, {len(allr)} RVEs)")
        summary["all_seeds"] = dict(mean=float(np.mean(allr)), sd=float(np.std(allr, ddof=1)), n=len(allr))
if a.png:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, az) = plt.subplots(1, 2, figsize=(11, 4.4), gridspec_kw=dict(width_ratios=[1.6, 1]))
    runs = [(r, "in-sample") for lv in summary["levels"] for r in lv["runs"]] + [(r, "held out") for r in summary.get("held_out_runs", [])]
    for r, lab in runs:
        d = json.load(open(os.path.join(ROOT, r["file"])))
        c = d["curve"]
        e, se = 100 * np.array(c["e_eng"]), np.array(c["s_eng"]) / 1e6
        ln, = ax.plot(e, se, "-" if lab == "in-sample" else "--",
                      label=f"seed {r['seed']} ({lab}), tauSat {r['tauSat']:g}: Rm "
                            + (f"{r['Rm']:.0f} MPa" if r["Rm"] is not None else "none"))
        if r["Rm"] is not None:
            ax.plot(100 * r["at"], r["Rm"], "v" if a.target == "first" else "^", color=ln.get_color(), ms=8)
        m = e <= 1.0
        az.plot(e[m], se[m], "-" if lab == "in-sample" else "--", color=ln.get_color(),
                label=f"seed {r['seed']}: Rp0.2 {r['Rp02']:.1f}, Rp0.5 {r['Rp05']:.1f}")
        for k, off, mk in (("Rp02", 0.2, "o"), ("Rp05", 0.5, "s")):
            E = d["E"] / 1e6 / 100  # MPa per % strain
            az.plot([off, off + r[k] / E], [0, r[k]], ":", color=ln.get_color(), lw=0.6)
            az.plot(off + r[k] / E, r[k], mk, color=ln.get_color(), mfc="none")
    ax.axhspan(band[0], band[1], alpha=0.15, color="C3", label=f"Rm {target:.0f} +/- 5 %: {band[0]:.0f}-{band[1]:.0f} MPa")
    if a.material == "ni_rt":
        for k, col in (("Rp02", "C2"), ("Rp05", "C4")):
            az.axhspan(c_ref[k] - c_ref[k + "_unc"], c_ref[k] + c_ref[k + "_unc"], alpha=0.15, color=col,
                       label=f"BCR-661 {k.replace('Rp0', 'Rp0.')} {c_ref[k]:.0f} +/- {c_ref[k + '_unc']:.0f} MPa")
        az.set_ylim(200, 360)
    else:
        lo, hi = ref["nimonic75_600C"]["Rp02_range"]
        az.axhspan(lo, hi, alpha=0.15, color="C2", label=f"Rp0.2 band {lo:.0f}-{hi:.0f} MPa (estimate)")
    ax.set_xlabel("engineering strain (%)")
    ax.set_ylabel("engineering stress (MPa)")
    ax.set_title(f"{a.material}: tau0 {runs[0][0]['tau0']:.1f}, h0 {runs[0][0]['h0']:.0f} MPa; Rm = "
                 + ("the first Considere maximum (v)" if a.target == "first" else "the largest stress (^)"), fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    az.set_xlabel("engineering strain (%)")
    az.set_title("yield: offset lines at 0.2 and 0.5 %", fontsize=9)
    az.legend(fontsize=6.5, loc="lower right")
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    print(f"wrote {a.png}")
out = os.path.join(ROOT, "results", f"tensile_rm_seeds-{a.material}.json")
json.dump(summary, open(out, "w"), indent=1)
print(f"wrote {os.path.relpath(out, ROOT)}")
