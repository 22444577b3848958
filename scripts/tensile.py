# Tensile virtual test: uniaxial tension of a periodic bonded RVE with slipping bonds.
#   scripts/yade scripts/tensile.py [--material ni_600C|ni_rt] [--axis 001|011|111|123|h,k,l]
#        [--orientation w,x,y,z] [--grains N|spheres] [--specimen lattice|packing] [--cells 3] [--n 1000]
#        [--seed S] [--plastic FILE] [--tau0 MPa] [--hardening perfect|linear|voce] [--h0 MPa] [--tauSat MPa]
#        [--reform F] [--neighbours D] [--no-volumetric] [--tensile-strength MPa] [--strain 0.45] [--dstrain D] [--dstrain-late 0] [--late-from 0.01] [--damping G]
#        [--collider-every-step]
#        [--vtk DIR] [--out results/tensile.json] [--no-plot]
# Library and procedure: python/crystal_dem/tensile.py; usage: docs/usage.md ("Tensile virtual test").
import argparse
import json
import math
import os
import sys
import time

import numpy as np

from crystal_dem import reference, tensile

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="tensile.py")
ap.add_argument("--material", default="ni_600C", help="elastic target, an [elastic.*] entry of data/reference.toml")
ap.add_argument("--axis", default=None, help="single crystal: crystal axis along the load, 001|011|111|123|h,k,l (default 001)")
ap.add_argument("--orientation", default=None, help="single crystal: orientation quaternion w,x,y,z (crystal -> global; load along global z)")
ap.add_argument("--grains", default=None,
                help="polycrystal: N Voronoi grains (crystal_dem.polycrystal), or 'spheres' (every sphere its own "
                     "randomly oriented grain)")
ap.add_argument("--specimen", choices=["lattice", "packing"], default=None,
                help="lattice: FCC single-crystal block (default for a single crystal); packing: random packing with "
                     "the calibrated contact constants (default, and required, for a polycrystal)")
ap.add_argument("--cells", type=int, default=3, help="lattice: unit cells per side (4 spheres each)")
ap.add_argument("--n", type=int, default=1000, help="packing: number of spheres")
ap.add_argument("--seed", type=int, default=1, help="packing and orientation seed")
ap.add_argument("--params", help="packing: contact parameters (default calibration/params/<material>_imposed.json)")
ap.add_argument("--plastic", help="JSON with tau0, hardening, h0, tauSat (Pa), reformDistance, strengths "
                                  "(default calibration/params/<material>_plastic.json)")
ap.add_argument("--tau0", type=float, help="critical resolved shear stress [MPa] (overrides --plastic)")
ap.add_argument("--hardening", choices=["perfect", "linear", "voce"])
ap.add_argument("--h0", type=float, help="initial hardening modulus [MPa]")
ap.add_argument("--tauSat", type=float, help="Voce saturation stress [MPa]")
ap.add_argument("--reform", type=float, help="re-forming distance, fraction of the bond radius (0 = never)")
ap.add_argument("--neighbours", type=float, default=0.0,
                help="bonds between new neighbours when bonds re-form (AnisoBondSlip.neighbourDistance, issue 8): "
                     "-1 = within the detection factor the first bonds were formed with, F > 0 = within F (r1+r2), "
                     "0 = off (default; docs/validation.md 'Rm with new neighbours')")
ap.add_argument("--dt-estimate", choices=["lanczos", "gershgorin"],
                help="critical-step estimate of the guard (default: gershgorin for a re-forming polycrystal, the "
                     "calibration's; else the guard's, lanczos since 2026-12-15; the Rm runs "
                     "of docs/validation.md before that used gershgorin, and re-forming runs recompute it every step)")
ap.add_argument("--no-volumetric", action="store_true",
                help="packing: leave the volumetric term out (lambdaV = 0), as re-forming runs did before 2026-12-15")
ap.add_argument("--tensile-strength", type=float, help="bond tensile strength [MPa] (0 = never breaks)")
ap.add_argument("--gb-rule", choices=["dominant", "hill", "voigt", "series"],
                help="grain-boundary rule of the bonds between grains (default: the contact file's, else dominant; "
                     "docs/theory.md, 'Which rule for a polycrystal')")
ap.add_argument("--grain-seed", type=int, help="seed of the Voronoi grain seeds and orientations (default: --seed)")
ap.add_argument("--untextured", action="store_true",
                help="polycrystal: remove the degree-4 texture of the random orientation set (crystal_dem.polycrystal.untextured)")
ap.add_argument("--strain", type=float, default=0.45, help="final engineering strain")
ap.add_argument("--dstrain", type=float, default=None,
                help="true-strain increment per time step up to --late-from (rate = dstrain/dt); default 4e-6 for a "
                     "re-forming polycrystal (the setting its parameters were calibrated at, with --damping 0.8 and the "
                     "gershgorin step), else 2e-6; quasi-static check: docs/validation.md (4e-6: Rp0.2 and the first "
                     "maximum within 0.7 %% of the slow limit on 500 spheres)")
ap.add_argument("--dstrain-late", type=float, default=0.0,
                help="true-strain increment per step from --late-from on (default 0 = --dstrain throughout); the cheap "
                     "large-strain setting of docs/validation.md 'The tensile test at a converged rate': --dstrain 4e-6 "
                     "--dstrain-late 8e-6 --damping 0.8, first maximum +0.3 to +2.1 %% of the slow limit at 1.9x fewer steps")
ap.add_argument("--late-from", type=float, default=0.01, help="engineering strain where --dstrain-late takes over (default 0.01)")
ap.add_argument("--damping", type=float, default=None,
                help="NewtonIntegrator local damping (default 0.8 for a re-forming polycrystal, else 0.2; 0.8 shortens the flow-stress transient, the slow limit "
                     "is the same within 0.5 %%: docs/validation.md)")
ap.add_argument("--collider-every-step", action="store_true",
                help="YADE's own collider test (every step while the cell is pulled) instead of PeriCollideTrigger "
                     "(docs/performance.md, 'The tensile test's step'; the same results to round-off)")
ap.add_argument("--vtk", help="directory for VTK snapshots (spheres and bonds) at a few strains, for ParaView")
ap.add_argument("--out", default=os.path.join(ROOT, "results", "tensile.json"))
ap.add_argument("--no-plot", action="store_true")
ap.add_argument("--replot", metavar="JSON", help="only redraw the plot of an earlier run's JSON (to the PNG beside --out)")
args = ap.parse_args(argv)


def reference_bands(material, grains):
    """{quantity: (low, high)} of the tensile reference for the plot (polycrystals only)."""
    if grains is None:
        return {}
    r = reference.load()["tensile"]
    if material == "ni_rt":
        c = r["nimonic75_rt_bcr661"]
        return {k: (c[k] - u, c[k] + u) for k, u in (("Rp02", c["Rp02_unc"]), ("Rp05", c["Rp05_unc"]), ("Rm", 0.05 * c["Rm"]))}
    if material == "ni_600C":
        c = r["nimonic75_600C"]
        return {"Rp02": tuple(c["Rp02_range"]), "Rm": tuple(c["Rm_range"])}
    return {}


sys.path.insert(0, os.path.join(ROOT, "calibration"))
from tensile_considere import RM_HALF_WIDTH, first_maximum  # noqa: E402

if args.replot:
    d = json.load(open(args.replot))
    if "Rm_first" not in d:  # runs made before the first maximum was reported
        d.update(first_maximum(d["curve"]["eps_true"], d["curve"]["sigma_true"]))
    png = os.path.splitext(args.out if "--out" in argv else args.replot)[0] + ".png"
    tensile.plot(d["curve"], d, png, title=f"{d['material']}, {d['orientation']}, {d['n']} spheres"
                 + (f", new neighbours {d['neighbour_distance']:g}" if d.get("neighbour_distance") else ""),
                 ref=reference_bands(d["material"], (d.get("polycrystal") or {}).get("grains")))
    print(f"wrote {png}")
    sys.exit(0)


def fail(msg):
    print(f"tensile.py: error: {msg}", file=sys.stderr)
    sys.exit(2)


try:
    crystal = np.array(reference.elastic_target(args.material)) * 1e9
except KeyError as e:
    fail(e.args[0])
if args.strain <= 0 or not math.isfinite(args.strain):
    fail(f"--strain {args.strain}: must be > 0")
if not 0 <= args.dstrain_late < 1e-3 or not math.isfinite(args.dstrain_late):
    fail(f"--dstrain-late {args.dstrain_late}: must be in [0, 1e-3) (0 = --dstrain throughout)")
if not args.late_from > 0 or not math.isfinite(args.late_from):
    fail(f"--late-from {args.late_from}: must be > 0")
if args.n < 8:
    fail(f"--n {args.n}: a packing needs at least 8 spheres")
if args.cells < 1:
    fail(f"--cells {args.cells}: must be >= 1")

# plastic parameters: file, then options
pfile = args.plastic or os.path.join(ROOT, "calibration", "params", f"{args.material}_plastic.json")
plastic, psource = {}, "options"
if os.path.exists(pfile):
    pj = json.load(open(pfile))
    plastic = {k: pj[k] for k in tensile.PLASTIC_KEYS if k in pj}
    psource = os.path.relpath(pfile, ROOT)
elif args.plastic:
    fail(f"--plastic {args.plastic}: no such file")
for opt, key, scale in (("tau0", "tau0", 1e6), ("hardening", "hardening", None), ("h0", "h0", 1e6),
                        ("tauSat", "tauSat", 1e6), ("reform", "reformDistance", 1), ("tensile_strength", "tensileStrength", 1e6)):
    v = getattr(args, opt)
    if v is not None:
        plastic[key] = v * scale if scale else v
        psource = psource + " + options" if "options" not in psource else psource
if "tau0" not in plastic:
    fail(f"no plastic parameters: no {os.path.relpath(pfile, ROOT)} and no --tau0")
try:
    tensile.check_plastic(plastic)
except ValueError as e:
    fail(e.args[0])

# Defaults of the loading setting. A re-forming polycrystal (the large-strain model: the ni_rt
# file's, and every Rm calibration of docs/validation.md) runs by default at the setting its
# plastic parameters were calibrated at: 4e-6 per step, damping 0.8, the Gershgorin step (Rp0.2
# and the first Considere maximum within 0.7 % of the slow limit; 93,000 steps to 45 %). Why not
# the old defaults (2e-6, damping 0.2, the Lanczos step): twice the steps, and a run that differs
# in any detail from the calibration's follows another trajectory of the network, so it does not
# reproduce the calibrated figures (docs/validation.md, "Room temperature: a smaller h0 ...", item 1). Everything else
# (single crystals, the main job's elastic-plastic row without re-forming) keeps 2e-6 / 0.2 / the
# guard's estimate.
CALIBRATED_SETTING = dict(dstrain=4e-6, damping=0.8, dt_estimate="gershgorin")
calibrated_setting = args.grains is not None and plastic.get("reformDistance", 0) > 0
for k, v in (CALIBRATED_SETTING if calibrated_setting else dict(dstrain=2e-6, damping=0.2, dt_estimate=None)).items():
    if getattr(args, k) is None:
        setattr(args, k, v)
if not 0 < args.dstrain < 1e-3:
    fail(f"--dstrain {args.dstrain}: must be in (0, 1e-3)")
if not 0 <= args.damping < 1:
    fail(f"--damping {args.damping}: must be in [0, 1)")

poly = None
if args.grains is not None:
    if args.axis or args.orientation:
        fail("--grains makes a polycrystal: do not give --axis or --orientation")
    kind = args.specimen or "packing"
    if kind != "packing":
        fail("a polycrystal needs --specimen packing")
    axis = (0, 0, 1)
else:
    kind = args.specimen or "lattice"
    try:
        axis = tensile.parse_axis(args.axis or "001")
    except ValueError as e:
        fail(e.args[0])

contact = None
if kind == "packing":
    cfile = args.params or os.path.join(ROOT, "calibration", "params", f"{args.material}_imposed.json")
    if not os.path.exists(cfile):
        fail(f"no contact parameters {cfile}: run calibration/calibrate.py --material {args.material}")
    contact = json.load(open(cfile))
    # re-forming and the volumetric term together since 2026-12-15 (issue 8: the sites keep their
    # own references, docs/theory.md "Re-forming with the volumetric term"); before, re-forming
    # ran without the term, which --no-volumetric still gives (the Rm runs of docs/validation.md
    # made before that date)
    if args.no_volumetric and contact.get("lambdaV", 0) > 0:
        print(f"note: --no-volumetric: running without the volumetric term (lambdaV {contact['lambdaV'] / 1e9:.1f} GPa "
              f"in {os.path.relpath(cfile, ROOT)}): C12 and the bulk modulus come out low (docs/validation.md)")
        contact = dict(contact, lambdaV=0.0)

from yade import Quaternion  # noqa: E402

orientations = None
grain_ids = None
if args.grains is not None:
    from crystal_dem import packing
    pos, radii, box = packing.random_packing(args.n, seed=args.seed, radius=1e-3)
    if args.grains == "spheres":
        q = np.random.default_rng(args.seed).normal(size=(args.n, 4))
        q /= np.linalg.norm(q, axis=1)[:, None]
        orientations = [Quaternion(*map(float, x)) for x in q]
        grain_ids = np.arange(args.n)
        poly = dict(grains=args.n, rule="every sphere its own grain, orientations uniform on SO(3)")
    else:
        try:
            ng = int(args.grains)
        except ValueError:
            fail(f"--grains {args.grains}: a number of grains or 'spheres'")
        try:
            from crystal_dem import polycrystal
        except ImportError:
            fail("--grains N needs crystal_dem.polycrystal (branch 'poly', not merged yet); use --grains spheres")
        try:
            pc = polycrystal.voronoi_grains(pos, box, n_grains=ng, seed=args.seed if args.grain_seed is None else args.grain_seed,
                                            radii=radii)
        except ValueError as e:
            fail(e.args[0])
        if args.untextured:
            gq, uinfo = polycrystal.untextured(pc.grain_quats, pc.grain_volumes())
            pc.grain_quats = gq
            pc.quats = gq[pc.grain]
            print(f"untextured orientation set: texture index {uinfo['texture_index_before']:.3f} -> "
                  f"{uinfo['texture_index_after']:.1e} (grains turned by {uinfo['turn_mean_deg']:.1f} deg on average)")
        orientations = [Quaternion(*map(float, x)) for x in pc.quats]
        grain_ids = np.asarray(pc.grain)
        poly = dict(grains=ng, rule="periodic Voronoi grains (crystal_dem.polycrystal)", stats=pc.stats(),
                    grain_seed=args.seed if args.grain_seed is None else args.grain_seed, untextured=bool(args.untextured),
                    texture_index=polycrystal.texture_index(pc.grain_quats, pc.grain_volumes()))
        print(f"polycrystal: {ng} Voronoi grains, {args.n / ng:.1f} spheres per grain")
elif args.orientation:
    q = [float(v) for v in args.orientation.split(",")]
    if len(q) != 4 or np.linalg.norm(q) == 0:
        fail(f"--orientation {args.orientation}: four numbers w,x,y,z")
    orientations = Quaternion(*q)
    orientations.normalize()
    if kind == "lattice":
        fail("--orientation needs --specimen packing (the lattice block is turned by --axis)")

print(f"material {args.material}: crystal C11={crystal[0]/1e9:.1f} C12={crystal[1]/1e9:.1f} C44={crystal[2]/1e9:.1f} GPa")
print(f"plastic parameters ({psource}): " + ", ".join(
    f"{k}={v / 1e6:.1f} MPa" if k in ("tau0", "h0", "tauSat", "tensileStrength", "bendingStrength", "twistingStrength")
    else f"{k}={v}" for k, v in plastic.items()))
setting_is_calibrated = calibrated_setting and all(getattr(args, k) == v for k, v in CALIBRATED_SETTING.items())
print(f"loading: {args.dstrain:g} true strain per step" + (f" ({args.dstrain_late:g} from {args.late_from:g} on)"
                                                          if args.dstrain_late else "")
      + f", damping {args.damping:g}, {args.dt_estimate or 'the guard default'} step estimate"
      + ("  (the setting the re-forming polycrystal's parameters were calibrated at)" if setting_is_calibrated else ""))
try:
    spec = tensile.Specimen(crystal, plastic, kind=kind, axis=axis, cells=args.cells, n=args.n, seed=args.seed,
                            contact=contact, orientations=orientations, damping=args.damping, gb_rule=args.gb_rule,
                            neighbour_distance=args.neighbours, dt_estimate=args.dt_estimate,
                            collider_trigger=not args.collider_every_step)
except ValueError as e:
    fail(e.args[0])
cpu0 = time.process_time()  # CPU of the whole process (every OpenMP thread): the comparable cost on a shared machine
rec = tensile.run_tension(spec, strain=args.strain, dstrain=args.dstrain, vtk_dir=args.vtk,
                          sphere_data=dict(grain=grain_ids) if grain_ids is not None else None,
                          dstrain_late=args.dstrain_late or None, late_from=args.late_from)
rec["cpu_s"] = time.process_time() - cpu0
res = tensile.analyse(rec)
# Rm of this model is the FIRST Considere maximum (theta = d sigma/d eps falls to sigma, slopes
# over +/-0.025 of true strain): it converges with the rate and a real specimen necks there; the
# largest engineering stress to the end (res["Rm"], kept under that key for the older tables) is on
# polycrystals the fixed network's late rise, which is not converged at any affordable rate
# (docs/validation.md, "The tensile test at a converged rate"). One definition for the script and the
# calibrations: calibration/tensile_considere.py first_maximum.
res.update(first_maximum(rec["eps_true"], rec["sigma_true"]))

# reference values
ref_plot = reference_bands(args.material, args.grains)


def largest_note(r):
    if r["Rm_at_end"]:
        return "(the last point of the run)"
    if r["Rm_first"] and r["uniform_elongation"] > r["Rm_first_at"] + 0.01:
        return "(not Rm: past the first maximum, the network's late rise, not converged with the rate)"
    return "(at the first maximum)"


ref = reference.load()["tensile"]
lines = []
if args.material == "ni_rt" and args.grains is not None:
    c = ref["nimonic75_rt_bcr661"]
    for k, key, unc in (("Rp02", "Rp02", c["Rp02_unc"]), ("Rp05", "Rp05", c["Rp05_unc"]), ("Rm", "Rm", 0.05 * c["Rm"])):
        t = c[key]
        v = res["Rm_first"] if k == "Rm" else res[k]
        lines.append(f"  {k:5s} {('%.1f' % (v / 1e6)) if v else '  n/a':>8s} MPa   BCR-661 {t:.0f} +/- {unc:.0f} MPa"
                     + (f"   error {100 * (v / 1e6 / t - 1):+.1f} %" if v else "")
                     + ("   (the first Considere maximum)" if k == "Rm" and v else "")
                     + ("   (no Considere maximum before the end of the run)" if k == "Rm" and not v else ""))
    lines.append(f"  largest engineering stress to the end {res['Rm'] / 1e6:.1f} MPa at {100 * res['uniform_elongation']:.1f} %: "
                 f"error {100 * (res['Rm'] / 1e6 / c['Rm'] - 1):+.1f} % " + largest_note(res))
elif args.material == "ni_600C" and args.grains is not None:
    c = ref["nimonic75_600C"]
    for k, rng in (("Rp02", c["Rp02_range"]), ("Rm", c["Rm_range"])):
        v = res["Rm_first"] if k == "Rm" else res[k]
        inside = v is not None and rng[0] <= v / 1e6 <= rng[1]
        verdict = "inside" if inside else ("OUTSIDE" if v is not None else "not reached")
        if k == "Rm":
            verdict += " (the first Considere maximum)" if v else " (no Considere maximum before the end: run to larger strain)"
        lines.append(f"  {k:5s} {('%.1f' % (v / 1e6)) if v else '  n/a':>8s} MPa   600 C band {rng[0]:.0f}-{rng[1]:.0f} MPa "
                     f"(estimate): {verdict}")
    lines.append(f"  largest engineering stress to the end {res['Rm'] / 1e6:.1f} MPa at {100 * res['uniform_elongation']:.1f} % "
                 + largest_note(res))
print(f"\nresult ({spec.orientation_kind}, {spec.n} spheres, {rec['steps']} steps, {rec['wall_s']:.0f} s wall, "
      f"{rec['cpu_s']:.0f} s CPU"
      + (f", grain-boundary rule {spec.gb_rule}" if args.grains is not None else "") + "):")
print(f"  E     {res['E'] / 1e9:8.1f} GPa")
for k in ("Rp02", "Rp05"):
    print(f"  {k:5s} {('%.1f' % (res[k] / 1e6)) if res[k] else '  n/a':>8s} MPa")
if res["Rm_first"]:
    print(f"  Rm    {res['Rm_first'] / 1e6:8.1f} MPa at engineering strain {res['Rm_first_at']:.4f}  (the first Considere "
          f"maximum: theta = sigma, slopes over +/-{RM_HALF_WIDTH:g} of true strain)")
else:
    print(f"  Rm        n/a      (no Considere maximum before the end: theta stays above sigma)")
print(f"  largest engineering stress {res['Rm'] / 1e6:.1f} MPa at engineering strain {res['uniform_elongation']:.4f}"
      + ("  (the last point)" if res["Rm_at_end"] else ""))
if kind == "lattice":
    m = tensile.schmid_factor(axis)
    if res["Rp02"]:
        print(f"  Schmid factor {m:.4f}: Rp0.2 x m / tau0 = {res['Rp02'] * m / plastic['tau0']:.3f}")
if lines:
    print("against the reference:")
    print("\n".join(lines))
out = dict(material=args.material, crystal=crystal.tolist(), specimen=kind, orientation=spec.orientation_kind,
           axis=list(axis) if args.grains is None else None, polycrystal=poly, n=spec.n, bonds=spec.nbonds0,
           cells=args.cells if kind == "lattice" else None, seed=args.seed, plastic=plastic, plastic_source=psource,
           contact=contact, grain_boundary_rule=spec.gb_rule, damping=args.damping, dt=spec.dt,
           dt_estimate=spec.dt_estimate, neighbour_distance=spec.neighbour_distance, collider_trigger=spec.trigger is not None,
           **res, curve={k: v for k, v in rec.items()
                                                                            if isinstance(v, (list, dict))},
           failed=rec["failed"], steps=rec["steps"], wall_s=rec["wall_s"], cpu_s=rec["cpu_s"], rate=rec["rate"], dstrain=rec["dstrain"], late=rec.get("late"),
           schmid_factor=tensile.schmid_factor(axis) if args.grains is None else None,
           calibrated_setting=bool(setting_is_calibrated))
os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
json.dump(out, open(args.out, "w"), indent=1)
print(f"wrote {args.out}")
if not args.no_plot:
    png = os.path.splitext(args.out)[0] + ".png"
    tensile.plot(rec, res, png, title=f"{args.material}, {spec.orientation_kind}, {spec.n} spheres"
                 + (f", new neighbours {spec.neighbour_distance:g}" if spec.neighbour_distance else ""), ref=ref_plot)
    print(f"wrote {png}")
