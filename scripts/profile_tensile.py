# Where the time of a tensile step goes (issue 9 "Speed"). Runs scripts/tensile.py (its options
# after "--") to its --strain (choose one past yield), then, with the test's servo still in place,
# runs --steps more steps with O.timingEnabled and prints, per engine, its share of the step
# (execTime), the process CPU time per step (all threads) and the time not booked to any engine.
#   scripts/yade -j2 scripts/profile_tensile.py [--steps 200] [--block 20] [--perf FILE] [--ab trigger] [--out JSON] -- \
#       --grains 50 --n 10000 --seed 11 --strain 0.005 --dstrain 3.48e-5 --no-plot --out results/prof.json
# --perf FILE: also `perf record -g` this process over the timed steps (perf report -i FILE).
# Figures and what they led to: docs/performance.md, "The tensile test's step".
import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import time

from yade import O

from crystal_dem import reference, tensile

argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
ours, rest = (argv[: argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv else (argv, [])
ap = argparse.ArgumentParser(prog="profile_tensile.py")
ap.add_argument("--steps", type=int, default=200, help="timed steps after the tensile.py run")
ap.add_argument("--block", type=int, default=20, help="steps per timed block (CPU per step is reported per block)")
ap.add_argument("--perf", help="perf record -g output file over the timed steps")
ap.add_argument("--out", help="JSON with the per-engine times")
ap.add_argument("--ab", choices=["trigger"],
                help="interleaved A/B instead of one profile: 'trigger' alternates blocks with PeriCollideTrigger dead "
                     "(A: YADE's collider test) and alive (B), and reports each B block's CPU per step against the mean "
                     "of the A blocks on either side (the load cancels)")
_prof = ap.parse_args(ours)  # not "args": tensile.py runs in this namespace and has its own
if _prof.steps < _prof.block or _prof.block < 1:
    sys.exit("profile_tensile.py: --steps must be >= --block >= 1")


def _cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _name(e):
    return (e.label or type(e).__name__) + ("" if not e.label else f" ({type(e).__name__})")


def profile(steps, block):
    """Time `steps` steps of the current O.engines in blocks of `block`; returns a dict."""
    O.timingEnabled = True
    for e in O.engines:
        e.execTime, e.execCount = 0, 0
    blocks = []
    perf = None
    if _prof.perf:
        perf = subprocess.Popen(["perf", "record", "-g", "-F", "499", "-o", _prof.perf, "-p", str(os.getpid())],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(2.0)
    w0, c0 = time.time(), _cpu()
    done = 0
    while done < steps:
        n = min(block, steps - done)
        wb, cb = time.time(), _cpu()
        O.run(n, True)
        blocks.append(dict(steps=n, wall_s=time.time() - wb, cpu_s=_cpu() - cb))
        done += n
    wall, cpu = time.time() - w0, _cpu() - c0
    if perf is not None:
        perf.send_signal(signal.SIGINT)
        perf.wait()
    O.timingEnabled = False
    eng = [dict(engine=_name(e), exec_s=e.execTime * 1e-9, calls=e.execCount) for e in O.engines]
    booked = sum(x["exec_s"] for x in eng)
    cpb = sorted(b["cpu_s"] / b["steps"] for b in blocks)
    out = dict(steps=steps, wall_s=wall, cpu_s=cpu, cpu_per_step_s=cpu / steps, wall_per_step_s=wall / steps,
               cpu_per_step_block_median_s=cpb[len(cpb) // 2], engines=eng, unbooked_wall_s=wall - booked,
               threads=O.numThreads, load=os.getloadavg(), blocks=blocks)
    print(f"profile_tensile: {steps} steps, {1e3 * wall / steps:.1f} ms wall and {1e3 * cpu / steps:.1f} ms CPU per step "
          f"(median over blocks {1e3 * cpb[len(cpb) // 2]:.1f} ms), {O.numThreads} threads, load {os.getloadavg()[0]:.1f}")
    print(f"  {'engine':58s} {'ms/step':>8s} {'% wall':>7s} {'calls':>6s}")
    for x in eng:
        print(f"  {x['engine']:58s} {1e3 * x['exec_s'] / steps:8.2f} {100 * x['exec_s'] / wall:7.1f} {x['calls']:6d}")
    print(f"  {'(not booked to an engine)':58s} {1e3 * (wall - booked) / steps:8.2f} {100 * (wall - booked) / wall:7.1f}")
    return out


def ab_trigger(spec, steps, block):
    """Blocks A B A B ... A: the trigger dead (A) or alive (B); ratios B / mean(A on either side)."""
    if spec.trigger is None:
        sys.exit("profile_tensile.py --ab trigger: the specimen has no PeriCollideTrigger (drop --collider-every-step)")
    O.timingEnabled = True
    col = next(e for e in O.engines if type(e).__name__ == "InsertionSortCollider")
    nblocks = 2 * max(1, steps // (2 * block)) + 1
    blocks = []
    for k in range(nblocks):
        spec.trigger.dead = (k % 2 == 0)
        t0, a0, c0 = col.execTime, col.numAction, _cpu()
        O.run(block, True)
        blocks.append(dict(variant="A" if k % 2 == 0 else "B", cpu_per_step_s=(_cpu() - c0) / block,
                           collider_per_step_s=(col.execTime - t0) * 1e-9 / block, collider_runs=col.numAction - a0))
    spec.trigger.dead = False
    O.timingEnabled = False
    ratios = [blocks[k]["cpu_per_step_s"] / (0.5 * (blocks[k - 1]["cpu_per_step_s"] + blocks[k + 1]["cpu_per_step_s"]))
              for k in range(1, nblocks, 2)]
    med = sorted(ratios)[len(ratios) // 2]
    A = [b for b in blocks if b["variant"] == "A"]
    B = [b for b in blocks if b["variant"] == "B"]
    mean = lambda xs: sum(xs) / len(xs)  # noqa: E731
    out = dict(ab="trigger", block=block, blocks=blocks, ratios=ratios, ratio_median=med,
               cpu_A=mean([b["cpu_per_step_s"] for b in A]), cpu_B=mean([b["cpu_per_step_s"] for b in B]),
               collider_A=mean([b["collider_per_step_s"] for b in A]), collider_B=mean([b["collider_per_step_s"] for b in B]),
               runs_A=sum(b["collider_runs"] for b in A), runs_B=sum(b["collider_runs"] for b in B),
               steps_A=block * len(A), steps_B=block * len(B), threads=O.numThreads, load=os.getloadavg())
    print(f"profile_tensile --ab trigger: {nblocks} blocks of {block} steps, {O.numThreads} threads, load {os.getloadavg()[0]:.1f}")
    print(f"  A (YADE's test): {1e3 * out['cpu_A']:.1f} ms CPU per step, collider {1e3 * out['collider_A']:.2f} ms wall per step, "
          f"{out['runs_A']} runs in {out['steps_A']} steps")
    print(f"  B (trigger):     {1e3 * out['cpu_B']:.1f} ms CPU per step, collider {1e3 * out['collider_B']:.2f} ms wall per step, "
          f"{out['runs_B']} runs in {out['steps_B']} steps")
    print(f"  B / A per block, CPU: median {med:.3f} [{min(ratios):.3f}-{max(ratios):.3f}] over {len(ratios)} blocks")
    return out


_run = tensile.run_tension


def run_tension(spec, *a, **k):
    rec = _run(spec, *a, **k)
    print(f"profile_tensile: tensile.py's run ended at step {O.iter} (engineering strain {rec['e_eng'][-1]:.4f}, "
          f"{int(spec.slip.slippingCount)} bonds slipping); timing {_prof.steps} more steps", flush=True)
    p = ab_trigger(spec, _prof.steps, _prof.block) if _prof.ab == "trigger" else profile(_prof.steps, _prof.block)
    p.update(slipping_after=int(spec.slip.slippingCount), bonds=spec.nbonds0, n=spec.n, iter_end=O.iter)
    if _prof.out:
        os.makedirs(os.path.dirname(os.path.abspath(_prof.out)), exist_ok=True)
        json.dump(p, open(_prof.out, "w"), indent=1)
        print(f"wrote {_prof.out}")
    return rec


tensile.run_tension = run_tension
# run in this namespace, as scripts/yade runs a script (as scripts/bench_timestep.py does)
sys.argv = [os.path.join(reference.REPO_ROOT, "scripts", "tensile.py")] + rest
exec(compile(open(sys.argv[0]).read(), sys.argv[0], "exec"), globals())
