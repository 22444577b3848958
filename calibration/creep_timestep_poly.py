# Creep clock error against cost on the default polycrystal of scripts/creep.py (issue 10,
# time scaling): the 500-sphere, 30-grain specimen (crystal_dem.creep.POLY_SPECIMEN, its
# calibrated rate constant and bond strength), 600 C, 160 MPa engineering stress, to 4.2 % creep
# strain, once per clock bound (maxStrainIncrement) and per number of re-equilibration blocks per
# cycle; t(2 %), t(4 %), the intact network's minimum rate (before the first break) and the creep
# strain at fixed times against the finest run, with the CPU time of each run (the machine is
# shared: CPU, not wall time): the speed-against-error plot of the polycrystal.
#   scripts/yade calibration/creep_timestep_poly.py [--bounds 1.6e-4,3.2e-4,6.4e-4,1.28e-3]
#        [--blocks 8] [--seeds 1] [--dir results/creep_timestep_poly] [--plot docs/figures/creep_timestep_poly.png]
#   PYTHONPATH=python /usr/bin/python3 calibration/creep_timestep_poly.py --report-only ...   # table and plot from the runs
# Resumable: each run writes its own JSON in --dir and is skipped when that file exists (runs
# can go in parallel processes, one --bounds / --blocks / --seeds subset each). The reference is
# the first bound of --bounds with the first --blocks, seed 1.
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from crystal_dem import creep, reference  # noqa: E402

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="creep_timestep_poly.py")
ap.add_argument("--bounds", default="1.6e-4,3.2e-4,6.4e-4,1.28e-3", help="clock bounds, the first is the reference")
ap.add_argument("--blocks", default="8", help="re-equilibration blocks (of 10 dynamic steps) per cycle, the first is the reference")
ap.add_argument("--seeds", default="1", help="packing and orientation seeds (the reference is seed 1)")
ap.add_argument("--stress", type=float, default=160.0)
ap.add_argument("--max-strain", type=float, default=0.042)
ap.add_argument("--hours-at", default="300,1000", help="times of the strain comparison [h] (primary, intact secondary)")
ap.add_argument("--dir", default=os.path.join(ROOT, "results", "creep_timestep_poly"))
ap.add_argument("--out", default=None, help="summary JSON (default: <dir>/summary.json)")
ap.add_argument("--plot", default=os.path.join(ROOT, "docs", "figures", "creep_timestep_poly.png"))
ap.add_argument("--report-only", action="store_true", help="no runs: table and plot from the JSON files in --dir")
args = ap.parse_args(argv)

bounds = [float(b) for b in args.bounds.split(",")]
blocks = [int(b) for b in args.blocks.split(",")]
seeds = [int(s) for s in args.seeds.split(",")]
hours_at = [float(h) for h in args.hours_at.split(",")]
P = creep.POLY_SPECIMEN
os.makedirs(args.dir, exist_ok=True)


def path(bound, eb, seed):
    return os.path.join(args.dir, f"b{bound:g}_e{eb}_s{seed}.json")


if not args.report_only:
    law = creep.default_law(polycrystal=True)
    strength = creep.default_tensile_strength(polycrystal=True)
    for seed in seeds:
        for eb in blocks:
            for bound in bounds:
                p = path(bound, eb, seed)
                if os.path.exists(p):
                    continue
                print(f"run: bound {bound:g}, {eb} blocks, seed {seed}", flush=True)
                r = creep.run_creep(stress=args.stress * 1e6, law=law, mode="engineering", hours=1e9, max_strain=args.max_strain,
                                    max_strain_increment=bound, tensile_strength=strength, grains=P["grains"], n=P["n"],
                                    seed=seed, equil_blocks=eb, progress_every=60)
                r["date"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
                json.dump(r, open(p, "w"))


def load(bound, eb, seed):
    p = path(bound, eb, seed)
    return json.load(open(p)) if os.path.exists(p) else None


def figures(r):
    t, e = (np.asarray(v) for v in r["curve"])
    nb = r["bonds_curve"]
    ib = next((k for k, v in enumerate(nb) if v < nb[0]), len(nb))  # the intact network: up to the first break
    it = creep.analyse(t[:ib], e[:ib]) if ib >= 10 else {}
    out = dict(bound=r["max_strain_increment"], blocks=r["equil_blocks"], seed=r["seed"], cycles=r["cycles"],
               cpu_s=r["cpu_s"], wall_s=r["wall_s"], cpu_equilibration_s=r["cpu_equilibration_s"],
               steps_per_cycle=r["steps_per_cycle_mean"], t2_h=(r["time_to_2pct_s"] or np.nan) / 3600,
               t4_h=(r["time_to_4pct_s"] or np.nan) / 3600, intact_min_rate=it.get("min_rate_per_s", np.nan),
               first_break_h=(r["first_break_s"] or np.nan) / 3600, bonds_broken=r["bonds_broken"],
               servo_error_mean=r["servo_error_mean"], servo_error_max=r["servo_error_max"],
               dt_reductions=r.get("dt_reductions", 0),
               # dynamic steps: the deterministic measure of the cost (CPU time on a shared machine is
               # not); a run without the record (the reference): cycles x the full blocks (the 1e-5
               # early exit is never reached on this specimen)
               steps=int(r.get("dynamic_steps") or r["cycles"] * 10 * r["equil_blocks"]))
    for h in hours_at:
        out[f"strain_at_{h:g}h"] = float(np.interp(h * 3600, t, e))
    return out


rows = []
for seed in seeds:
    for eb in blocks:
        for bound in bounds:
            r = load(bound, eb, seed)
            if r is not None:
                rows.append(figures(r))
ref = next((x for x in rows if x["bound"] == bounds[0] and x["blocks"] == blocks[0] and x["seed"] == 1), None)
if ref is None:
    sys.exit("creep_timestep_poly.py: the reference run (first bound, first blocks, seed 1) is missing")
keys = ["t2_h", "t4_h", "intact_min_rate"] + [f"strain_at_{h:g}h" for h in hours_at]
for x in rows:
    for k in keys:
        x[k + "_err"] = float(x[k] / ref[k] - 1)
print("| seed | bound | blocks | cycles | dynamic steps | CPU [s] | t(2 %) [h] | t(4 %) [h] | intact min rate [1/s] | "
      + " | ".join(f"strain at {h:g} h" for h in hours_at) + " | first break [h] | broken | servo error mean |")
for x in rows:
    print(f"| {x['seed']} | {x['bound']:g} | {x['blocks']} | {x['cycles']} | {x['steps']} | {x['cpu_s']:.0f} | "
          f"{x['t2_h']:.0f} ({x['t2_h_err']:+.2%}) | {x['t4_h']:.0f} ({x['t4_h_err']:+.2%}) | "
          f"{x['intact_min_rate']:.4g} ({x['intact_min_rate_err']:+.2%}) | "
          + " | ".join(f"{x[f'strain_at_{h:g}h']:.5f} ({x[f'strain_at_{h:g}h_err']:+.2%})" for h in hours_at)
          + f" | {x['first_break_h']:.0f} | {x['bonds_broken']} | {x['servo_error_mean']:.1e} |")
out = args.out or os.path.join(args.dir, "summary.json")
json.dump(dict(rows=rows, reference=dict(bound=bounds[0], blocks=blocks[0], seed=1), stress_MPa=args.stress,
               max_strain=args.max_strain, specimen=P), open(out, "w"), indent=1)
print(f"wrote {out}")

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
fig, ax = plt.subplots(figsize=(10, 5))
marks = dict(t2_h=("o", "t(2 %)"), t4_h=("s", "t(4 %)"), intact_min_rate=("^", "intact minimum rate"))
marks.update({f"strain_at_{h:g}h": ("v" if i == 0 else "d", f"strain at {h:g} h") for i, h in enumerate(hours_at)})
colors = dict(zip(marks, ("C0", "C1", "C2", "C3", "C4")))
for eb, ls, fill in zip(blocks, ("-", "--", ":"), ("full", "none", "none")):
    sel = sorted((x for x in rows if x["blocks"] == eb and x["seed"] == 1 and x is not ref), key=lambda x: x["steps"])
    if not sel:
        continue
    for k, (m, lab) in marks.items():
        ax.loglog([x["steps"] for x in sel], [max(abs(x[k + "_err"]), 1e-5) for x in sel], m + ls, color=colors[k],
                  fillstyle=fill, label=f"{lab}, {eb} blocks/cycle")
    for x in sel:
        ax.annotate(f"{x['bound']:.2g}, {x['cpu_s']:.0f} s CPU", (x["steps"], max(abs(x["t4_h_err"]), 1e-5)), fontsize=7,
                    xytext=(3, 4 if eb == blocks[0] else -10), textcoords="offset points")
# the specimen's seed scatter at the same settings, for scale: the clock's error should sit below it
for x in rows:
    if x["seed"] != 1 and x["blocks"] == blocks[0]:
        s1 = next((y for y in rows if y["seed"] == 1 and y["bound"] == x["bound"] and y["blocks"] == x["blocks"]), None)
        if s1 is None:
            continue
        for k in ("t2_h", "t4_h"):
            ax.axhline(abs(x[k] / s1[k] - 1), color=colors[k], lw=0.7, ls="-.",
                       label=f"{marks[k][1]}: seed {x['seed']} vs seed 1 at {x['bound']:g}")
ax.axvline(ref["steps"], color="gray", ls=":", lw=0.8)
ax.annotate(f"reference {bounds[0]:g}", (ref["steps"], 1.2e-4), fontsize=7, rotation=90)
ax.set_xlabel("dynamic steps of the run to %.1f %% creep strain (%d spheres, %d grains)" % (args.max_strain * 100, P["n"], P["grains"]))
ax.set_ylabel("relative difference from the reference")
ax.set_title("polycrystal creep clock: error against cost (labels: maxStrainIncrement, CPU)", fontsize=10)
ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
fig.tight_layout()
fig.savefig(args.plot, dpi=120)
print(f"wrote {args.plot}")
