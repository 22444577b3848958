#!/usr/bin/python3
"""Cross-engine benchmark (figures, not a test), all measured in one run:
  * --slip: only the cost of slip and of failure in LIGGGHTS per bond-step (slip_box.in, [001]
    single crystal pulled past yield, so every bond slips): elastic (tau0 0), slip active
    (tau0 100 MPa), slip + failure state active (strengths too high to break: the failure step,
    the full response and the Failure block are paid, nothing breaks), and the fused slip step
    (slip_fused yes), with its warm start (slip_warm_start yes), also with the failure state,
    interleaved, best of --repeat; --np 1,2 runs every case serially and with mpirun -np 2
    (default 1), --cases a subset (ratios: median, interquartile range and range over the rounds,
    of the loop's wall time and of the process CPU time);
  * LIGGGHTS: aniso_bond vs pair gran hooke/tangential history on the same FCC packing
    (scripts/liggghts_decks/bench_pair.in), serial and mpirun -np 2, --repeat rounds; in each
    round the two styles run back to back (interleaved, so both see the same machine load) and
    the round's ratio of 'Pair time' is kept: the median and the range of the ratios over the
    rounds are reported (and the best pair and loop time of each style, per bond-step);
  * YADE on the same scene (scripts/bench_fcc_yade.py), 1 and 2 OpenMP threads (--no-yade: skip).
    /usr/bin/python3 scripts/bench_liggghts.py [--cells 12] [--steps 300] [--repeat 3] [--np 1,2]
  * --replay: the slip step by stage (scripts/bench_slip_replay.cpp, compiled with LIGGGHTS' flags
    against crystal_bond/): slip_box fused run to --replay-steps (default 400,700,1000), each
    snapshot's atoms' stresses and bonds' histories dumped, and the next slip step of every bond
    replayed from them (exactly the inputs the next time step would use), timed by stage;
  * --ab OLD_LMP: instead, A/B of two builds of aniso_bond (OLD_LMP against the current
    build), interleaved the same way: the ratio new / old of the pair time (with --slip: every
    slip case with both binaries, ratios to the elastic law per build and new / old per case).
"""
import argparse
import json
import os
import re
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ap = argparse.ArgumentParser()
ap.add_argument("--cells", type=int, default=12)
ap.add_argument("--steps", type=int, default=300)
ap.add_argument("--repeat", type=int, default=3)
ap.add_argument("--out", default=os.path.join(ROOT, "results", "bench_liggghts.json"))
ap.add_argument("--slip", action="store_true", help="only the slip / failure cost in LIGGGHTS (slip_box.in)")
ap.add_argument("--np", default=None, help="process counts of the LIGGGHTS pair benchmark (default 1,2) or of --slip (default 1)")
ap.add_argument("--cases", default=None, help="--slip: a comma-separated subset of the cases (elastic is always run)")
ap.add_argument("--no-yade", action="store_true", help="skip the YADE runs")
ap.add_argument("--ab", metavar="OLD_LMP", help="A/B of the aniso_bond pair time: this lmp binary against the current build")
ap.add_argument("--lmp", metavar="NEW_LMP", help="--slip: this lmp binary as the current build (e.g. a copy, so the cache can be rebuilt meanwhile)")
ap.add_argument("--replay", action="store_true", help="the slip step by stage, replayed from slip_box snapshots (bench_slip_replay.cpp)")
ap.add_argument("--replay-steps", default="400,700,1000", help="--replay: the snapshots' steps (slip_box at the --slip bench's rate)")
a = ap.parse_args()
env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1")


def slip_bench():
    """--slip: per round, every case back to back (and, with --ab OLD_LMP, each case also with the
    old binary), so every run of a round sees the same machine load; the ratios slip / elastic
    are taken within each round (median and range over the rounds), as well as the best times."""
    import tempfile
    import numpy as np
    sys_path = os.path.join(ROOT, "scripts")
    import sys
    sys.path.insert(0, sys_path)
    import crosscheck as cc
    cells, steps = 4, 1000
    bonds = 6 * 4 * cells ** 3
    fail = "tensileStrength 1e12 bendingStrength 1e12 twistingStrength 1e12"
    # "slip" and "slip+failure" run the default order explicitly (slip_fused no): slip_fused
    # yes is the default since 2026-12-15 (ninth session); "slip fused" is what users get
    cases = {"elastic": dict(tau0="0"), "slip": dict(tau0="100e6", pairextra="slip_fused no"),
             "slip+failure": dict(tau0="100e6", matextra=fail, pairextra="slip_fused no"),
             # the fused slip step (pair_style ... slip_fused yes; docs/liggghts.md "Fused slip step"), and with its warm start
             "slip fused": dict(tau0="100e6", pairextra="slip_fused yes"),
             "slip fused+warm": dict(tau0="100e6", pairextra="slip_fused yes slip_warm_start yes"),
             "slip+failure fused+warm": dict(tau0="100e6", matextra=fail, pairextra="slip_fused yes slip_warm_start yes")}
    if a.cases:
        want = {"elastic"} | {c.strip() for c in a.cases.split(",")}
        unknown = want - set(cases)
        if unknown:
            raise SystemExit(f"--cases: unknown {sorted(unknown)}; known: {list(cases)}")
        cases = {k: v for k, v in cases.items() if k in want}
    builds = {"new": a.lmp} if not a.ab else {"new": a.lmp, "old": a.ab}
    nps = [int(x) for x in (a.np or "1").split(",")]
    # (build, case, processes); with --ab the old build runs every case (a build of before
    # slip_fused existed would stop on the keyword: leave those out with --cases)
    runs = [(bld, k, n) for n in nps for k in cases for bld in builds]
    best = {r: 1e30 for r in runs}
    rounds, rounds_cpu = [], []
    import resource
    for rnd in range(a.repeat):
        t_round, c_round = {}, {}
        for bld, k, nproc in (runs if rnd % 2 == 0 else runs[::-1]):  # interleaved: every case sees the same machine load
            v = cases[k]
            d = tempfile.mkdtemp(prefix="bench-slip-")
            cc.bond_dump_include(d, slip=float(v["tau0"]) > 0, failure="matextra" in v)
            args = sum((["-var", key, val] for key, val in v.items()), [])
            deck = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "slip_box.in"),
                    "-var", "cells", str(cells), "-var", "steps", str(steps), "-var", "strain", "0.004", "-var", "out", "b.json"] + args
            if builds[bld] is None:
                cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc)]
            else:
                cmd = [builds[bld]] if nproc == 1 else ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nproc), builds[bld]]
            ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            out = subprocess.run(cmd + deck, capture_output=True, text=True, env=env, cwd=d, stdin=subprocess.DEVNULL).stdout
            ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            # the process' CPU time (user + system, the whole run: setup too, the same in every
            # case): less sensitive than the loop's wall time to a machine shared by other jobs
            c_round[(bld, k, nproc)] = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
            # the deck runs in blocks of "run N pre no post no" (no per-block pair timing): the
            # loop times of all blocks (pair + neighbour + communication + the servo, the same in every case)
            t = sum(float(x) for x in re.findall(r"^Loop time of ([0-9.eE+-]+)", out, re.M))
            if not t > 0:
                raise SystemExit(f"no loop time from {cmd[0]} ({k}): {out[-2000:]}")
            t_round[(bld, k, nproc)] = t
            best[(bld, k, nproc)] = min(best[(bld, k, nproc)], t)
        rounds.append(t_round)
        rounds_cpu.append(c_round)
        print(f"  round {rnd + 1}/{a.repeat}: " + "  ".join(f"{b_}/{k}/np{n_} {1e9 * t / (steps * bonds):.0f}" for (b_, k, n_), t in t_round.items())
              + " ns per bond-step (loop wall time)", flush=True)
    res = dict(cells=cells, steps=steps, bonds=bonds, repeat=a.repeat, ab=a.ab, np=nps)

    def stats(r):
        """median, interquartile range (numpy's linear quartiles) and range of a list of ratios"""
        r = sorted(r)
        return dict(median=float(np.median(r)), q1=float(np.percentile(r, 25)), q3=float(np.percentile(r, 75)), min=r[0], max=r[-1], all=r)

    def fmt(st):
        return f"x{st['median']:.3f} [IQR {st['q1']:.3f}-{st['q3']:.3f}; {st['min']:.3f}-{st['max']:.3f}]"

    for nproc in nps:
        sfx = "" if nproc == 1 else f"_np{nproc}"  # np 1: the keys of before
        for bld in builds:
            ks = [k for k in cases if (bld, k, nproc) in best]
            ns = {k: 1e9 * best[(bld, k, nproc)] / (steps * bonds) for k in ks}
            res[f"{bld}_best_ns_per_bond_step{sfx}"] = ns
            for k in ks:
                if k == "elastic":
                    continue
                st = stats([t[(bld, k, nproc)] / t[(bld, "elastic", nproc)] for t in rounds])
                res[f"{bld}_ratio_{k}{sfx}"] = st
                sc = stats([t[(bld, k, nproc)] / t[(bld, "elastic", nproc)] for t in rounds_cpu])
                res[f"{bld}_cpu_ratio_{k}{sfx}"] = sc
                print(f"LIGGGHTS np{nproc} {bld} {k:24s} best {ns[k]:7.1f} ns per bond-step (elastic {ns['elastic']:.1f}); "
                      f"/ elastic: loop wall {fmt(st)}, process CPU {fmt(sc)}")
        if a.ab:
            for k in [k for k in cases if ("old", k, nproc) in best]:
                st = stats([t[("new", k, nproc)] / t[("old", k, nproc)] for t in rounds])
                sc = stats([t[("new", k, nproc)] / t[("old", k, nproc)] for t in rounds_cpu])
                res[f"new_over_old_{k}{sfx}"] = st
                res[f"new_over_old_cpu_{k}{sfx}"] = sc
                print(f"A/B np{nproc} {k:24s} new / old: loop wall {fmt(st)}, process CPU {fmt(sc)}")
    # the figures of the first version of this benchmark: best ns per bond-step of the current build
    res["slip_ns_per_bond_step"] = res.get("new_best_ns_per_bond_step", res.get(f"new_best_ns_per_bond_step_np{nps[0]}"))
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    json.dump(res, open(a.out.replace(".json", "_slip.json"), "w"), indent=1)


def replay_bench():
    """--replay: snapshots of slip_box (the --slip bench's 4^3 cells and strain rate, slip_fused
    yes) at the given steps; per snapshot the atoms' Love-Weber stresses and the bonds' histories
    (Force, Slip, the fused cache) are dumped and joined per bond (a = the lower tag, as the
    adapter), then bench_slip_replay.cpp replays and times the next slip step of every bond."""
    import shutil
    import sys
    import tempfile
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    import crosscheck as cc
    lay = cc.history_layout(True, False)
    ncache = 11  # crystal_bond::fusedslip::kDoubles (checked by the replay: it reads them after the Slip block)
    n = 9 + lay["_size"] + ncache
    d = tempfile.mkdtemp(prefix="bench-replay-")
    exe = os.path.join(d, "bench_slip_replay")
    flags = ["-O2", "-funroll-loops", "-fstrict-aliasing", "-std=c++17", "-I/usr/include/eigen3", "-I" + ROOT]  # engines/liggghts.sh CCFLAGS
    subprocess.run(["g++"] + flags + [os.path.join(ROOT, "scripts", "bench_slip_replay.cpp"), "-o", exe], check=True)
    lmp = [a.lmp] if a.lmp else [os.path.join(ROOT, "scripts", "liggghts")]
    for steps in [int(x) for x in a.replay_steps.split(",")]:
        sd = os.path.join(d, f"s{steps}")
        os.makedirs(sd)
        cols = " ".join(f"c_bonds[{k}]" for k in range(1, n + 1))
        fmt = " ".join(["%.17g"] * n)
        stress = " ".join(f"f_aniso_bond_stress[{k}]" for k in range(1, 7))
        open(os.path.join(sd, "bonddump.in"), "w").write(
            f'write_dump all local ${{bname}} {cols} modify format "{fmt}"\n'
            f'write_dump all custom atoms.dump id {stress} modify format "%d{" %.17g" * 6}"\n')
        deck = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "slip_box.in"), "-var", "cells", "4", "-var", "steps", str(steps),
                "-var", "strain", repr(0.004 * steps / 1000), "-var", "out", "b.json", "-var", "tau0", "100e6", "-var", "pairextra", "slip_fused yes"]
        out = subprocess.run(lmp + deck, capture_output=True, text=True, env=env, cwd=sd, stdin=subprocess.DEVNULL)
        if not os.path.exists(os.path.join(sd, "atoms.dump")):
            raise SystemExit(f"slip_box to step {steps} failed: {out.stdout[-2000:]}{out.stderr[-2000:]}")
        lines = open(os.path.join(sd, "atoms.dump")).read().splitlines()
        k0 = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
        at = {int(l.split()[0]): l.split()[1:7] for l in lines[k0:]}
        rows = []
        for b in cc.read_dump(os.path.join(sd, "b.json.bonds")):
            i, j = int(b[0]), int(b[1])
            h = b[9:]
            rows.append(" ".join(at[min(i, j)] + at[max(i, j)] + [repr(float(x)) for x in h[2:]]))
        open(os.path.join(sd, "replay.txt"), "w").write("\n".join(rows) + "\n")
        r = subprocess.run([exe, os.path.join(sd, "replay.txt")], capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"bench_slip_replay failed: {r.stderr}")
        print(f"slip_box, fused, step {steps}: " + r.stdout, flush=True)
    shutil.rmtree(d)


if a.replay:
    replay_bench()
    raise SystemExit(0)
if a.slip:
    slip_bench()
    raise SystemExit(0)
pairs = 6 * 4 * a.cells ** 3


def lig(model, np_, lmp=None):
    """(pair time, loop time) [s] of one run of bench_pair.in; lmp: that binary instead of the cached build."""
    deck = ["-in", os.path.join(ROOT, "scripts", "liggghts_decks", "bench_pair.in"), "-var", "model", model,
            "-var", "cells", str(a.cells), "-var", "steps", str(a.steps)]
    if lmp is None:
        cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(np_)] + deck
    else:
        cmd = ([lmp] if np_ == 1 else ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np_), lmp]) + deck
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd="/tmp", stdin=subprocess.DEVNULL).stdout
    pair = float(re.findall(r"^Pair\s+time \(%\) = ([0-9.eE+-]+)", out, re.M)[-1])
    loop = float(re.findall(r"^Loop time of ([0-9.eE+-]+)", out, re.M)[-1])
    return pair, loop


def interleaved(variants, np_):
    """variants: {name: (model, lmp)}; --repeat rounds, the variants back to back in each
    round (the first variant first in odd rounds, last in even ones). Returns the best (pair,
    loop) per variant and the per-round pair times."""
    best = {m: [1e30, 1e30] for m in variants}
    rounds = []
    for k in range(a.repeat):
        order = list(variants) if k % 2 == 0 else list(variants)[::-1]
        t = {}
        for m in order:
            p, l = lig(*variants[m][:1], np_, variants[m][1])
            t[m] = p
            best[m] = [min(best[m][0], p), min(best[m][1], l)]
        rounds.append(t)
        print(f"  np{np_} round {k + 1}: " + "  ".join(f"{m} {t[m]:.4f} s" for m in variants), flush=True)
    return best, rounds


def ratio_stats(rounds, num, den):
    r = sorted(t[num] / t[den] for t in rounds)
    return dict(median=float(np.median(r)), min=r[0], max=r[-1], all=r)


import numpy as np  # noqa: E402

res = dict(cells=a.cells, steps=a.steps, repeat=a.repeat, pairs=pairs)
nps = [int(x) for x in (a.np or "1,2").split(",")]
if a.ab:
    for np_ in nps:
        best, rounds = interleaved({"new": ("aniso", None), "old": ("aniso", a.ab)}, np_)
        st = ratio_stats(rounds, "new", "old")
        res[f"ab_np{np_}"] = dict(st, new_pair_ns=1e9 * best["new"][0] / (a.steps * pairs), old_pair_ns=1e9 * best["old"][0] / (a.steps * pairs))
        print(f"A/B aniso_bond pair time new / old, np{np_}: median x{st['median']:.3f} [{st['min']:.3f}-{st['max']:.3f}] over {a.repeat} rounds")
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    json.dump(res, open(a.out.replace(".json", "_ab.json"), "w"), indent=1)
    raise SystemExit(0)
for np_ in nps:
    best, rounds = interleaved({"aniso": ("aniso", None), "hooke": ("hooke", None)}, np_)
    for m, (p, l) in best.items():
        res[f"liggghts_{m}_np{np_}"] = dict(pair_ns=1e9 * p / (a.steps * pairs), loop_ns=1e9 * l / (a.steps * pairs))
    res[f"ratio_pair_np{np_}"] = ratio_stats(rounds, "aniso", "hooke")
if a.no_yade:
    nps_y = []
else:
    nps_y = (1, 2)
for j in nps_y:
    out = subprocess.run([os.path.join(ROOT, "scripts", "yade"), f"-j{j}", os.path.join(ROOT, "scripts", "bench_fcc_yade.py"),
                          str(a.cells), str(a.steps)], capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL).stdout
    res[f"yade_j{j}"] = json.loads(out.split("RESULT ", 1)[1].splitlines()[0])
print(f"{'':28s}{'pair/loop ns per bond-step (best)':>34s}")
for np_ in nps:
    for m in ("aniso", "hooke"):
        r = res[f"liggghts_{m}_np{np_}"]
        print(f"LIGGGHTS {m:6s} np{np_}        {r['pair_ns']:10.1f} {r['loop_ns']:10.1f}")
    st = res[f"ratio_pair_np{np_}"]
    print(f"  aniso / hooke pair time, np{np_}: median x{st['median']:.3f} [{st['min']:.3f}-{st['max']:.3f}] over {a.repeat} interleaved rounds  (goal <= 1.2)")
for j in nps_y:
    r = res[f"yade_j{j}"]
    print(f"YADE ours -j{j} ({r['bonds']} bonds)  {r['loop_ns_per_bond']:10.1f} {r['step_ns_per_bond']:10.1f}  (InteractionLoop / whole step)")
if nps_y and 1 in nps and 2 in nps:
    print(f"strong scaling LIGGGHTS aniso loop np1/np2: x{res['liggghts_aniso_np1']['loop_ns'] / res['liggghts_aniso_np2']['loop_ns']:.2f}; "
          f"YADE -j1/-j2: x{res['yade_j1']['step_ns_per_bond'] / res['yade_j2']['step_ns_per_bond']:.2f}")
    print(f"YADE whole step / LIGGGHTS loop (serial, ours): x{res['yade_j1']['step_ns_per_bond'] / res['liggghts_aniso_np1']['loop_ns']:.2f}")
os.makedirs(os.path.dirname(a.out), exist_ok=True)
json.dump(res, open(a.out, "w"), indent=1)
