# Creep virtual test (issue 10): constant uniaxial stress on a periodic bonded RVE at
# temperature T, lateral stresses zero, time advanced by the creep clock (AnisoBondCreep).
#   scripts/yade scripts/creep.py [--stress 160] [--celsius 600 | --T 873.15] [--mode engineering|true]
#        [--grains 30] [--n 500] [--seed 1] | --single-crystal [--axis 0,0,1] [--cells 3]
#        [--hours 20000] [--max-strain 0.042] [--max-strain-increment B] [--target-rate 1e-9]
#        [--out results/creep.json] [--plot results/creep.png]
# Default: the BCR-425 condition, 600 C and 160 MPa ([creep.nimonic75_bcr425]) on the
# polycrystal (since 15 Dec 2026, session 6): 500 spheres in 30 periodic Voronoi grains, seed 1
# (crystal_dem.creep.POLY_SPECIMEN; crystal_dem.polycrystal, as scripts/tensile.py --grains,
# with the same grain-boundary rule: polycrystal.VIRTUAL_TEST_GB_RULE, 'dominant'), the
# specimen on which the polycrystal's rate constant and bond strength were calibrated.
# --single-crystal: a [001] (--axis) FCC single crystal of 4 cells^3 spheres (108 by default),
# the default before; ./run main runs it (the polycrystal does not fit its 3-minute budget:
# docs/validation.md "The polycrystal as the default specimen"). The bond creep law is
# crystal_dem.creep.default_law(): n = 5 and Q = 276 kJ/mol ([creep.norton]) with the rate
# constant calibrated to --target-rate (default: [creep.target_600C_160MPa], NOT certified),
# times the polycrystal's factor (calibration/params/creep_polycrystal.json) on the polycrystal.
# Bond tensile strength (--tensile-strength): the polycrystal's 648 MPa from
# calibration/params/creep_polycrystal.json (its specimen strength at the 600 C Rm band centre:
# docs/validation.md "Polycrystal creep: which bonds break"); 270 MPa on the single crystal.
# Creep clock bound (--max-strain-increment): each specimen's default from its own
# speed-against-error study (crystal_dem.creep.DEFAULT_MAX_STRAIN_INCREMENT, docs/validation.md).
# Prints the minimum creep rate (and, on a polycrystal whose bonds break, that of the intact
# network before the first break), the end of primary creep and the times to 2 % and 4 % strain;
# writes the JSON and a plot of strain and strain rate against time.
import argparse
import json
import os
import sys

import numpy as np

from crystal_dem import creep, polycrystal, reference

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ref = reference.load()["creep"]["nimonic75_bcr425"]
ap = argparse.ArgumentParser(prog="creep.py")
ap.add_argument("--stress", type=float, default=float(ref["stress"]), help="applied stress [MPa] (default BCR-425: 160)")
g = ap.add_mutually_exclusive_group()
g.add_argument("--T", type=float, help="temperature [K] (default BCR-425: 873.15)")
g.add_argument("--celsius", type=float, help="temperature [C]")
ap.add_argument("--mode", default="engineering", choices=["engineering", "true"],
                help="constant engineering stress (constant force, as a creep machine) or constant true stress")
P = creep.POLY_SPECIMEN
ap.add_argument("--single-crystal", action="store_true",
                help="an FCC single crystal (--axis along the load, --cells) instead of the default polycrystal "
                     "(./run main runs this one: the polycrystal does not fit its budget)")
ap.add_argument("--axis", default=None, help="single crystal: crystal axis along the load, h,k,l (default 0,0,1)")
ap.add_argument("--cells", type=int, default=None, help="single crystal: FCC unit cells per side, 4 cells^3 spheres (default 3)")
ap.add_argument("--grains", type=int, default=None,
                help=f"polycrystal (the default specimen): this many periodic Voronoi grains (default {P['grains']})")
ap.add_argument("--n", type=int, default=None, help=f"spheres of the polycrystal (default {P['n']})")
ap.add_argument("--seed", type=int, default=None, help=f"packing and orientation seed of the polycrystal (default {P['seed']})")
ap.add_argument("--hours", type=float, default=20000.0, help="creep time limit [h]")
ap.add_argument("--max-strain", type=float, default=0.042, help="stop at this creep strain (0: run the full time)")
ap.add_argument("--max-strain-increment", type=float, default=None,
                help="creep clock: largest creep slip of a bond per cycle; default "
                     f"{creep.DEFAULT_MAX_STRAIN_INCREMENT['polycrystal']:g} on the polycrystal, "
                     f"{creep.DEFAULT_MAX_STRAIN_INCREMENT['single_crystal']:g} on the single crystal "
                     "(each from its speed-against-error study, error stated in docs/validation.md)")
ap.add_argument("--target-rate", type=float, help="minimum creep rate [1/s] of a [001] single crystal at 600 C / 160 MPa "
                "to calibrate the bond rate constant on (default: [creep.target_600C_160MPa], not certified)")
ap.add_argument("--tensile-strength", type=float, default=None,
                help="bond tensile strength [MPa]; default polycrystal: calibration/params/creep_polycrystal.json, 648 MPa, "
                     "which gives the 500-sphere polycrystal a specimen strength of 585 MPa, the 600 C Rm band centre "
                     "(docs/validation.md); single crystal 270, which gives a [001] specimen strength of about 740 MPa, "
                     "near the room-temperature Rm of [tensile.nimonic75_rt_datasheet] (an upper bound at 600 C)")
ap.add_argument("--out", default=os.path.join(ROOT, "results", "creep.json"))
ap.add_argument("--plot", default=None, help="PNG path (default: beside --out)")
ap.add_argument("--no-plot", action="store_true")
ap.add_argument("--replot", default=None, metavar="JSON",
                help="do not run: print the figures of, and plot, the JSON of a finished run (give its specimen flags)")
args = ap.parse_args(argv)

T = args.T if args.T is not None else (args.celsius + 273.15 if args.celsius is not None else float(ref["T"]))
if not (T > 0):
    sys.exit(f"creep.py: temperature must be > 0 K (got {T} K)")
if args.single_crystal:
    if any(v is not None for v in (args.grains, args.n, args.seed)):
        sys.exit("creep.py: --single-crystal takes --axis and --cells, not the polycrystal's --grains, --n, --seed")
    args.axis = args.axis or "0,0,1"
    args.cells = 3 if args.cells is None else args.cells
else:
    if args.axis is not None or args.cells is not None:
        sys.exit("creep.py: --axis and --cells are the single crystal's: add --single-crystal")
    args.grains = P["grains"] if args.grains is None else args.grains
    args.n = P["n"] if args.n is None else args.n
    args.seed = P["seed"] if args.seed is None else args.seed
    args.axis, args.cells = "0,0,1", 3  # unused by the polycrystal (the closed form printed for comparison is [001]'s)
if args.max_strain_increment is None:
    args.max_strain_increment = creep.DEFAULT_MAX_STRAIN_INCREMENT["single_crystal" if args.single_crystal else "polycrystal"]
axis = tuple(float(v) for v in args.axis.split(","))
law = creep.default_law(T=T, target_rate=args.target_rate, polycrystal=args.grains is not None)
if args.grains is not None:
    print(f"polycrystal rate constant: {creep.polycrystal_factor():.4g} x the single crystal's ({creep.POLY_CALIBRATION}; "
          "1 = not calibrated)", flush=True)
if args.grains is not None and not (args.grains >= 1 and args.n >= 2 * args.grains):
    sys.exit(f"creep.py: --grains {args.grains} --n {args.n}: need grains >= 1 and at least 2 spheres per grain")
what = (f"along [{args.axis}], {4 * args.cells ** 3} spheres" if args.grains is None
        else f"polycrystal, {args.n} spheres in {args.grains} grains (seed {args.seed}), grain-boundary rule "
             f"{polycrystal.VIRTUAL_TEST_GB_RULE} (as tensile.py and elasticity.py)")
print(f"creep: {args.stress:g} MPa ({args.mode}) at {T:.2f} K {what}; "
      f"law n = {law['m'] * law['p'] / (law['m'] + law['p']):g}, Q = {law['Q'] / 1e3:g} kJ/mol, "
      f"gamma0Dot = {law['gamma0Dot']:.4g} 1/s", flush=True)
strength = (creep.default_tensile_strength(polycrystal=args.grains is not None) if args.tensile_strength is None
            else args.tensile_strength * 1e6)
print(f"bond tensile strength {strength / 1e6:.0f} MPa", flush=True)
try:
    if args.replot:  # no run: print and plot a finished run's JSON (the same settings must be given)
        res = json.load(open(args.replot))
    else:
        res = creep.run_creep(stress=args.stress * 1e6, law=law, axis=axis, cells=args.cells, mode=args.mode, hours=args.hours,
                              max_strain=args.max_strain or None, max_strain_increment=args.max_strain_increment,
                              tensile_strength=strength, grains=args.grains, n=args.n, seed=args.seed)
except ValueError as e:
    sys.exit(f"creep.py: {e}")


def hours(s):
    return "not reached" if s is None else f"{s / 3600:.0f} h"


it = res.get("intact")
closed = (f"closed form of the law, true stress: {creep.steady_rate_single_crystal(law, args.stress * 1e6, axis):.3e}"
          if args.grains is None else f"for comparison, the closed form of a [001] single crystal with this rate constant, true stress: "
          f"{creep.steady_rate_single_crystal(law, args.stress * 1e6):.3e}")
damaged = args.grains is not None and res["bonds_broken"] and it is not None and it["end_of_primary_s"] is not None
if damaged:
    # a polycrystal whose bonds break: the minimum creep rate and the end of primary of a creep
    # test are those of the intact network (secondary creep, before the first break); late in the
    # run the damaged network's rate falls below it, because broken bonds become frictional
    # contacts that do not creep (docs/validation.md, polycrystal t(2 %) / t(4 %))
    print(f"minimum creep rate      {it['min_rate_per_s']:.3e} 1/s at {it['min_rate_time_s'] / 3600:.0f} h (the intact network, "
          f"before the first bond break at {res['first_break_s'] / 3600:.0f} h; {closed})")
    print(f"end of primary creep    {hours(it['end_of_primary_s'])} at {it['end_of_primary_strain'] * 100:.2f} % strain (intact network)")
    print(f"  (the whole curve's smallest rate, {res['min_rate_per_s']:.3e} 1/s at {res['min_rate_time_s'] / 3600:.0f} h, and its "
          f"'end of primary', {hours(res['end_of_primary_s'])}, are the damaged network's: broken bonds become contacts that do not creep)")
else:
    print(f"minimum creep rate      {res['min_rate_per_s']:.3e} 1/s ({closed})")
    print(f"end of primary creep    {hours(res['end_of_primary_s'])} at {res['end_of_primary_strain'] * 100:.2f} % strain")
print(f"  (of the mean inelastic strain: {res['inelastic']['min_rate_per_s']:.3e} 1/s; under a constant true stress the total "
      f"strain creeps slower by the elastic strain, {res['elastic_strain']:.2e}: docs/validation.md, the offset)")
print(f"time to 2 % strain      {hours(res['time_to_2pct_s'])}")
print(f"time to 4 % strain      {hours(res['time_to_4pct_s'])}")
print(f"bonds broken            {res['bonds_broken']} of {res['bonds_curve'][0]}" + (
      f", the first at {res['first_break_s'] / 3600:.0f} h" if res['first_break_s'] is not None else ""))
print(f"{res['cycles']} creep cycles, {res['creep_time_s'] / 3600:.0f} h of creep in {res['wall_s']:.0f} s of wall time "
      f"({res['cpu_s']:.0f} s CPU, {res['cpu_equilibration_s'] / max(res['cpu_s'], 1e-9) * 100:.0f} % of it re-equilibrating); "
      f"clock bound {args.max_strain_increment:g}; "
      f"specimen tensile strength {res['tensile_strength_specimen_Pa'] / 1e6:.0f} MPa")
if not args.replot:
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(res, f, indent=1)
    print(f"wrote {args.out}")
if not args.no_plot:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t, e = (np.array(v) for v in res["curve"])
    tr, r = (np.array(v) for v in res["rate_curve"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.5, 7), sharex=True)
    a1.plot(t / 3600, e * 100, "k-")
    for lv, key in ((2, "time_to_2pct_s"), (4, "time_to_4pct_s")):
        if res[key] is not None:
            a1.plot(res[key] / 3600, lv, "o", label=f"{lv} %: {res[key] / 3600:.0f} h")
    # on a polycrystal whose bonds break, the end of primary of the intact network (the whole
    # curve's is taken after the breaks, where the damaged network's rate falls)
    broke = res["first_break_s"] is not None and it is not None
    eop = it["end_of_primary_s"] if broke else res["end_of_primary_s"]
    a1.axvline(eop / 3600, color="gray", ls=":", label="end of primary" + (" (intact network)" if broke else ""))
    a1.set_ylabel("creep strain [%]")
    a1.legend()
    a1.set_title(f"{args.stress:g} MPa ({args.mode}), {T - 273.15:.0f} C, " + (f"[{args.axis}] single crystal" if args.grains is None
                 else f"polycrystal ({args.n} spheres, {args.grains} grains)"))
    a2.semilogy(tr / 3600, r, "b-")
    a2.axhline(res["min_rate_per_s"], color="r", ls="--", label=(f"smallest rate of the damaged network {res['min_rate_per_s']:.2e} 1/s"
               if damaged else f"minimum {res['min_rate_per_s']:.2e} 1/s"))
    a2.axvline(eop / 3600, color="gray", ls=":")
    if res["first_break_s"] is not None:
        for a in (a1, a2):
            a.axvline(res["first_break_s"] / 3600, color="orange", ls="-.", lw=0.8,
                      label=f"first bond break ({res['bonds_broken']} by the end)" if a is a1 else None)
        if it is not None:
            a2.axhline(it["min_rate_per_s"], color="g", ls=":", label=f"minimum creep rate (intact network) {it['min_rate_per_s']:.2e} 1/s")
        a1.legend()
    a2.set_xlabel("time [h]")
    a2.set_ylabel("creep rate [1/s]")
    a2.legend()
    fig.tight_layout()
    png = args.plot or os.path.splitext(args.out)[0] + ".png"
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")
