#!/usr/bin/python3
"""Cross-engine benchmark (figures, not a test), all measured in one run:
  * LIGGGHTS: aniso_bond vs pair gran hooke/tangential history on the same FCC packing
    (scripts/liggghts_decks/bench_pair.in), serial and mpirun -np 2, best of --repeat
    interleaved runs, 'Pair time' and 'Loop time' per bond-step;
  * YADE on the same scene (scripts/bench_fcc_yade.py), 1 and 2 OpenMP threads.
    /usr/bin/python3 scripts/bench_liggghts.py [--cells 12] [--steps 300] [--repeat 3]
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
a = ap.parse_args()
env = dict(os.environ, CRYSTAL_DEM_NO_BUILD="1")
pairs = 6 * 4 * a.cells ** 3


def lig(model, np_):
    out = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(np_), "-in",
                          os.path.join(ROOT, "scripts", "liggghts_decks", "bench_pair.in"), "-var", "model", model,
                          "-var", "cells", str(a.cells), "-var", "steps", str(a.steps)],
                         capture_output=True, text=True, env=env, cwd="/tmp", stdin=subprocess.DEVNULL).stdout
    pair = float(re.findall(r"^Pair\s+time \(%\) = ([0-9.eE+-]+)", out, re.M)[-1])
    loop = float(re.findall(r"^Loop time of ([0-9.eE+-]+)", out, re.M)[-1])
    return pair, loop


res = {}
for np_ in (1, 2):
    best = {m: [1e30, 1e30] for m in ("aniso", "hooke")}
    for _ in range(a.repeat):
        for m in best:  # interleaved, so both see the same machine load
            p, l = lig(m, np_)
            best[m] = [min(best[m][0], p), min(best[m][1], l)]
    for m, (p, l) in best.items():
        res[f"liggghts_{m}_np{np_}"] = dict(pair_ns=1e9 * p / (a.steps * pairs), loop_ns=1e9 * l / (a.steps * pairs))
    res[f"ratio_pair_np{np_}"] = best["aniso"][0] / best["hooke"][0]
for j in (1, 2):
    out = subprocess.run([os.path.join(ROOT, "scripts", "yade"), f"-j{j}", os.path.join(ROOT, "scripts", "bench_fcc_yade.py"),
                          str(a.cells), str(a.steps)], capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL).stdout
    res[f"yade_j{j}"] = json.loads(out.split("RESULT ", 1)[1].splitlines()[0])
print(f"{'':28s}{'pair/loop ns per bond-step':>28s}")
for np_ in (1, 2):
    for m in ("aniso", "hooke"):
        r = res[f"liggghts_{m}_np{np_}"]
        print(f"LIGGGHTS {m:6s} np{np_}        {r['pair_ns']:10.1f} {r['loop_ns']:10.1f}")
    print(f"  aniso / hooke pair time, np{np_}: x{res[f'ratio_pair_np{np_}']:.2f}  (goal <= 1.5)")
for j in (1, 2):
    r = res[f"yade_j{j}"]
    print(f"YADE ours -j{j} ({r['bonds']} bonds)  {r['loop_ns_per_bond']:10.1f} {r['step_ns_per_bond']:10.1f}  (InteractionLoop / whole step)")
print(f"strong scaling LIGGGHTS aniso loop np1/np2: x{res['liggghts_aniso_np1']['loop_ns'] / res['liggghts_aniso_np2']['loop_ns']:.2f}; "
      f"YADE -j1/-j2: x{res['yade_j1']['step_ns_per_bond'] / res['yade_j2']['step_ns_per_bond']:.2f}")
print(f"YADE whole step / LIGGGHTS loop (serial, ours): x{res['yade_j1']['step_ns_per_bond'] / res['liggghts_aniso_np1']['loop_ns']:.2f}")
os.makedirs(os.path.dirname(a.out), exist_ok=True)
json.dump(res, open(a.out, "w"), indent=1)
