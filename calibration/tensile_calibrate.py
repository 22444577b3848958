"""First plastic calibration (issue 9 item 4): tau0 and the initial hardening h0 of the
bonds so that a polycrystal RVE reproduces Rp0.2 and Rp0.5 of a tensile target.

    /usr/bin/python3 calibration/tensile_calibrate.py --material ni_rt      # BCR-661, room temperature
    /usr/bin/python3 calibration/tensile_calibrate.py --material ni_600C    # 600 C band (an estimate)

Each trial is one run of scripts/tensile.py (random packing, 50 Voronoi grains with the
'dominant' grain-boundary rule by default (--grains spheres: every sphere its own grain, as the
first calibration), the calibrated elastic contact constants of the material, Voce hardening)
to a small strain, past Rp0.5. Runs are cached under results/tensile_calibration/ by their
parameters, so an interrupted calibration resumes.

Iteration (why it converges fast): rate-independent plasticity with a yield stress that
scales with tau0 makes Rp0.2 / tau0 =: M_eff (the model's Taylor factor) nearly constant, so
tau0 <- tau0 Rp0.2_target / Rp0.2 is a Newton step; the strain hardening between the two
offsets, Rp0.5 - Rp0.2, is the polycrystal's gradual yield plus M_eff^2 h0 (0.005 - 0.002)
(Taylor: d sigma / d eps_p = M^2 d tau / d Gamma), so h0 is moved by the missing difference
over M_eff^2 * 0.003. Writes calibration/params/<material>_plastic.json.

tauSat (Voce saturation) controls Rm, which needs large strain with re-forming; it is not
calibrated here (docs/validation.md, "Plastic calibration": what the model gives).
"""
import argparse
import hashlib
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
from crystal_dem import reference  # noqa: E402
from crystal_dem.sweeps import run_tensile_cached  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--material", default="ni_rt", choices=["ni_rt", "ni_600C"])
ap.add_argument("--n", type=int, default=500)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--strain", type=float, default=0.008)
ap.add_argument("--tau0", type=float, help="first guess [MPa] (default Rp0.2 / 3.06, the Taylor factor)")
ap.add_argument("--h0", type=float, default=640.0, help="first guess [MPa]")
ap.add_argument("--tauSat", type=float, default=400.0, help="Voce saturation [MPa] (not calibrated here)")
ap.add_argument("--iterations", type=int, default=4)
ap.add_argument("--grains", default="50", help="Voronoi grains (default 50), or 'spheres' (every sphere its own grain, "
                                              "the first calibration of 2026-12-14)")
ap.add_argument("--gb-rule", default="dominant", help="grain-boundary rule (docs/theory.md: dominant is the default)")
ap.add_argument("--dstrain", type=float, default=2e-6, help="true-strain increment per step (docs/validation.md: rate study)")
ap.add_argument("--damping", type=float, default=0.2,
                help="NewtonIntegrator damping (0.2: the calibrations of docs/validation.md; scripts/tensile.py's default "
                     "is 0.2 as well; 0.8 moves Rp0.2 by 0.15 %% at 4e-6, docs/validation.md)")
ap.add_argument("--jobs", type=int, default=1)
args = ap.parse_args()

ref = reference.load()
taylor = ref["slip"]["fcc"]["taylor_factor_random_fcc"]
if args.material == "ni_rt":
    c = ref["tensile"]["nimonic75_rt_bcr661"]
    target = dict(Rp02=c["Rp02"], Rp05=c["Rp05"])
    tol = dict(Rp02=c["Rp02_unc"] / 2, Rp05=c["Rp05_unc"] / 2)
    source = "BCR-661 certificate [tensile.nimonic75_rt_bcr661]"
else:
    c = ref["tensile"]["nimonic75_600C"]
    lo, hi = c["Rp02_range"]
    target = dict(Rp02=0.5 * (lo + hi))  # the band's centre; Rp0.5 is not given at 600 C
    tol = dict(Rp02=0.25 * (hi - lo))
    source = "[tensile.nimonic75_600C] band centre (an estimate, not certified data)"
CACHE = os.path.join(ROOT, "results", "tensile_calibration")
os.makedirs(CACHE, exist_ok=True)


def run(tau0, h0):
    key = dict(material=args.material, n=args.n, seed=args.seed, strain=args.strain, tau0=round(tau0, 3),
               h0=round(h0, 3), tauSat=args.tauSat)
    if args.grains != "spheres" or args.dstrain != 2e-6:  # keys of the 2026-12-14 runs unchanged
        key.update(grains=args.grains, gb_rule=args.gb_rule, dstrain=args.dstrain)
    if args.damping != 0.2:
        key.update(damping=args.damping)
    name = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:12]
    out = os.path.join(CACHE, f"{args.material}-{name}.json")
    opts = ["--material", args.material, "--grains", args.grains, "--n", str(args.n), "--seed", str(args.seed),
            "--gb-rule", args.gb_rule, "--dstrain", str(args.dstrain), "--damping", f"{args.damping:g}", "--dstrain-late", "0",
            "--tau0", f"{tau0:.3f}", "--hardening", "voce", "--h0", f"{h0:.3f}", "--tauSat", f"{args.tauSat}",
            "--reform", "0", "--strain", str(args.strain)]
    d = run_tensile_cached(opts, out)
    return dict(tau0=tau0, h0=h0, Rp02=d["Rp02"] / 1e6, Rp05=d["Rp05"] / 1e6, E=d["E"] / 1e9, wall_s=d["wall_s"],
                file=os.path.relpath(out, ROOT))


tau0 = args.tau0 or target["Rp02"] / taylor
h0 = args.h0
history = []
for it in range(args.iterations):
    r = run(tau0, h0)
    r["M_eff"] = r["Rp02"] / tau0
    history.append(r)
    err = {k: r[k] - target[k] for k in target}
    print(f"iteration {it}: tau0 {tau0:.2f} MPa, h0 {h0:.1f} MPa -> Rp0.2 {r['Rp02']:.1f}, Rp0.5 {r['Rp05']:.1f} MPa "
          f"(M_eff = Rp0.2/tau0 = {r['M_eff']:.3f}; errors " + ", ".join(f"{k} {v:+.1f}" for k, v in err.items()) + ")",
          flush=True)
    if all(abs(err[k]) <= tol[k] for k in target):
        break
    M = r["M_eff"]
    new_tau0 = tau0 * target["Rp02"] / r["Rp02"]
    if "Rp05" in target:
        d_target = target["Rp05"] - target["Rp02"]
        d_now = r["Rp05"] - r["Rp02"]
        h0 = max(0.0, h0 + (d_target - d_now) / (M * M * 0.003))
    tau0 = new_tau0
best = min(history, key=lambda r: sum(abs(r[k] - target[k]) / tol[k] for k in target))
out = dict(tau0=best["tau0"] * 1e6, hardening="voce", h0=best["h0"] * 1e6, tauSat=args.tauSat * 1e6,
           reformDistance=0.0, material=args.material, target=target, tolerance=tol, target_source=source,
           result=dict(Rp02=best["Rp02"], Rp05=best["Rp05"], E_GPa=best["E"]),
           M_eff=best["Rp02"] / best["tau0"], taylor_factor_random_fcc=taylor,
           rve=dict(n=args.n, seed=args.seed, grains="every sphere its own grain" if args.grains == "spheres" else
                    f"{args.grains} Voronoi grains", grain_boundary_rule=args.gb_rule, dstrain=args.dstrain,
                    strain=args.strain),
           history=history, note="written by calibration/tensile_calibrate.py; stresses in Pa (history in MPa); "
                                 "tauSat not calibrated (Rm needs large strain with re-forming)")
pfile = os.path.join(ROOT, "calibration", "params", f"{args.material}_plastic.json")
json.dump(out, open(pfile, "w"), indent=1)
print(f"wrote {os.path.relpath(pfile, ROOT)}: tau0 {best['tau0']:.2f} MPa, h0 {best['h0']:.1f} MPa; "
      f"Rp0.2 {best['Rp02']:.1f}, Rp0.5 {best['Rp05']:.1f} MPa; M_eff {out['M_eff']:.3f} (Taylor {taylor})")
