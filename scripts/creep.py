# Creep virtual test (issue 10): constant uniaxial stress on a periodic bonded RVE at
# temperature T, lateral stresses zero, time advanced by the creep clock (AnisoBondCreep).
#   scripts/yade scripts/creep.py [--stress 160] [--celsius 600 | --T 873.15] [--mode engineering|true]
#        [--axis 0,0,1] [--cells 3] [--grains N [--n 500] [--seed 1]] [--hours 20000] [--max-strain 0.042]
#        [--max-strain-increment 4e-5] [--target-rate 1e-9] [--out results/creep.json] [--plot results/creep.png]
# Default: the BCR-425 condition, 600 C and 160 MPa ([creep.nimonic75_bcr425]) on a [001]
# single crystal of 108 spheres; --grains N: a polycrystal of --n spheres in N periodic Voronoi
# grains (crystal_dem.polycrystal, as scripts/tensile.py --grains, with the same grain-boundary
# rule: polycrystal.VIRTUAL_TEST_GB_RULE, 'dominant'; why the single crystal stays
# the default: docs/validation.md "Creep", polycrystal). The bond creep law is
# crystal_dem.creep.default_law(): n = 5 and Q = 276 kJ/mol ([creep.norton]) with the rate
# constant calibrated to --target-rate (default: [creep.target_600C_160MPa], NOT certified).
# Bond tensile strength (--tensile-strength): 270 MPa on the single crystal; the polycrystal's own
# 648 MPa from calibration/params/creep_polycrystal.json (its specimen strength at the 600 C Rm
# band centre: docs/validation.md "Polycrystal creep: which bonds break").
# Prints the minimum creep rate, the end of primary creep and the times to 2 % and 4 % strain;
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
ap.add_argument("--axis", default="0,0,1", help="crystal axis along the load, h,k,l")
ap.add_argument("--cells", type=int, default=3, help="FCC unit cells per side (4 cells^3 spheres)")
ap.add_argument("--grains", type=int, default=None, help="polycrystal: this many periodic Voronoi grains (default: single crystal)")
ap.add_argument("--n", type=int, default=500, help="spheres of the polycrystal (--grains)")
ap.add_argument("--seed", type=int, default=1, help="packing and orientation seed of the polycrystal (--grains)")
ap.add_argument("--hours", type=float, default=20000.0, help="creep time limit [h]")
ap.add_argument("--max-strain", type=float, default=0.042, help="stop at this creep strain (0: run the full time)")
ap.add_argument("--max-strain-increment", type=float, default=4e-5,
                help="creep clock: largest creep slip of a bond per cycle (error against it: docs/validation.md)")
ap.add_argument("--target-rate", type=float, help="minimum creep rate [1/s] of a [001] single crystal at 600 C / 160 MPa "
                "to calibrate the bond rate constant on (default: [creep.target_600C_160MPa], not certified)")
ap.add_argument("--tensile-strength", type=float, default=None,
                help="bond tensile strength [MPa]; default single crystal 270, which gives a [001] specimen strength of "
                     "about 740 MPa, near the room-temperature Rm of [tensile.nimonic75_rt_datasheet] (an upper bound at "
                     "600 C); polycrystal (--grains): calibration/params/creep_polycrystal.json, 648 MPa, which gives the "
                     "500-sphere polycrystal a specimen strength of 585 MPa, the 600 C Rm band centre (docs/validation.md)")
ap.add_argument("--out", default=os.path.join(ROOT, "results", "creep.json"))
ap.add_argument("--plot", default=None, help="PNG path (default: beside --out)")
ap.add_argument("--no-plot", action="store_true")
args = ap.parse_args(argv)

T = args.T if args.T is not None else (args.celsius + 273.15 if args.celsius is not None else float(ref["T"]))
if not (T > 0):
    sys.exit(f"creep.py: temperature must be > 0 K (got {T} K)")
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
    res = creep.run_creep(stress=args.stress * 1e6, law=law, axis=axis, cells=args.cells, mode=args.mode, hours=args.hours,
                          max_strain=args.max_strain or None, max_strain_increment=args.max_strain_increment,
                          tensile_strength=strength, grains=args.grains, n=args.n, seed=args.seed)
except ValueError as e:
    sys.exit(f"creep.py: {e}")


def hours(s):
    return "not reached" if s is None else f"{s / 3600:.0f} h"


print(f"minimum creep rate      {res['min_rate_per_s']:.3e} 1/s (" + (
      f"closed form of the law, true stress: {creep.steady_rate_single_crystal(law, args.stress * 1e6, axis):.3e})"
      if args.grains is None else f"a [001] single crystal's closed form: {creep.steady_rate_single_crystal(law, args.stress * 1e6):.3e})"))
print(f"  (of the mean inelastic strain: {res['inelastic']['min_rate_per_s']:.3e} 1/s; under a constant true stress the total "
      f"strain creeps slower by the elastic strain, {res['elastic_strain']:.2e}: docs/validation.md, the offset)")
print(f"end of primary creep    {hours(res['end_of_primary_s'])} at {res['end_of_primary_strain'] * 100:.2f} % strain")
print(f"time to 2 % strain      {hours(res['time_to_2pct_s'])}")
print(f"time to 4 % strain      {hours(res['time_to_4pct_s'])}")
print(f"bonds broken            {res['bonds_broken']} of {res['bonds_curve'][0]}" + (
      f", the first at {res['first_break_s'] / 3600:.0f} h" if res['first_break_s'] is not None else ""))
print(f"{res['cycles']} creep cycles, {res['creep_time_s'] / 3600:.0f} h of creep in {res['wall_s']:.0f} s of wall time; "
      f"specimen tensile strength {res['tensile_strength_specimen_Pa'] / 1e6:.0f} MPa")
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
    a1.axvline(res["end_of_primary_s"] / 3600, color="gray", ls=":", label="end of primary")
    a1.set_ylabel("creep strain [%]")
    a1.legend()
    a1.set_title(f"{args.stress:g} MPa ({args.mode}), {T - 273.15:.0f} C, " + (f"[{args.axis}] single crystal" if args.grains is None
                 else f"polycrystal ({args.n} spheres, {args.grains} grains)"))
    a2.semilogy(tr / 3600, r, "b-")
    a2.axhline(res["min_rate_per_s"], color="r", ls="--", label=f"minimum {res['min_rate_per_s']:.2e} 1/s")
    a2.axvline(res["end_of_primary_s"] / 3600, color="gray", ls=":")
    a2.set_xlabel("time [h]")
    a2.set_ylabel("creep rate [1/s]")
    a2.legend()
    fig.tight_layout()
    png = args.plot or os.path.splitext(args.out)[0] + ".png"
    fig.savefig(png, dpi=120)
    print(f"wrote {png}")
