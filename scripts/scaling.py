#!/usr/bin/env python3
"""Large N in LIGGGHTS under MPI (issue 11, item 5): cost per bond-step, memory per bond and
bond exactness across processors, for a random packing of N spheres in Voronoi grains.

    scripts/scaling.py [--n 1e4 1e5 1e6] [--np 1 2] [--reps 2] [--steps 20] [--vol]
                       [--grain-spheres 1000] [--tile K] [--no-baseline] [--json results/scaling.json]
    scripts/scaling.py --n 1e4 1e5 1e6 --pack-bench 60      (cpu per fast_packing iteration only)

For each N: crystal_dem.packing.fast_packing (cached on disk), Voronoi grains by position
(crystal_dem.polycrystal.voronoi_grains, one grain per --grain-spheres spheres), then
scripts/liggghts_decks/scale_bonds.in with -np 1 and -np 2 alternated run by run (--reps
times each), so that the load of a shared machine falls on both process counts alike, and
before each run bench_pair.in (FCC 12^3 cells, 41,472 bonds) at the same process count, the
yardstick: the ratio run / yardstick cancels most of the load (docs/scaling.md).

Per run: the bond count at formation and after the run (the model prints both), the loop and
pair time of the 'run steps' (LIGGGHTS' timer), and the peak resident memory (VmHWM from
/proc/<pid>/status, polled every 0.2 s) of every LIGGGHTS process. Figures: wall time per
bond-step (loop time / (steps x bonds)), cost per bond-step (the same x P: processor-seconds),
memory per bond (sum of the processes' peaks / bonds; and the growth between sizes).

Also importable (tests/test_liggghts_scaling.py): write_scene(), run_deck(), read_bonds().
"""
import argparse
import json
import os
import re
import subprocess
import sys
import threading
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python"))
DECK = os.path.join(ROOT, "scripts", "liggghts_decks", "scale_bonds.in")
PARAMS = os.path.join(ROOT, "calibration", "params", "ni_600C_imposed.json")
DENSITY = 8400.0  # kg/m^3, as the RVE decks (data/reference.toml: Nimonic 75 ~8.37e3)


def g(x):
    return repr(float(x))


def material_params():
    """The calibrated Ni 600 C contact-level constants (the RVE's), and lambdaV."""
    prm = json.load(open(PARAMS))
    return {k: prm[k] for k in ("C11", "C12", "C44", "lambdaV", "formulation")}


def write_scene(work, pos, radii, box, grain, quats, prm=None):
    """The three include files of scale_bonds.in in work/: scene.data (atoms keyed by
    position: id i+1 is sphere i, type = grain + 1), mat.in (one crystal/material block per
    grain type, the same constants), orient.in (one 'set type' per grain). Returns the paths."""
    prm = prm or material_params()
    os.makedirs(work, exist_ok=True)
    n, G = len(pos), len(quats)
    data = os.path.join(work, "scene.data")
    with open(data, "w") as f:
        f.write(f"crystal-dem scaling: {n} spheres, {G} grains\n\n{n} atoms\n{G} atom types\n\n")
        for ax in "xyz":
            f.write(f"0 {g(box)} {ax}lo {ax}hi\n")
        f.write("\nAtoms\n\n")
        # atom_style sphere: id type diameter density x y z
        rows = np.column_stack([np.arange(1, n + 1), grain + 1, 2 * radii, np.full(n, DENSITY), pos % box])
        np.savetxt(f, rows, fmt=["%d", "%d", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g"])
    mat = os.path.join(work, "mat.in")
    block = f"C11 {g(prm['C11'])} C12 {g(prm['C12'])} C44 {g(prm['C44'])} formulation {prm['formulation']}"
    with open(mat, "w") as f:
        f.write("fix mat all crystal/material " + " &\n    ".join(f"type {t + 1} {block}" for t in range(G)) + "\n")
    orient = os.path.join(work, "orient.in")
    with open(orient, "w") as f:
        for t, q in enumerate(quats):
            f.write(f"set type {t + 1} property/atom crystalOrientation {g(q[0])} {g(q[1])} {g(q[2])} {g(q[3])}\n")
    return data, mat, orient


def tile(pos, radii, box, k):
    """k x k x k periodic copies of a periodic packing: a periodic packing of k^3 n spheres
    (the same local structure, so the same cost per bond; used when a machine is too busy to
    relax the large packing itself)."""
    sh = np.array([(i, j, l) for i in range(k) for j in range(k) for l in range(k)], float) * box
    return (pos[None, :, :] + sh[:, None, :]).reshape(-1, 3), np.tile(radii, k ** 3), box * k


def make_scene(work, n, seed=1, grain_spheres=1000, radius=1e-3, info=None, tiles=1):
    """fast_packing + Voronoi grains (one per grain_spheres spheres, at least 2) + write_scene.
    tiles k > 1: the packing of n / k^3 spheres, tiled k x k x k. Returns dict(pos, radii,
    box, grain, quats, fraction, files, n_grains, pack_seconds)."""
    from crystal_dem import packing, polycrystal
    t0 = time.time()
    if tiles > 1:
        m = n // tiles ** 3
        if m * tiles ** 3 != n:
            raise ValueError(f"--tile {tiles}: n = {n} is not a multiple of {tiles ** 3}")
        pos, radii, box = tile(*packing.fast_packing(m, seed=seed, radius=radius, info=info), tiles)
    else:
        pos, radii, box = packing.fast_packing(n, seed=seed, radius=radius, info=info)
    t_pack = time.time() - t0
    # atoms in cell order: neighbours near in memory (a random order costs LIGGGHTS' pair loop
    # cache misses on every bond), ids following it
    pos = pos % box
    nc = max(1, int(box // (4 * radius)))
    c = np.minimum((pos * (nc / box)).astype(np.int64), nc - 1)
    order = np.argsort((c[:, 0] * nc + c[:, 1]) * nc + c[:, 2], kind="stable")
    pos, radii = pos[order], radii[order]
    G = max(2, int(round(n / grain_spheres)))
    pc = polycrystal.voronoi_grains(pos, box, n_grains=G, seed=seed, radii=radii)
    files = write_scene(work, pos, radii, box, pc.grain, pc.grain_quats)
    fraction = float(np.sum(4 / 3 * np.pi * radii ** 3) / box ** 3)
    return dict(pos=pos % box, radii=radii, box=box, grain=pc.grain, quats=pc.grain_quats, fraction=fraction,
                files=files, n_grains=G, pack_seconds=t_pack)


def _descendants(pid):
    """pids of the processes below pid (Linux /proc)."""
    kids = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                kids.setdefault(ppid, []).append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += kids.get(p, [])
    return out


def _status_kb(pid, key):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def run_deck(work, nproc=1, steps=20, dt=2e-8, bf=1.05, dumpbonds=False, vol=False, vf=1.0, lv=None, drift=0.0,
             vamp=0.5, grid=None, timeout=3600, out="scale"):
    """scale_bonds.in in work/ (after write_scene). Returns the parsed figures and the peak RSS
    (kB) of every LIGGGHTS process."""
    prm = material_params()
    cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", DECK, "-var", "data", "scene.data",
           "-var", "mat", "mat.in", "-var", "orient", "orient.in", "-var", "bf", g(bf), "-var", "steps", str(steps),
           "-var", "dt", g(dt), "-var", "dumpbonds", "1" if dumpbonds else "0", "-var", "drift", g(drift),
           "-var", "vamp", g(vamp), "-var", "out", out, "-log", f"log.{out}.np{nproc}"]
    if vol:
        cmd += ["-var", "vol", "1", "-var", "lv", g(prm["lambdaV"] if lv is None else lv), "-var", "vf", g(vf)]
    if grid:
        cmd += ["-var", "grid", grid]
    t0 = time.time()
    pr = subprocess.Popen(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, errors="replace",
                          stdin=subprocess.DEVNULL)
    peak = {}

    def poll():
        while pr.poll() is None:
            for p in _descendants(pr.pid):
                try:
                    comm = open(f"/proc/{p}/comm").read().strip()
                except OSError:
                    continue
                if comm.startswith("lmp"):
                    hwm = _status_kb(p, "VmHWM")
                    if hwm:
                        peak[p] = max(peak.get(p, 0), hwm)
            time.sleep(0.2)

    th = threading.Thread(target=poll, daemon=True)
    th.start()
    try:
        so, se = pr.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        pr.kill()
        so, se = pr.communicate()
        raise RuntimeError(f"LIGGGHTS timed out after {timeout} s in {work}:\n{so[-3000:]}")
    th.join()
    wall = time.time() - t0
    if pr.returncode != 0:
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {work}:\n{so[-3000:]}\n{se[-3000:]}")
    m = re.search(r"aniso_bond: (\d+) bonds formed at step 0; critical time step ([0-9.eE+-]+)", so)
    after = re.findall(r"aniso_bond: (\d+) bonds at the setup of the run at step (\d+)", so)
    loops = re.findall(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", so, re.M)
    pairs = re.findall(r"^Pair\s+time \(%\) = ([0-9.eE+-]+)", so, re.M)
    neigh = re.findall(r"^Neigh\s+time \(%\) = ([0-9.eE+-]+)", so, re.M)
    comm = re.findall(r"^Comm\s+time \(%\) = ([0-9.eE+-]+)", so, re.M)
    mem = re.findall(r"^Memory usage per processor = ([0-9.eE+-]+) Mbytes", so, re.M)
    if not m or not loops:
        raise RuntimeError(f"no bond count or timer in the LIGGGHTS output ({work}):\n{so[-3000:]}")
    k = [i for i, l in enumerate(loops) if int(l[2]) == steps]
    k = k[-1] if k else len(loops) - 1
    nb = int(m.group(1))
    loop = float(loops[k][0])
    res = dict(n=int(loops[k][3]), nproc=nproc, steps=steps, bonds_formed=nb,
               bonds_after=int(after[-1][0]) if after else None, dt_crit=float(m.group(2)), loop=loop,
               pair=float(pairs[k]) if k < len(pairs) else None, neigh=float(neigh[k]) if k < len(neigh) else None,
               comm=float(comm[k]) if k < len(comm) else None,
               lammps_mem_mb=float(mem[-1]) if mem else None, rss_peak_kb=sorted(peak.values()), wall=wall,
               stdout=so)
    res["wall_per_bond_step"] = loop / (steps * nb) if nb else None
    res["cost_per_bond_step"] = res["wall_per_bond_step"] * nproc if nb else None
    res["rss_total_kb"] = sum(peak.values())
    return res


def run_baseline(work, nproc=1, cells=12, steps=100, timeout=1800):
    """bench_pair.in (FCC, 12^3 cells, 41,472 bonds, aniso_bond) at nproc: the yardstick
    measured next to every run, so that a shared machine's load cancels in the ratio.
    Returns the loop time per bond-step (s)."""
    os.makedirs(work, exist_ok=True)
    cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in",
           os.path.join(ROOT, "scripts", "liggghts_decks", "bench_pair.in"), "-var", "cells", str(cells),
           "-var", "steps", str(steps), "-log", f"log.bench.np{nproc}"]
    pr = subprocess.run(cmd, cwd=work, capture_output=True, text=True, errors="replace", timeout=timeout,
                        stdin=subprocess.DEVNULL)
    loops = re.findall(r"^Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", pr.stdout, re.M)
    m = re.search(r"aniso_bond: (\d+) bonds formed", pr.stdout)
    if pr.returncode != 0 or not loops or not m:
        raise RuntimeError(f"bench_pair.in failed (rc={pr.returncode}):\n{pr.stdout[-2000:]}\n{pr.stderr[-2000:]}")
    loop = [float(t) for t, n in loops if int(n) == steps][-1]
    return loop / (steps * int(m.group(1)))


def read_bonds(path):
    """Bonds (flag 1) of a scale_bonds.in bond dump: (tags (m, 2) with a < b, K (m, 9)), sorted
    by tags. Raises ValueError if a pair is listed twice."""
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("ITEM: ENTRIES"):
                break
        for line in f:
            rows.append(line.split())
    a = np.array(rows, dtype=float).reshape(-1, 12)
    a = a[a[:, 2] == 1]
    t = np.sort(a[:, :2].astype(np.int64), axis=1)
    o = np.lexsort((t[:, 1], t[:, 0]))
    t, K = t[o], a[o, 3:]
    if len(t) > 1 and np.any(np.all(t[1:] == t[:-1], axis=1)):
        raise ValueError(f"{path}: a bond is listed twice")
    return t, K


def read_atoms(path):
    """id type x y z qw qx qy qz of a scale_bonds.in atom dump, sorted by id."""
    with open(path) as f:
        lines = f.read().split("ITEM: ATOMS", 1)[1].splitlines()[1:]
    a = np.array([l.split() for l in lines if l.strip()], dtype=float)
    return a[np.argsort(a[:, 0])]


def pack_bench(ns, iterations=100, reps=2, seed=1):
    """CPU seconds per fast_packing iteration at each N, the sizes alternated rep by rep (the
    first `iterations` of the relaxation, which stops there: the count to convergence is
    N-independent, 800-1000, tests/test_packing.py). CPU time, not wall: the machine is shared."""
    from crystal_dem import packing
    out = []
    for rep in range(reps):
        for n in (ns if rep % 2 == 0 else ns[::-1]):
            info = {}
            try:
                packing.fast_packing(int(n), seed=seed, maxiter=iterations, cache=False, info=info)
            except RuntimeError:
                pass  # not relaxed after `iterations`: expected
            row = dict(n=int(n), rep=rep, iterations=info["iterations"], cpu=info["cpu_seconds"], wall=info["wall_seconds"],
                       cpu_per_iteration=info["cpu_seconds"] / info["iterations"], rebuilds=info["rebuilds"])
            print(f"fast_packing N = {int(n)}: {row['cpu_per_iteration'] * 1e3:.2f} ms cpu / iteration "
                  f"({row['cpu_per_iteration'] / n * 1e9:.0f} ns per sphere), wall {row['wall']:.1f} s", flush=True)
            out.append(row)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", nargs="+", type=float, default=[1e4, 1e5, 1e6])
    ap.add_argument("--np", dest="nps", nargs="+", type=int, default=[1, 2])
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--steps", type=int, default=20, help="at least this many steps; more at small N "
                    "(2e6 / N) so that every run times about the same number of bond-steps")
    ap.add_argument("--tile", type=int, default=1, help="relax N / k^3 spheres and tile them k x k x k")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--grain-spheres", type=int, default=1000)
    ap.add_argument("--no-baseline", dest="baseline", action="store_false",
                    help="skip bench_pair.in before each run (the yardstick the ratios are taken against)")
    ap.add_argument("--vol", action="store_true", help="add fix aniso_bond/volumetric (calibrated lambdaV)")
    ap.add_argument("--work", default=os.path.join(ROOT, "results", "scaling"))
    ap.add_argument("--json", default=None)
    ap.add_argument("--pack-bench", type=int, default=0, metavar="K",
                    help="only time K iterations of fast_packing at each N (cpu per iteration), no LIGGGHTS")
    a = ap.parse_args()
    if a.pack_bench:
        rows = pack_bench(a.n, a.pack_bench, a.reps, a.seed)
        if a.json:
            json.dump(dict(date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), command=" ".join(sys.argv), pack=rows),
                      open(a.json, "w"), indent=1)
        return
    out = dict(date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), command=" ".join(sys.argv), runs=[], packings={})
    for n in map(int, a.n):
        work = os.path.join(a.work, f"n{n}")
        info = {}
        sc = make_scene(work, n, seed=a.seed, grain_spheres=a.grain_spheres, info=info, tiles=a.tile)
        out["packings"][n] = dict(info, n_grains=sc["n_grains"], fraction=sc["fraction"], tiles=a.tile)
        steps = max(a.steps, int(2e6 / n))
        print(f"N = {n}: packing {info}, {sc['n_grains']} grains", flush=True)
        for rep in range(a.reps):
            for P in (a.nps if rep % 2 == 0 else a.nps[::-1]):  # alternate, and alternate the order
                base = run_baseline(os.path.join(a.work, "bench"), P) if a.baseline else None
                r = run_deck(work, P, steps=steps, vol=a.vol, vf=1 / sc["fraction"])
                r.pop("stdout")
                r["rep"] = rep
                r["baseline_wall_per_bond_step"] = base
                r["ratio_to_baseline"] = r["wall_per_bond_step"] / base if base else None
                out["runs"].append(r)
                ok = "exact" if r["bonds_after"] == r["bonds_formed"] else "CHANGED"
                print(f"  np {P} rep {rep}: {r['bonds_formed']} bonds ({ok} after {steps} steps), loop {r['loop']:.3f} s, "
                      f"{r['wall_per_bond_step'] * 1e9:.1f} ns wall / bond-step, {r['cost_per_bond_step'] * 1e9:.1f} ns cost, "
                      f"RSS {[k // 1024 for k in r['rss_peak_kb']]} MiB = {r['rss_total_kb'] * 1024 / r['bonds_formed']:.0f} B/bond"
                      + (f", {r['ratio_to_baseline']:.2f} x bench_pair ({base * 1e9:.1f} ns)" if base else ""),
                      flush=True)
                if a.json:
                    os.makedirs(os.path.dirname(os.path.abspath(a.json)), exist_ok=True)
                    json.dump(out, open(a.json, "w"), indent=1)
    bad = [r for r in out["runs"] if r["bonds_after"] != r["bonds_formed"]]
    if bad:
        print(f"bond count changed in {len(bad)} runs", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
