# Benchmark (prints figures; not a pass/fail test): cost per bond-step of our anisotropic
# bond law (Law2_ScGeom6D_AnisoBondPhys_AnisoBond) against YADE's own
# Law2_ScGeom6D_CohFrictPhys_CohesionMoment (with moments) on the same bonded packing,
# interleaved so that machine noise cancels (issue 11 item 3):
#
#   scripts/yade -j1 scripts/bench_law.py [--n 10000] [--rounds 20] [--block 20] [--out FILE]
#   scripts/yade -j2 scripts/bench_law.py ...
#   scripts/yade -j1 scripts/bench_law.py --quick          # smoke check, ~300 spheres
#   scripts/yade -j1 scripts/bench_law.py --lean ...       # adds the lean bond path (AnisoBondArray)
#   /usr/bin/python3 scripts/bench_law.py --ab OTHER_ROOT [--threads 1] ...   # A/B of two builds (see ab_driver)
#   scripts/yade -j1 scripts/bench_law.py --sweep 0.02,0.05,0.1,0.2,0.5 [--rounds 6] [--block 10]
#                                          # the collider's sweep margin (see sweep() below)
#   /usr/bin/python3 scripts/bench_law.py --script-ab 0.05,0.5 [--repeats 2] -- scripts/tensile.py ARGS
#                                          # a whole script under two margins (see script_ab_driver)
#
# The collider's sweep (Verlet) margin, InsertionSortCollider.verletDist, is that of
# ys.engines (yadescene.VERLET, a fraction of the smallest radius) in both scenes unless
# --verlet / --cohfrict-verlet say otherwise ("yade": YADE's default, 0.5 r, the margin of every
# figure in docs/performance.md before 2026-12-15 15:00).
#
# Design. One YADE process holds two scenes built from the same packing (O.addScene /
# O.switchToScene), each with its own engines:
#   scene "cohfrict": ForceResetter, collider, InteractionLoop(ScGeom6D, CohFrict Ip2/Law2), Newton
#   scene "ours":     ForceResetter, collider, InteractionLoop(ScGeom6D, our Ip2/Law2), AnisoBondGuard, Newton
#   scene "lean" (--lean): ForceResetter, AnisoBondArray, collider, InteractionLoop, guard, Newton: the
#                      lean bond path (issue 11 item 2), the bonds computed outside the interaction container
# Collider, geometry functor, detection factors, time step and initial velocities are the same.
# Three variants run in blocks of --block steps:
#   C  cohfrict        the CohFrict scene
#   G  ours            our scene as users run it (with the guard)
#   N  ours_noguard    the same scene with the guard taken out of O.engines for the block, i.e.
#                      exactly the CohFrict engine list apart from the law (like-for-like whole step)
#   L  lean            the lean scene with the guard (--lean)
#   M  lean_noguard    the lean scene without the guard (--lean)
#   W  lean_wb         (--lean-diag) the lean scene as on branch leanyade: forces written into the phys
#                      objects every step, each bond's forces added to the force container one by one
#                      (AnisoBondArray.deferForces = perBodySums = False)
#   F  lean_calls      (--lean-diag) the lean scene with each bond's forces added one by one
#                      (perBodySums = False), the phys written only when read
#   S  lean_nostore    (--lean-diag) diagnostic bound: bonds evaluated, forces applied, stored nowhere
#                      (debugSkip = 1: wrong physics, cost only)
#   E  lean_noeval     (--lean-diag) diagnostic bound: no bond evaluated, only the per-body sums of
#                      zero forces (debugSkip = 2): what is left is the floor, the rest of the step
# in the sequence C G C N C G ... C (--rounds blocks of each of ours, 2 rounds + 1 of C; with --lean
# C G C N C L C M C G ..., 4 rounds + 1), so that
# every block of ours sits between two CohFrict blocks. Each block starts with one untimed
# step (after a scene switch the caches hold the other scene), then times each of --block steps
# (O.step() in a loop: the engines run in this thread, OpenMP threads as given by -jN):
#   loop_ns   InteractionLoop execTime (O.timingEnabled), median over the steps of the block
#   step_ns   wall time of the whole step, median over the steps of the block
#   cpu_ns    process CPU time of the whole block / steps (all threads; with -j1 this leaves out
#             the time the process waited for the CPU while other jobs ran, and it includes the
#             guard's NaN check every 100 steps, which a median would drop)
#   array_ns  (lean) AnisoBondArray execTime, median over the steps of the block
#   rest_ns   (lean) wall time of the step less AnisoBondArray's execTime, median over the steps
#   *_mean_ns, engines_ns, guard_ns: block means (JSON only)
# The medians over the steps drop the steps during which the process was descheduled (a
# preempted step costs several times a normal one on this shared machine). All are per bond.
# The ratio of a block of ours is taken against the mean of the CohFrict blocks just before and
# just after it (about a second apart, so both see the same machine load, and a linear drift
# of the load cancels); the report gives the median of these ratios over blocks and their
# spread (interquartile range and min-max).
import argparse
import datetime
import hashlib
import json
import os
import subprocess
import sys
import time

import numpy as np


def ab_driver(argv):
    """--ab OLD_ROOT (run with /usr/bin/python3, not YADE): A/B of two builds of the plugin on
    the elastic scene of ours (with the guard, as users run it). Two YADE processes, one with this
    checkout's plugin and one with OLD_ROOT's (its own scripts/yade and build/), each build the
    same scene and then wait on stdin; blocks run in the sequence O T O T ... O (O = old, T =
    this one), one process at a time, and each T block is divided by the mean of the O blocks
    around it, as in the interleaved law benchmark (issue 8: elastic cost within 3 %)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--ab", required=True, help="root of the other checkout (built: OLD_ROOT/build/yade-launcher.txt)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--rounds", type=int, default=20)
    ap.add_argument("--block", type=int, default=20)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    script = os.path.abspath(__file__)
    env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1")
    procs = {}
    for key, r in (("old", os.path.abspath(a.ab)), ("new", root)):
        cmd = [os.path.join(r, "scripts", "yade"), f"-j{a.threads}", script, "--serve", "--n", str(a.n), "--block", str(a.block)]
        procs[key] = subprocess.Popen(cmd, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)

    def expect(key, tag):
        for line in procs[key].stdout:
            if line.startswith(tag + " "):
                return json.loads(line[len(tag) + 1:])
        raise RuntimeError(f"{key} process ended before {tag}")

    info = {key: expect(key, "READY") for key in procs}
    print("ready:", info, flush=True)
    seq = ["old"] + ["new", "old"] * a.rounds
    blocks = []
    t0 = time.time()
    for key in seq:
        procs[key].stdin.write("block\n")
        procs[key].stdin.flush()
        b = expect(key, "BLOCK")
        b["build"] = key
        blocks.append(b)
    for key in procs:
        procs[key].stdin.write("quit\n")
        procs[key].stdin.flush()
        procs[key].wait(timeout=60)

    def st(x):
        x = np.asarray(x, float)
        q1, med, q3 = np.percentile(x, [25, 50, 75])
        return dict(median=float(med), q1=float(q1), q3=float(q3), min=float(x.min()), max=float(x.max()), n=int(len(x)))

    ms = ("loop_ns", "step_ns", "cpu_ns")
    ratios = {m: st([b[m] / (0.5 * (blocks[k - 1][m] + blocks[k + 1][m])) for k, b in enumerate(blocks) if b["build"] == "new"])
              for m in ms}
    summary = {key: {m: st([b[m] for b in blocks if b["build"] == key]) for m in ms} for key in procs}
    res = dict(benchmark="bench_law A/B of builds", date=datetime.datetime.now().isoformat(timespec="seconds"),
               command=" ".join(["/usr/bin/python3", "scripts/bench_law.py", *argv]), threads=a.threads, n=a.n, rounds=a.rounds,
               block_steps=a.block, processes=info, elapsed_s=time.time() - t0, summary=summary, ratios=ratios, blocks=blocks)
    print(f"{len(seq)} blocks (O T O ... O), {a.threads} thread(s), {time.time() - t0:.0f} s")
    for m in ms:
        s_ = ratios[m]
        print(f"  {m:8s} new {summary['new'][m]['median']:7.1f} ns, old {summary['old'][m]['median']:7.1f} ns; "
              f"ratio new/old x{s_['median']:.3f} [{s_['q1']:.3f}-{s_['q3']:.3f}] [{s_['min']:.3f}-{s_['max']:.3f}]")
    out = a.out or os.path.join(root, "results", f"bench_law_ab_j{a.threads}.json")
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "w") as f:
        json.dump(res, f, indent=1)
    print(f"wrote {out}")


def _flat(d, prefix=""):
    """the numbers of a nested JSON dict, as {'a.b': value}"""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[prefix + k] = v
    return out


def script_ab_driver(argv):
    """--script-ab M1,M2,... [--repeats R] [--threads 1] [--out FILE] -- SCRIPT ARGS (run with
    /usr/bin/python3): run a whole YADE script (e.g. scripts/tensile.py with the main job's
    options) once per margin, R times in the sequence M1 M2 ... M1 M2 ..., each in its own
    process, and report each run's process CPU time (user + sys, from wait4: the whole run,
    YADE's start-up included, which is the same for every margin) and the ratio of each margin
    to the first one in the same repetition. ys.engines' default margin is replaced by the
    run's (scripts that set the collider's verletDist themselves keep theirs). "{out}" in ARGS
    is replaced by a per-run JSON path, and the scalar results of the runs are compared
    (largest relative difference to the first margin's run): the margin must not change them
    beyond round-off of the interactions' order."""
    if "--" not in argv:
        raise SystemExit("--script-ab: give the script after --")
    k = argv.index("--")
    ap = argparse.ArgumentParser()
    ap.add_argument("--script-ab", required=True, help="margins, fractions of the smallest radius ('yade': 0.5 r)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv[:k])
    script, sargs = argv[k + 1], argv[k + 2:]
    margins = a.script_ab.split(",")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    tmp = os.path.join(root, "results", "bench_law_script_ab")
    os.makedirs(tmp, exist_ok=True)
    env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1")
    runs = []
    for rep in range(a.repeats):
        for m in margins:
            jout = os.path.join(tmp, f"{os.path.splitext(os.path.basename(script))[0]}_j{a.threads}_{rep}_{m}.json")
            cmd = [os.path.join(root, "scripts", "yade"), f"-j{a.threads}", os.path.abspath(__file__), "--with-margin", m,
                   os.path.abspath(script), *[x.replace("{out}", jout) for x in sargs]]
            t0 = time.time()
            p = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            text = p.stdout.read()
            _, status, ru = os.wait4(p.pid, 0)
            if status != 0:
                raise RuntimeError(f"{' '.join(cmd)} failed:\n{text[-3000:]}")
            info = next((json.loads(line[len("MARGIN_RUN "):]) for line in text.splitlines() if line.startswith("MARGIN_RUN ")), {})
            res = _flat(json.load(open(jout))) if os.path.exists(jout) else {}
            runs.append(dict(repeat=rep, margin=m, cpu_s=ru.ru_utime + ru.ru_stime, wall_s=time.time() - t0, **info,
                             results={key: v for key, v in res.items() if not key.endswith("_s")}))  # *_s: timings
            r = runs[-1]
            print(f"repeat {rep} margin {m}: CPU {r['cpu_s']:.1f} s, wall {r['wall_s']:.1f} s, "
                  f"{r.get('iterations')} steps, {r.get('collider_runs')} collider runs", flush=True)
    ratios, diffs, dkey = {}, {}, {}
    for m in margins[1:]:
        ratios[m] = [b["cpu_s"] / f["cpu_s"] for f, b in zip([r for r in runs if r["margin"] == margins[0]],
                                                              [r for r in runs if r["margin"] == m])]
        d = 0.0
        for f, b in zip([r for r in runs if r["margin"] == margins[0]], [r for r in runs if r["margin"] == m]):
            for key, v in f["results"].items():
                w = b["results"].get(key)
                if w is not None and v != 0 and abs(w - v) / abs(v) > d:
                    d, dkey[m] = abs(w - v) / abs(v), key
        diffs[m] = d
    out = a.out or os.path.join(root, "results", "bench_law_script_ab.json")
    res = dict(benchmark="bench_law --script-ab", date=datetime.datetime.now().isoformat(timespec="seconds"),
               command=" ".join(["/usr/bin/python3", "scripts/bench_law.py", *argv]), margins=margins, runs=runs,
               cpu_ratio_to_first=ratios, max_rel_diff_of_results_to_first=diffs, max_rel_diff_key=dkey)
    with open(out, "w") as f:
        json.dump(res, f, indent=1)
    for m in margins[1:]:
        print(f"margin {m} / {margins[0]}: CPU ratio per repeat {', '.join(f'{x:.3f}' for x in ratios[m])}; "
              f"largest relative difference of the scalar results {diffs[m]:.2e} ({dkey.get(m)})")
    print(f"wrote {out}")


if "--ab" in sys.argv:
    ab_driver(sys.argv[1:])
    sys.exit(0)
if "--script-ab" in sys.argv:
    script_ab_driver(sys.argv[1:])
    sys.exit(0)

from yade import (O, utils, CohFrictMat, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                  Law2_ScGeom6D_CohFrictPhys_CohesionMoment, InteractionLoop, ForceResetter,
                  InsertionSortCollider, Bo1_Sphere_Aabb, Ig2_Sphere_Sphere_ScGeom6D, NewtonIntegrator,
                  AnisoBondGuard)

from crystal_dem import packing, reference
from crystal_dem import yadescene as ys

argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv


def _margin(text):
    """a margin option: a fraction of the smallest radius, or 'yade' (YADE's default, 0.5 r) -> None"""
    return None if text == "yade" else float(text)


if argv[:1] == ["--with-margin"]:  # (used by --script-ab) run a script with ys.engines' default margin replaced
    run_margin = _margin(argv[1])
    _engines = ys.engines

    def _engines_with_margin(*a, **kw):
        kw.setdefault("verlet", run_margin)
        return _engines(*a, **kw)

    ys.engines = _engines_with_margin
    sys.argv = argv[2:]
    # exec in a namespace of its own but with the real __main__ left in place (runpy would swap it,
    # and YADE binds engine labels and PyRunner commands in __main__, whose __builtins__ must be the module)
    import builtins
    exec(compile(open(argv[2]).read(), argv[2], "exec"), {"__name__": "__main__", "__file__": argv[2], "__builtins__": builtins})
    col = [e for e in O.engines if isinstance(e, InsertionSortCollider)]
    print("MARGIN_RUN " + json.dumps(dict(iterations=O.iter, collider_runs=col[0].numAction if col else None,
                                          verletDist=col[0].verletDist if col else None, interactions=len(O.interactions))),
          flush=True)
    sys.exit(0)

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, default=10000, help="spheres in the packing")
ap.add_argument("--rounds", type=int, default=20, help="blocks of each variant of ours (CohFrict: 2 rounds + 1)")
ap.add_argument("--block", type=int, default=20, help="timed steps per block")
ap.add_argument("--formulation", default="imposed", choices=("imposed", "emergent"))
ap.add_argument("--quick", action="store_true", help="smoke check: 300 spheres, 3 rounds of 5 steps")
ap.add_argument("--verlet", type=_margin, default=ys.VERLET,
                help=f"collider sweep margin of both scenes, a fraction of the smallest radius (default: ys.engines', "
                     f"{ys.VERLET}; 'yade': YADE's default, 0.5)")
ap.add_argument("--cohfrict-verlet", type=lambda t: t if t == "same" else _margin(t), default="same",
                help="the CohFrict scene's margin if not that of --verlet ('yade': YADE's default, CohFrict as YADE users run it)")
ap.add_argument("--sweep-scenes", default="elastic,slip",
                help="scenes of --sweep: elastic, slip, gas (unbonded spheres flying at 1 m/s: the worst case of a tight margin)")
ap.add_argument("--sweep", default=None,
                help="margins M1,M2,... (fractions of the smallest radius; the last one is the reference): CPU per bond-step "
                     "of our elastic scene and of a scene with slip under tension at each margin, interleaved (see sweep())")
ap.add_argument("--lean", action="store_true", help="add the lean bond path (L, M: AnisoBondArray, issue 11 item 2)")
ap.add_argument("--lean-diag", action="store_true",
                help="with --lean: also the lean scene with write-back every step (W) and the diagnostic bounds "
                     "without storing the forces (S) and without evaluating any bond (E)")
ap.add_argument("--out", default=None, help="JSON output (default results/bench_law_j<threads>.json)")
ap.add_argument("--serve", action="store_true", help="(used by --ab) build the scene of ours, then run a block per 'block' line on stdin")
args = ap.parse_args(argv)
if args.cohfrict_verlet == "same":
    args.cohfrict_verlet = args.verlet
if args.quick:
    args.n, args.rounds, args.block = 300, 3, 5
threads = O.numThreads
out = args.out or os.path.join(reference.REPO_ROOT, "results", f"bench_law_j{threads}.json")
GAP = 1.05  # bonds between spheres closer than 1.05 (r1 + r2)
DT = 1e-9  # far below the critical step of both scenes (checked by the guard for ours)

PLUGIN = os.path.join(reference.REPO_ROOT, "build", "yade_plugins", "libcrystal_dem_yade.so")
try:  # the plugin this process loaded (another engineer may rebuild it during the run)
    plugin = dict(path=PLUGIN, mtime=datetime.datetime.fromtimestamp(os.path.getmtime(PLUGIN)).isoformat(timespec="seconds"),
                  sha256=hashlib.sha256(open(PLUGIN, "rb").read()).hexdigest()[:16])
except OSError:
    plugin = dict(path=PLUGIN)
t0 = time.time()
pos, radii, box = packing.random_packing(args.n, seed=11)
print(f"packing of {args.n} spheres: {time.time() - t0:.1f} s (cached after the first run)")


def _common_start():
    O.periodic = True
    O.cell.setBox(box, box, box)


def _bodies(mat):
    for p, r in zip(pos, radii):
        O.bodies.append(utils.sphere(tuple(p), r, material=mat))


def _perturb():
    # same random velocities in both scenes, so that the forces are non-trivial
    rng = np.random.default_rng(0)
    for b in O.bodies:
        b.state.vel = tuple(1e-3 * rng.normal(size=3))


def build_ours(margin, lean=False):
    _common_start()
    mat = O.materials.append(ys.material(46e9, 0, 141e9, formulation=args.formulation, aspectN=2.0, aspectS=0.5))
    O.engines = ys.engines(detection=GAP, verlet=margin, lean=lean)
    _bodies(mat)
    O.dt = 1e-12
    nb = ys.bond_now()
    O.dt = DT
    _perturb()
    return nb


def build_cohfrict(margin):
    _common_start()
    mat = O.materials.append(CohFrictMat(young=200e9, poisson=0.3, density=8400, isCohesive=True,
                                         normalCohesion=1e12, shearCohesion=1e12, momentRotationLaw=True,
                                         alphaKr=0.25, alphaKtw=0.5))
    O.engines = [ForceResetter(),
                 InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=GAP)]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=GAP)],
                                 [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True)],
                                 [Law2_ScGeom6D_CohFrictPhys_CohesionMoment()]),
                 NewtonIntegrator(damping=0.0)]
    if margin is not None:  # as ys.engines sets it (None: YADE's default)
        O.engines[1].verletDist = -margin if margin > 0 else 0.0
    _bodies(mat)
    O.dt = 1e-12
    O.step()  # forms the cohesive bonds (setCohesionNow turns itself off)
    O.dt = DT
    _perturb()
    return cohfrict_bonds()


def cohfrict_bonds():
    return sum(1 for i in O.interactions if i.isReal and not i.phys.cohesionBroken)


def build_slip(margin, dt=None):
    """The benchmark's packing as the Ni 600 C crystal of the tensile test (calibrated contact
    constants, volumetric term, slip with Voce hardening: calibration/params/ni_600C_*.json),
    every sphere its own randomly oriented grain, pulled along z into the plastic range: 0.3 %
    strain in 200 steps (damping 0.2), then on at the main job's rate (4e-6 per step) while
    timed. Returns (bonds, dt)."""
    from yade import Matrix3, Quaternion, Vector3, AnisoBondSlip, AnisoBondVolumetric
    pdir = os.path.join(reference.REPO_ROOT, "calibration", "params")
    contact = json.load(open(os.path.join(pdir, "ni_600C_imposed.json")))
    plastic = {k: v for k, v in json.load(open(os.path.join(pdir, "ni_600C_plastic.json"))).items()
               if k in ("tau0", "hardening", "h0", "tauSat", "reformDistance")}
    crystal = [float(c) * 1e9 for c in reference.elastic_target("ni_600C")]
    _common_start()
    mat = O.materials.append(ys.material(contact["C11"], contact["C12"], contact["C44"], "imposed",
                                         aspectN=contact.get("aspectN", 1.0), aspectS=contact.get("aspectS", 1.0),
                                         bendingFactor=contact.get("bendingFactor", 1.0),
                                         twistingFactor=contact.get("twistingFactor", 1.0), grainBoundaryRule="dominant",
                                         crystalConstants=Vector3(*crystal), **plastic))
    q = np.random.default_rng(1).normal(size=(len(pos), 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    for p, r, qq in zip(pos, radii, q):
        b = utils.sphere(tuple(p), r, material=mat)
        b.state.ori = Quaternion(*map(float, qq))
        O.bodies.append(b)
    phi = float(np.sum(4 / 3 * np.pi * radii ** 3) / box ** 3)
    extra = [AnisoBondVolumetric(lambdaV=float(contact["lambdaV"]), volumeFactor=1 / phi), AnisoBondSlip(volumeFactor=1 / phi)]
    O.engines = ys.engines(detection=GAP, damping=0.2, extra=extra, verlet=margin)
    O.dt = 1e-12
    nb = ys.bond_now()
    O.dt = dt if dt is not None else ys.set_critical_dt(0.5)  # the same bonds at every margin: one estimate
    O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 3e-3 / 200 / O.dt)
    for _ in range(200):
        O.step()
    O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 4e-6 / O.dt)
    return nb, O.dt


def build_gas(margin):
    """The benchmark's packing at 90 % radii, unbonded, soft contacts (as tests/yade/case_verlet.py),
    every sphere flying at 1 m/s in a random direction, dt 2e-5 s: each sphere moves 0.02 r
    per step, so the collider re-runs every few steps at a tight margin. The worst case of a
    tight margin (broken pieces, granular flow). Costs are per sphere-step ("bonds" = spheres)."""
    _common_start()
    ys.flying_gas(pos, radii)
    O.engines = ys.engines(detection=1.0, verlet=margin)
    O.dt = 2e-5
    O.step()
    return len(O.bodies)


def sweep(margins):
    """The margin sweep: for each margin (fraction of the smallest radius) the scenes of
    --sweep-scenes (default two; build_gas is the third), our
    elastic scene (build_ours, the spheres barely move: the collider should hardly ever re-run)
    and the scene with slip under tension (build_slip: the cell stretches every step). In each
    round every scene runs one block (an untimed step, then --block steps), in the order of the
    margins turned by one place each round; the CPU of a block per bond-step is divided by that
    of the reference margin (the last one) in the same round and scene. Reported per scene and
    margin: median [min-max] over rounds of that ratio, the collider runs per step and the
    interactions (bonds + idle candidate pairs)."""
    scenes = {}
    dt_slip = None
    for k, m in enumerate(margins):
        for kind in KINDS:
            if not scenes:
                O.reset()
                sc = O.thisScene
            else:
                sc = O.addScene()
                O.switchToScene(sc)
            if kind == "elastic":
                nb = build_ours(m)
            elif kind == "gas":
                nb = build_gas(m)
            else:
                nb, dt_slip = build_slip(m, dt_slip)
            col = next(e for e in O.engines if isinstance(e, InsertionSortCollider))
            scenes[(kind, m)] = dict(scene=sc, bonds=nb, collider=col)
            print(f"built {kind} at margin {m}: {nb} bonds, {len(O.interactions)} interactions", flush=True)
    for key, d in scenes.items():  # warm-up
        O.switchToScene(d["scene"])
        for _ in range(max(3, args.block // 2)):
            O.step()
    blocks = []
    t0 = time.time()
    for r in range(args.rounds):
        order = margins[r % len(margins):] + margins[:r % len(margins)]
        for m in order:
            for kind in KINDS:
                d = scenes[(kind, m)]
                O.switchToScene(d["scene"])
                O.step()  # untimed: caches after the switch
                n0, c0, w0 = d["collider"].numAction, time.process_time(), time.perf_counter()
                for _ in range(args.block):
                    O.step()
                cpu, wall = time.process_time() - c0, time.perf_counter() - w0
                blocks.append(dict(round=r, margin=m, scene=kind, cpu_ns=cpu / args.block / d["bonds"] * 1e9,
                                   wall_ns=wall / args.block / d["bonds"] * 1e9,
                                   collider_runs=d["collider"].numAction - n0, interactions=len(O.interactions),
                                   bonds=len(ys.bonds())))
        print(f"round {r + 1}/{args.rounds}: " + ", ".join(f"{b['scene'][0]}{b['margin']} {b['cpu_ns']:.0f}"
                                                           for b in blocks[-len(KINDS) * len(margins):]) + " ns/bond-step CPU", flush=True)
    ref = margins[-1]
    table = {}
    for kind in KINDS:
        for m in margins:
            mine = [b for b in blocks if b["scene"] == kind and b["margin"] == m]
            rat = [b["cpu_ns"] / next(c["cpu_ns"] for c in blocks if c["scene"] == kind and c["margin"] == ref and c["round"] == b["round"])
                   for b in mine]
            st = lambda x: dict(median=float(np.median(x)), min=float(np.min(x)), max=float(np.max(x)),
                                q1=float(np.percentile(x, 25)), q3=float(np.percentile(x, 75)))
            table[f"{kind} {m}"] = dict(scene=kind, margin=m, bonds=scenes[(kind, m)]["bonds"], cpu_ns=st([b["cpu_ns"] for b in mine]),
                                        ratio_to_ref=st(rat),
                                        collider_runs_per_step=float(np.sum([b["collider_runs"] for b in mine]) / (len(mine) * args.block)),
                                        interactions=int(np.median([b["interactions"] for b in mine])),
                                        bonds_after=mine[-1]["bonds"])
    print(f"\nmargin sweep, {args.n} spheres, {O.numThreads} thread(s), {args.rounds} rounds of {args.block} steps, "
          f"{time.time() - t0:.0f} s; CPU per bond-step, ratio to margin {ref} in the same round: median [min-max]")
    print(f"{'scene':8s} {'margin':>6s} {'bonds':>7s} {'interactions':>12s} {'collider/step':>13s} {'CPU ns':>8s} {'ratio':>22s}")
    for t in table.values():
        rr = t["ratio_to_ref"]
        print(f"{t['scene']:8s} {t['margin']:6g} {t['bonds']:7d} {t['interactions']:12d} {t['collider_runs_per_step']:13.2f} "
              f"{t['cpu_ns']['median']:8.1f} x{rr['median']:.3f} [{rr['min']:.3f}-{rr['max']:.3f}]")
    res = dict(benchmark="bench_law --sweep", date=datetime.datetime.now().isoformat(timespec="seconds"), commit=git("rev-parse", "HEAD"),
               command=" ".join(["scripts/yade", f"-j{threads}", "scripts/bench_law.py", *argv]), plugin=plugin,
               n=args.n, rounds=args.rounds, block_steps=args.block, margins=margins, reference_margin=ref, dt_elastic=DT,
               dt_slip=dt_slip, table=table, blocks=blocks, loadavg=open("/proc/loadavg").read().split()[:3])
    o = args.out or os.path.join(reference.REPO_ROOT, "results", f"bench_law_sweep_j{threads}.json")
    os.makedirs(os.path.dirname(os.path.abspath(o)), exist_ok=True)
    with open(o, "w") as f:
        json.dump(res, f, indent=1)
    print(f"wrote {o}")


def git(*a):
    try:
        return subprocess.run(["git", "-C", reference.REPO_ROOT, *a], capture_output=True, text=True).stdout.rstrip()
    except OSError:
        return ""


KINDS = args.sweep_scenes.split(",")
if args.sweep:
    sweep([_margin(x) if x != "yade" else 0.5 for x in args.sweep.split(",")])
    sys.exit(0)

if args.serve:  # one build of the A/B (--ab): our elastic scene with the guard, blocks on request
    O.reset()
    nb_serve = build_ours(args.verlet)
    eng_serve = list(O.engines)
    loop_serve = next(e for e in eng_serve if isinstance(e, InteractionLoop))
    O.timingEnabled = True
    for _ in range(max(5, args.block // 2)):
        O.step()
    print("READY " + json.dumps(dict(bonds=nb_serve, root=reference.REPO_ROOT, plugin=plugin, threads=O.numThreads)), flush=True)
    for line in sys.stdin:
        if line.strip() != "block":
            break
        O.step()  # untimed: refill the caches after the other process ran
        for e in eng_serve:
            e.execTime = 0
        wall, cpu, lp = np.empty(args.block), np.empty(args.block), np.empty(args.block)
        t0, c0, l0 = time.perf_counter(), time.process_time(), 0
        for k in range(args.block):
            O.step()
            t, c, l = time.perf_counter(), time.process_time(), loop_serve.execTime
            wall[k], cpu[k], lp[k] = t - t0, c - c0, (l - l0) * 1e-9
            t0, c0, l0 = t, c, l
        per = 1e9 / nb_serve
        print("BLOCK " + json.dumps(dict(loop_ns=float(np.median(lp) * per), step_ns=float(np.median(wall) * per),
                                         cpu_ns=float(cpu.mean() * per), bonds=len(ys.bonds()))), flush=True)
    sys.stdout.flush()
    os._exit(0)

O.reset()
SC_OURS = O.thisScene
nb_ours = build_ours(args.verlet)
SC_COH = O.addScene()
O.switchToScene(SC_COH)
nb_coh = build_cohfrict(args.cohfrict_verlet)
SCENES = [SC_OURS, SC_COH]
n_int_coh = len(O.interactions)  # bonds + the collider's idle candidate pairs (the Verlet margin's)
O.switchToScene(SC_OURS)
n_int_ours = len(O.interactions)
O.switchToScene(SC_COH)
n_int_lean = None
if args.lean:
    SC_LEAN = O.addScene()
    O.switchToScene(SC_LEAN)
    nb_lean = build_ours(args.verlet, lean=True)
    SCENES.append(SC_LEAN)
print(f"bonds: ours {nb_ours}, CohFrict {nb_coh}" + (f", lean {nb_lean}" if args.lean else "")
      + f"; interactions: ours {n_int_ours}, CohFrict {n_int_coh}; {O.numThreads} thread(s)")

engines = {}
for sc in SCENES:
    O.switchToScene(sc)
    engines[sc] = list(O.engines)
guard = next(e for e in engines[SC_OURS] if isinstance(e, AnisoBondGuard))
noguard = [e for e in engines[SC_OURS] if e is not guard]
VARIANTS = {  # name: (scene, engine list, bond count)
    "cohfrict": (SC_COH, engines[SC_COH], nb_coh),
    "ours": (SC_OURS, engines[SC_OURS], nb_ours),
    "ours_noguard": (SC_OURS, noguard, nb_ours),
}
GUARDS = [guard]
if args.lean:
    guard_lean = next(e for e in engines[SC_LEAN] if isinstance(e, AnisoBondGuard))
    GUARDS.append(guard_lean)
    VARIANTS["lean"] = (SC_LEAN, engines[SC_LEAN], nb_lean)
    VARIANTS["lean_noguard"] = (SC_LEAN, [e for e in engines[SC_LEAN] if e is not guard_lean], nb_lean)
# AnisoBondArray attributes per lean variant (set before the block's untimed step); the defaults otherwise
LEAN_DEFAULT = dict(deferForces=True, perBodySums=True, debugSkip=0)
LEAN_ATTRS = {}
if args.lean and args.lean_diag:
    for name, attrs in (("lean_wb", dict(deferForces=False, perBodySums=False)), ("lean_calls", dict(perBodySums=False)),
                        ("lean_nostore", dict(debugSkip=1)), ("lean_noeval", dict(debugSkip=2))):
        VARIANTS[name] = (SC_LEAN, engines[SC_LEAN], nb_lean)
        LEAN_ATTRS[name] = attrs
NAMES = list(VARIANTS)
LETTER = dict(cohfrict="C", ours="G", ours_noguard="N", lean="L", lean_noguard="M", lean_wb="W", lean_calls="F", lean_nostore="S",
              lean_noeval="E")


def set_lean(name):
    for e in VARIANTS[name][1]:
        if type(e).__name__ == "AnisoBondArray":
            for k, v in dict(LEAN_DEFAULT, **LEAN_ATTRS.get(name, {})).items():
                setattr(e, k, v)


def steps(n):
    # O.step() runs the step synchronously in this thread; O.run(n, True) would wait by polling
    # every 40 ms, which quantises a 1 s block's wall time by up to 4 %.
    for _ in range(n):
        O.step()


def describe(eng):
    """Engine classes, with the InteractionLoop's functors, for the like-for-like check."""
    d = []
    for e in eng:
        if isinstance(e, InteractionLoop):
            d.append(dict(InteractionLoop=[type(f).__name__ for disp in (e.geomDispatcher, e.physDispatcher, e.lawDispatcher)
                                           for f in disp.functors]))
        else:
            d.append(type(e).__name__)
    return d


def block(name):
    sc, eng, nb = VARIANTS[name]
    O.switchToScene(sc)
    O.engines = eng
    set_lean(name)
    O.step()  # untimed: refill the caches after the scene switch
    for e in eng:
        e.execTime = 0
        e.execCount = 0
    loop = next(e for e in eng if isinstance(e, InteractionLoop))
    arr = [e for e in eng if type(e).__name__ == "AnisoBondArray"]
    wall, cpu, lp, ar = np.empty(args.block), np.empty(args.block), np.empty(args.block), np.zeros(args.block)
    t0, c0, l0, a0 = time.perf_counter(), time.process_time(), 0, 0
    for k in range(args.block):  # per-step times, so that a step during which the process waited
        O.step()                 # for the CPU can be told from the others (median over the block)
        t, c, l = time.perf_counter(), time.process_time(), loop.execTime
        a = sum(e.execTime for e in arr)
        wall[k], cpu[k], lp[k], ar[k] = t - t0, c - c0, (l - l0) * 1e-9, (a - a0) * 1e-9
        t0, c0, l0, a0 = t, c, l, a
    per = 1e9 / nb  # s per step -> ns per bond-step
    return dict(variant=name, loop_ns=np.median(lp) * per, array_ns=np.median(ar) * per, rest_ns=np.median(wall - ar) * per,
                step_ns=np.median(wall) * per,
                cpu_ns=cpu.mean() * per, loop_mean_ns=lp.mean() * per, step_mean_ns=wall.mean() * per,
                engines_ns=sum(e.execTime for e in eng) * 1e-9 / args.block * per,
                guard_ns=sum(g.execTime for g in GUARDS if g in eng) * 1e-9 / args.block * per)


# warm-up of every variant (first steps after building, allocation of per-thread buffers)
O.timingEnabled = True
for name in NAMES:
    sc, eng, nb = VARIANTS[name]
    O.switchToScene(sc)
    O.engines = eng
    set_lean(name)
    steps(max(5, args.block // 2))

SEQ = ["cohfrict"]
for r in range(args.rounds):
    SEQ += ["ours", "cohfrict", "ours_noguard", "cohfrict"]
    if args.lean:
        SEQ += ["lean", "cohfrict", "lean_noguard", "cohfrict"]
        for name in LEAN_ATTRS:
            SEQ += [name, "cohfrict"]
blocks = []
t_start = time.time()
for name in SEQ:
    blocks.append(block(name))
O.timingEnabled = False
if args.lean:
    set_lean("lean")  # the diagnostic attributes off again
O.switchToScene(SC_OURS)
O.engines = engines[SC_OURS]
elapsed = time.time() - t_start

if args.lean:  # the idle candidate pairs only: the bonds left the container at the first step
    O.switchToScene(SC_LEAN)
    n_int_lean = len(O.interactions)
# sanity: bonds intact and state finite in both scenes after the run
O.switchToScene(SC_COH)
nb_coh_after = cohfrict_bonds()
finite_coh = bool(all(np.isfinite(list(b.state.pos)).all() for b in O.bodies))
O.switchToScene(SC_OURS)
nb_ours_after = len(ys.bonds())
finite_ours = bool(all(np.isfinite(list(b.state.pos)).all() for b in O.bodies))
if args.lean:
    O.switchToScene(SC_LEAN)
    nb_lean_after = len(ys.bonds())
    finite_lean = bool(all(np.isfinite(list(b.state.pos)).all() for b in O.bodies))
    O.switchToScene(SC_OURS)


def stats(x):
    x = np.asarray(x, float)
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    return dict(median=float(med), min=float(x.min()), max=float(x.max()), q1=float(q1), q3=float(q3), n=int(len(x)))


METRICS = ("loop_ns", "step_ns", "cpu_ns", "loop_mean_ns", "step_mean_ns", "engines_ns", "guard_ns", "array_ns")
summary = {name: {m: stats([b[m] for b in blocks if b["variant"] == name]) for m in METRICS} for name in NAMES}
# ratio of each block of ours to the mean of the two CohFrict blocks around it
pairs = {name: [] for name in NAMES if name != "cohfrict"}
for k, b in enumerate(blocks):
    if b["variant"] != "cohfrict":
        q = {m: b[m] / (0.5 * (blocks[k - 1][m] + blocks[k + 1][m])) for m in METRICS[:5]}
        # the lean path's AnisoBondArray (its bond work) against CohFrict's InteractionLoop (all of its bond work)
        q["array_ns"] = b["array_ns"] / (0.5 * (blocks[k - 1]["loop_ns"] + blocks[k + 1]["loop_ns"]))
        # the rest of the step (per step: wall time less AnisoBondArray's execTime, median over the
        # block) against CohFrict's whole step (wall, median): both wall clocks, so a descheduled
        # step, which the medians drop, cannot make it negative
        q["rest_ns"] = b["rest_ns"] / (0.5 * (blocks[k - 1]["step_ns"] + blocks[k + 1]["step_ns"]))
        pairs[b["variant"]].append(q)
ratios = {
    "loop": stats([q["loop_ns"] for q in pairs["ours"]]),
    "loop_noguard_blocks": stats([q["loop_ns"] for q in pairs["ours_noguard"]]),
    "step_with_guard": stats([q["step_ns"] for q in pairs["ours"]]),
    "step_without_guard": stats([q["step_ns"] for q in pairs["ours_noguard"]]),
    "cpu_with_guard": stats([q["cpu_ns"] for q in pairs["ours"]]),
    "cpu_without_guard": stats([q["cpu_ns"] for q in pairs["ours_noguard"]]),
    "loop_block_mean": stats([q["loop_mean_ns"] for q in pairs["ours"]]),
    "step_block_mean_with_guard": stats([q["step_mean_ns"] for q in pairs["ours"]]),
    "step_block_mean_without_guard": stats([q["step_mean_ns"] for q in pairs["ours_noguard"]]),
}
if args.lean:
    ratios.update({
        "lean_loop": stats([q["loop_ns"] for q in pairs["lean"]]),
        "lean_array": stats([q["array_ns"] for q in pairs["lean"]]),
        "lean_step_with_guard": stats([q["step_ns"] for q in pairs["lean"]]),
        "lean_step_without_guard": stats([q["step_ns"] for q in pairs["lean_noguard"]]),
        "lean_cpu_with_guard": stats([q["cpu_ns"] for q in pairs["lean"]]),
        "lean_cpu_without_guard": stats([q["cpu_ns"] for q in pairs["lean_noguard"]]),
    })
    # lean against the default path, block by block: each lean block over the mean of the
    # default-path (with guard) blocks of the same round (the nearest before and after it)
    for name in LEAN_ATTRS:
        ratios.update({
            f"{name}_cpu": stats([q["cpu_ns"] for q in pairs[name]]),
            f"{name}_loop": stats([q["loop_ns"] for q in pairs[name]]),
            f"{name}_array": stats([q["array_ns"] for q in pairs[name]]),
            # the rest of the step: whole step CPU less the engine's own time, against CohFrict's whole step
            f"{name}_rest": stats([q["rest_ns"] for q in pairs[name]]),
        })
    ratios["lean_rest"] = stats([q["rest_ns"] for q in pairs["lean"]])
    idx = [k for k, b in enumerate(blocks) if b["variant"] == "ours"]
    lean_vs_default = []
    for k, b in enumerate(blocks):
        if b["variant"] == "lean":
            before = [j for j in idx if j < k][-1:]
            after = [j for j in idx if j > k][:1]
            ref = [blocks[j]["cpu_ns"] for j in before + after]
            lean_vs_default.append(b["cpu_ns"] / np.mean(ref))
    ratios["lean_over_default_cpu"] = stats(lean_vs_default)

GOAL = 1.3
GOAL_LEAN = 0.6  # issue 11 item 2: the lean path at most 0.6x CohFrict per bond-step
res = dict(
    benchmark="bench_law interleaved", date=datetime.datetime.now().isoformat(timespec="seconds"),
    commit=git("rev-parse", "HEAD"),
    uncommitted_in_plugin_sources=git("status", "--porcelain", "--", "crystal_bond", "yade_plugins").splitlines(),
    plugin=plugin,
    command=" ".join(["scripts/yade", f"-j{threads}", "scripts/bench_law.py", *argv]),
    threads=threads, n=args.n, formulation=args.formulation, rounds=args.rounds, verlet_fraction=args.verlet, verlet_fraction_cohfrict=args.cohfrict_verlet, interactions={"ours": n_int_ours, "cohfrict": n_int_coh, "lean": n_int_lean}, block_steps=args.block, dt=DT,
    engines={name: describe(VARIANTS[name][1]) for name in NAMES},
    bonds=dict(ours=nb_ours, cohfrict=nb_coh, ours_after=nb_ours_after, cohfrict_after=nb_coh_after,
               **(dict(lean=nb_lean, lean_after=nb_lean_after) if args.lean else {})),
    finite=dict(ours=finite_ours, cohfrict=finite_coh, **(dict(lean=finite_lean) if args.lean else {})), elapsed_s=elapsed,
    summary=summary, ratios=ratios, goal=GOAL, goal_lean=GOAL_LEAN, sequence=SEQ, blocks=blocks)

print(f"\n{len(SEQ)} blocks of {args.block} steps ({' '.join(LETTER[n] for n in SEQ[:9])} ... C, {args.rounds} of each of ours), {threads} thread(s), "
      f"{nb_ours} bonds, {elapsed:.0f} s; commit {res['commit'][:10]}"
      + (" (plugin sources modified)" if res["uncommitted_in_plugin_sources"] else ""))
print("ns per bond-step, median over blocks [min-max]")
print(f"{'variant':14s} {'InteractionLoop':>24s} {'whole step (wall)':>24s} {'whole step (CPU)':>24s} {'guard':>6s}")
for name in NAMES:
    s = summary[name]
    print(f"{name:14s}" + "".join(f" {s[m]['median']:8.1f} [{s[m]['min']:6.1f}-{s[m]['max']:6.1f}]"
                                  for m in ("loop_ns", "step_ns", "cpu_ns")) + f" {s['guard_ns']['median']:6.1f}")
print("ratio ours / CohFrict (mean of the CohFrict blocks around each block): median [IQR] [min-max]")
for key, label in (("loop", "InteractionLoop"), ("step_with_guard", "whole step wall, ours with guard"),
                   ("step_without_guard", "whole step wall, without guard"), ("cpu_with_guard", "whole step CPU, with guard"),
                   ("cpu_without_guard", "whole step CPU, without guard")):
    s = ratios[key]
    print(f"  {label:32s} x{s['median']:.3f}  [{s['q1']:.3f}-{s['q3']:.3f}]  [{s['min']:.3f}-{s['max']:.3f}]"
          f"  {'meets' if s['median'] <= GOAL else 'MISSES'} goal <= {GOAL}")
if args.lean:
    print(f"lean path (AnisoBondArray) / CohFrict, goal <= {GOAL_LEAN}:")
    for key, label in (("lean_cpu_with_guard", "whole step CPU, with guard"), ("lean_cpu_without_guard", "whole step CPU, without guard"),
                       ("lean_step_with_guard", "whole step wall, with guard"), ("lean_step_without_guard", "whole step wall, without guard"),
                       ("lean_array", "AnisoBondArray / CohFrict loop"), ("lean_loop", "InteractionLoop / CohFrict loop")):
        s = ratios[key]
        goal = key.startswith(("lean_cpu", "lean_step"))
        print(f"  {label:32s} x{s['median']:.3f}  [{s['q1']:.3f}-{s['q3']:.3f}]  [{s['min']:.3f}-{s['max']:.3f}]"
              + (f"  {'meets' if s['median'] <= GOAL_LEAN else 'MISSES'} goal <= {GOAL_LEAN}" if goal else ""))
    keys = [("lean_rest", "lean: rest of step / CohFrict step"), ("lean_over_default_cpu", "lean / default path, CPU")]
    for name in LEAN_ATTRS:
        keys += [(f"{name}_cpu", f"{name}: whole step CPU"), (f"{name}_array", f"{name}: array / CohFrict loop"),
                 (f"{name}_loop", f"{name}: loop / CohFrict loop"), (f"{name}_rest", f"{name}: rest / CohFrict step")]
    for key, label in keys:
        s = ratios[key]
        print(f"  {label:32s} x{s['median']:.3f}  [{s['q1']:.3f}-{s['q3']:.3f}]  [{s['min']:.3f}-{s['max']:.3f}]")
os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
with open(out, "w") as f:
    json.dump(res, f, indent=1)
print(f"wrote {out}")
case_out = os.environ.get("CASE_OUT")  # for tests/test_bench.py
if case_out:
    with open(case_out, "w") as f:
        json.dump(res, f, indent=1)
