# What the time-step estimate buys on the tensile test (issue 11 item 4, issue 9's speed goal):
# runs scripts/tensile.py with AnisoBondGuard.estimate = --estimate. With --same-rate the
# strain increment per step is scaled by criticalDt / gershgorinDt, so the run pulls at the
# physical strain rate of a 'gershgorin' run with the given --dstrain (the quasi-static
# requirement is a rate, not a number of steps: docs/validation.md), in fewer steps.
#   scripts/yade scripts/bench_timestep.py --estimate gershgorin|lanczos [--same-rate] -- <tensile.py options>
# Prints the time step, the step count, and the wall and CPU time per 1 % strain of the tension
# phase (tensile.py's JSON has wall_s, steps; cpu_s is added).
import argparse
import os
import sys
import time

from yade import AnisoBondGuard

from crystal_dem import reference, tensile
from crystal_dem import yadescene as ys

argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ours, rest = (argv[: argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv else (argv, [])
ap = argparse.ArgumentParser(prog="bench_timestep.py")
ap.add_argument("--estimate", choices=["gershgorin", "lanczos"], required=True)
ap.add_argument("--same-rate", action="store_true",
                help="scale tensile.py's --dstrain by criticalDt/gershgorinDt (the strain rate of a 'gershgorin' run)")
_bench = ap.parse_args(ours)  # not "args": tensile.py runs in this namespace and has its own

_engines = ys.engines


def engines(*a, **k):
    e = _engines(*a, **k)
    for x in e:
        if isinstance(x, AnisoBondGuard):
            x.estimate = _bench.estimate
    return e


ys.engines = engines
_run = tensile.run_tension


def run_tension(spec, *a, **k):
    g = ys.guard()
    scale = g.criticalDt / g.gershgorinDt if _bench.same_rate else 1.0
    if "dstrain" in k:
        k["dstrain"] *= scale
    print(f"bench_timestep: estimate {_bench.estimate}, criticalDt {g.criticalDt:.4e} s = {g.criticalDt / g.gershgorinDt:.3f} "
          f"x gershgorinDt (damping {g.damping}), dstrain x {scale:.3f}", flush=True)
    c0 = time.process_time()
    rec = _run(spec, *a, **k)
    rec["cpu_s"] = time.process_time() - c0
    e_end = rec["e_eng"][-1] if rec.get("e_eng") else float("nan")
    print(f"bench_timestep: estimate {_bench.estimate}: {rec['steps']} steps, {rec['wall_s']:.1f} s wall to strain {e_end:.4f}: "
          f"{rec['wall_s'] / (100 * e_end):.1f} s wall and {rec['cpu_s'] / (100 * e_end):.1f} s CPU per 1 % strain, "
          f"{rec['steps'] / (100 * e_end):.0f} steps per 1 %", flush=True)
    rec["bench_estimate"] = _bench.estimate
    rec["bench_dstrain_scale"] = scale
    return rec


tensile.run_tension = run_tension
# run in this namespace, as scripts/yade runs a script (YADE's engine labels are set through
# this namespace's __builtins__; runpy would give the script a dict there)
sys.argv = [os.path.join(reference.REPO_ROOT, "scripts", "tensile.py")] + rest
exec(compile(open(sys.argv[0]).read(), sys.argv[0], "exec"), globals())
