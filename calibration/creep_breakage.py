# Which bonds break in polycrystal creep (issue 10), and what strength keeps a creep test at
# 160 MPa intact. Runs crystal_dem.creep.run_creep on the polycrystal of scripts/creep.py
# --grains and, after the elastic loading and after every creep cycle, records the normal
# traction F_n/A_b of every intact bond, split into grain-boundary bonds (misorientation
# > 1e-6 rad) and grain-interior bonds, and for every bond that broke since the last cycle:
# grain boundary or not, its angle to the load axis, the normal and shear traction and the
# outer-fibre bending stress it carried in the cycle before it broke.
#   scripts/yade calibration/creep_breakage.py [--n 500] [--grains 30] [--seed 1] [--stress 160]
#        [--hours 1000] [--tensile-strength MPa] (default: the polycrystal default, 648) (1e6: bonds never break; the tractions they reach)
#        [--gb-rule dominant|series|voigt|hill] [--gb-strength 1] [--every 1] [--out results/creep_breakage.json]
#   PYTHONPATH=python python3 calibration/creep_breakage.py --calibrate-strength results/creep_breakage.json [--target-MPa 585]
#        the polycrystal's bond tensile strength from a run's largest bond traction at load, so that
#        the specimen's first bond breaks at the 600 C Rm of [tensile.nimonic75_600C] (band centre);
#        written to calibration/params/creep_polycrystal.json (tensile_strength_Pa)
import argparse
import json
import math
import os
import sys

import numpy as np

from crystal_dem import creep, polycrystal, reference

ROOT = reference.REPO_ROOT
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ap = argparse.ArgumentParser(prog="creep_breakage.py")
ap.add_argument("--n", type=int, default=500)
ap.add_argument("--grains", type=int, default=30)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--stress", type=float, default=160.0, help="MPa, engineering")
ap.add_argument("--hours", type=float, default=1000.0)
ap.add_argument("--tensile-strength", type=float, default=None, help="default: crystal_dem.creep.default_tensile_strength(polycrystal=True); "
                "bond tensile strength [MPa]; a large value (1e6) to see the tractions an unbreakable network reaches")
ap.add_argument("--gb-rule", default=None, help="default: the polycrystal virtual tests' rule (crystal_dem.polycrystal."
                "VIRTUAL_TEST_GB_RULE, 'dominant', as scripts/creep.py --grains and tensile.py); 'series' before session 5")
ap.add_argument("--gb-strength", type=float, default=1.0)
ap.add_argument("--max-strain-increment", type=float, default=4e-5)
ap.add_argument("--every", type=int, default=1, help="traction statistics every this many cycles (breaks: every cycle)")
ap.add_argument("--out", default=os.path.join(ROOT, "results", "creep_breakage.json"))
ap.add_argument("--calibrate-strength", metavar="RUN.json", help="instead of a run: set the polycrystal bond strength from this run")
ap.add_argument("--target-MPa", type=float, default=None, help="specimen strength to aim at (default: the 600 C Rm band centre)")
args = ap.parse_args(argv)

if args.calibrate_strength:
    # elastic at load: the largest bond traction scales with the applied stress, so the
    # specimen's first bond breaks at stress * strength / max traction; solve for the strength
    import datetime
    run = json.load(open(args.calibrate_strength))
    band = reference.load()["tensile"]["nimonic75_600C"]["Rm_range"]
    target = args.target_MPa if args.target_MPa is not None else 0.5 * (band[0] + band[1])
    st0 = run["stats"][0]
    tmax = max(st0["gb"]["max_MPa"], st0["interior"]["max_MPa"])
    strength = target * tmax / run["args"]["stress"]
    path = os.path.join(ROOT, creep.POLY_CALIBRATION)
    cal = json.load(open(path)) if os.path.exists(path) else {}
    cal.update(tensile_strength_Pa=strength * 1e6, tensile_strength_specimen_target_MPa=target,
               tensile_strength_from=dict(run=os.path.relpath(os.path.abspath(args.calibrate_strength), ROOT),
                                          max_traction_at_load_MPa=tmax, applied_MPa=run["args"]["stress"],
                                          spheres=run["run"]["spheres"], grains=run["args"]["grains"], seed=run["args"]["seed"],
                                          grain_boundary_rule=run["run"].get("grain_boundary_rule") or run["args"].get("gb_rule")
                                          or polycrystal.virtual_test_gb_rule(),
                                          date=datetime.date.today().isoformat()),
               tensile_strength_note="bond tensile strength of the polycrystal creep test: its specimen strength (first bond to "
                                     "break, elastic estimate) at the 600 C Rm band centre of [tensile.nimonic75_600C] (an "
                                     "estimate, not certified); the single crystal's 270 MPa gives this polycrystal 240 MPa")
    json.dump(cal, open(path, "w"), indent=1)
    print(f"largest bond traction at {run['args']['stress']:g} MPa: {tmax:.2f} MPa (concentration {tmax / run['args']['stress']:.4f}); "
          f"bond tensile strength {strength:.1f} MPa gives a specimen strength of {target:g} MPa; wrote {path}")
    sys.exit(0)

from yade import O, Vector3  # noqa: E402  (a run needs YADE: scripts/yade)

GB_ANGLE_DEG = math.degrees(1e-6)  # crystal_bond::grainBoundaryAngle, in the unit of AnisoBondPhys.misorientation


def bond_table():
    """per intact bond: key, normal traction, shear traction, bending stress, |cos| to z, GB flag"""
    rows = {}
    for i in O.interactions:
        if not i.isReal or not i.phys.bonded:
            continue
        ph = i.phys
        x1, x2 = O.bodies[i.id1].state.pos, O.bodies[i.id2].state.pos + O.cell.hSize * Vector3(*i.cellDist)
        nv = (x2 - x1).normalized()
        fn = -ph.normalForce.dot(nv) / ph.area
        fs = ph.shearForce.norm() / ph.area
        Rb = math.sqrt(ph.area / math.pi)
        m = ph.moment
        mb = (m - m.dot(nv) * nv).norm()
        sb = 4 * mb / (math.pi * Rb ** 3)
        rows[(i.id1, i.id2)] = (fn, fs, sb, abs(nv[2]), ph.misorientation > GB_ANGLE_DEG, ph.misorientation)
    return rows


rec = dict(args=vars(args), stats=[], breaks=[])
last = {}


def on_cycle(cr, ts, es):
    global last
    rows = bond_table()
    t, e = ts[-1], es[-1]
    for k, v in last.items():
        if k not in rows:
            i = O.interactions[k[0], k[1]]
            mode = int(i.phys.failureMode) if i is not None and i.isReal and hasattr(i.phys, "failureMode") else None
            rec["breaks"].append(dict(t_h=t / 3600, strain=e, cycle=int(cr.cycles), ids=list(k), mode=mode, gb=bool(v[4]),
                                      misorientation_deg=v[5], cos_z=v[3], traction_MPa=v[0] / 1e6, shear_MPa=v[1] / 1e6,
                                      bending_MPa=v[2] / 1e6))
    if cr.cycles % args.every == 0 or not rec["stats"]:
        a = np.array([r[:4] for r in rows.values()])
        gb = np.array([r[4] for r in rows.values()])
        st = dict(t_h=t / 3600, strain=e, cycle=int(cr.cycles), bonds=len(rows), gb_bonds=int(gb.sum()))
        for name, sel in (("gb", gb), ("interior", ~gb)):
            fn = a[sel, 0]
            st[name] = dict(max_MPa=float(fn.max() / 1e6), p99_MPa=float(np.percentile(fn, 99) / 1e6),
                            mean_MPa=float(fn.mean() / 1e6), max_shear_MPa=float(a[sel, 1].max() / 1e6),
                            max_bending_MPa=float(a[sel, 2].max() / 1e6))
        j = int(np.argmax(a[:, 0]))
        st["max_bond"] = dict(gb=bool(gb[j]), cos_z=float(a[j, 3]), traction_MPa=float(a[j, 0] / 1e6))
        rec["stats"].append(st)
        if len(rec["stats"]) % 50 == 1:
            print(f"breakage: t = {t / 3600:7.1f} h strain {e * 100:.3f} %: {len(rows)} bonds, max traction GB "
                  f"{st['gb']['max_MPa']:.0f} / interior {st['interior']['max_MPa']:.0f} MPa, {len(rec['breaks'])} broken",
                  flush=True)
    last = rows


law = creep.default_law(polycrystal=True)
res = creep.run_creep(stress=args.stress * 1e6, law=law, mode="engineering", hours=args.hours, max_strain=None,
                      max_strain_increment=args.max_strain_increment, tensile_strength=(creep.default_tensile_strength(True) if args.tensile_strength is None else args.tensile_strength * 1e6),
                      grains=args.grains, n=args.n, seed=args.seed, gb_rule=args.gb_rule, gb_strength=args.gb_strength,
                      on_cycle=on_cycle)
rec["run"] = {k: res[k] for k in ("min_rate_per_s", "min_rate_time_s", "end_of_primary_s", "end_of_primary_strain", "time_to_2pct_s",
                                  "time_to_4pct_s", "cycles", "creep_time_s", "wall_s", "bonds", "spheres", "elastic_strain",
                                  "tensile_strength_specimen_Pa", "servo_error_max", "servo_error_mean", "final_strain", "grain_stats",
                                  "grain_boundary_rule")}
rec["run"]["curve"] = res["curve"]
rec["law"] = law
b = rec["breaks"]
ngb = sum(x["gb"] for x in b)
s0 = rec["stats"][0]
print(f"at load: max traction GB {s0['gb']['max_MPa']:.1f} MPa, interior {s0['interior']['max_MPa']:.1f} MPa "
      f"({s0['gb_bonds']} of {s0['bonds']} bonds on grain boundaries)")
sl = rec["stats"][-1]
print(f"at {sl['t_h']:.0f} h: max traction GB {sl['gb']['max_MPa']:.1f} MPa, interior {sl['interior']['max_MPa']:.1f} MPa; "
      f"peak over the run GB {max(x['gb']['max_MPa'] for x in rec['stats']):.1f}, interior {max(x['interior']['max_MPa'] for x in rec['stats']):.1f}")
print(f"{len(b)} bonds broke, {ngb} on grain boundaries; first at {b[0]['t_h']:.0f} h" if b else "no bond broke")
os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
json.dump(rec, open(args.out, "w"), indent=1)
print(f"wrote {args.out} ({res['cycles']} cycles, {res['wall_s']:.0f} s)")
