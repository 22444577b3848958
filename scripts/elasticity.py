# Elasticity virtual test: C11, C12, C44 of a periodic bonded RVE against a target.
#   scripts/yade scripts/elasticity.py [--material ni_600C] [--formulation imposed]
#        [--n 1000] [--seed S] [--held-out S1,S2|none] [--orientation w,x,y,z|random]
#        [--params FILE] [--affine] [--strain 1e-5] [--tol 1e-4] [--out results/elasticity.json] [--no-plot]
#        [--grains N|spheres] [--euler FILE] [--grain-seed S] [--gb-rule dominant|hill|voigt|series]
# With --grains (or --euler) the RVE is a polycrystal of periodic Voronoi grains
# (crystal_dem.polycrystal) and the result is its isotropic K, G, E against the Voigt, Reuss
# and Hill averages of the target crystal (docs/validation.md, "Polycrystal elasticity").
# Contact parameters come from --params, else calibration/params/<material>_<formulation>.json
# (written by calibration/calibrate.py), else the affine estimate for the target.
# Without --seed (the README's main job) it runs seed 1, one of the packings the parameters
# were calibrated on (in-sample), and seed 4, which the calibration never saw (held out), and
# reports both against the target. With --seed S it runs that packing only (plus --held-out).
import argparse
import json
import os
import sys
import time

import numpy as np

from crystal_dem import calibrate, packing, reference, rve

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="elasticity.py")
ap.add_argument("--material", default="ni_600C", help="target: an [elastic.*] entry of data/reference.toml")
ap.add_argument("--formulation", default="imposed", choices=["imposed", "emergent"])
ap.add_argument("--n", type=int, default=1000, help="number of spheres (1000: about 0.3 %% seed scatter, see docs/validation.md)")
ap.add_argument("--seed", type=int, help="packing seed (default: 1, plus the held-out seed 4)")
ap.add_argument("--held-out", default=None,
                help="further seeds to run and report beside --seed, comma-separated, or 'none' "
                     "(default: 4 when --seed is not given, none otherwise)")
ap.add_argument("--orientation", default="1,0,0,0", help="crystal orientation quaternion w,x,y,z, or 'random'")
ap.add_argument("--params", help="JSON file with contact parameters")
ap.add_argument("--affine", action="store_true", help="skip relaxation (affine response only)")
ap.add_argument("--strain", type=float, default=1e-5)
ap.add_argument("--tol", type=float, default=1e-4, help="relaxation tolerance (relative stress change per 100 steps)")
ap.add_argument("--relax-steps", type=int, help="relax exactly this many steps per strain (instead of --tol)")
ap.add_argument("--out", default=os.path.join(ROOT, "results", "elasticity.json"))
ap.add_argument("--no-plot", action="store_true")
ap.add_argument("--grains", help="polycrystal: number of Voronoi grains, or 'spheres' (every sphere its own grain)")
ap.add_argument("--euler", help="polycrystal: file of Bunge Euler angles (phi1 Phi phi2, degrees), one grain a line")
ap.add_argument("--grain-seed", type=int, help="seed of the grain seeds and orientations (default: the packing seed)")
ap.add_argument("--gb-rule", choices=["dominant", "hill", "voigt", "series"],
                help="grain-boundary rule of the bonds (default: the parameter file's, else dominant; docs/theory.md)")
args = ap.parse_args(argv)
poly = args.grains is not None or args.euler is not None

target = np.array(reference.elastic_target(args.material)) * 1e9
seed = 1 if args.seed is None else args.seed
if args.held_out is None:
    held_out = [4] if args.seed is None else []
elif args.held_out.strip().lower() in ("", "none"):
    held_out = []
else:
    held_out = [int(v) for v in args.held_out.split(",")]
held_out = [s for i, s in enumerate(held_out) if s != seed and s not in held_out[:i]]
if args.orientation == "random":
    q = np.random.default_rng(seed).normal(size=4)
    orientation = tuple(q / np.linalg.norm(q))
else:
    orientation = tuple(float(v) for v in args.orientation.split(","))

pfile = args.params or os.path.join(ROOT, "calibration", "params", f"{args.material}_{args.formulation}.json")
if os.path.exists(pfile):
    params = json.load(open(pfile))
    source = os.path.relpath(pfile, ROOT)
else:
    if args.formulation != "imposed":
        sys.exit(f"no calibrated parameters in {pfile}; run calibration/calibrate.py --formulation {args.formulation}")
    rho = 4.06  # sum A L / V of the default packing; refined by calibration
    cs, lam = calibrate.solve_imposed(target, rho)
    params = dict(C11=cs[0], C12=cs[1], C44=cs[2], lambdaV=lam, formulation="imposed")
    source = "affine estimate (uncalibrated)"
if poly:
    params = dict(params)
    from crystal_dem import polycrystal
    params["grainBoundaryRule"] = polycrystal.virtual_test_gb_rule(params, args.gb_rule)  # the rule of every polycrystal virtual test
print(f"target {args.material}: C11={target[0]/1e9:.1f} C12={target[1]/1e9:.1f} C44={target[2]/1e9:.1f} GPa")
print(f"contact parameters ({source}): " + ", ".join(
    f"{k}={v/1e9:.2f} GPa" if k in ("C11", "C12", "C44", "lambdaV") else f"{k}={v}" for k, v in params.items()
    if not isinstance(v, (dict, list))))


def sample_label(s):
    """Whether packing seed s (at this size) was one the parameters were calibrated on."""
    cal = params.get("seeds")
    if cal is None:
        return "parameters name no calibration seeds"
    if params.get("packing", 3) != packing.ALGORITHM:  # calibrated on packings this generator no longer makes
        return "held out (calibrated on other packings)"
    if s in cal and int(params.get("n", -1)) == args.n and params.get("material", args.material) == args.material:
        return "in-sample (calibration seed)"
    return "held out"


def grains_for(s):
    """Per-sphere orientations of the polycrystal on packing seed s, and the builder."""
    from scipy.spatial.transform import Rotation
    from crystal_dem import polycrystal
    gseed = s if args.grain_seed is None else args.grain_seed
    built = {}

    def make(pos, radii, box):
        if args.grains == "spheres":
            q = Rotation.random(len(pos), random_state=gseed).as_quat()
            built["stats"] = dict(grains=len(pos), spheres=len(pos), note="every sphere its own grain")
            return np.c_[q[:, 3:], q[:, :3]]
        ng = None if args.grains is None else int(args.grains)
        if ng is None:
            ng = len(polycrystal.read_euler_file(args.euler))
        pcx = polycrystal.voronoi_grains(pos, box, n_grains=ng, seed=gseed, euler_file=args.euler, radii=radii)
        built["stats"] = pcx.stats()
        built["poly"] = pcx
        return pcx.quats
    return make, built


def run_poly(s):
    from crystal_dem import polycrystal
    t0 = time.time()
    make, built = grains_for(s)
    r = rve.RVE(params, n=args.n, seed=s, orientations=make)
    C, Ca, steps = r.stiffness(amp=args.strain, tol=None if args.affine else args.tol, fixed_steps=args.relax_steps)
    wall = time.time() - t0
    res, aff = r.isotropic_constants(C), r.isotropic_constants(Ca)
    bounds = polycrystal.hill_average(*target)
    gb = [i.phys.misorientation for i in rve.ys.bonds()]
    gbf = float(np.mean(np.array(gb) > 1e-4))
    st = built["stats"]
    print(f"\nseed {s}: polycrystal, {st['grains']} grains ({r.n} spheres, {r.nbonds} bonds, "
          f"{100*gbf:.0f} % grain-boundary bonds, rule {params['grainBoundaryRule']}; {steps} steps, {wall:.0f} s)")
    if "esd_mean" in st:
        print(f"  grain size (equivalent-sphere diameter) {st['esd_mean']*1e3:.2f} +- {st['esd_std']*1e3:.2f} mm, "
              f"{st['spheres_per_grain_mean']:.1f} spheres per grain ({st['spheres_per_grain_min']}..{st['spheres_per_grain_max']})")
    print(f"{'':4s}{'model':>9s}{'Voigt':>9s}{'Reuss':>9s}{'Hill':>9s}{'vs Hill':>9s}{'affine':>9s}   (GPa)")
    errors = {}
    for k in ("K", "G", "E"):
        errors[k] = res[k] / bounds["hill"][k] - 1
        print(f"{k:4s}{res[k]/1e9:9.1f}{bounds['voigt'][k]/1e9:9.1f}{bounds['reuss'][k]/1e9:9.1f}{bounds['hill'][k]/1e9:9.1f}"
              f"{100*errors[k]:8.1f}%{aff[k]/1e9:9.1f}")
    inside = {k: bool(bounds["reuss"][k] * (1 - 1e-9) <= res[k] <= bounds["voigt"][k] * (1 + 1e-9)) for k in ("G", "E")}
    print(f"nu {res['nu']:.3f} (Hill {bounds['hill']['nu']:.3f}); E, G between Reuss and Voigt: "
          f"{'yes' if all(inside.values()) else 'NO'}; anisotropy residual {100*res['anisotropy']:.2f} % of the tensor norm")
    return dict(seed=s, sample="polycrystal", n=r.n, bonds=r.nbonds, coordination=r.coordination,
                grain_seed=s if args.grain_seed is None else args.grain_seed, grains=st,
                grain_boundary_bond_fraction=gbf, misorientation_mean_deg=float(np.mean(gb)),
                grain_boundary_rule=params["grainBoundaryRule"],
                result={k: res[k] for k in ("K", "G", "E", "nu", "anisotropy")},
                affine={k: aff[k] for k in ("K", "G", "E", "nu", "anisotropy")},
                bounds=bounds, errors=errors, between_bounds=inside, C6x6_global=C.tolist(),
                rho=rve.ys.bond_density(), steps=steps, wall_s=wall, packing_s=r.t_packing,
                run_s=wall - r.t_packing, _rve=r, _res=res, _aff=aff)


def run(s):
    if poly:
        return run_poly(s)
    t0 = time.time()
    r = rve.RVE(params, n=args.n, seed=s, orientation=orientation)
    t_setup = time.time() - t0
    C, Ca, steps = r.stiffness(amp=args.strain, tol=None if args.affine else args.tol, fixed_steps=args.relax_steps)
    wall = time.time() - t0
    res = r.crystal_constants(C)
    aff = r.crystal_constants(Ca)
    label = sample_label(s)
    print(f"\nseed {s}: {label}")
    print(f"{'':6s}{'model':>9s}{'target':>9s}{'error':>9s}{'affine':>9s}   (GPa; {r.n} spheres, {r.nbonds} bonds, {steps} steps, {wall:.0f} s)")
    errors = {}
    for k, t in zip(("C11", "C12", "C44"), target):
        errors[k] = res[k] / t - 1
        print(f"{k:6s}{res[k]/1e9:9.1f}{t/1e9:9.1f}{100*errors[k]:8.1f}%{aff[k]/1e9:9.1f}")
    tz = 2 * target[2] / (target[0] - target[1])
    print(f"{'Zener':6s}{res['zener']:9.2f}{tz:9.2f}{100*(res['zener']/tz-1):8.1f}%{aff['zener']:9.2f}")
    print(f"non-cubic remainder {100*res['noncubic']:.2f} % of the tensor norm; C12-C44 = {(res['C12']-res['C44'])/1e9:+.1f} GPa "
          f"(target {(target[1]-target[2])/1e9:+.1f})")
    return dict(seed=s, sample=label, n=r.n, bonds=r.nbonds, coordination=r.coordination,
                result={k: res[k] for k in ("C11", "C12", "C44", "zener", "noncubic")},
                affine={k: aff[k] for k in ("C11", "C12", "C44", "zener", "noncubic")},
                errors=errors, C6x6_crystal=res["C6x6_crystal"], C6x6_global=C.tolist(),
                rho=rve.ys.bond_density(), steps=steps, wall_s=wall, setup_s=t_setup, packing_s=r.t_packing,
                run_s=wall - r.t_packing, _rve=r, _res=res, _aff=aff)


main = run(seed)
extra = [run(s) for s in held_out]
if extra and not poly:
    print(f"\n{args.material}, {args.n} spheres: error against the target "
          f"(C11 {target[0]/1e9:.1f} / C12 {target[1]/1e9:.1f} / C44 {target[2]/1e9:.1f} GPa)")
    for d in [main] + extra:
        print(f"  seed {d['seed']:<3d} {d['sample']:30s}" + "".join(
            f"  {k} {d['result'][k]/1e9:6.1f} ({100*d['errors'][k]:+.1f} %)" for k in ("C11", "C12", "C44")))
    print(f"  DEM time {sum(d['run_s'] for d in [main] + extra):.0f} s in all")
r, res, aff = main.pop("_rve"), main.pop("_res"), main.pop("_aff")
for d in extra:
    for k in ("_rve", "_res", "_aff", "C6x6_global"):
        d.pop(k)
out = dict(material=args.material, formulation=args.formulation, orientation=orientation, strain=args.strain,
           relax_steps=args.relax_steps, tol=None if args.affine else args.tol, params=params, params_source=source,
           target=dict(zip(("C11", "C12", "C44"), target.tolist())), **main, held_out=extra)
os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
json.dump(out, open(args.out, "w"), indent=1)
print(f"wrote {args.out}")
if poly:
    out.pop("target")
    out["target"] = dict(zip(("C11", "C12", "C44"), target.tolist()))
if not args.no_plot and not poly:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.2))
    x = np.arange(3)
    ax.bar(x - 0.27, target / 1e9, 0.27, label="target")
    ax.bar(x, [res[k] / 1e9 for k in ("C11", "C12", "C44")], 0.27, label="DEM (relaxed)")
    ax.bar(x + 0.27, [aff[k] / 1e9 for k in ("C11", "C12", "C44")], 0.27, label="affine")
    ax.set_xticks(x, ["C11", "C12", "C44"])
    ax.set_ylabel("GPa")
    ax.set_title(f"{args.material}, {args.formulation}, {r.n} spheres, seed {seed} ({main['sample']})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    png = os.path.splitext(args.out)[0] + ".png"
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")
