#!/usr/bin/python3
"""Cross-check the anisotropic crystal bond between engines and between MPI layouts.

One packing (positions, radii, crystal orientations, bond list) is run
  * in LIGGGHTS with 1 process and with 2 processes (domain split along x, so bonds cross
    the processor boundary): after one small imposed displacement field the per-bond forces
    must agree to --tol-np (default 1e-10, relative to the largest bond force), and after a
    dynamic run with drift (atoms migrate between processors and through the periodic
    boundary, neighbour lists are rebuilt) as well; no bond may be lost;
  * in YADE (through scripts/yade, only if YADE and our plugin are built: build/yade-launcher.txt)
    with the same displacement field, and after 200 free steps.
  * slip (slip_path) and slip + re-forming + breakage (fail_path, issue 8): a two-grain cluster
    on a prescribed path past yield, np 1 vs np 2 and YADE vs LIGGGHTS, per-bond force, plastic
    displacement, accumulated slip, plastic rotation, intact/broken state, failure mode and
    re-forming count.
Each comparison has its own tolerance (TOL below), set 10-50x above the value measured on
this machine (written next to it), so a real regression fails; --tol-np / --tol-yade replace
all np1/np2 resp. YADE tolerances. Prints a table; exits non-zero when a tolerance fails.
--json FILE writes the figures. --rve: only the volumetric-term check of issue 11 (the
calibrated Ni 600 C RVE, affine C11 C12 C44 LIGGGHTS vs YADE, np 2 vs np 1). --creep: only the
creep check of issue 10 (a single bond and a small block under constant load with the creep
clock: creep displacement against creep time and per-bond d_p, YADE vs LIGGGHTS, np 2 vs np 1).
--creep-failure: only the creep-with-breakage check (issue 10 item 5: the block with a tensile
strength creep brings bonds to; the same bonds break at the same creep step in both engines).
--neighbours: only the new-neighbour check of issue 8 item 3 (neighbours_path: bonds released
and formed, per-bond state every 25 steps, YADE vs LIGGGHTS, np 2 vs np 1, restart, reversed
ids, energy balance; bars NEIGH_TOL).

    scripts/crosscheck.py [--cells 3] [--no-yade] [--no-dynamic] [--json out.json]
Run inside YADE (internal): CROSSCHECK_IN=in.json CROSSCHECK_OUT=out.json scripts/yade crosscheck.py
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DECK = os.path.join(ROOT, "scripts", "liggghts_decks", "packing.in")
NI600 = dict(C11=221e9, C12=145e9, C44=102e9)

# Tolerances (relative to the largest force of the compared set, positions to a diameter),
# 10-50x above the values measured on this machine (2 cores, GCC 12.2, Open MPI 4.1.4). Each
# figure was measured 3 times per configuration (identical every time: both engines are
# deterministic for a given layout); the range is over --cells 3/4/5, --steps 300/400 and
# both formulations (the test runs --cells 3 --steps 300, imposed: the first figure).
TOL = {
    # bit-identical: every processor evaluates a bond with identical inputs. Measured 0.0 in
    # all configurations; the tolerance only leaves a few ulps for another compiler/libm.
    "static_bond_np": 1e-15,
    # per-atom totals add the same bond forces in another order: measured 1.3e-16 (3.7e-17..1.3e-16)
    "static_atom_np": 5e-15,
    # dynamic run with migration: the trajectories differ by summation order at round-off,
    # amplified over the run; measured 1.1e-11 (8.6e-12..2.1e-11)
    "dynamic_bond_np": 5e-10,
    # measured 2.6e-15 (2.3e-15..6.9e-15) of a diameter
    "dynamic_pos_np": 1e-13,
    # YADE vs LIGGGHTS, static, strain 1e-6: round-off of the displaced positions relative to
    # the stretch (eps |x| / |u|); per-bond force measured 2.1e-10 (1.2e-10..2.2e-10), per-atom
    # torque 7.8e-11 (3.8e-11..8.0e-11)
    "yade_bond": 5e-9,
    "yade_torque": 2e-9,
    # 200 free steps from random velocities and spins: measured 2.4e-11 (2.4e-11..4.5e-11)
    "yade_dynamic": 1e-9,
    # slip (issue 8): a two-grain cluster (450 bonds, all slip, 60 across the processor
    # boundary) on a prescribed path past yield (slip_path). np1 vs np2 per-bond force, d_p,
    # Gamma: measured 0.0 (bit-identical: positions are prescribed and the per-atom stresses
    # are summed in partner-tag order; before that order, 5e-14); the issue asks for 1e-10, the
    # tolerance leaves a few ulps. YADE vs LIGGGHTS: 1.2e-13 / 1.5e-13 / 4.0e-14 (YADE sums the
    # stresses in interaction order); the issue asks for 1e-9, kept as the tolerance.
    "slip_np": 1e-14,
    "slip_yade": 1e-9,
    # slip + breakage (fail_path): the issue asks for 1e-10 (np) and 1e-9 (YADE); measured below
    "fail_np": 1e-10,
    "fail_yade": 1e-9,
    # free tension to failure (fail_dynamic_path), np1 vs np2: measured 1.2e-11 (largest of
    # force 5.8e-12, d_p 2.8e-12, Gamma 2.5e-12, psi_p 4.8e-12, plastic rotation 1.2e-11); the issue asks for 1e-10
    "fail_dyn_np": 1e-10,
}

# Slip cross-check (issue 8): material, path and slip settings shared by both engines
SLIP_MAT = dict(NI600, tau0=100e6, hardening="linear", h0=2e9)
SLIP_VF = (2 * np.sqrt(2) * 0.5e-3) ** 3 / 4 / (4.0 / 3.0 * np.pi * 0.5e-3 ** 3)  # FCC: sum V_i = volume


def slip_path(cells=3, steps=200, dt=1e-9, strain=4e-3, seed=7):
    """A free-standing two-grain FCC cluster (grain boundary bonds resolve on both grains'
    systems) whose atoms move at constant prescribed velocities, no rotation: after `steps`
    steps the displacement is strain * (A (x - c)) + a non-affine part, A = tension along z
    with lateral contraction plus a random general part. Yield (tau0 100 MPa, Schmid ~0.4 ->
    250 MPa, ~1.2e-3 strain) is passed at about a third of the path."""
    p = fcc_packing(cells=cells, periodic=False, seed=seed)
    p["box"] = [[lo - 2e-3, hi + 2e-3] for lo, hi in p["box"]]  # room to move (fixed boundaries)
    rng = np.random.default_rng(seed)
    x = np.asarray(p["pos"])
    c = x.mean(axis=0)
    A = np.diag([-0.35, -0.35, 1.0]) + 0.3 * rng.uniform(-1, 1, size=(3, 3))
    u = strain * ((x - c) @ A.T + 0.1 * 0.5e-3 * rng.uniform(-1, 1, size=x.shape))
    return p, u / (steps * dt), steps, dt


def compare_slip(A, B):
    """per-bond (force, d_p, Gamma) differences relative to the largest of each in A."""
    common = sorted(set(A) & set(B))
    get = lambda S, k: np.array([np.atleast_1d(S[key][k]) for key in common])
    out = {}
    for k in ("force", "dp", "gamma"):
        a, b = get(A, k), get(B, k)
        out[k] = float(np.max(np.linalg.norm(a - b, axis=1)) / np.max(np.linalg.norm(a, axis=1)))
    return out, len(set(A) - set(B)), len(set(B) - set(A))


def liggghts_slip_bonds(run):
    """{(a, b): force, dp, gamma} of a run_liggghts result (history columns from the state table)."""
    return {k: dict(force=v["force"], dp=v["hist"][HIST["plasticDisp"]], gamma=v["hist"][HIST["slipGamma"]][0])
            for k, v in run["bonds"].items()}


def run_slip(work, nproc, yade=False):
    p, vel, steps, dt = slip_path()
    if yade:
        y = run_yade(p, SLIP_MAT, work, np.asarray(p["pos"]), vel=vel, steps=steps, dt=dt, slip=dict(volume_factor=SLIP_VF))
        return p, y["bonds"], None
    r = run_liggghts(p, SLIP_MAT, work, nproc, steps=steps, dt=dt, vel=vel,
                     bondopts=f"bond_distance_factor {p['factor']} contact_distance_factor 1.2 volume_factor {SLIP_VF!r}",
                     extra=["unfix integr", "fix integr all nve", "fix zero all setforce 0 0 0"])
    return p, liggghts_slip_bonds(r), r

# Failure cross-check (issue 8): slip, re-forming AND breakage on one prescribed path. Strengths
# chosen so that along the path some bonds break in tension, some yield in bending/twisting and
# break at the rotation limit, most slip and stay intact, and slipping bonds re-form (0.004 of
# the bond radius: 535 re-formings of 401 bonds; counts printed by the crosscheck).
FAIL_MAT = dict(SLIP_MAT, tensileStrength=340e6, bendingStrength=60e6, twistingStrength=45e6, rotationLimit=1.2e-3, friction=0.4,
                reformDistance=0.004)


def fail_path(cells=3, steps=200, dt=1e-9, strain=6e-3, spin=5e-4, seed=7):
    """slip_path's two-grain cluster with a larger strain, prescribed spins (rotations of
    order spin rad over the path, so bonds bend and twist past their yield moments) and a
    drift along x of a third of the cluster, so atoms and bonds move across the processor
    boundary (np 2: the domain is cut at the middle of x) with neighbour-list rebuilds."""
    p, vel, steps, dt = slip_path(cells=cells, steps=steps, dt=dt, strain=strain, seed=seed)
    rng = np.random.default_rng(seed + 1)
    x = np.asarray(p["pos"])
    vel = vel + np.array([0.35 * (x[:, 0].max() - x[:, 0].min()) / (steps * dt), 0, 0])
    omega = spin / (steps * dt) * rng.normal(size=x.shape)
    return p, vel, omega, steps, dt


def fail_dynamic_path(cells=3, steps=400, dt=5e-9, rate=8000.0, spin=1500.0, seed=7):
    """Free tension to failure: the two-grain cluster, free particles (nve/sphere) started with
    an axial velocity field rate * (z - z_c) (the cluster pulls itself apart), random spins
    (spin rad/s) and a drift along x across the processor boundary. Bonds slip, bend
    plastically and break; broken faces come back into contact. Measured (FAIL_MAT): 397 intact,
    53 broken (2 tension, 51 bending), 322 slipped, 10 broken pairs touching at the end."""
    p = fcc_packing(cells=cells, periodic=False, seed=seed)
    p["box"] = [[lo - 2e-3, hi + 2e-3] for lo, hi in p["box"]]
    x = np.asarray(p["pos"])
    rng = np.random.default_rng(3)
    vel = np.zeros_like(x)
    vel[:, 2] = rate * (x[:, 2] - x[:, 2].mean())
    vel[:, 0] += 0.35 * (x[:, 0].max() - x[:, 0].min()) / (steps * dt)
    omega = rng.normal(scale=spin, size=x.shape)
    return p, vel, omega, steps, dt


def liggghts_fail_bonds(run, slip=True):
    """{(a, b): flag, mode, force, dp, gamma, prot, pracc} of the bonds (intact and broken) of a
    run_liggghts result of a failure scene (history columns from the state table)."""
    L = history_layout(slip, True)
    out = {}
    for k, v in run["bonds"].items():
        h = v["hist"]
        if h[0] == 0:  # an unbonded touching pair (a contact, no bond)
            continue
        out[k] = dict(flag=h[0], mode=h[L["failureMode"]][0], force=v["force"], dp=h[L["plasticDisp"]], gamma=h[L["slipGamma"]][0],
                      prot=h[L["plasticRot"]], pracc=h[L["plasticRotAcc"]][0], reforms=int(h[L["reformCount"]][0]))
    return out


def counts_line(stdout):
    """(intact, broken in lists, broke during the run, re-formed) of the last run, from the
    line aniso_bond prints at the end of a run of a failure scene."""
    import re
    m = re.findall(r"aniso_bond: step \d+: (\d+) intact bonds, (\d+) broken pairs in the neighbour lists; (\d+) bonds broke and (\d+) re-formed", stdout)
    return tuple(int(c) for c in m[-1]) if m else None


def run_fail(work, nproc, yade=False, mat=None):
    p, vel, omega, steps, dt = fail_path()
    mat = mat or FAIL_MAT
    if yade:
        y = run_yade(p, mat, work, np.asarray(p["pos"]), vel=vel, omega=omega, steps=steps, dt=dt, slip=dict(volume_factor=SLIP_VF, track_broken=True))
        return p, y, None
    r = run_liggghts(p, mat, work, nproc, steps=steps, dt=dt, vel=vel, omega=omega,
                     bondopts=f"bond_distance_factor {p['factor']} contact_distance_factor 1.2 volume_factor {SLIP_VF!r}",
                     extra=["unfix integr", "fix integr all nve", "fix zero all setforce 0 0 0"])
    return p, liggghts_fail_bonds(r), r


def compare_fail(A, B, keys=("force", "dp", "gamma", "prot", "pracc"), intact_only=("force",)):
    """per-bond differences relative to the largest of each in A over the bonds in both
    (force: intact bonds only, the others over intact and broken), and the pairs whose flag
    (intact / broken) or failure mode differ."""
    common = sorted(set(A) & set(B))
    out = {}
    for k in keys:
        sel = [c for c in common if k not in intact_only or A[c]["flag"] == 1]
        if k == "prot":  # YADE's psi_p of a bond it re-formed in its last slip step is the next step's
            sel = [c for c in sel if not B[c].get("reformed_last")]
        a = np.array([np.atleast_1d(A[c][k]) for c in sel])
        b = np.array([np.atleast_1d(B[c][k]) for c in sel])
        scale = np.max(np.linalg.norm(a, axis=1))
        out[k] = float(np.max(np.linalg.norm(a - b, axis=1)) / scale) if scale > 0 else float(np.max(np.abs(b)))
    # intact/broken, mode, and the number of re-formings of the intact bonds (YADE reports the
    # count before its last slip step: the LIGGGHTS count at the same instant)
    state = sum(1 for c in common if (A[c]["flag"] == 1) != (B[c]["flag"] == 1) or A[c]["mode"] != B[c]["mode"]
                or (A[c]["flag"] == 1 and "reforms" in B[c] and A[c].get("reforms") != B[c]["reforms"]))
    return out, state, len(set(A) - set(B)), len(set(B) - set(A))

# ----------------------------------------------------------------------------- bond state

def state_table():
    """[(name, n, group)] of the one state table (crystal_bond/state.hpp, CRYSTAL_BOND_STATE_FIELDS)."""
    import re
    text = open(os.path.join(ROOT, "crystal_bond", "state.hpp")).read()
    table = text[text.index("#define CRYSTAL_BOND_STATE_FIELDS"):]
    table = table[:table.index("// clang-format on")]
    return [(name, int(n), group) for name, n, group in re.findall(r"X\((\w+),\s*(\d+),\s*\w+,\s*(\w+),", table)]


def history_layout(slip=True, failure=False):
    """Offsets of the bond state fields in a LIGGGHTS bond's history columns: {name: slice}
    into the 'hist' array of canonical_bonds (which starts with the adapter's flag and step).
    LIGGGHTS stores the Force block, then the Slip block when some material slips (slip), then
    the Failure block when some material has a strength or re-forms (failure). '_size' is the
    number of values; '_size_elastic' that of the Force block alone (+2)."""
    out, k = {"flag": slice(0, 1), "step": slice(1, 2)}, 2
    fields = state_table()
    out["_size_elastic"] = 2 + sum(n for _, n, g in fields if g == "Force")
    for want in ("Force", "Slip", "Failure"):
        if (want == "Slip" and not slip) or (want == "Failure" and not failure):
            continue
        for name, n, group in fields:
            if group == want:
                out[name] = slice(k, k + n)
                k += n
    out["_size"] = k
    return out


def layout_of(mats):
    """(slip, failure) layout flags of a scene with these materials (one dict per atom type)."""
    mats = mats if isinstance(mats, list) else [mats]
    slip = any(float(m.get("tau0", 0)) > 0 for m in mats)
    failure = any(float(m.get(k, 0)) > 0 for m in mats for k in FAILURE_KEYS)
    return slip, failure


FAILURE_KEYS = ("tensileStrength", "bendingStrength", "twistingStrength", "rotationLimit", "reformDistance")


class _Layout(dict):
    """history_layout(), parsed on first use (the YADE side of this script never needs it)."""
    def __missing__(self, key):
        if not self.get("_loaded"):
            self.update(history_layout(), _loaded=True)
            return self[key]
        raise KeyError(key)


HIST = _Layout()


def bond_dump_include(d, slip=False, failure=False):
    """bonddump.in: 'write_dump' of all bonds (compute pair/gran/local: tags, periodic flag,
    force and torque on i, then every history value) to file ${bname}, full precision. The
    number of columns follows the state table: the Force block, the Slip block when some
    material slips (tau0 > 0), the Failure block when some material has a strength."""
    n = 9 + history_layout(slip, failure)["_size"]
    cols = " ".join(f"c_bonds[{k}]" for k in range(1, n + 1))
    fmt = " ".join(["%.17g"] * n)
    open(os.path.join(d, "bonddump.in"), "w").write(f'write_dump all local ${{bname}} {cols} modify format "{fmt}"\n')

# ----------------------------------------------------------------------------- packing

def random_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def fcc_packing(cells=3, R=0.5e-3, grains=2, periodic=True, seed=1, factor=1.001):
    """FCC block (nearest neighbours touching, 2R apart) of cells^3 unit cells, split into
    `grains` slabs along y with random crystal orientations (so bonds across grain
    boundaries exist). The box is periodic in all directions (or not)."""
    rng = np.random.default_rng(seed)
    a0 = 2.0 * np.sqrt(2.0) * R
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) + 0.25
    pos = np.array([(np.array([i, j, k]) + b) * a0 for i in range(cells) for j in range(cells)
                    for k in range(cells) for b in base])
    L = cells * a0
    box = [[0.0, L]] * 3
    qs = [random_quat(rng) for _ in range(grains)]
    grain = np.minimum((pos[:, 1] / L * grains).astype(int), grains - 1)
    ori = np.array([qs[g] for g in grain])
    p = dict(box=box, periodic=[periodic] * 3, pos=pos.tolist(), radius=[R] * len(pos),
             ori=ori.tolist(), density=8400.0, factor=factor)
    p["bonds"] = bond_list(p)
    return p


def min_image(p, d):
    d = np.array(d, float)
    for k in range(3):
        if p["periodic"][k]:
            Lk = p["box"][k][1] - p["box"][k][0]
            d[..., k] -= Lk * np.round(d[..., k] / Lk)
    return d


def bond_list(p):
    x = np.asarray(p["pos"]); r = np.asarray(p["radius"])
    out = []
    for i in range(len(x)):
        d = min_image(p, x[i + 1:] - x[i])
        dist = np.linalg.norm(d, axis=1)
        for j in np.nonzero(dist <= p["factor"] * (r[i] + r[i + 1:]))[0]:
            out.append([i + 1, int(i + 2 + j)])  # tags (1-based), a < b
    return out


def displacement_field(p, strain=1e-6, noise=0.3, seed=2):
    """u(x) = E x + random part (noise * |E| * R per particle); E a general (non-symmetric)
    small gradient, so bonds see normal and shear stretch and a rigid-rotation part."""
    rng = np.random.default_rng(seed)
    x = np.asarray(p["pos"])
    E = strain * rng.uniform(-1, 1, size=(3, 3))
    c = np.array([0.5 * (lo + hi) for lo, hi in p["box"]])
    u = (x - c) @ E.T + noise * strain * np.asarray(p["radius"])[:, None] * rng.uniform(-1, 1, size=x.shape)
    return u

# ----------------------------------------------------------------------------- LIGGGHTS

def g(v):
    return repr(float(v))


def write_liggghts_inputs(p, mat, d, newpos=None, vel=None, omega=None, extra=()):
    bnd = " ".join("p" if per else "f" for per in p["periodic"])
    box = " ".join(f"{g(lo)} {g(hi)}" for lo, hi in p["box"])
    mats = mat if isinstance(mat, list) else [mat]  # one dict per atom type
    kw = " ".join(f"type {t + 1} " + " ".join(f"{k} {v}" for k, v in m.items()) for t, m in enumerate(mats))
    lines = [f"boundary {bnd}", f"region box block {box} units box", f"create_box {len(mats)} box",
             "fix ori all property/atom crystalOrientation vector yes yes no 1 0 0 0",
             f"fix mat all crystal/material {kw}"]
    types = p.get("type", [1] * len(p["pos"]))
    for x, t in zip(p["pos"], types):
        lines.append(f"create_atoms {t} single {g(x[0])} {g(x[1])} {g(x[2])} units box")
    for i, r in enumerate(p["radius"]):
        lines.append(f"set atom {i + 1} diameter {g(2 * r)} density {g(p['density'])}")
    open(os.path.join(d, "scene.in"), "w").write("\n".join(lines) + "\n")
    lines = [f"set atom {i + 1} property/atom crystalOrientation {' '.join(g(c) for c in q)}" for i, q in enumerate(p["ori"])]
    open(os.path.join(d, "orient.in"), "w").write("\n".join(lines) + "\n")
    lines = []
    if newpos is not None:
        lines += [f"set atom {i + 1} x {g(x[0])} y {g(x[1])} z {g(x[2])}" for i, x in enumerate(newpos)]
    if vel is not None:
        lines += [f"set atom {i + 1} vx {g(v[0])} vy {g(v[1])} vz {g(v[2])}" for i, v in enumerate(vel)]
    if omega is not None:
        lines += [f"set atom {i + 1} omegax {g(w[0])} omegay {g(w[1])} omegaz {g(w[2])}" for i, w in enumerate(omega)]
    lines += list(extra)
    open(os.path.join(d, "disp.in"), "w").write("\n".join(lines) + "\n")
    slip, failure = layout_of(mats)
    bond_dump_include(d, slip=slip, failure=failure)


def read_dump(path):
    """Rows of a LAMMPS text dump (atoms or local) as a float array."""
    with open(path) as f:
        lines = f.read().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS") or l.startswith("ITEM: ENTRIES"))
    rows = [list(map(float, l.split())) for l in lines[k + 1:] if l.strip()]
    return np.array(rows) if rows else np.zeros((0, 1))


def canonical_bonds(rows):
    """{(a, b): dict(force_b, torque_i, i, hist)} with a < b tags; force on b (a gets -)."""
    out = {}
    for r in rows:
        ti, tj = int(r[0]), int(r[1])
        a, b = min(ti, tj), max(ti, tj)
        f_i = r[3:6]
        out[(a, b)] = dict(force=(-f_i if ti == a else f_i), torque_i=r[6:9], i=ti, hist=r[9:])
    return out


def run_liggghts(p, mat, workdir, nproc=1, steps=0, dt=1e-9, newpos=None, vel=None, omega=None,
                 bondopts=None, timeout=1800, extra_env=None, edit_scene=None, extra=()):
    os.makedirs(workdir, exist_ok=True)
    write_liggghts_inputs(p, mat, workdir, newpos, vel, omega, extra)
    if edit_scene:  # edit_scene(text) is applied to scene.in and orient.in (tests of bad input)
        for name in ("scene.in", "orient.in"):
            path = os.path.join(workdir, name)
            text = edit_scene(open(path).read())
            open(path, "w").write(text)
    opts = bondopts or f"bond_distance_factor {p['factor']} contact_distance_factor 1.2"
    cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", DECK,
           "-var", "scene", "scene.in", "-var", "orient", "orient.in", "-var", "disp", "disp.in",
           "-var", "out", "out", "-var", "steps", str(steps), "-var", "dt", repr(dt),
           "-var", "bondopts", opts, "-log", "log.liggghts"]
    env = dict(os.environ, **(extra_env or {}))
    pr = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, errors="replace", timeout=timeout, env=env,
                        stdin=subprocess.DEVNULL)
    if pr.returncode != 0 or not os.path.exists(os.path.join(workdir, "out.bonds")):
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {workdir}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    atoms = read_dump(os.path.join(workdir, "out.atoms"))
    atoms = atoms[np.argsort(atoms[:, 0])]
    return dict(atoms=atoms, bonds=canonical_bonds(read_dump(os.path.join(workdir, "out.bonds"))),
                formed=canonical_bonds(read_dump(os.path.join(workdir, "out.formed.bonds"))), stdout=pr.stdout)

# ----------------------------------------------------------------------------- YADE

def yade_available():
    """YADE and our plugin are built: build/yade-launcher.txt names an existing launcher."""
    f = os.path.join(ROOT, "build", "yade-launcher.txt")
    return os.path.exists(f) and os.path.exists(open(f).read().strip())


def launch_yade_side(work, env_var, payload, timeout, name="yade"):
    """Runs this file inside YADE (scripts/yade -j1, in `work`) with `payload` written to the
    JSON file that env_var names (the YADE side's entry point dispatches on it); returns the
    JSON the YADE side wrote to CROSSCHECK_OUT. Raises with YADE's output if it failed."""
    os.makedirs(work, exist_ok=True)
    inp, out = os.path.join(work, f"{name}_in.json"), os.path.join(work, f"{name}_out.json")
    with open(inp, "w") as f:
        json.dump(payload, f)
    env = dict(os.environ, CROSSCHECK_OUT=out, CRYSTAL_DEM_NO_BUILD="1")
    env[env_var] = inp
    pr = subprocess.run([os.path.join(ROOT, "scripts", "yade"), "-j1", os.path.abspath(__file__)], cwd=work,
                        capture_output=True, text=True, errors="replace", timeout=timeout, env=env, stdin=subprocess.DEVNULL)
    if pr.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"YADE failed (rc={pr.returncode}):\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    with open(out) as f:
        return json.load(f)


def run_yade(p, mat, workdir, newpos, timeout=1800, vel=None, omega=None, steps=0, dt=1e-9, slip=None):
    """Static (steps=0): fixed bodies at newpos, one step, forces of newpos. Dynamic: free
    bodies starting at newpos (must be unstrained for the integrators to coincide) with vel,
    omega; forces after `steps` steps (YADE computes forces before moving, so it runs one
    step more and reports that step's forces, which belong to the positions after `steps`)."""
    r = launch_yade_side(workdir, "CROSSCHECK_IN", dict(packing=p, mat=mat, newpos=np.asarray(newpos).tolist(), steps=steps, dt=dt,
                                                 vel=None if vel is None else np.asarray(vel).tolist(),
                                                 omega=None if omega is None else np.asarray(omega).tolist(), slip=slip), timeout)
    bonds = {}
    for a, b, f, dp, gm, *rest in r["bonds"]:
        bonds[(a, b)] = dict(force=np.array(f), dp=np.array(dp), gamma=gm, flag=1.0, mode=0.0)
        if rest:  # failure state (a failure scene)
            bonds[(a, b)].update(prot=np.array(rest[0]), pracc=rest[1], reformed_last=rest[2], reforms=rest[3])
    for a, b, mode, dp, gm, prot, pracc in r.get("broken", []):
        bonds[(a, b)] = dict(force=np.zeros(3), dp=np.array(dp), gamma=gm, flag=2.0, mode=float(mode), prot=np.array(prot), pracc=pracc)
    return dict(bonds=bonds, atoms_force=np.array(r["force"]), atoms_torque=np.array(r["torque"]))


def yade_side():
    """Runs inside YADE: build the packing, bond it, impose the displaced positions, one step."""
    from yade import O, utils, Quaternion, Vector3, Matrix3
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from crystal_dem import yadescene as ys
    d = json.load(open(os.environ["CROSSCHECK_IN"]))
    p, mat = d["packing"], d["mat"]
    O.reset()
    if any(p["periodic"]):
        O.periodic = True
        O.cell.hSize = Matrix3(*[(hi - lo) if i == j else 0.0 for i, (lo, hi) in enumerate(p["box"]) for j in range(3)])
    slip = d.get("slip")
    extra = {k: float(mat[k]) for k in ("aspectN", "aspectS", "tau0", "h0", "tauSat", "friction") + FAILURE_KEYS if k in mat}
    if "hardening" in mat:
        extra["hardening"] = mat["hardening"]
    m = O.materials.append(ys.material(mat["C11"], mat["C12"], mat["C44"], formulation=mat.get("formulation", "imposed"),
                                       density=p["density"], **extra))
    dynamic = d.get("steps", 0) > 0 and not slip
    ids = O.bodies.append([utils.sphere(tuple(x), r, material=m, fixed=not dynamic) for x, r in zip(p["pos"], p["radius"])])
    for i, q in zip(ids, p["ori"]):
        O.bodies[i].state.ori = Quaternion(*q)
    if slip:
        from yade import AnisoBondSlip
        O.engines = ys.engines(detection=p["factor"], extra=[AnisoBondSlip(volumeFactor=slip["volume_factor"])])
    else:
        O.engines = ys.engines(detection=p["factor"])
    O.dt = 1e-9
    ys.bond_now()
    for i, x in zip(ids, d["newpos"]):
        O.bodies[i].state.pos = Vector3(*x)
    plastic = {}
    broken = {}

    def canon(a, b, *vecs):  # canonical: a = lower id; relative quantities (b - a) change sign
        return (a, b, *vecs) if a < b else (b, a, *[-v for v in vecs])

    def record_broken():  # failure state of bonds that broke (frozen from the break on)
        for I in O.interactions:
            if I.isReal and getattr(I.phys, "plastic", False) and I.phys.broken:
                a, b, dp, prot = canon(I.id1, I.id2, np.array(I.phys.plasticDisp), np.array(I.phys.plasticRot))
                if (a, b) not in broken:
                    broken[(a, b)] = [a + 1, b + 1, int(I.phys.failureMode), dp.tolist(), float(I.phys.slipGamma), prot.tolist(), float(I.phys.plasticRotAcc)]
    if slip:
        # fixed bodies moving at prescribed constant velocities (and spins, if given): the same
        # path as LIGGGHTS' fix nve + setforce 0 (which keeps omega as set). The plastic state
        # after `steps` iterations is the one LIGGGHTS applies at its step `steps`; the forces
        # (and the failure state) of the next iteration use it.
        for i, v in zip(ids, d["vel"]):
            O.bodies[i].state.vel = Vector3(*v)
        if d.get("omega") is not None:
            for i, w in zip(ids, d["omega"]):
                O.bodies[i].state.angVel = Vector3(*w)
        O.dt = d["dt"]
        if slip.get("track_broken"):
            for k in range(d["steps"]):
                O.step()
                record_broken()
        else:
            O.run(d["steps"], True)
        reforms = {}
        for I in ys.bonds():
            plastic[(I.id1, I.id2)] = (np.array(I.phys.plasticDisp), I.phys.slipGamma)
            reforms[(I.id1, I.id2)] = I.phys.reformCount
        O.step()
        if slip.get("track_broken"):
            record_broken()
    elif dynamic:
        for i, v, w in zip(ids, d["vel"], d["omega"]):
            O.bodies[i].state.vel = Vector3(*v)
            O.bodies[i].state.angVel = Vector3(*w)
        O.dt = d["dt"]
        O.run(d["steps"] + 1, True)
    else:
        O.step()
    bonds = []
    for I in ys.bonds():
        a, b = I.id1, I.id2
        f = I.phys.normalForce + I.phys.shearForce  # force on id2
        dp, gm = plastic.get((a, b), (np.zeros(3), 0.0))
        prot = np.array(I.phys.plasticRot) if getattr(I.phys, "plastic", False) else np.zeros(3)
        pracc = float(I.phys.plasticRotAcc) if getattr(I.phys, "plastic", False) else 0.0
        if a > b:  # canonical: a = lower id; d_p is c_b - c_a, so it changes sign with the order
            a, b, f, dp, prot = b, a, -f, -dp, -prot
        row = [a + 1, b + 1, [f[0], f[1], f[2]], [float(c) for c in dp], float(gm)]
        if slip and slip.get("track_broken"):
            # a bond YADE re-formed in the slip step of this last iteration has the carried-over
            # psi_p already; LIGGGHTS does that at the start of its next step, which is not run
            rc = reforms.get((I.id1, I.id2), I.phys.reformCount)
            row += [prot.tolist(), pracc, bool(I.phys.reformCount != rc), int(rc)]
        bonds.append(row)
    json.dump(dict(bonds=bonds, broken=list(broken.values()), force=[list(O.forces.f(i)) for i in ids], torque=[list(O.forces.t(i)) for i in ids]),
              open(os.environ["CROSSCHECK_OUT"], "w"))

# ----------------------------------------------------------------------------- comparisons

def compare_bonds(A, B):
    """(max |f_A - f_B| / max |f_A|, bonds only in A, bonds only in B)."""
    common = sorted(set(A) & set(B))
    fa = np.array([A[k]["force"] for k in common]) if common else np.zeros((0, 3))
    fb = np.array([B[k]["force"] for k in common]) if common else np.zeros((0, 3))
    scale = np.max(np.linalg.norm(fa, axis=1)) if common else 1.0
    err = float(np.max(np.linalg.norm(fa - fb, axis=1)) / scale) if common else float("inf")
    return err, len(set(A) - set(B)), len(set(B) - set(A)), float(scale)


def rve_main(work, yade=True, json_out=None):
    """Prints the RVE cross-check; non-zero exit when YADE and LIGGGHTS differ by more than 1e-4
    in C11, C12, C44 or np 2 and np 1 by more than 1e-10 (the issue's figures)."""
    r = rve_volumetric(work, yade=yade)
    L1, L2 = r["L1"], r["L2"]
    npd = float(np.abs(L2["C"] - L1["cube"]["C"]).max() / np.abs(L1["cube"]["C"]).max())
    print(f"RVE: {L1['cube']['bonds']} bonds, lambdaV {L1['cube']['lambdaV']:.6g} Pa, volume factor {L1['cube']['volume_factor']:.6g}; "
          f"work dir {work}")
    ok = npd <= 1e-10
    rows = dict(np2_vs_np1=npd, dt_crit=L1["cube"]["dt_crit"])
    print(f"{'':6s} {'LIGGGHTS':>14s} {'YADE':>14s} {'rel. diff':>10s}")
    for k in ("C11", "C12", "C44"):
        lv = r["lig_cubic"][k]
        yv = r["yade_cubic"][k] if yade else float("nan")
        rel = abs(lv / yv - 1) if yade else float("nan")
        ok &= (not yade) or rel <= 1e-4
        rows[k] = dict(liggghts=lv, yade=yv, rel=rel)
        print(f"{k:6s} {lv / 1e9:14.6f} {yv / 1e9:14.6f} {rel:10.2e}   GPa (affine)")
    print(f"np 2 vs np 1 (largest entry of the normal-strain block): {npd:.2e}; critical time step {L1['cube']['dt_crit']:.6g} s")
    if json_out:
        json.dump(dict(ok=bool(ok), **rows), open(json_out, "w"), indent=1)
    return 0 if ok else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cells", type=int, default=3, help="FCC unit cells per side (4 atoms each)")
    ap.add_argument("--formulation", default="imposed", choices=["imposed", "emergent"])
    ap.add_argument("--tol-np", type=float, default=None, help="replace all np1/np2 tolerances (default: TOL)")
    ap.add_argument("--tol-yade", type=float, default=None, help="replace all YADE tolerances (default: TOL)")
    ap.add_argument("--steps", type=int, default=400, help="dynamic np1/np2 run length")
    ap.add_argument("--no-yade", action="store_true")
    ap.add_argument("--no-dynamic", action="store_true")
    ap.add_argument("--no-slip", action="store_true", help="skip the slip cross-check (issue 8)")
    ap.add_argument("--no-fail", action="store_true", help="skip the slip + breakage cross-check (issue 8)")
    ap.add_argument("--workdir", default=None)
    ap.add_argument("--json", default=None)
    ap.add_argument("--rve", action="store_true", help="only the volumetric-term RVE check (issue 11): calibrated Ni 600 C "
                    "RVE, C11 C12 C44 LIGGGHTS vs YADE, np 2 vs np 1")
    ap.add_argument("--creep", action="store_true", help="only the creep check (issue 10): a single bond and a small block under "
                    "constant load with the creep clock, YADE vs LIGGGHTS, np 2 vs np 1")
    ap.add_argument("--creep-failure", action="store_true", help="only the creep-with-failure check (issue 10 item 5): the block under "
                    "constant load with creep and a tensile strength creep brings bonds to, YADE vs LIGGGHTS, np 2 vs np 1")
    ap.add_argument("--creep-reform", action="store_true", help="only the creep-with-re-forming check (issue 10 item 5, issue 8): the "
                    "block under constant load with creep, slip and re-forming, YADE vs LIGGGHTS, np 2 vs np 1, restart")
    ap.add_argument("--creep-bending", action="store_true", help="only the creep-to-bending/twisting-limit check (issue 10 item 5): "
                    "the block loaded sideways, creep drives bonds to their bending and twisting strengths, YADE vs LIGGGHTS, np 2 vs np 1")
    ap.add_argument("--neighbours", action="store_true", help="only the new-neighbour check (issue 8 item 3): neighbours_path, "
                    "YADE vs LIGGGHTS, np 2 vs np 1, restart, reversed ids, energy balance")
    ap.add_argument("--volumetric-reform", action="store_true", help="only the volumetric term with re-forming and new neighbours "
                    "(issue 8): VR_PATHS, YADE vs LIGGGHTS, np 2 vs np 1, restart, energy balance, closed-form energy")
    a = ap.parse_args(argv)
    work = a.workdir or tempfile.mkdtemp(prefix="crosscheck-")
    if a.volumetric_reform:
        return volreform_main(work, yade=not a.no_yade and yade_available(), json_out=a.json)[0]
    if a.neighbours:
        return neighbours_main(work, yade=not a.no_yade and yade_available(), json_out=a.json)[0]
    if a.creep:
        return creep_main(work, yade=not a.no_yade and yade_available(), json_out=a.json)[0]
    if a.creep_bending:
        return creep_bend_main(work, yade=not a.no_yade and yade_available(), json_out=a.json)[0]
    if a.creep_reform:
        return creep_reform_main(work, yade=not a.no_yade and yade_available(), json_out=a.json, restart_at=CREEP_REFORM_CYCLES // 2)[0]
    if a.creep_failure:
        y = not a.no_yade and yade_available()
        r1 = creep_fail_main(work, yade=y, json_out=a.json)[0]
        r2 = creep_fail_main(work, yade=y, mat_extra=CREEP_SLIP_FAIL_MAT, label="creep+slip+failure", tag="slipfail",
                             json_out=a.json and a.json.replace(".json", "-slip.json"))[0]
        return r1 or r2
    if a.rve:
        return rve_main(work, yade=not a.no_yade and yade_available(), json_out=a.json)
    mat = dict(NI600, formulation=a.formulation)
    if a.formulation == "emergent":
        mat.update(aspectN=2.0, aspectS=0.5)
    p = fcc_packing(cells=a.cells)
    x0 = np.asarray(p["pos"])
    u = displacement_field(p)
    newpos = x0 + u
    nb = len(p["bonds"])
    expected = {tuple(b) for b in p["bonds"]}
    rows, ok = [], True
    tols = dict(TOL)
    for k in tols:
        if a.tol_np is not None and k.endswith("_np"):
            tols[k] = a.tol_np
        if a.tol_yade is not None and k.startswith("yade"):
            tols[k] = a.tol_yade

    def check(name, value, tol, extra=""):
        nonlocal ok
        passed = value <= tol
        ok &= passed
        rows.append((name, value, tol, "ok" if passed else "FAIL", extra))

    # static: one displacement field, np 1 vs np 2
    s1 = run_liggghts(p, mat, os.path.join(work, "static-np1"), 1, newpos=newpos)
    s2 = run_liggghts(p, mat, os.path.join(work, "static-np2"), 2, newpos=newpos)
    check("bonds formed == packing bond list (np1)", float(set(s1["formed"]) != expected), 0, f"{len(s1['formed'])}/{nb}")
    check("bonds formed == packing bond list (np2)", float(set(s2["formed"]) != expected), 0, f"{len(s2['formed'])}/{nb}")
    # with 'processors * 1 1' and 2 processes the domain is cut at the middle of x (and at the
    # periodic boundary): count the bonds whose ends lie on different sides
    xm = 0.5 * (p["box"][0][0] + p["box"][0][1])
    side = newpos[:, 0] >= xm
    crossing = sum(1 for ta, tb in p["bonds"] if side[ta - 1] != side[tb - 1])
    check("static: bonds across the processor boundary (must be > 0)", float(crossing == 0), 0, f"{crossing} of {nb}")
    err, only1, only2, scale = compare_bonds(s1["bonds"], s2["bonds"])
    check("static: per-bond force np1 vs np2", err, tols["static_bond_np"], f"max|f|={scale:.3e} N, lost {only1}/{only2}")
    check("static: bonds lost np1/np2", float(only1 + only2 + (len(s1['bonds']) != nb)), 0, f"{len(s1['bonds'])}, {len(s2['bonds'])}")
    fa = np.max(np.abs(s1["atoms"][:, 8:14] - s2["atoms"][:, 8:14])) / np.max(np.abs(s1["atoms"][:, 8:11]))
    check("static: per-atom force+torque np1 vs np2", float(fa), tols["static_atom_np"])

    if not a.no_dynamic:
        rng = np.random.default_rng(3)
        L = p["box"][0][1] - p["box"][0][0]
        dt = 5e-9
        drift = np.array([0.6 * L / (a.steps * dt), 0.2 * L / (a.steps * dt), 0.0])  # crosses processors and the periodic box
        # Strains ~1e-4 here: a bond force is a small difference of large positions, so its
        # round-off relative to the force is ~eps |x| / |u|; at 1e-6 strain that alone is
        # ~3e-10 once trajectories differ by summation order (np1 vs np2 add forces in
        # different orders), which would hide real errors at the 1e-10 level.
        pos_dyn = x0 + displacement_field(p, strain=1e-4)
        vel = drift + rng.normal(scale=1.0, size=x0.shape)
        omega = rng.normal(scale=2000.0, size=x0.shape)
        d1 = run_liggghts(p, mat, os.path.join(work, "dyn-np1"), 1, steps=a.steps, dt=dt, newpos=pos_dyn, vel=vel, omega=omega)
        d2 = run_liggghts(p, mat, os.path.join(work, "dyn-np2"), 2, steps=a.steps, dt=dt, newpos=pos_dyn, vel=vel, omega=omega)
        err, only1, only2, scale = compare_bonds(d1["bonds"], d2["bonds"])
        check(f"dynamic ({a.steps} steps, migration): per-bond force np1 vs np2", err, tols["dynamic_bond_np"], f"max|f|={scale:.3e} N")
        check("dynamic: bonds lost (np1 + np2)", float(len(expected - set(d1["bonds"])) + len(expected - set(d2["bonds"]))), 0,
              f"{len(d1['bonds'])}, {len(d2['bonds'])} of {nb}")
        dx = np.max(np.abs(min_image(p, d1["atoms"][:, 2:5] - d2["atoms"][:, 2:5]))) / (2 * p["radius"][0])
        check("dynamic: positions np1 vs np2 (/diameter)", float(dx), tols["dynamic_pos_np"])
        rot = max(np.max(np.abs(np.concatenate([v["hist"][HIST["rotA"]], v["hist"][HIST["rotB"]]]) - np.array([1, 0, 0, 0, 1, 0, 0, 0])))
                  for v in d1["bonds"].values())
        rows.append(("dynamic: largest |D - I| component (rotations integrated)", rot, None, "info", ""))

    if a.cells < 3 and not a.no_yade:  # YADE's periodic collider refuses bodies this large relative to the cell
        a.no_yade = True
        rows.append(("YADE crosscheck", float("nan"), None, "skipped", "needs --cells >= 3"))
    if not a.no_yade and yade_available():
        y = run_yade(p, mat, os.path.join(work, "yade"), newpos)
        err, only_l, only_y, scale = compare_bonds(s1["bonds"], y["bonds"])
        check("YADE vs LIGGGHTS: per-bond force", err, tols["yade_bond"], f"max|f|={scale:.3e} N, only L {only_l}, only Y {only_y}")
        check("YADE vs LIGGGHTS: same bond set", float(only_l + only_y), 0, f"{len(y['bonds'])} bonds in YADE")
        ft = np.max(np.abs(s1["atoms"][:, 11:14] - y["atoms_torque"])) / np.max(np.abs(s1["atoms"][:, 11:14]))
        check("YADE vs LIGGGHTS: per-atom torque", float(ft), tols["yade_torque"])
        # dynamics: both engines integrate positions and rotations from the same unstrained
        # start with random velocities and spins (velocity Verlet == leapfrog when f0 = 0)
        rng = np.random.default_rng(5)
        vel, omega = rng.normal(scale=1.0, size=x0.shape), rng.normal(scale=2000.0, size=x0.shape)
        ld = run_liggghts(p, mat, os.path.join(work, "dyn-yade-L"), 1, steps=200, dt=5e-9, vel=vel, omega=omega)
        yd = run_yade(p, mat, os.path.join(work, "dyn-yade-Y"), x0, vel=vel, omega=omega, steps=200, dt=5e-9)
        err, only_l, only_y, scale = compare_bonds(ld["bonds"], yd["bonds"])
        check("YADE vs LIGGGHTS: per-bond force after 200 free steps", err, tols["yade_dynamic"],
              f"max|f|={scale:.3e} N, only L {only_l}, only Y {only_y}")
    elif not any(r[0] == "YADE crosscheck" for r in rows):
        rows.append(("YADE crosscheck", float("nan"), None, "skipped", "no build/yade-launcher.txt" if not a.no_yade else "--no-yade"))

    if not a.no_slip:
        # slip: the same prescribed path in LIGGGHTS np1, np2 and YADE
        ps, l1, r1 = run_slip(os.path.join(work, "slip-np1"), 1)
        _, l2, _ = run_slip(os.path.join(work, "slip-np2"), 2)
        nbs = len(ps["bonds"])
        xs = r1["atoms"][:, 2:5]
        sd = xs[:, 0] >= 0.5 * (ps["box"][0][0] + ps["box"][0][1])
        cross = sum(1 for ta, tb in ps["bonds"] if sd[ta - 1] != sd[tb - 1])
        check("slip: bonds across the processor boundary (must be > 0)", float(cross == 0), 0, f"{cross} of {nbs}")
        e, o1, o2 = compare_slip(l1, l2)
        slipped = sum(1 for v in l1.values() if v["gamma"] > 0)
        check("slip: bonds that slipped (np1; must be > half)", float(slipped <= nbs // 2), 0, f"{slipped} of {nbs}")
        check("slip: bonds lost np1/np2", float(o1 + o2 + (len(l1) != nbs) + (len(l2) != nbs)), 0, f"{len(l1)}, {len(l2)} of {nbs}")
        for k in ("force", "dp", "gamma"):
            check(f"slip: per-bond {k} np1 vs np2", e[k], tols["slip_np"])
        if not a.no_yade and yade_available():
            _, yb, _ = run_slip(os.path.join(work, "slip-yade"), 1, yade=True)
            e, ol, oy = compare_slip(l1, yb)
            check("slip: YADE vs LIGGGHTS same bond set", float(ol + oy), 0, f"{len(yb)} bonds in YADE")
            for k in ("force", "dp", "gamma"):
                check(f"slip: YADE vs LIGGGHTS per-bond {k}", e[k], tols["slip_yade"])

    if not a.no_fail:
        # slip AND breakage (tension, bending/twisting at the rotation limit) on one prescribed
        # path with drift across the processor boundary: LIGGGHTS np1, np2 and YADE
        pf, f1, r1 = run_fail(os.path.join(work, "fail-np1"), 1)
        _, f2, r2 = run_fail(os.path.join(work, "fail-np2"), 2)
        nbf = len(pf["bonds"])
        c1, c2 = counts_line(r1["stdout"]), counts_line(r2["stdout"])
        modes = {m: sum(1 for v in f1.values() if v["flag"] >= 2 and v["mode"] == m) for m in (1, 2, 3)}
        intact = sum(1 for v in f1.values() if v["flag"] == 1)
        slipped = sum(1 for v in f1.values() if v["gamma"] > 0)
        bent = sum(1 for v in f1.values() if v["flag"] == 1 and v["pracc"] > 0)
        check("fail: bonds broke in tension and in bending or twisting (np1)", float(not (modes[1] > 0 and modes[2] + modes[3] > 0)), 0,
              f"tension {modes[1]}, bending {modes[2]}, twisting {modes[3]} of {nbf}")
        check("fail: intact bonds that slipped / bent plastically (np1)", float(not (slipped > nbf // 2 and bent > 0)), 0,
              f"{intact} intact, {slipped} slipped, {bent} intact with plastic rotation")
        check("fail: intact + broken == formed, np1 and np2 (none lost or duplicated)",
              float(len(f1) != nbf or len(f2) != nbf or set(f1) != {tuple(b) for b in pf["bonds"]}), 0, f"{len(f1)}, {len(f2)} of {nbf}")
        check("fail: bonds re-formed (np1; > 0)", float(c1 is None or c1[3] == 0), 0,
              f"{c1[3] if c1 else None} re-formings of {sum(1 for v in f1.values() if v['reforms'] > 0)} bonds")
        check("fail: printed counts np1 == np2 and == the dump", float(c1 is None or c1 != c2 or c1[0] != intact or c1[1] + c1[0] != nbf),
              0, f"np1 {c1}, np2 {c2} (intact, broken, broke in run, re-formed)")
        x0f = np.asarray(pf["pos"])[:, 0]
        xm = 0.5 * (pf["box"][0][0] + pf["box"][0][1])
        moved = int(np.sum((x0f >= xm) != (r1["atoms"][:, 2] >= xm)))
        check("fail: atoms that changed processor during the run (np2; > 0)", float(moved == 0), 0, f"{moved} of {len(x0f)}")
        e, st, o1, o2 = compare_fail(f1, f2)
        check("fail: bond state (intact/broken, mode, re-formings) np1 vs np2", float(st + o1 + o2), 0, f"{st} differ, only np1 {o1}, only np2 {o2}")
        for k in ("force", "dp", "gamma", "prot", "pracc"):
            check(f"fail: per-bond {k} np1 vs np2", e[k], tols["fail_np"])
        # free dynamics: forces move the particles, so np1 and np2 differ by summation order
        # (round-off), which the breaks must not amplify
        pd, vd, wd, nd, dtd = fail_dynamic_path()
        dyn = {}
        for n in (1, 2):
            rr = run_liggghts(pd, FAIL_MAT, os.path.join(work, f"faildyn-np{n}"), n, steps=nd, dt=dtd, vel=vd, omega=wd,
                              bondopts=f"bond_distance_factor {pd['factor']} contact_distance_factor 1.2 volume_factor {SLIP_VF!r}")
            dyn[n] = (liggghts_fail_bonds(rr), rr)
        e, st, o1, o2 = compare_fail(dyn[1][0], dyn[2][0])
        cd1, cd2 = counts_line(dyn[1][1]["stdout"]), counts_line(dyn[2][1]["stdout"])
        touching = sum(1 for v in dyn[1][1]["bonds"].values() if v["hist"][0] == 2)
        check("fail dynamic (free particles, 400 steps): bonds broke, same counts np1/np2", float(cd1 is None or cd1 != cd2 or cd1[1] == 0), 0,
              f"np1 {cd1}, np2 {cd2}; {touching} broken pairs touching")
        check("fail dynamic: bond state (intact/broken, mode) np1 vs np2, none lost", float(st + o1 + o2 + (len(dyn[1][0]) != len(pd["bonds"]))), 0,
              f"{st} differ, only np1 {o1}, only np2 {o2}")
        check("fail dynamic: per-bond force, d_p, Gamma, psi_p np1 vs np2 (largest)", max(e.values()), tols["fail_dyn_np"],
              ", ".join(f"{k} {v:.1e}" for k, v in e.items()))
        dxd = np.max(np.abs(dyn[1][1]["atoms"][:, 2:5] - dyn[2][1]["atoms"][:, 2:5])) / (2 * pd["radius"][0])
        check("fail dynamic: positions np1 vs np2 (/diameter)", float(dxd), tols["dynamic_pos_np"])
        if not a.no_yade and yade_available():
            _, yf, _ = run_fail(os.path.join(work, "fail-yade"), 1, yade=True)
            yb = yf["bonds"]
            e, st, ol, oy = compare_fail(f1, yb)
            yb_broken = sum(1 for v in yb.values() if v["flag"] >= 2)
            check("fail: YADE vs LIGGGHTS same bonds, same intact/broken, modes and re-formings", float(st + ol + oy), 0,
                  f"{st} differ, only L {ol}, only Y {oy}; YADE {len(yb) - yb_broken} intact, {yb_broken} broken")
            for k in ("force", "dp", "gamma", "prot", "pracc"):
                check(f"fail: YADE vs LIGGGHTS per-bond {k}", e[k], tols["fail_yade"])

    print(f"packing: FCC {a.cells}^3 cells, {len(x0)} atoms, {nb} bonds, {a.formulation}; work dir {work}")
    print(f"{'check':62s} {'value':>11s} {'tol':>8s}  result")
    for name, v, tol, res, extra in rows:
        print(f"{name:62s} {v:11.3e} {('%.0e' % tol) if tol is not None else '':>8s}  {res:6s} {extra}")
    if a.json:
        json.dump(dict(ok=bool(ok), atoms=len(x0), bonds=nb, rows=[dict(name=r[0], value=r[1], tol=r[2], result=r[3], extra=r[4]) for r in rows]),
                  open(a.json, "w"), indent=1)
    return 0 if ok else 1


# ----------------------------------------------------------------------------- volumetric RVE
# Issue 11, item 1: the calibrated Ni 600 C RVE (calibration/params/ni_600C_imposed.json:
# contact constants C*, lambdaV; volume factor 1 / solid fraction as in crystal_dem.rve) on
# the same random periodic packing (1000 spheres, seed 1) in both engines. Affine response:
# the bonded state is the stress-free reference, each normal strain is imposed on the box and
# the positions, one force evaluation, particle rotations zero (what RVE.stiffness(tol=None)
# gives as its affine matrix). Shear: LIGGGHTS 3.8 cannot shear a periodic granular box
# (a triclinic box misses bonds across the boundary and hangs under MPI, see
# rve_elastic.in), so C44 comes from the crystal turned 45 degrees about x, y and z: for a
# cubic response C'11 + C'22 - 2 C'12 = 4 C44 in the turned frame. Both engines get the same
# strains and orientations, so every entry compared is the same quantity.

RVE_DECK = os.path.join(ROOT, "scripts", "liggghts_decks", "rve_elastic.in")
RVE_PARAMS = os.path.join(ROOT, "calibration", "params", "ni_600C_imposed.json")
RVE_MODES = ("xx", "yy", "zz")
_c, _s = np.cos(np.pi / 8), np.sin(np.pi / 8)
# crystal -> lab quaternions (w x y z); for each turned crystal the two lab axes whose normal
# strains give C44
RVE_ORIS = {"cube": ((1.0, 0.0, 0.0, 0.0), None), "x45": ((_c, _s, 0.0, 0.0), (1, 2)),
            "y45": ((_c, 0.0, _s, 0.0), (0, 2)), "z45": ((_c, 0.0, 0.0, _s), (0, 1))}


def rve_params(lambdaV=None):
    prm = json.load(open(RVE_PARAMS))
    out = {k: prm[k] for k in ("C11", "C12", "C44", "lambdaV", "formulation")}
    if lambdaV is not None:
        out["lambdaV"] = lambdaV
    return out


def rve_packing(n=1000, seed=1, radius=1e-3):
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from crystal_dem import packing
    pos, radii, box = packing.random_packing(n, seed=seed, radius=radius)
    return np.asarray(pos, float) % box, np.asarray(radii, float), float(box)


def rve_cubic(blocks):
    """C11, C12 (cube orientation, means over the three axes) and C44 (mean of the three
    turned crystals) from {ori: 6x3 normal-strain block (rows xx yy zz yz xz xy)}."""
    K = blocks["cube"]
    out = dict(C11=float(np.mean([K[0, 0], K[1, 1], K[2, 2]])),
               C12=float(np.mean([K[0, 1], K[0, 2], K[1, 2], K[1, 0], K[2, 0], K[2, 1]])))
    c44 = []
    for name, (q, ax) in RVE_ORIS.items():
        if ax is None or name not in blocks:
            continue
        B, (i, j) = blocks[name], ax
        c44.append((B[i, i] + B[j, j] - B[i, j] - B[j, i]) / 4)
    out["C44"] = float(np.mean(c44)) if c44 else float("nan")
    return out


def write_rve_scene(work, n, seed):
    """The RVE packing as a LIGGGHTS scene file work/scene.in (box, atoms, diameters); returns
    the packing (positions, radii, box length)."""
    pos, radii, box = rve_packing(n, seed)
    os.makedirs(work, exist_ok=True)
    lines = [f"region box block 0 {g(box)} 0 {g(box)} 0 {g(box)} units box", "create_box 1 box"]
    lines += [f"create_atoms 1 single {g(x[0])} {g(x[1])} {g(x[2])} units box" for x in pos]
    lines += [f"set atom {i + 1} diameter {g(2 * r)} density 8400" for i, r in enumerate(radii)]
    open(os.path.join(work, "scene.in"), "w").write("\n".join(lines) + "\n")
    return pos, radii, box


def run_rve_liggghts(work, nproc=1, n=1000, seed=1, amp=1e-5, gap=0.05, lambdaV=None, ori="cube", timeout=900):
    """One LIGGGHTS run of rve_elastic.in: 6x3 block of the normal strains (Pa), energies, bonds,
    critical time step."""
    prm = rve_params(lambdaV)
    pos, radii, box = write_rve_scene(work, n, seed)
    fraction = float(np.sum(4 / 3 * np.pi * radii ** 3) / box ** 3)
    vf = 1 / fraction
    out = os.path.join(work, "rve.json")
    if os.path.exists(out):
        os.remove(out)
    q = RVE_ORIS[ori][0]
    cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", RVE_DECK, "-var", "scene", "scene.in",
           "-var", "out", "rve.json", "-var", "C11", g(prm["C11"]), "-var", "C12", g(prm["C12"]), "-var", "C44", g(prm["C44"]),
           "-var", "lv", g(prm["lambdaV"]), "-var", "vf", g(vf), "-var", "bf", g(1 + gap), "-var", "amp", g(amp),
           "-var", "lx", g(box), "-var", "ly", g(box), "-var", "lz", g(box), "-log", "log.liggghts"]
    for k, v in zip(("qw", "qx", "qy", "qz"), q):
        cmd += ["-var", k, g(v)]
    pr = subprocess.run(cmd, cwd=work, capture_output=True, text=True, errors="replace", timeout=timeout, stdin=subprocess.DEVNULL)
    if pr.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {work}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    rows = {r["mode"]: r for r in map(json.loads, open(out).read().splitlines())}
    import re
    m = re.search(r"aniso_bond: (\d+) bonds formed at step 0; critical time step ([0-9.eE+-]+)", pr.stdout)
    idx = [0, 1, 2, 5, 4, 3]  # LAMMPS xx yy zz xy xz yz -> Voigt xx yy zz yz xz xy
    C = np.array([[rows[mode]["stress"][idx[I]] / amp for mode in RVE_MODES] for I in range(6)])
    return dict(C=C, ref=np.array(rows["ref"]["stress"]), energy={k: v["energy"] for k, v in rows.items()},
                bonds=int(m.group(1)), dt_crit=float(m.group(2)), fraction=fraction, volume_factor=vf, radii=radii, box=box,
                stdout=pr.stdout, lambdaV=prm["lambdaV"], amp=amp)


def run_rve_yade(work, n=1000, seed=1, amp=1e-5, lambdaV=None, oris=tuple(RVE_ORIS), timeout=1800):
    """crystal_dem.rve.RVE in YADE, the same strains: {ori: 6x3 block}, energies, bonds, dt."""
    r = launch_yade_side(work, "CROSSCHECK_RVE_IN", dict(params=rve_params(lambdaV), n=n, seed=seed, amp=amp, oris=list(oris)), timeout, name="rve")
    r["C"] = {k: np.array(v) for k, v in r["C"].items()}
    return r


def rve_yade_side():
    """Runs inside YADE: crystal_dem.rve.RVE with the calibrated parameters, affine responses."""
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from crystal_dem.rve import RVE
    from crystal_dem import yadescene as ys
    from yade import O
    d = json.load(open(os.environ["CROSSCHECK_RVE_IN"]))
    amp = d["amp"]
    voigt = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))
    res = dict(C={}, energy={}, bonds={}, dt_crit={}, sites={})
    for ori in d["oris"]:
        rve = RVE(d["params"], n=d["n"], seed=d["seed"], orientation=RVE_ORIS[ori][0])
        # LIGGGHTS' check_timestep is the undamped Gershgorin bound; YADE's guard now defaults to
        # the Lanczos estimate and divides both by sqrt(1 + damping) (docs/theory.md, "Critical
        # time step"), so compare its Gershgorin bound with the damping factor taken out (read before the
        # bodies are made static below: a scene without moving bodies has no critical step)
        g = ys.guard()
        res["dt_crit"][ori] = float(g.gershgorinDt * (1.0 + g.damping) ** 0.5)
        # no motion in the evaluation step: RVE.apply's step would move the (unbalanced) affine
        # state by a dt^2 / m before the stress is read (2e-3 of the stress); LIGGGHTS' run 0
        # moves nothing
        for b in O.bodies:
            b.dynamic = False
        C = np.zeros((6, 3))
        for k in range(3):
            H = np.zeros((3, 3))
            H[k, k] = amp
            s, _, _ = rve.apply(H, tol=None)
            for I, ij in enumerate(voigt):
                C[I, k] = s[ij] / amp
            res["energy"][f"{ori}-{RVE_MODES[k]}"] = float(rve.vol.energy) if rve.vol is not None else 0.0
        res["C"][ori] = C.tolist()
        res["bonds"][ori] = int(rve.nbonds)
        res["sites"][ori] = int(rve.vol.siteCount) if rve.vol is not None else 0
    json.dump(res, open(os.environ["CROSSCHECK_OUT"], "w"))


RVE_DYN_DECK = os.path.join(ROOT, "scripts", "liggghts_decks", "rve_dynamic.in")


def rve_dynamic(work, nproc=1, n=1000, seed=1, steps=300, vol=True, gap=0.05, drift=20.0, timeout=900, write_at=0, lambdaV=None,
                dt=2e-8, check=True, allow_error=False):
    """Free dynamics of the calibrated RVE (rve_dynamic.in): final atoms (id x v f) and the
    loop time per step (s)."""
    prm = rve_params(lambdaV)
    pos, radii, box = write_rve_scene(work, n, seed)
    vf = box ** 3 / float(np.sum(4 / 3 * np.pi * radii ** 3))
    cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", RVE_DYN_DECK, "-var", "scene", "scene.in",
           "-var", "out", "dyn", "-var", "C11", g(prm["C11"]), "-var", "C12", g(prm["C12"]), "-var", "C44", g(prm["C44"]),
           "-var", "lv", g(prm["lambdaV"]), "-var", "vf", g(vf), "-var", "bf", g(1 + gap), "-var", "lx", g(box),
           "-var", "steps", str(steps), "-var", "vol", "1" if vol else "0", "-var", "drift", g(drift), "-var", "wr", str(write_at), "-var", "dt", g(dt), "-var", "check", "yes" if check else "no",
           "-log", "log.liggghts"]
    pr = subprocess.run(cmd, cwd=work, capture_output=True, text=True, errors="replace", timeout=timeout, stdin=subprocess.DEVNULL)
    if allow_error and pr.returncode != 0:  # the ranks' message may be only in the log
        log = os.path.join(work, "log.liggghts")
        return dict(error=pr.stdout + pr.stderr + (open(log, errors="replace").read() if os.path.exists(log) else ""))
    if pr.returncode != 0 or not os.path.exists(os.path.join(work, "dyn.atoms")):
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {work}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    import re
    loops = [float(x) for x in re.findall(r"Loop time of ([0-9.eE+-]+) on", pr.stdout)]
    atoms = read_dump(os.path.join(work, "dyn.atoms"))
    ke = [float(m.group(1)) for m in re.finditer(r"^\s*\d+\s+1000\s+(\S+)\s", pr.stdout, re.M)]
    return dict(atoms=atoms[np.argsort(atoms[:, 0])], loop=loops[1] / steps, box=box, stdout=pr.stdout, ke=ke)


# What a continuation deck states again after read_restart, shared by the restart decks below:
# the settings of the deck that wrote the file (neighbour settings are not kept in a restart
# file, and a different newton or communicate setting would spoil the exact continuation), and
# the fix property/atom of the crystal orientations, which takes its per-atom values back from
# the file only when declared again under the same name.
RESTART_SETTINGS = """newton       off
communicate  single vel yes
neighbor     1e-4 bin
neigh_modify delay 0
fix ori all property/atom crystalOrientation vector yes yes no 1 0 0 0
"""


RVE_RESTARTED = "read_restart rve.restart\n" + RESTART_SETTINGS + """fix mat all crystal/material type 1 C11 {C11} C12 {C12} C44 {C44} formulation imposed
pair_style   gran model off tangential off cohesion aniso_bond bond_step 0 bond_distance_factor {bf} contact_distance_factor 1.2
pair_coeff   * *
fix          vol all aniso_bond/volumetric lambdaV {lv} volume_factor {vf}
fix          integr all nve/sphere
timestep     2e-8
run          {steps}
dump         d all custom 1 dyn.atoms id x y z vx vy vz fx fy fz
dump_modify  d sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
run          0
"""


def rve_restart(work, nproc=1, steps=100, write_at=50, drift=200.0, gap=0.05):
    """rve_dynamic with write_restart at write_at, and its continuation from the file (a fresh
    process: the sites come back from the bond history alone). Returns (uninterrupted, restarted)."""
    a = rve_dynamic(work, nproc, steps=steps, drift=drift, write_at=write_at)
    prm = rve_params()
    pos, radii, box = rve_packing()
    vf = box ** 3 / float(np.sum(4 / 3 * np.pi * radii ** 3))
    d = os.path.join(work, "restarted")
    os.makedirs(d, exist_ok=True)
    os.replace(os.path.join(work, "rve.restart"), os.path.join(d, "rve.restart"))
    open(os.path.join(d, "in"), "w").write(RVE_RESTARTED.format(C11=g(prm["C11"]), C12=g(prm["C12"]), C44=g(prm["C44"]), bf=g(1 + gap),
                                                                 lv=g(prm["lambdaV"]), vf=g(vf), steps=steps - write_at))
    pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", "in", "-log", "log.liggghts"], cwd=d,
                        capture_output=True, text=True, errors="replace", timeout=900, stdin=subprocess.DEVNULL)
    if pr.returncode != 0 or not os.path.exists(os.path.join(d, "dyn.atoms")):
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {d}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    atoms = read_dump(os.path.join(d, "dyn.atoms"))
    return a, dict(atoms=atoms[np.argsort(atoms[:, 0])], box=box, stdout=pr.stdout)


def rve_volumetric(work, n=1000, seed=1, amp=1e-5, yade=True):
    """The cross-check of issue 11.1: LIGGGHTS (np 1, np 2) vs YADE blocks and C11 C12 C44."""
    L1 = {o: run_rve_liggghts(os.path.join(work, f"lig-{o}-np1"), 1, n, seed, amp, ori=o) for o in RVE_ORIS}
    L2 = run_rve_liggghts(os.path.join(work, "lig-cube-np2"), 2, n, seed, amp, ori="cube")
    L0 = run_rve_liggghts(os.path.join(work, "lig-cube-lv0"), 1, n, seed, amp, lambdaV=0.0, ori="cube")
    out = dict(lig={o: rve_cubic({"cube": L1["cube"]["C"], o: r["C"]}) for o, r in L1.items()},
               lig_cubic=rve_cubic({o: r["C"] for o, r in L1.items()}), L1=L1, L2=L2, L0=L0)
    if yade:
        Y = run_rve_yade(os.path.join(work, "yade"), n, seed, amp)
        out["Y"] = Y
        out["yade_cubic"] = rve_cubic(Y["C"])
    return out


# ----------------------------------------------------------------------------- creep (issue 10)
# The time-dependent bond law (crystal_bond/creep.hpp) and its creep clock in both engines:
# YADE's AnisoBondCreep and LIGGGHTS' fix aniso_bond/creep (same core functions,
# crystal_bond/creep_record.hpp). Scenes both engines can run step for step: a bonded
# assembly whose lowest atoms are held (YADE fixed bodies; LIGGGHTS atoms left out of the
# integration), whose top atoms carry a constant force along z (YADE O.forces.addF each step;
# LIGGGHTS fix addforce), all free atoms a viscous drag -gamma v (YADE the same force; LIGGGHTS
# fix viscous, which sees the same half-step velocity), no other damping. With these forces
# leapfrog (YADE) and velocity Verlet (LIGGGHTS) give the same positions once their first
# half-step velocities agree: LIGGGHTS starts the loaded atoms at v0 = dt F / (2 m - dt gamma)
# (creep_v0), so that v(dt/2) = dt F / m as in YADE, which starts at rest. Every cycleSteps
# steps the clock takes one creep step at the equilibrium the damped dynamics reached, so the
# creep displacement of the loaded atoms is recorded against the creep time at each cycle.
#   creep_bond_scene: a single bond along [001] (atom 1 held, atom 2 pulled);
#   creep_block_scene: a two-grain FCC block (2^3 cells, 32 atoms), bottom layer held, top
#   layer pulled (160 MPa on the section), grain-boundary bonds slip on both grains' systems.
# The law: the default Nimonic 75 law (crystal_dem.creep.default_law, at 600 C) taken to
# T = 900 K (the Arrhenius factor in play) with dashpots (tauN 2e7 s, tauS 1e7 s at Tref), so
# slip, hardening, recovery and the Maxwell elements all act. YADE needs AnisoPlasticBondPhys
# bonds (plasticDisp): its material gets a tensile strength no bond reaches (1e13 Pa).
CREEP_LAW = dict(T=900.0, Tref=873.15, Q=276e3, m=10.0, p=10.0, s0=40e6, h=1.67e9, r0=0.0708,
                 gamma0Dot=1.3119002520027808e-10, tauN=2e7, tauS=1e7)
CREEP_CLOCK = dict(cycleSteps=200, maxStrainIncrement=4e-5)
CREEP_DT, CREEP_GAMMA = 1e-8, 50.0  # time step [s] (critical ~3e-8), drag [N s/m] (critical for the single bond: 55)
CREEP_TOL = {
    # YADE vs LIGGGHTS (creep displacement against creep time, relative to the largest creep
    # displacement / the last creep time; per-bond d_p; mean creep slip). The issue asks 1e-8.
    # Measured (2026-12-15): single bond 0.0 in all four (bit-identical); block displacement
    # 4.8e-12, time 4.1e-13, d_p 2.6e-13, mean slip 2.0e-13 (summation orders of the particles'
    # forces and stresses differ between the engines). The tolerance sits 20x above the block.
    "yade": 1e-10,
    # -np 2 vs -np 1 on the block (the issue's 1e-10): measured displacement 2.4e-12, time
    # 4.0e-13, d_p 1.6e-13, creepDisp 1.6e-13, viscousDisp 2.0e-11 (the smallest quantity, so
    # the largest relative round-off), s 7.1e-15, Gamma 1.5e-13; the tolerance is 5x the largest
    "np": 1e-10,
    # restart at creep step 6 of 12 against the uninterrupted run: measured -np 1 displacement
    # 3.8e-12, time 1.6e-16, d_p 3.0e-15, viscousDisp 3.6e-11; -np 2 7.6e-12, 9.9e-14, 2.4e-13, 5.1e-11
    "restart": 1e-10,
}


def creep_bond_scene(F=200.0):
    R = 0.5e-3
    p = dict(box=[[-2e-3, 2e-3], [-2e-3, 2e-3], [-2e-3, 4e-3]], periodic=[False] * 3, pos=[[0.0, 0.0, 0.0], [0.0, 0.0, 2 * R]],
             radius=[R, R], ori=[[1.0, 0.0, 0.0, 0.0]] * 2, density=8400.0, factor=1.001)
    p["bonds"] = bond_list(p)
    return p, [1], {2: F}


def creep_block_scene(cells=2, stress=160e6, seed=3):
    p = fcc_packing(cells=cells, periodic=False, grains=2, seed=seed)
    p["box"] = [[lo - 2e-3, hi + 2e-3] for lo, hi in p["box"]]
    x = np.asarray(p["pos"])
    z = x[:, 2]
    R = p["radius"][0]
    fixed = [int(i) + 1 for i in np.nonzero(z < z.min() + 0.1 * R)[0]]
    top = [int(i) + 1 for i in np.nonzero(z > z.max() - 0.1 * R)[0]]
    a0 = 2 * np.sqrt(2) * R
    F = float(stress * (cells * a0) ** 2 / len(top))
    return p, fixed, {t: F for t in top}


def creep_mass(p, i):
    return p["density"] * 4.0 / 3.0 * np.pi * p["radius"][i - 1] ** 3


def creep_v0(p, tag, F, dt=CREEP_DT, gamma=CREEP_GAMMA):
    """LIGGGHTS start velocity of a loaded atom: velocity Verlet's v(dt/2) = v0 + dt/(2m) (F - gamma v0)
    equals leapfrog's dt F / m (YADE, from rest)."""
    m = creep_mass(p, tag)
    return dt * F / (2 * m - dt * gamma)


def creep_history_layout(failure=False):
    """history_layout of a creeping scene: Force, Slip (d_p, grains), [Failure,] Creep blocks
    (failure: some material has a strength; the Failure block sits before the Creep block)."""
    L = history_layout(slip=True, failure=failure)
    k = L["_size"]
    for name, n, group in state_table():
        if group == "Creep":
            L[name] = slice(k, k + n)
            k += n
    L["_size"] = k
    return L


def creep_thermo(stdout):
    """[(step, creep time, cycles, z of the loaded atoms' centre)] of the creep run's thermo lines."""
    out, on = [], False
    for line in stdout.splitlines():
        t = line.split()
        if t[:2] == ["Step", "creep[1]"]:
            on = True
            continue
        if on and line.startswith("Loop time"):
            on = False
            continue
        if on and len(t) == 4:
            try:
                out.append((int(t[0]), float(t[1]), float(t[2]), float(t[3])))
            except ValueError:
                pass
    # a deck with several runs prints the step between them twice (end of one, setup of the next)
    return [c for k, c in enumerate(out) if k + 1 == len(out) or out[k + 1][0] != c[0]]


def creep_dumps(mat, N):
    """dump lines of a creep deck: with failure parameters the tags and flag of every pair every
    N steps (brk.dump), with re-forming also the tags and re-forming count (ref.dump)."""
    failure = layout_of(mat)[1]
    out = [f"dump brk all local {N} brk.dump c_bonds[1] c_bonds[2] c_bonds[10]"] if failure else []
    if float(mat.get("reformDistance", 0)) > 0:
        out.append(f"dump ref all local {N} ref.dump c_bonds[1] c_bonds[2] c_bonds[{10 + creep_history_layout(True)['reformCount'].start}]")
    return out


def creep_load_dir(p):
    """unit vector of the load on the top atoms (p["load_dir"]; default +z, the tension of the creep test)."""
    u = np.asarray(p.get("load_dir", [0.0, 0.0, 1.0]), dtype=float)
    return u / np.linalg.norm(u)


def creep_load_vec(p, F):
    return " ".join(g(F * c) for c in creep_load_dir(p))


def creep_track_var(p):
    """LIGGGHTS variable ztop: the loaded atoms' centre along the load (z for the tension scenes)."""
    u = creep_load_dir(p)
    if np.array_equal(u, [0.0, 0.0, 1.0]):
        return "variable ztop equal xcm(top,z)"
    return "variable ztop equal " + "+".join(f"xcm(top,{c})*{u[k]!r}" for k, c in enumerate("xyz") if u[k] != 0)


def creep_bondopts(p, mat):
    """the aniso_bond pair settings of a creep deck (volume_factor: the Love-Weber stress of slip)."""
    return f"bond_distance_factor {p['factor']} contact_distance_factor 1.2" + (f" volume_factor {SLIP_VF!r}" if float(mat.get("tau0", 0)) > 0 else "")


def creep_liggghts(work, scene, nproc=1, cycles=30, law=None, clock=None, restart_at=None, steps=None, mat_extra=None, energy=False):
    """LIGGGHTS run of a creep scene (packing.in): the curve from thermo, final atoms and bonds.
    restart_at: also write creep.restart after that many cycles (the run goes on in the same
    process); steps: run this many steps (default cycles * cycleSteps). mat_extra: more
    fix crystal/material keywords (failure: strengths, friction); with a strength the bonds'
    flags are also dumped at every creep step (brk.dump: which bonds broke by which creep step).
    energy: compute aniso_bond/energy before the pair style, its values and f_creep[8] printed
    every step to energy.txt (creep_energy_print)."""
    p, fixed, loads = scene
    law, clock = dict(law or CREEP_LAW), dict(CREEP_CLOCK, **(clock or {}))
    N = int(clock["cycleSteps"])
    mat = dict(NI600, **law, **(mat_extra or {}))
    failure = layout_of(mat)[1]
    top = sorted(loads)
    F = loads[top[0]]
    assert all(v == F for v in loads.values())
    extra = [f"group held id {' '.join(map(str, fixed))}", "group free subtract all held", f"group top id {' '.join(map(str, top))}",
             "unfix integr", "fix integr free nve/sphere", f"fix visc free viscous {g(CREEP_GAMMA)}", f"fix load top addforce {creep_load_vec(p, F)}"]
    u = creep_load_dir(p)
    extra += [f"set atom {t} " + " ".join(f"v{c} {g(creep_v0(p, t, F) * u[k])}" for k, c in enumerate("xyz") if u[k] != 0) for t in top]
    extra += ["fix creep all aniso_bond/creep " + " ".join(f"{k} {v}" for k, v in clock.items()) + f" volumeFactor {SLIP_VF!r}",
              creep_track_var(p), "thermo_style custom step f_creep[1] f_creep[3] v_ztop", f"thermo {N}",
              "thermo_modify format float %.17g"]
    extra += creep_dumps(mat, N)  # failure: tags and flag of every pair at every creep step (and at the start of the run)
    if energy:
        extra += creep_energy_print()
    total = steps if steps is not None else cycles * N
    if restart_at:
        extra += [f"run {restart_at * N}", "write_restart creep.restart"]
        total -= restart_at * N
    os.makedirs(work, exist_ok=True)
    write_liggghts_inputs(p, mat, work, extra=extra)
    if energy:  # the compute before the pair style (orient.in is included before it)
        open(os.path.join(work, "orient.in"), "a").write("\ncompute E all aniso_bond/energy\n")
    n = 9 + creep_history_layout(failure)["_size"]
    cols = " ".join(f"c_bonds[{k}]" for k in range(1, n + 1))
    open(os.path.join(work, "bonddump.in"), "w").write(f'write_dump all local ${{bname}} {cols} modify format "{" ".join(["%.17g"] * n)}"\n')
    cmd = [os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", DECK, "-var", "scene", "scene.in", "-var", "orient", "orient.in",
           "-var", "disp", "disp.in", "-var", "out", "out", "-var", "steps", str(total), "-var", "dt", repr(CREEP_DT),
           "-var", "bondopts", creep_bondopts(p, mat), "-log", "log.liggghts"]
    pr = subprocess.run(cmd, cwd=work, capture_output=True, text=True, errors="replace", timeout=1800, stdin=subprocess.DEVNULL)
    if pr.returncode != 0 or not os.path.exists(os.path.join(work, "out.bonds")):
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {work}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    return creep_liggghts_result(work, pr.stdout, failure=failure, N=N)


def creep_liggghts_result(work, stdout, failure=False, N=None):
    atoms = read_dump(os.path.join(work, "out.atoms"))
    L = creep_history_layout(failure)
    bonds = {}
    for k, v in canonical_bonds(read_dump(os.path.join(work, "out.bonds"))).items():
        h = v["hist"]
        if h[0] == 0:  # an unbonded touching pair (a contact of a failure scene)
            continue
        bonds[k] = dict(flag=h[0], force=v["force"], dp=h[L["plasticDisp"]], creepDisp=h[L["creepDisp"]], viscousDisp=h[L["viscousDisp"]],
                        s=h[L["creepS"]][0], gamma=h[L["creepGamma"]][0])
        bonds[k]["slipGamma"] = h[L["slipGamma"]][0]  # rate-independent slip (0 without tau0)
        if failure:
            bonds[k]["mode"] = h[L["failureMode"]][0]
            bonds[k]["prot"], bonds[k]["pracc"] = h[L["plasticRot"]], h[L["plasticRotAcc"]][0]
            bonds[k]["moment"] = bond_moment(h, L) if h[0] == 1 else np.zeros(3)
    curve = creep_thermo(stdout)
    out = dict(atoms=atoms[np.argsort(atoms[:, 0])], bonds=bonds, curve=curve, stdout=stdout)
    if failure and os.path.exists(os.path.join(work, "brk.dump")):
        out["intact"] = creep_intact_by_cycle(os.path.join(work, "brk.dump"), N)
    if os.path.exists(os.path.join(work, "ref.dump")):
        out["reforms"] = creep_reforms_by_cycle(os.path.join(work, "ref.dump"), N)
    if os.path.exists(os.path.join(work, "energy.txt")):
        out["energy"] = np.loadtxt(os.path.join(work, "energy.txt"), comments="#", ndmin=2)
    return out


def dump_local_by_cycle(path, N):
    """(creep step j, rows) for every snapshot of a LIGGGHTS `dump local` file whose time step
    is a multiple of N (j = step / N), each row the snapshot's numbers as floats."""
    step, rows, mode = None, [], None
    for line in open(path):
        if line.startswith("ITEM: TIMESTEP"):
            if step is not None and step % N == 0:
                yield step // N, rows
            step, rows, mode = None, [], "step"
        elif line.startswith("ITEM: ENTRIES"):
            mode = "rows"
        elif line.startswith("ITEM:"):
            mode = None
        elif mode == "step":
            step, mode = int(line), None
        elif mode == "rows" and line.strip():
            rows.append(tuple(float(x) for x in line.split()))
    if step is not None and step % N == 0:
        yield step // N, rows


def creep_reforms_by_cycle(path, N):
    """{creep step j: {(a, b): re-forming count}} from ref.dump (dump local every N steps of
    tags and re-forming count; under MPI a pair across processors is listed by both, with the
    same count when both history copies agree; a disagreement keeps the larger and is
    counted in the key (-1, j))."""
    out = {}
    for j, rows in dump_local_by_cycle(path, N):
        d, bad = {}, 0
        for a, b, c in rows:
            k = (min(int(a), int(b)), max(int(a), int(b)))
            if k in d and d[k] != c:
                bad += 1
            d[k] = max(c, d.get(k, c))
        if bad:
            d[(-1, j)] = bad
        out[j] = d
    return out


def creep_intact_by_cycle(path, N):
    """{creep step j: sorted intact bonds (a, b)} from brk.dump (dump local every N steps of
    tags and flag; j = step / N; under MPI a pair across processors is listed by both)."""
    return {j: sorted({(min(int(a), int(b)), max(int(a), int(b))) for a, b, f in rows if f == 1.0})
            for j, rows in dump_local_by_cycle(path, N)}


CREEP_RESTARTED = "read_restart creep.restart\n" + RESTART_SETTINGS + """{mat}
pair_style   gran model off tangential off cohesion aniso_bond bond_step 0 {bondopts}
pair_coeff   * *
timestep     {dt}
fix integr free nve/sphere
fix visc free viscous {gamma}
fix load top addforce {F}
fix creep all aniso_bond/creep {clock} volumeFactor {vf}
{track}
compute      bonds all pair/gran/local id force torque history
thermo_style custom step f_creep[1] f_creep[3] v_ztop
thermo {N}
thermo_modify format float %.17g
{dumps}
run {steps}
write_dump   all custom out.atoms id type x y z vx vy vz fx fy fz tqx tqy tqz modify format "%d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
variable     bname string out.bonds
include      bonddump.in
"""


def creep_restart(work, scene, nproc=1, cycles=20, restart_at=10, clock=None, mat_extra=None):
    """The block run for `cycles` creep cycles with write_restart after `restart_at` (one
    process), and its continuation from the file in a new process. Returns (uninterrupted, restarted).
    clock, mat_extra: as creep_liggghts (a failure scene restarts with its broken bonds)."""
    p, fixed, loads = scene
    a = creep_liggghts(os.path.join(work, "full"), scene, nproc, cycles=cycles, restart_at=restart_at, clock=clock, mat_extra=mat_extra)
    clock = dict(CREEP_CLOCK, **(clock or {}))
    d = os.path.join(work, "restarted")
    os.makedirs(d, exist_ok=True)
    os.replace(os.path.join(work, "full", "creep.restart"), os.path.join(d, "creep.restart"))
    os.replace(os.path.join(work, "full", "bonddump.in"), os.path.join(d, "bonddump.in"))
    N = int(clock["cycleSteps"])
    mat = dict(NI600, **CREEP_LAW, **(mat_extra or {}))
    # the same pair settings (volume_factor: a slip scene's Love-Weber stress) and dumps as the first part
    deck = CREEP_RESTARTED.format(mat="fix mat all crystal/material type 1 " + " ".join(f"{k} {v}" for k, v in mat.items()), bondopts=creep_bondopts(p, mat),
                                  dumps="\n".join(creep_dumps(mat, N)), dt=repr(CREEP_DT),
                                  gamma=g(CREEP_GAMMA), F=creep_load_vec(p, next(iter(loads.values()))), track=creep_track_var(p), clock=" ".join(f"{k} {v}" for k, v in clock.items()),
                                  vf=repr(SLIP_VF), N=N, steps=(cycles - restart_at) * N)
    open(os.path.join(d, "in"), "w").write(deck)
    pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", "in", "-log", "log.liggghts"], cwd=d,
                        capture_output=True, text=True, errors="replace", timeout=900, stdin=subprocess.DEVNULL)
    if pr.returncode != 0 or not os.path.exists(os.path.join(d, "out.bonds")):
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {d}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    return a, creep_liggghts_result(d, pr.stdout, failure=layout_of(mat)[1], N=N)


def creep_yade(work, scene, cycles=30, law=None, clock=None, timeout=1800, mat_extra=None):
    """The same scene in YADE (creep_yade_side inside scripts/yade). mat_extra: material
    keywords (strengths, friction; default a tensile strength no bond reaches)."""
    p, fixed, loads = scene
    r = launch_yade_side(work, "CROSSCHECK_CREEP_IN",
                  dict(packing=p, mat=NI600, mat_extra=mat_extra, law=dict(law or CREEP_LAW), clock=dict(CREEP_CLOCK, **(clock or {})), fixed=fixed,
                       loads={str(k): v for k, v in loads.items()}, cycles=cycles, dt=CREEP_DT, gamma=CREEP_GAMMA, volume_factor=SLIP_VF),
                  timeout)
    bonds = {(a, b): dict(dp=np.array(dp), force=np.array(f), **{k: np.array(v) for k, v in (more[0] if more else {}).items()})
             for a, b, dp, f, *more in r["bonds"]}
    return dict(curve=[tuple(c) for c in r["curve"]], bonds=bonds, meanGamma=r["meanGamma"], meanS=r["meanS"], bondCount=r["bondCount"],
                intact={int(j): sorted(tuple(b) for b in v) for j, v in r.get("intact", {}).items()}, tension=r.get("tension", []),
                reforms={int(j): {(a, b): float(c) for a, b, c in v} for j, v in r.get("reforms", {}).items()},
                modes={tuple(int(t) for t in k.split()): m for k, m in r.get("modes", {}).items()})


def creep_yade_side():
    """Runs inside YADE: bond the scene, then damped dynamics under the loads with AnisoBondCreep."""
    import builtins
    from yade import O, utils, Quaternion, Vector3, AnisoBondCreep, PyRunner
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from crystal_dem import yadescene as ys
    d = json.load(open(os.environ["CROSSCHECK_CREEP_IN"]))
    p, mat, law, clock = d["packing"], d["mat"], d["law"], d["clock"]
    O.reset()
    extra = {k: (float(v) if k != "hardening" else v) for k, v in (d.get("mat_extra") or dict(tensileStrength=1e13)).items()}
    m = O.materials.append(ys.material(mat["C11"], mat["C12"], mat["C44"], density=p["density"], **extra))
    held = set(t - 1 for t in d["fixed"])
    ids = O.bodies.append([utils.sphere(tuple(x), r, material=m, fixed=(i in held)) for i, (x, r) in enumerate(zip(p["pos"], p["radius"]))])
    for i, q in zip(ids, p["ori"]):
        O.bodies[i].state.ori = Quaternion(*q)
    if float(extra.get("tau0", 0)) > 0:  # rate-independent slip too: AnisoBondSlip (after the clock, inserted below)
        from yade import AnisoBondSlip
        O.engines = ys.engines(detection=p["factor"], extra=[AnisoBondSlip(volumeFactor=float(d["volume_factor"]))])
    else:
        O.engines = ys.engines(detection=p["factor"])
    O.dt = d["dt"]
    ys.bond_now()
    creep = AnisoBondCreep(cycleSteps=int(clock["cycleSteps"]), maxStrainIncrement=float(clock["maxStrainIncrement"]),
                           volumeFactor=float(d["volume_factor"]), label="creep", **{k: float(v) for k, v in law.items()})
    loads = {int(k) - 1: float(v) for k, v in d["loads"].items()}
    free = [i for i in ids if i not in held]
    top = sorted(loads)
    gamma = float(d["gamma"])
    u = np.asarray(p.get("load_dir", [0.0, 0.0, 1.0]), dtype=float)
    u = Vector3(*(u / np.linalg.norm(u)))
    curve, seen = [], [0]
    intact, tension = {}, []  # intact bonds (1-based tags) at each creep step; largest normal traction of a bond

    final = []  # the bonds at the last creep step, before that iteration's AnisoBondSlip (if any)

    def bond_rows():
        rows = []
        for I in ys.bonds():
            a, b = I.id1, I.id2
            dp = np.array(I.phys.plasticDisp)
            f = np.array(I.phys.normalForce + I.phys.shearForce)
            mo, pr = np.array(I.phys.moment), np.array(I.phys.plasticRot)  # moment on id2; psi_p (b relative to a)
            if a > b:
                a, b, dp, f, mo, pr = b, a, -dp, -f, -mo, -pr
            rows.append([a + 1, b + 1, dp.tolist(), f.tolist(), dict(moment=mo.tolist(), prot=pr.tolist(), pracc=float(I.phys.plasticRotAcc))])
        return rows

    reforms = {}  # {creep step: [[a, b, re-forming count]]} (1-based tags) of a scene that re-forms
    modes = {}  # {"a b": failure mode} of the broken bonds

    def record():
        bs = list(ys.bonds())
        intact[creep.cycles] = sorted([min(I.id1, I.id2) + 1, max(I.id1, I.id2) + 1] for I in bs)
        if float(extra.get("reformDistance", 0)) > 0:
            reforms[creep.cycles] = [[min(I.id1, I.id2) + 1, max(I.id1, I.id2) + 1, I.phys.reformCount] for I in bs]
        sn = [-(I.phys.normalForce.dot((O.bodies[I.id2].state.pos - O.bodies[I.id1].state.pos).normalized())) / I.phys.area for I in bs]
        tension.append(max(sn) if sn else 0.0)

    def record_modes():  # the mode a bond broke in, every iteration (the pair is dropped once apart)
        for I in O.interactions:
            fm = getattr(I.phys, "failureMode", 0) if I.isReal else 0
            if fm > 0:
                modes.setdefault(f"{min(I.id1, I.id2) + 1} {max(I.id1, I.id2) + 1}", int(fm))
    moment_modes = any(float(extra.get(k, 0)) > 0 for k in ("bendingStrength", "twistingStrength"))

    def step():  # before Newton: the drag sees the half-step velocity that moved the positions
        for i in free:
            f = -gamma * O.bodies[i].state.vel
            if i in loads:
                f += loads[i] * u
            O.forces.addF(i, f)
        if moment_modes:
            record_modes()
        if creep.cycles != seen[0]:  # a creep step was taken in this iteration: positions are those of its equilibrium
            seen[0] = creep.cycles
            curve.append((O.iter, creep.creepTime, creep.cycles, sum(O.bodies[i].state.pos.dot(u) for i in top) / len(top)))
            if d.get("mat_extra"):
                record()
            if creep.cycles == int(d["cycles"]):
                # LIGGGHTS' d_p at the end of its last step: its slip of that step is applied at the
                # start of the next (not run); YADE's AnisoBondSlip follows in this iteration
                final[:] = bond_rows()

    builtins._crosscheck_creep_step = step
    O.engines = O.engines[:3] + [creep, PyRunner(iterPeriod=1, initRun=True, command="_crosscheck_creep_step()")] + O.engines[3:]
    # YADE's iteration k + 1 computes the forces at LIGGGHTS' positions of step k (bond_now took
    # iteration 0); the clock's first action (k + 1 = 1) starts its count, so creep step j is
    # taken at iteration 1 + j N = LIGGGHTS step j N
    n = int(d["cycles"]) * int(clock["cycleSteps"]) + 1
    O.run(n, True)
    if O.iter < n:
        raise RuntimeError(f"YADE stopped at iteration {O.iter} of {n}")
    bonds = final if final else bond_rows()
    json.dump(dict(curve=curve, bonds=bonds, meanGamma=creep.meanGamma, meanS=creep.meanS, bondCount=creep.bondCount, intact=intact,
                   tension=tension, reforms=reforms, modes=modes), open(os.environ["CROSSCHECK_OUT"], "w"))


def creep_curve_diff(A, B):
    """(creep time, creep displacement) differences of two curves cycle by cycle: creep
    displacement = z of the loaded atoms' centre minus its value at the first creep step,
    relative to the largest creep displacement of A; times relative to A's last."""
    a = np.array([c[1:] for c in A if c[2] > 0])
    b = np.array([c[1:] for c in B if c[2] > 0])
    n = min(len(a), len(b))
    if n < 2 or not np.array_equal(a[:n, 1], b[:n, 1]):
        return dict(n=n, time=float("inf"), disp=float("inf"), max_disp=0.0)
    ua, ub = a[:n, 2] - a[0, 2], b[:n, 2] - b[0, 2]
    return dict(n=n, time=float(np.max(np.abs(a[:n, 0] - b[:n, 0])) / a[n - 1, 0]),
                disp=float(np.max(np.abs(ua - ub)) / np.max(np.abs(ua))), max_disp=float(np.max(np.abs(ua))),
                creep_time=float(a[n - 1, 0]), cycles=int(a[n - 1, 1]))


def creep_bond_diff(A, B, keys=("dp",)):
    """per-bond differences relative to the largest of each in A, and the bonds only in A / B."""
    common = sorted(set(A) & set(B))
    out = {}
    for k in keys:
        a = np.array([np.atleast_1d(A[c][k]) for c in common])
        b = np.array([np.atleast_1d(B[c][k]) for c in common])
        out[k] = float(np.max(np.linalg.norm(a - b, axis=1)) / np.max(np.linalg.norm(a, axis=1)))
    return out, len(set(A) - set(B)), len(set(B) - set(A))


class CheckTable:
    """The rows of a cross-check table (creep, creep with failure, new neighbours): each check
    passes when value <= tol; report() prints the table, writes it as JSON and gives the exit
    code."""

    def __init__(self):
        self.rows, self.ok = [], True

    def __call__(self, name, value, tol, extra=""):
        passed = bool(value <= tol)
        self.ok &= passed
        self.rows.append(dict(name=name, value=float(value), tol=tol, result="ok" if passed else "FAIL", extra=extra))

    def report(self, json_out=None, width=48):
        for r in self.rows:
            print(f"{r['name']:{width}s} {r['value']:11.3e} {r['tol']:8.0e}  {r['result']:6s} {r['extra']}")
        if json_out:
            json.dump(dict(ok=bool(self.ok), rows=self.rows), open(json_out, "w"), indent=1)
        return 0 if self.ok else 1


def creep_main(work, yade=True, cycles=30, json_out=None):
    """Prints the creep cross-check (single bond, block; YADE vs LIGGGHTS, np 2 vs np 1);
    non-zero exit when a tolerance of CREEP_TOL fails."""
    check = CheckTable()

    out = {}
    for name, scene in (("bond", creep_bond_scene()), ("block", creep_block_scene())):
        L1 = creep_liggghts(os.path.join(work, f"{name}-np1"), scene, 1, cycles=cycles)
        out[name] = dict(L1=L1)
        c = L1["curve"]
        if yade:
            Y = creep_yade(os.path.join(work, f"{name}-yade"), scene, cycles=cycles)
            out[name]["Y"] = Y
            dc = creep_curve_diff(c, Y["curve"])
            check(f"{name}: creep displacement YADE vs LIGGGHTS", dc["disp"], CREEP_TOL["yade"],
                  f"{dc['n']} creep steps to {dc.get('creep_time', 0) / 3600:.4g} h, creep displacement {dc['max_disp']:.4e} m")
            check(f"{name}: creep time YADE vs LIGGGHTS", dc["time"], CREEP_TOL["yade"])
            e, ol, oy = creep_bond_diff(L1["bonds"], Y["bonds"], ("dp",))
            check(f"{name}: per-bond d_p YADE vs LIGGGHTS", e["dp"], CREEP_TOL["yade"], f"only L {ol}, only Y {oy}")
            check(f"{name}: same bonds YADE / LIGGGHTS", float(ol + oy), 0)
            lg = np.mean([v["gamma"] for v in L1["bonds"].values()])
            check(f"{name}: mean creep slip YADE vs LIGGGHTS", abs(lg / Y["meanGamma"] - 1), CREEP_TOL["yade"], f"{lg:.6e}")
        if name == "block":
            L2 = creep_liggghts(os.path.join(work, f"{name}-np2"), scene, 2, cycles=cycles)
            out[name]["L2"] = L2
            p = scene[0]
            xm = 0.5 * (p["box"][0][0] + p["box"][0][1])
            side = np.asarray(p["pos"])[:, 0] >= xm
            cross = sum(1 for ta, tb in p["bonds"] if side[ta - 1] != side[tb - 1])
            dc = creep_curve_diff(c, L2["curve"])
            check("block: creep displacement np2 vs np1", dc["disp"], CREEP_TOL["np"], f"{cross} of {len(p['bonds'])} bonds across the processors")
            check("block: creep time np2 vs np1", dc["time"], CREEP_TOL["np"])
            e, o1, o2 = creep_bond_diff(L1["bonds"], L2["bonds"], ("dp", "creepDisp", "viscousDisp", "s", "gamma"))
            for k, v in e.items():
                check(f"block: per-bond {k} np2 vs np1", v, CREEP_TOL["np"])
            check("block: bonds lost np1/np2", float(o1 + o2 + (len(L1["bonds"]) != len(p["bonds"]))), 0, f"{len(L1['bonds'])}, {len(L2['bonds'])}")
    return check.report(json_out), out, check.rows


# ----------------------------------------------------------------------------- creep with failure (issue 10, item 5)
# Creep together with breakage: the block of creep_block_scene under its constant load with the
# creep law AND a tensile strength that creep brings bonds to. Under the load the most loaded
# bond's normal traction is 109.5 MPa after settling; creep redistributes the load within the
# statically indeterminate block and raises it by about 1 MPa per creep step once
# maxStrainIncrement is 2e-4 (YADE, 2026-12-15), so with a strength of 120 MPa the first bonds
# break in tension at creep step 22 (about 330 h of creep), and the load they shed breaks more
# (108 -> 84 intact bonds by creep step 27), after which the block carries the load on the
# rest. Broken bonds become frictional contacts (friction 0.4) in both engines; they are not
# creep-stepped and leave the Love-Weber stresses (YADE: AnisoBondCreep walks the formed bonds;
# LIGGGHTS: fix aniso_bond/creep the history flag 1).
CREEP_FAIL_MAT = dict(tensileStrength=120e6, friction=0.4)
CREEP_FAIL_CLOCK = dict(maxStrainIncrement=2e-4)
CREEP_FAIL_CYCLES = 36
# Creep together with rate-independent slip (tau0 > 0, linear hardening) and breakage: the same
# block and strength, tau0 40 MPa (101 of the 108 bonds slip within 12 creep steps), YADE with
# AnisoBondSlip after AnisoBondCreep (LIGGGHTS' order: the pair's slip step at the start of a
# step, the clock at its end). Slip loads the bonds differently: 26 break, at creep steps 4-17.
CREEP_SLIP_FAIL_MAT = dict(tau0=40e6, hardening="linear", h0=2e9, **CREEP_FAIL_MAT)
CREEP_FAIL_TOL = {
    # Measured 2026-12-15 (identical on every run: both engines are deterministic for a given
    # layout), relative as in creep_main. YADE vs LIGGGHTS: creep displacement to the first
    # break 8.7e-13, creep time 8.9e-13; whole run (breaks included) 4.3e-14 and 3.1e-13; per-bond
    # d_p of the intact bonds 4.4e-13 (the issue asks 1e-8 up to the first break). -np 2 vs -np 1:
    # displacement 6.5e-14, time 6.6e-13, d_p 3.6e-13, creepDisp 3.7e-13, viscousDisp 1.05e-12
    # (the smallest quantity), s 4.9e-14, Gamma 3.4e-13, intact bond forces 1.8e-12, atom forces
    # 6.0e-12 of the largest bond force (the issue asks 1e-10). Restart at creep step 25 of 30:
    # displacement 6.0e-14, time 1.9e-16, d_p 3.3e-15, viscousDisp 3.2e-13. The tolerances sit
    # 8-20x above the largest of each group (summation orders differ between the engines, the
    # layouts and a restart's neighbour lists; another compiler moves them by that much).
    "yade": 2e-11,
    "np": 5e-11,
    "restart": 5e-12,
}


def creep_fail_scene():
    return creep_block_scene()


def creep_breaks(intact, bonds):
    """{bond: the first creep step at which it is no longer intact} from {creep step: intact
    bonds} (creep steps 1, 2, ...); bonds that never broke are left out."""
    out = {}
    for j in sorted(k for k in intact if k > 0):
        alive = set(map(tuple, intact[j]))
        for b in bonds:
            if b not in alive and b not in out:
                out[b] = j
    return out


def creep_fail_main(work, yade=True, cycles=CREEP_FAIL_CYCLES, json_out=None, mat_extra=None, label="creep+failure", tag="fail"):
    """Prints the creep-with-failure cross-check of one material (mat_extra, default
    CREEP_FAIL_MAT; check names start with label, run directories with tag); returns (rc, runs, rows)."""
    check = CheckTable()

    scene = creep_fail_scene()
    p = scene[0]
    allb = [tuple(b) for b in p["bonds"]]
    kw = dict(cycles=cycles, clock=CREEP_FAIL_CLOCK, mat_extra=mat_extra or CREEP_FAIL_MAT)
    L1 = creep_liggghts(os.path.join(work, f"{tag}-np1"), scene, 1, **kw)
    out = dict(L1=L1, scene=scene)
    b1 = creep_breaks(L1["intact"], allb)
    first = min(b1.values()) if b1 else None
    check(f"{label}: bonds broke during creep (LIGGGHTS)", 0.0 if b1 and first > 1 else 1.0, 0,
          f"{len(b1)} of {len(allb)} broke, the first at creep step {first}")
    c1 = [c for c in L1["curve"] if c[2] > 0]
    if yade:
        Y = creep_yade(os.path.join(work, f"{tag}-yade"), scene, **kw)
        out["Y"] = Y
        by = creep_breaks(Y["intact"], allb)
        cy = [c for c in Y["curve"] if c[2] > 0]
        pre = creep_curve_diff([c for c in c1 if c[2] <= (first or cycles)], [c for c in cy if c[2] <= (first or cycles)])
        check(f"{label}: creep displacement YADE vs LIGGGHTS to 1st break", pre["disp"], CREEP_FAIL_TOL["yade"],
              f"{pre['n']} creep steps to {pre.get('creep_time', 0) / 3600:.4g} h, creep displacement {pre['max_disp']:.4e} m")
        check(f"{label}: creep time YADE vs LIGGGHTS to 1st break", pre["time"], CREEP_FAIL_TOL["yade"])
        whole = creep_curve_diff(c1, cy)
        check(f"{label}: creep displacement YADE vs LIGGGHTS, whole run", whole["disp"], CREEP_FAIL_TOL["yade"],
              f"{whole['n']} creep steps to {whole.get('creep_time', 0) / 3600:.4g} h, creep displacement {whole['max_disp']:.4e} m")
        check(f"{label}: creep time YADE vs LIGGGHTS, whole run", whole["time"], CREEP_FAIL_TOL["yade"])
        diff = sorted(set(b1.items()) ^ set(by.items()))
        check(f"{label}: bonds broken at a different creep step YADE / LIGGGHTS", float(len(diff)), 0, f"{len(by)} broke in YADE")
        intactL = {k: v for k, v in L1["bonds"].items() if v["flag"] == 1}
        # (d_p, not the force: LIGGGHTS' bond dump re-evaluates the bonds after the last creep
        # step, with its new d_p; YADE's phys holds the force of its last law step, before it)
        e, ol, oy = creep_bond_diff(intactL, Y["bonds"], ("dp",))
        check(f"{label}: per-bond d_p of the intact bonds YADE vs LIGGGHTS", e["dp"], CREEP_FAIL_TOL["yade"], f"only L {ol}, only Y {oy}")
        check(f"{label}: same intact bonds YADE / LIGGGHTS", float(ol + oy), 0, f"{len(intactL)} intact")
    L2 = creep_liggghts(os.path.join(work, f"{tag}-np2"), scene, 2, **kw)
    out["L2"] = L2
    b2 = creep_breaks(L2["intact"], allb)
    xm = 0.5 * (p["box"][0][0] + p["box"][0][1])
    side = np.asarray(p["pos"])[:, 0] >= xm
    cross = sum(1 for ta, tb in allb if side[ta - 1] != side[tb - 1])
    crossb = sum(1 for ta, tb in b1 if side[ta - 1] != side[tb - 1])
    dc = creep_curve_diff(c1, [c for c in L2["curve"] if c[2] > 0])
    check(f"{label}: creep displacement np2 vs np1", dc["disp"], CREEP_FAIL_TOL["np"],
          f"{cross} of {len(allb)} bonds across the processors, {crossb} of them broke")
    check(f"{label}: creep time np2 vs np1", dc["time"], CREEP_FAIL_TOL["np"])
    check(f"{label}: bonds broken at a different creep step np2 / np1", float(len(set(b1.items()) ^ set(b2.items()))), 0)
    e, o1, o2 = creep_bond_diff(L1["bonds"], L2["bonds"], ("dp", "creepDisp", "viscousDisp", "s", "gamma"))
    for k, v in e.items():
        check(f"{label}: per-bond {k} np2 vs np1", v, CREEP_FAIL_TOL["np"])
    # every bond is in the final dump once, intact or broken (flag 2/3, mode tension), on both layouts
    lost = 0
    for L in (L1, L2):
        fl = {k: v["flag"] for k, v in L["bonds"].items()}
        lost += sum(1 for b in allb if b not in fl) + sum(1 for b in fl if b not in set(allb))
        lost += sum(1 for b in allb if b in fl and (fl[b] == 1) != (b not in b1))
    # a pair across the processors has a history copy on each side (newton off), and compute
    # pair/gran/local lists one of them; had the other copy broken at another step (or not at
    # all), one of its two atoms would carry a bond force the other does not: the atoms' forces
    # at the end, np 2 against np 1, relative to the largest bond force (the atoms' net forces
    # are the small dynamic remainders of the bond forces, 0.1-1 N against 55 N)
    fa, fb = L1["atoms"][:, 8:11], L2["atoms"][:, 8:11]
    fmax = max(np.linalg.norm(v["force"]) for v in L1["bonds"].values())
    check(f"{label}: per-atom force np2 vs np1", float(np.max(np.linalg.norm(fa - fb, axis=1)) / fmax), CREEP_FAIL_TOL["np"],
          f"of the largest bond force {fmax:.4g} N")
    e, o1, o2 = creep_bond_diff({k: v for k, v in L1["bonds"].items() if v["flag"] == 1}, L2["bonds"], ("force",))
    check(f"{label}: per-bond force of the intact bonds np2 vs np1", e["force"], CREEP_FAIL_TOL["np"])
    check(f"{label}: bonds lost, duplicated or in another state np1/np2", float(lost), 0,
          f"{sum(1 for v in L1['bonds'].values() if v['flag'] == 1)} intact + {sum(1 for v in L1['bonds'].values() if v['flag'] != 1)} broken")
    return check.report(json_out, width=66), out, check.rows


def creep_energy_print(every=1):
    """disp.in lines: every `every` steps, step, compute E's nine values, kinetic energies, sum
    |f|^2/m and |t|^2/I (the time-centred kinetic energy of velocity Verlet), the creep fix's
    creepDissip (f_creep[8]) and creep steps (f_creep[3]) to energy.txt."""
    v = ["variable s equal step", "compute ke all ke", "compute er all erotate/sphere",
         "compute pa all property/atom radius tqx tqy tqz",
         "variable fm atom (fx*fx+fy*fy+fz*fz)/mass", "variable tm atom (c_pa[2]*c_pa[2]+c_pa[3]*c_pa[3]+c_pa[4]*c_pa[4])/(0.4*mass*c_pa[1]*c_pa[1])",
         "compute fs all reduce sum v_fm v_tm", "variable k equal c_ke", "variable r equal c_er",
         "variable f2 equal c_fs[1]", "variable t2 equal c_fs[2]", "variable cd equal f_creep[8]", "variable cn equal f_creep[3]"]
    v += [f"variable e{k} equal c_E[{k}]" for k in range(1, 10)]
    cols = " ".join(["${s}"] + [f"${{e{k}}}" for k in range(1, 10)] + ["${k}", "${r}", "${f2}", "${t2}", "${cd}", "${cn}"])
    return v + [f'fix pr all print {every} "{cols}" file energy.txt screen no']


def creep_energy_free(work, nproc=1, steps=3000, rate=10000.0, cycle=1, max_strain=1e-5, mat_extra=None, spin=0.0):
    """A free block (creep_block_scene's 32 atoms, nothing held, no load, no drag) started with
    an axial velocity field rate * (z - z_c) that stretches it past the tensile strength (the
    tension wave breaks bonds within the first 15 steps), the creep clock every `cycle` steps
    (1: every break happens in the step after a creep step), compute aniso_bond/energy: returns
    the energy table (creep_energy_print's columns) and the counts of the run."""
    p = creep_block_scene()[0]
    x = np.asarray(p["pos"])
    vel = np.zeros_like(x)
    vel[:, 2] = rate * (x[:, 2] - x[:, 2].mean())
    # spin: particle spins about z and x growing along z (rad/s per m): the layers twist and bend
    # against each other (the bending/twisting limits; 0: none)
    omega = np.zeros_like(x)
    omega[:, 2] = spin * (x[:, 2] - x[:, 2].mean())
    omega[:, 0] = 0.5 * spin * (x[:, 2] - x[:, 2].mean())
    mat = dict(NI600, **CREEP_LAW, **(mat_extra or CREEP_FAIL_MAT))
    extra = ["fix creep all aniso_bond/creep cycleSteps %d maxStrainIncrement %r volumeFactor %r" % (cycle, max_strain, SLIP_VF)] + creep_energy_print()
    os.makedirs(work, exist_ok=True)
    r = run_liggghts(p, mat, work, nproc, steps=steps, dt=CREEP_DT, vel=vel, omega=omega if spin else None, extra=extra,
                     edit_scene=lambda t: t if "create_box" in t else t + "\ncompute E all aniso_bond/energy\n")
    e = np.loadtxt(os.path.join(work, "energy.txt"), comments="#", ndmin=2)
    return dict(energy=e, counts=counts_line(r["stdout"]), stdout=r["stdout"])


def creep_energy_residual(e, dt=CREEP_DT):
    """(stored + time-centred kinetic + dissipated + creepDissip) minus its start, per step, and
    the dissipated total (the scale): columns of creep_energy_print."""
    K = e[:, 10] + e[:, 11] - dt * dt / 8 * (e[:, 12] + e[:, 13])
    total = K + e[:, 1:10].sum(axis=1) + e[:, 14]
    return total - total[0], float(e[-1, 4:10].sum() + e[-1, 14])



# ----------------------------------------------------------------------------- creep with re-forming (issue 10 item 5, issue 8)
# The block of creep_block_scene under its constant load with the creep law, rate-independent
# slip (tau0 40 MPa, linear hardening, as CREEP_SLIP_FAIL_MAT) and re-forming: a bond whose
# d_p - d_p0 passes reformDistance bond radii is formed anew at the current geometry, carrying
# its force, inheriting s and Gamma of both laws; its creepDisp and viscousDisp restart at zero
# (crystal_bond/creep_record.hpp creepOnReform, docs/theory.md "Creep with re-forming"). Both
# creep and slip move d_p; the check sees both (LIGGGHTS: the pair's slip step and re-forming
# at the start of step n+1, after the clock's creep step at the end of step n; YADE:
# AnisoBondCreep, then AnisoBondSlip, which in a creep iteration also checks the bonds below
# its Schmid screen). No strength: no bond breaks, so every difference is the re-forming's.
CREEP_REFORM_MAT = dict(tau0=40e6, hardening="linear", h0=2e9, reformDistance=0.004)
CREEP_REFORM_CLOCK = dict(maxStrainIncrement=2e-4)
CREEP_REFORM_CYCLES = 24
CREEP_REFORM_TOL = {"yade": 1e-8, "np": 1e-10, "restart": 1e-10}  # the issue's bars; measured values in docs/validation.md


def _qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by, aw * by + ay * bw + az * bx - ax * bz,
                     aw * bz + az * bw + ax * by - ay * bx])


def _qmat(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def bond_moment(h, L):
    """The bending + twisting moment on b (global frame) of a bond from its LIGGGHTS history h
    (layout L): crystal_bond/bond.hpp's evaluate, psi = R^T rotvec(D_b D_a^*), moment
    -R (k_t (psi_e.n0) n0 + k_b (psi_e - (psi_e.n0) n0)), psi_e = psi - psi_p; R the mid-rotation.
    (YADE's phys.moment is the same quantity; the LIGGGHTS dump has only the torque on i.)"""
    Da, Db = np.asarray(h[L["rotA"]]), np.asarray(h[L["rotB"]])
    s = 1.0 if Da.dot(Db) >= 0 else -1.0
    R = _qmat(Da + s * Db)
    q = _qmul(Db, Da * np.array([1, -1, -1, -1]))
    if q[0] < 0:
        q = -q
    sn = np.linalg.norm(q[1:])
    rv = (2 * np.arctan2(sn, q[0]) / sn) * q[1:] if sn > 0 else np.zeros(3)
    n0 = np.asarray(h[L["normal0"]])
    psiE = R.T @ rv - np.asarray(h[L["plasticRot"]])
    tw = psiE.dot(n0)
    mr = h[L["kTwist"]][0] * tw * n0 + h[L["kBend"]][0] * (psiE - tw * n0)
    return -R @ mr


def creep_reform_table(reforms):
    """{(bond, creep step): re-forming count} of {creep step: {bond: count}}; creep step 0 left out."""
    return {(b, j): c for j, d in reforms.items() if j > 0 for b, c in d.items()}


def creep_reform_main(work, yade=True, cycles=CREEP_REFORM_CYCLES, json_out=None, restart_at=None):
    """The creep-with-re-forming cross-check: YADE vs LIGGGHTS (creep displacement against creep
    time, per-bond d_p, the re-forming count of every bond at every creep step), -np 2 vs -np 1,
    and (restart_at) a restart in the middle. Returns (rc, runs, rows)."""
    check = CheckTable()
    scene = creep_block_scene()
    p = scene[0]
    kw = dict(cycles=cycles, clock=CREEP_REFORM_CLOCK, mat_extra=CREEP_REFORM_MAT)
    L1 = creep_liggghts(os.path.join(work, "reform-np1"), scene, 1, **kw)
    out = dict(L1=L1, scene=scene)
    t1 = creep_reform_table(L1["reforms"])
    last = L1["reforms"][max(L1["reforms"])]
    total = sum(last.values())
    first = min((j for (b, j), c in t1.items() if c > 0), default=None)
    check("creep+reform: bonds re-formed during creep (LIGGGHTS)", 0.0 if total > 0 else 1.0, 0,
          f"{total:.0f} re-formings of {sum(1 for c in last.values() if c > 0)} bonds, the first by creep step {first}")
    c1 = [c for c in L1["curve"] if c[2] > 0]
    if yade:
        Y = creep_yade(os.path.join(work, "reform-yade"), scene, **kw)
        out["Y"] = Y
        ty = creep_reform_table(Y["reforms"])
        d = creep_curve_diff(c1, [c for c in Y["curve"] if c[2] > 0])
        check("creep+reform: creep displacement YADE vs LIGGGHTS", d["disp"], CREEP_REFORM_TOL["yade"],
              f"{d['n']} creep steps to {d.get('creep_time', 0) / 3600:.4g} h, creep displacement {d['max_disp']:.4e} m")
        check("creep+reform: creep time YADE vs LIGGGHTS", d["time"], CREEP_REFORM_TOL["yade"])
        e, ol, oy = creep_bond_diff(L1["bonds"], Y["bonds"], ("dp",))
        check("creep+reform: per-bond d_p YADE vs LIGGGHTS", e["dp"], CREEP_REFORM_TOL["yade"], f"only L {ol}, only Y {oy}")
        diff = sum(1 for k in set(t1) | set(ty) if t1.get(k) != ty.get(k))
        check("creep+reform: (bond, creep step) re-forming counts differing YADE / LIGGGHTS", float(diff), 0,
              f"{len(t1)} compared, {sum(ty.get((b, max(Y['reforms'])), 0) for b, _ in t1 if _ == max(L1['reforms'])):.0f} re-formings in YADE")
    L2 = creep_liggghts(os.path.join(work, "reform-np2"), scene, 2, **kw)
    out["L2"] = L2
    t2 = creep_reform_table(L2["reforms"])
    xm = 0.5 * (p["box"][0][0] + p["box"][0][1])
    side = np.asarray(p["pos"])[:, 0] >= xm
    cross = [tuple(b) for b in p["bonds"] if side[b[0] - 1] != side[b[1] - 1]]
    crossr = sum(last.get(b, 0) for b in cross)
    d = creep_curve_diff(c1, [c for c in L2["curve"] if c[2] > 0])
    check("creep+reform: creep displacement np2 vs np1", d["disp"], CREEP_REFORM_TOL["np"],
          f"{len(cross)} of {len(p['bonds'])} bonds across the processors, {crossr:.0f} re-formings on them")
    check("creep+reform: creep time np2 vs np1", d["time"], CREEP_REFORM_TOL["np"])
    e, o1, o2 = creep_bond_diff(L1["bonds"], L2["bonds"], ("dp", "creepDisp", "viscousDisp", "s", "gamma", "slipGamma"))
    for k, v in e.items():
        check(f"creep+reform: per-bond {k} np2 vs np1", v, CREEP_REFORM_TOL["np"])
    diff = sum(1 for k in set(t1) | set(t2) if t1.get(k) != t2.get(k))
    check("creep+reform: (bond, creep step) re-forming counts differing np2 / np1", float(diff), 0)
    check("creep+reform: bonds lost np1/np2", float(o1 + o2 + (len(L1["bonds"]) != len(p["bonds"]))), 0, f"{len(L1['bonds'])}, {len(L2['bonds'])}")
    if restart_at:
        a, b = creep_restart(os.path.join(work, "reform-restart"), scene, 1, cycles=cycles, restart_at=restart_at, clock=CREEP_REFORM_CLOCK,
                             mat_extra=CREEP_REFORM_MAT)
        out["restart"] = (a, b)
        ca = [r for r in a["curve"] if r[2] > 0]
        cb = [r for r in b["curve"] if r[2] > restart_at]
        d = creep_curve_diff(ca, ca[:restart_at] + cb) if len(cb) == cycles - restart_at else dict(disp=float("inf"), time=float("inf"))
        ta, tb = creep_reform_table(a["reforms"]), creep_reform_table(b["reforms"])
        after = sum(1 for (bd, j), c in ta.items() if j == cycles and c > ta.get((bd, restart_at), 0))
        check("creep+reform: restart creep displacement", d["disp"], CREEP_REFORM_TOL["restart"], f"restart after creep step {restart_at} of {cycles}")
        check("creep+reform: restart creep time", d["time"], CREEP_REFORM_TOL["restart"])
        e, o1, o2 = creep_bond_diff(a["bonds"], b["bonds"], ("dp", "creepDisp", "viscousDisp", "s", "gamma", "slipGamma"))
        check("creep+reform: restart per-bond state (largest)", max(e.values()) + o1 + o2, CREEP_REFORM_TOL["restart"],
              " ".join(f"{k} {v:.2g}" for k, v in e.items()))
        diff = sum(1 for k in tb if ta.get(k) != tb[k])
        check("creep+reform: restart re-forming counts differing", float(diff), 0, f"{after} bonds re-formed after the restart")
    return check.report(json_out, width=70), out, check.rows

# ----------------------------------------------------------------------------- creep to the bending and twisting limits (issue 10 item 5, issue 8 item 5)
# The block of creep_block_scene, bottom layer held, the top layer pushed sideways (along x) by a
# constant force: a short cantilever. Its bonds carry shear and, through the particles'
# rotations, bending and twisting moments. Creep (slip and dashpots) lets the top drift, the
# particles rotate further and the moments grow at constant load until bonds reach their bending
# or twisting strength: the moment is capped there (plastic rotation psi_p, crystal_bond/
# failure.hpp) and a bond whose accumulated plastic rotation passes rotationLimit breaks in the
# mode that took it there. No tensile strength: every break is a bending or twisting one.
CREEP_BEND_TAU = 40e6  # shear stress of the side load on the block's section [Pa]
CREEP_BEND_MAT = dict(bendingStrength=60e6, twistingStrength=15e6, rotationLimit=1e-3, friction=0.4)
CREEP_BEND_CLOCK = dict(maxStrainIncrement=2e-4)
CREEP_BEND_CYCLES = 24
CREEP_BEND_TOL = {"yade": 1e-9, "np": 1e-10}  # the bars of issue 8 (moments 1e-9) and 10 (np); measured values in docs/validation.md


def creep_bend_scene(tau=CREEP_BEND_TAU):
    p, fixed, loads = creep_block_scene()
    top = sorted(loads)
    a0 = 2 * np.sqrt(2) * p["radius"][0]
    F = float(tau * (2 * a0) ** 2 / len(top))
    return dict(p, load_dir=[1.0, 0.0, 0.0]), fixed, {t: F for t in top}


def creep_bend_main(work, yade=True, cycles=CREEP_BEND_CYCLES, json_out=None, mat_extra=None):
    """The creep-to-bending/twisting-limit cross-check: YADE vs LIGGGHTS (creep displacement,
    the same bonds yielding and breaking in the same mode at the same creep step, per-bond
    moments, plastic rotations), -np 2 vs -np 1. Returns (rc, runs, rows)."""
    check = CheckTable()
    scene = creep_bend_scene()
    p = scene[0]
    allb = [tuple(b) for b in p["bonds"]]
    mat_extra = mat_extra or CREEP_BEND_MAT
    kw = dict(cycles=cycles, clock=CREEP_BEND_CLOCK, mat_extra=mat_extra)
    L1 = creep_liggghts(os.path.join(work, "bend-np1"), scene, 1, **kw)
    out = dict(L1=L1, scene=scene)
    b1 = creep_breaks(L1["intact"], allb)
    m1 = {k: int(v["mode"]) for k, v in L1["bonds"].items() if v["flag"] != 1}
    yielded = sum(1 for v in L1["bonds"].values() if v["pracc"] > 0)
    first = min(b1.values()) if b1 else None
    nmode = {m: sum(1 for v in m1.values() if v == m) for m in (1, 2, 3)}
    check("creep+bending: bonds yielded and broke in bending/twisting during creep (LIGGGHTS)",
          0.0 if b1 and first > 1 and nmode[1] == 0 and nmode[2] + nmode[3] == len(b1) else 1.0, 0,
          f"{yielded} yielded, {len(b1)} broke (bending {nmode[2]}, twisting {nmode[3]}), the first at creep step {first}")
    c1 = [c for c in L1["curve"] if c[2] > 0]
    intactL = {k: v for k, v in L1["bonds"].items() if v["flag"] == 1}
    Mmax = max(np.linalg.norm(v["moment"]) for v in intactL.values())
    if yade:
        Y = creep_yade(os.path.join(work, "bend-yade"), scene, **kw)
        out["Y"] = Y
        by = creep_breaks(Y["intact"], allb)
        pre = creep_curve_diff([c for c in c1 if c[2] <= (first or cycles)], [c for c in Y["curve"] if 0 < c[2] <= (first or cycles)])
        check("creep+bending: creep displacement YADE vs LIGGGHTS to 1st break", pre["disp"], CREEP_BEND_TOL["yade"],
              f"{pre['n']} creep steps to {pre.get('creep_time', 0) / 3600:.4g} h, displacement {pre['max_disp']:.4e} m")
        whole = creep_curve_diff(c1, [c for c in Y["curve"] if c[2] > 0])
        check("creep+bending: creep displacement YADE vs LIGGGHTS, whole run", whole["disp"], CREEP_BEND_TOL["yade"])
        check("creep+bending: creep time YADE vs LIGGGHTS, whole run", whole["time"], CREEP_BEND_TOL["yade"])
        diff = sorted(set(b1.items()) ^ set(by.items()))
        check("creep+bending: bonds broken at a different creep step YADE / LIGGGHTS", float(len(diff)), 0, f"{len(by)} broke in YADE")
        dm = sum(1 for k in set(m1) | set(Y["modes"]) if m1.get(k) != Y["modes"].get(k))
        check("creep+bending: bonds broken in a different mode YADE / LIGGGHTS", float(dm), 0)
        e, ol, oy = creep_bond_diff(intactL, Y["bonds"], ("dp", "prot", "pracc"))
        for k, v in e.items():
            check(f"creep+bending: per-bond {k} of the intact bonds YADE vs LIGGGHTS", v, CREEP_BEND_TOL["yade"])
        # YADE's moment is that of its last law step (before the last creep step's d_p and slip,
        # which do not change a moment); LIGGGHTS' is re-evaluated from the history at the end
        common = sorted(set(intactL) & set(Y["bonds"]))
        dmom = max(np.linalg.norm(intactL[k]["moment"] - Y["bonds"][k]["moment"]) for k in common) / Mmax
        check("creep+bending: per-bond moment of the intact bonds YADE vs LIGGGHTS", dmom, CREEP_BEND_TOL["yade"],
              f"of the largest, {Mmax:.4g} N m; only L {ol}, only Y {oy}")
    L2 = creep_liggghts(os.path.join(work, "bend-np2"), scene, 2, **kw)
    out["L2"] = L2
    b2 = creep_breaks(L2["intact"], allb)
    xm = 0.5 * (p["box"][0][0] + p["box"][0][1])
    side = np.asarray(p["pos"])[:, 0] >= xm
    cross = sum(1 for ta, tb in allb if side[ta - 1] != side[tb - 1])
    crossb = sum(1 for ta, tb in b1 if side[ta - 1] != side[tb - 1])
    dc = creep_curve_diff(c1, [c for c in L2["curve"] if c[2] > 0])
    check("creep+bending: creep displacement np2 vs np1", dc["disp"], CREEP_BEND_TOL["np"], f"{cross} of {len(allb)} bonds across, {crossb} of them broke")
    check("creep+bending: bonds broken at a different creep step np2 / np1", float(len(set(b1.items()) ^ set(b2.items()))), 0)
    e, o1, o2 = creep_bond_diff(L1["bonds"], L2["bonds"], ("dp", "prot", "pracc", "creepDisp", "viscousDisp", "s", "gamma"))
    for k, v in e.items():
        check(f"creep+bending: per-bond {k} np2 vs np1", v, CREEP_BEND_TOL["np"])
    dmom = max(np.linalg.norm(intactL[k]["moment"] - L2["bonds"][k]["moment"]) for k in intactL if k in L2["bonds"]) / Mmax
    check("creep+bending: per-bond moment np2 vs np1", dmom, CREEP_BEND_TOL["np"])
    m2 = {k: int(v["mode"]) for k, v in L2["bonds"].items() if v["flag"] != 1}
    check("creep+bending: bonds lost or in another state np1/np2", float(o1 + o2 + (m1 != m2)), 0)
    return check.report(json_out, width=72), out, check.rows

# ----------------------------------------------------------------------------- new neighbours
# Issue 8, item 3 (crystal_bond/reform.hpp; YADE AnisoBondSlip.neighbourDistance, LIGGGHTS
# pair_style ... neighbour_distance): a particle that re-forms a bond updates its neighbourhood
# (bonds beyond the bonding distance released, unbonded pairs within it bonded). LIGGGHTS cannot
# shear a periodic cell with bonds (docs/liggghts.md, "Limits"), so the scene is
# case_reform_neighbours' material on a free-standing cluster moved along a prescribed simple
# shear (the same path in both engines, so bonds, releases and new bonds can be compared one to
# one). Everything here is self-contained: neighbours_path, the two engines' runs, comparisons.
NEIGH_MAT = dict(NI600, tau0=60e6, hardening="linear", h0=2e9, reformDistance=0.02)
NEIGH_DET = 1.05   # bonding distance factor, as case_reform_neighbours (YADE: detection factor)
NEIGH_CDF = 1.6    # LIGGGHTS contact_distance_factor: stretched bonds of particles that do not re-form stay bonded
NEIGH_EVERY = 25   # checkpoint period [steps]
# Bars of the new-neighbour checks (tests/test_liggghts_neighbours.py uses them too), each about
# 10x the value measured 2026-12-15 (written beside it): the runs are deterministic, the margin
# covers another compiler's or libm's round-off. The issue asks for 1e-9 (YADE) and 1e-10 (np).
NEIGH_TOL = {
    "yade_force": 2e-12, "yade_dp": 2e-12, "yade_gamma": 2e-13,  # measured 1.8e-13, 1.6e-13, 1.4e-14 (contacts: 1.7e-13, 1.1e-13, 1.9e-14)
    "yade_energy": 1e-11,                                        # each term along the path, of the largest: 1.1e-14
    "np": 1e-14,                                                 # np 2 vs np 1, restart: 0.0 (bit-identical)
    "np_energy": 1e-12,                                          # 1.5e-14
    "swap_force": 3e-13, "swap_dp": 3e-13, "swap_gamma": 1e-13,  # reversed ids: 2.5e-14, 2.9e-14, 7.1e-15
    "balance": 1e-6,                                             # past step 20, of the work: 5.5e-7 (both engines)
    "balance_end": 5e-8,                                         # at the end: -1.1e-8
    "balance_yade": 1e-10,                                       # LIGGGHTS' against YADE's: 9.4e-15 (all steps)
}
ENERGY_NAMES = ["bondElastic", "contactElastic", "volumetricElastic", "slipDissip", "bendingDissip", "twistingDissip",
                "breakageRelease", "frictionDissip", "reformDissip"]


def neighbours_path(cells=3, steps=800, dt=1e-9, compression=0.4, shear=0.2, seed=11, drift=0.35):
    """The two-grain FCC cluster of fcc_packing (108 atoms), positions perturbed by 2 % of R
    before bonding within NEIGH_DET (r_a + r_b) (as case_reform_neighbours), moved at constant
    prescribed velocities v = G (x0 - x_c) / T over the path time T = steps dt: compression
    along z (G_zz = -compression) with lateral expansion (G_xx = G_yy = compression / 2) and a
    simple shear G_xy = shear; spins omega_z = -shear / (2 T), the rotation of that shear (so
    the crystals turn and new bonds see turned grains); and a drift along x of `drift` of the
    cluster width (atoms cross the processor boundary). Why compression: FCC second neighbours
    (1.41 (r_a + r_b) apart) come within the bonding distance only near 30 % compression along
    a direction close to <100> (measured from the positions: none under simple shear alone up to
    gamma = 0.6), while the lateral stretch pulls bonds past it."""
    p = fcc_packing(cells=cells, periodic=False, seed=seed, factor=NEIGH_DET)
    rng = np.random.default_rng(seed)
    R = p["radius"][0]
    x = np.asarray(p["pos"]) + 0.02 * R * rng.normal(size=(len(p["pos"]), 3))
    p["pos"] = x.tolist()
    p["bonds"] = bond_list(p)
    width = x[:, 0].max() - x[:, 0].min()
    p["box"] = [[lo - 6e-3, hi + 6e-3] for lo, hi in p["box"]]
    T = steps * dt
    G = np.array([[0.5 * compression, shear, 0.0], [0.0, 0.5 * compression, 0.0], [0.0, 0.0, -compression]])
    vel = (x - x.mean(axis=0)) @ G.T / T
    vel[:, 0] += drift * width / T
    omega = np.zeros_like(x)
    omega[:, 2] = -0.5 * shear / T
    return p, vel, omega, steps, dt


def neighbour_counts(stdout):
    """per-run (released, new) of the new-neighbour report lines, and per-run re-formings."""
    import re
    nb = [tuple(int(c) for c in m) for m in re.findall(r"new neighbours: (\d+) bonds released and (\d+) new bonds formed", stdout)]
    rf = [int(m) for m in re.findall(r"bonds broke and (\d+) re-formed during this run", stdout)]
    return nb, rf


def neighbours_liggghts(work, nproc=1, path=None, neighbour=-1, every=NEIGH_EVERY, energy=True, restart_at=None, extra_env=None):
    """LIGGGHTS along neighbours_path: bonds dumped every `every` steps (nb.<step>.bonds), the
    compute's nine energies and the power of the bond forces on the moving atoms every step
    (energy.txt: step, E1..E9, sum f.v + t.omega). restart_at: write_restart nb.restart there."""
    p, vel, omega, steps, dt = path or neighbours_path()
    extra = ["unfix integr", "fix integr all nve/noforce"]  # x += dt v; v, omega as set; forces stay readable
    if energy:
        extra += ["variable s equal step", "compute pa all property/atom omegax omegay omegaz tqx tqy tqz",
                  "variable pw atom fx*vx+fy*vy+fz*vz+c_pa[1]*c_pa[4]+c_pa[2]*c_pa[5]+c_pa[3]*c_pa[6]",
                  "compute P all reduce sum v_pw", "variable pp equal c_P"]
        extra += [f"variable e{k} equal c_E[{k}]" for k in range(1, 10)]
        cols = " ".join(["${s}"] + [f"${{e{k}}}" for k in range(1, 10)] + ["${pp}"])
        extra += [f'fix pr all print 1 "{cols}" file energy.txt screen no']
    for c in range(every, steps + 1, every):
        extra += [f"run {every}", f"variable bname string nb.{c}.bonds", "include bonddump.in"]
        if restart_at == c:
            extra.append("write_restart nb.restart")
    bondopts = (f"bond_distance_factor {NEIGH_DET} contact_distance_factor {NEIGH_CDF} volume_factor {SLIP_VF!r}"
                + (f" neighbour_distance {neighbour}" if neighbour else ""))
    add = (lambda t: t if "create_box" in t else t + "\ncompute E all aniso_bond/energy\n") if energy else None
    r = run_liggghts(p, NEIGH_MAT, work, nproc, steps=0, dt=dt, vel=vel, omega=omega, bondopts=bondopts, extra=extra,
                     edit_scene=add, extra_env=extra_env)
    r["checkpoints"] = {c: neighbour_bonds(canonical_bonds(read_dump(os.path.join(work, f"nb.{c}.bonds"))))
                        for c in range(every, steps + 1, every)}
    r["counts"] = neighbour_counts(r["stdout"])
    if energy:
        a = np.loadtxt(os.path.join(work, "energy.txt"), comments="#", ndmin=2)
        r["energy"] = dict(step=a[:, 0].astype(int), E={n: a[:, 1 + k] for k, n in enumerate(ENERGY_NAMES)}, power=a[:, 10])
    r["bondopts"], r["path"], r["dir"] = bondopts, (p, vel, omega, steps, dt), work
    return r


def neighbour_bonds(rows):
    """{(a, b): force, dp, gamma, reforms} of the intact bonds (flag 1) of a LIGGGHTS bond dump."""
    L = history_layout(True, True)
    return {k: dict(force=v["force"], dp=v["hist"][L["plasticDisp"]], gamma=v["hist"][L["slipGamma"]][0],
                    reforms=int(v["hist"][L["reformCount"]][0])) for k, v in rows.items() if v["hist"][0] == 1}


NEIGH_RESTARTED = "processors   * 1 1\nread_restart nb.restart\n" + RESTART_SETTINGS + """fix mat all crystal/material {kw}
{compute}pair_style   gran model off tangential off cohesion aniso_bond bond_step 0 {bondopts}
pair_coeff   * *
compute      bonds all pair/gran/local id force torque history
fix          integr all nve/noforce
timestep     {dt!r}
{runs}
"""


def neighbours_continue(A, work, nproc=1, restart_at=400):
    """The continuation of run A (neighbours_liggghts with restart_at) from its write_restart in
    a fresh process on nproc processes, to the end of the path: its checkpoints and counts. With
    the energy compute when A had one (the history layout must match; the tallies themselves
    are not in restart files and start from zero)."""
    p, vel, omega, steps, dt = A["path"]
    d = os.path.join(work, f"continued{nproc}")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(A["dir"], "nb.restart"), "rb") as f:
        open(os.path.join(d, "nb.restart"), "wb").write(f.read())
    open(os.path.join(d, "bonddump.in"), "w").write(open(os.path.join(A["dir"], "bonddump.in")).read())
    kw = "type 1 " + " ".join(f"{k} {v}" for k, v in NEIGH_MAT.items())
    runs = "\n".join(f"run {NEIGH_EVERY}\nvariable bname string nb.{c}.bonds\ninclude bonddump.in"
                     for c in range(restart_at + NEIGH_EVERY, steps + 1, NEIGH_EVERY))
    compute = "compute      E all aniso_bond/energy\n" if "energy" in A else ""
    open(os.path.join(d, "in"), "w").write(NEIGH_RESTARTED.format(kw=kw, compute=compute, bondopts=A["bondopts"], dt=dt, runs=runs))
    pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", "in", "-log", "log.liggghts"], cwd=d,
                        capture_output=True, text=True, errors="replace", timeout=900, stdin=subprocess.DEVNULL)
    if pr.returncode != 0:
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {d}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    return dict(stdout=pr.stdout, counts=neighbour_counts(pr.stdout),
                checkpoints={c: neighbour_bonds(canonical_bonds(read_dump(os.path.join(d, f"nb.{c}.bonds"))))
                             for c in range(restart_at + NEIGH_EVERY, steps + 1, NEIGH_EVERY)})


def neighbours_yade(work, path=None, neighbour=-1, every=NEIGH_EVERY, timeout=1800):
    """YADE along the same path (fixed bodies at the prescribed velocities and spins,
    AnisoBondSlip with neighbourDistance): the bonds at the same checkpoints, the counts, and
    O.energy with the power of the bond forces every step (YADE's iteration m+1 computes the
    forces of LIGGGHTS' step m: it moves after its forces)."""
    p, vel, omega, steps, dt = path or neighbours_path()
    r = launch_yade_side(work, "CROSSCHECK_NEIGHBOURS_IN", dict(packing=p, mat=NEIGH_MAT, vel=np.asarray(vel).tolist(), omega=np.asarray(omega).tolist(),
                                                      steps=steps, dt=dt, every=every, neighbour=neighbour, volume_factor=SLIP_VF), timeout)
    cps = {}
    for c, rows in r["checkpoints"].items():
        cps[int(c)] = {(a, b): dict(force=np.array(f), dp=np.array(dp), gamma=gm, reforms=rc) for a, b, f, dp, gm, rc in rows}
    e = r["energy"]
    return dict(checkpoints=cps, counts={int(c): v for c, v in r["counts"].items()}, energy=dict(step=np.array(e["step"]), power=np.array(e["power"]),
                                                                  E={n: np.array(e["E"].get(n, [0.0] * len(e["step"]))) for n in ENERGY_NAMES}))


def prescribed_cluster_scene(d, probe, tag, before=()):
    """Inside YADE: the fixed-body cluster of a prescribed-path check (the new-neighbour and the
    volumetric re-forming checks): material and bodies from d["packing"]/d["mat"], the engines
    with `before` (e.g. the volumetric term), a dead PyRunner calling `probe` after the forces and
    before the slip step, and AnisoBondSlip with d's neighbour distance; energy tracked, bonded.
    Returns (body ids, the runner, the slip engine)."""
    from yade import O, utils, Quaternion, PyRunner, AnisoBondSlip
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from crystal_dem import yadescene as ys
    p, mat = d["packing"], d["mat"]
    O.reset()
    extra = {k: float(mat[k]) for k in ("tau0", "h0", "tauSat", "friction") + FAILURE_KEYS if k in mat}
    m = O.materials.append(ys.material(mat["C11"], mat["C12"], mat["C44"], density=p["density"], hardening=mat["hardening"], **extra))
    ids = O.bodies.append([utils.sphere(tuple(x), r, material=m, fixed=True) for x, r in zip(p["pos"], p["radius"])])
    for i, q in zip(ids, p["ori"]):
        O.bodies[i].state.ori = Quaternion(*q)
    runner = PyRunner(command=probe, iterPeriod=1, label=tag + "probe")
    slip = AnisoBondSlip(volumeFactor=d["volume_factor"], neighbourDistance=d["neighbour"], label=tag + "slip")
    O.engines = ys.engines(detection=p["factor"], extra=[*before, runner, slip])  # the probe: after the forces, before the slip step
    runner.dead = True
    O.trackEnergy = True
    O.dt = 1e-9
    ys.bond_now()
    ys.guard().estimate = "gershgorin"  # bonds re-form every few steps; fixed bodies: no bound anyway
    return ids, runner, slip


def bonded_rows():
    """Inside YADE: every formed bond as [id1+1, id2+1, force, d_p, Gamma, re-formings], ids
    ordered (LIGGGHTS tags) with force and d_p turned to that order."""
    from yade import O
    rows = []
    for I in O.interactions:
        if not (I.isReal and I.phys.bonded):
            continue
        a, b = I.id1, I.id2
        f, dp = np.array(I.phys.normalForce + I.phys.shearForce), np.array(I.phys.plasticDisp)
        if a > b:
            a, b, f, dp = b, a, -f, -dp
        rows.append([a + 1, b + 1, f.tolist(), dp.tolist(), float(I.phys.slipGamma), int(I.phys.reformCount)])
    return rows


def neighbours_yade_side():
    """Runs inside YADE (CROSSCHECK_NEIGHBOURS_IN): the path of neighbours_yade."""
    from yade import O, Vector3
    d = json.load(open(os.environ["CROSSCHECK_NEIGHBOURS_IN"]))
    ids, runner, slip = prescribed_cluster_scene(d, "neighbours_probe()", "nb")
    for i, v, w in zip(ids, d["vel"], d["omega"]):
        O.bodies[i].state.vel = Vector3(*v)
        O.bodies[i].state.angVel = Vector3(*w)
    O.dt = d["dt"]
    every, steps = d["every"], d["steps"]
    res = dict(checkpoints={}, counts={}, energy=dict(step=[], power=[], E={n: [] for n in ENERGY_NAMES}))

    def neighbours_probe():
        s = O.iter - 1  # LIGGGHTS' step whose forces this iteration computed
        P = sum(O.forces.f(i).dot(O.bodies[i].state.vel) + O.forces.t(i).dot(O.bodies[i].state.angVel) for i in ids)
        e = res["energy"]
        e["step"].append(s)
        e["power"].append(float(P))
        have = dict(O.energy.items())
        for n in ENERGY_NAMES:
            e["E"][n].append(float(have.get(n, 0.0)))
        if s > 0 and s % every == 0:
            rows = bonded_rows()
            res["checkpoints"][s] = rows
            res["counts"][s] = [int(slip.newBondCount), int(slip.releasedCount), int(slip.reformedCount)]
    globals()["neighbours_probe"] = neighbours_probe
    runner.dead = False
    O.run(steps + 1, True)
    if O.iter < steps + 2:
        raise RuntimeError(f"YADE stopped at iteration {O.iter}")
    json.dump(res, open(os.environ["CROSSCHECK_OUT"], "w"))


def compare_neighbour_checkpoints(A, B, keys=("force", "dp", "gamma")):
    """Over the common checkpoints: the largest per-bond difference of each key relative to the
    largest value of A at that checkpoint, the number of bonds in one set only (summed over the
    checkpoints) and of bonds whose re-forming counts differ."""
    out = {k: 0.0 for k in keys}
    only, reforms = 0, 0
    for c in sorted(set(A) & set(B)):
        a, b = A[c], B[c]
        only += len(set(a) ^ set(b))
        common = sorted(set(a) & set(b))
        reforms += sum(1 for k in common if a[k]["reforms"] != b[k]["reforms"])
        for k in keys:
            va = np.array([np.atleast_1d(a[x][k]) for x in common])
            vb = np.array([np.atleast_1d(b[x][k]) for x in common])
            scale = np.max(np.linalg.norm(va, axis=1))
            if scale > 0:
                out[k] = max(out[k], float(np.max(np.linalg.norm(va - vb, axis=1)) / scale))
    return out, only, reforms


def energy_balance(e, dt):
    """(stored + dissipated - W) / W along the path, W the work done on the moving atoms against
    the bond and contact forces, trapezoidal in the per-step power (forces of step 0 are zero:
    the bonds formed unstrained there). Returns (steps, relative gap, W, total)."""
    s, P = e["step"], e["power"]
    keep = s >= 1
    s, P = s[keep], P[keep]
    E = {n: v[keep] for n, v in e["E"].items()}
    Pfull = np.concatenate([[0.0], P])
    W = -dt * np.concatenate([[0.0], np.cumsum(0.5 * (Pfull[1:] + Pfull[:-1]))])[1:]
    total = sum(E[n] for n in ENERGY_NAMES)
    return s, (total - W) / np.maximum(np.abs(W), 1e-300), W, total



def reversed_path(path):
    """The same path with the atom ids reversed (every pair's a and b swap), and the map of its
    checkpoints back to the original ids (force on b and d_p = c_b - c_a change sign)."""
    p, vel, omega, steps, dt = path
    n = len(p["pos"])
    q = dict(p, pos=p["pos"][::-1], ori=p["ori"][::-1], radius=p["radius"][::-1])
    q["bonds"] = bond_list(q)
    back = lambda cps: {c: {(n + 1 - b, n + 1 - a): dict(v, force=-v["force"], dp=-v["dp"]) for (a, b), v in bonds.items()}
                        for c, bonds in cps.items()}
    return (q, np.asarray(vel)[::-1], np.asarray(omega)[::-1], steps, dt), back


def neighbours_main(work, yade=True, json_out=None, restart_at=400):
    """Prints the new-neighbour cross-check (NEIGH_TOL); non-zero exit when a bar fails."""
    check = CheckTable()
    A = neighbours_liggghts(os.path.join(work, "np1"), 1, restart_at=restart_at)
    nb, rf = A["counts"]
    extra = f"{sum(r for r, _ in nb)} released, {sum(n for _, n in nb)} new, {sum(rf)} re-formings"
    s, gap, _, _ = energy_balance(A["energy"], A["path"][4])
    check("balance (stored + dissipated - W) / W", float(np.max(np.abs(gap[s > 20]))), NEIGH_TOL["balance"], extra)
    check("balance at the end", abs(float(gap[-1])), NEIGH_TOL["balance_end"])
    scale = max(np.max(np.abs(v)) for v in A["energy"]["E"].values())
    B = neighbours_liggghts(os.path.join(work, "np2"), 2)
    err, only, reforms = compare_neighbour_checkpoints(A["checkpoints"], B["checkpoints"])
    check("np2 vs np1: per-bond force, d_p, Gamma", max(err.values()), NEIGH_TOL["np"], f"{only} bonds in one only, counts equal: {A['counts'] == B['counts']}")
    check("np2 vs np1: bonds or counts differ", float(only + reforms + (A["counts"] != B["counts"])), 0)
    check("np2 vs np1: energies", max(np.max(np.abs(A["energy"]["E"][n] - B["energy"]["E"][n])) for n in ENERGY_NAMES) / scale, NEIGH_TOL["np_energy"])
    C = neighbours_continue(A, work, nproc=2, restart_at=restart_at)
    err, only, reforms = compare_neighbour_checkpoints({c: v for c, v in A["checkpoints"].items() if c > restart_at}, C["checkpoints"])
    check(f"restart at {restart_at} (np 2) vs uninterrupted", max(err.values()) + only + reforms, NEIGH_TOL["np"])
    rpath, back = reversed_path(A["path"])
    Rv = neighbours_liggghts(os.path.join(work, "reversed"), 1, path=rpath, energy=False)
    err, only, reforms = compare_neighbour_checkpoints(A["checkpoints"], back(Rv["checkpoints"]))
    for k in ("force", "dp", "gamma"):
        check(f"reversed ids: per-bond {k}", err[k] + only + reforms, NEIGH_TOL[f"swap_{k}"])
    if yade:
        Y = neighbours_yade(os.path.join(work, "yade"))
        err, only, reforms = compare_neighbour_checkpoints(A["checkpoints"], Y["checkpoints"])
        for k in ("force", "dp", "gamma"):
            check(f"YADE vs LIGGGHTS: per-bond {k}", err[k], NEIGH_TOL[f"yade_{k}"])
        cum, c = {}, np.zeros(3, int)
        for k, step in enumerate(sorted(A["checkpoints"])):
            c += (nb[k][1], nb[k][0], rf[k])
            cum[step] = c.tolist()
        same = cum == {st: list(v) for st, v in Y["counts"].items() if st in cum}
        check("YADE vs LIGGGHTS: bonds or counts differ", float(only + reforms + (not same)), 0, f"{len(A['checkpoints'])} checkpoints")
        ye = {n: dict(zip(Y["energy"]["step"], Y["energy"]["E"][n])) for n in ENERGY_NAMES}
        d = max(abs(A["energy"]["E"][n][k] - ye[n][st]) for n in ENERGY_NAMES for k, st in enumerate(A["energy"]["step"]))
        check("YADE vs LIGGGHTS: energies", d / scale, NEIGH_TOL["yade_energy"])
        sY, gY, _, _ = energy_balance(Y["energy"], A["path"][4])
        yg = dict(zip(sY, gY))
        check("YADE vs LIGGGHTS: balance", max(abs(g - yg[st]) for st, g in zip(s, gap)), NEIGH_TOL["balance_yade"])
    return check.report(json_out), check.rows


# ----------------------------------------------------------------------------- volumetric term with re-forming (issue 8)
# fix aniso_bond/volumetric together with re-forming and new neighbours (docs/liggghts.md, "Many-body
# volumetric term", docs/theory.md "Re-forming with the volumetric term"): the sites keep their own
# references (keyed by partner tag and periodic shift), a re-forming keeps them, a change of the
# neighbour set re-bases them through F and books the energy it moves as reformDissip, as YADE's
# AnisoBondVolumetric. Scene: neighbours_path's two-grain cluster (108 atoms, NEIGH_MAT: slip,
# re-forming past 0.02 of the bond radius), stretched along z, then sheared (VR_PATHS), along a
# prescribed path in both engines; bonds and per-atom forces (bonds + term) every VR_EVERY steps.
VR_LAMBDA = 100e9  # lambdaV [Pa] (case_reform_volumetric's)
VR_EVERY = 25
VR_PATHS = {
    # re-forming only: affine stretch 1 %, then 10 % compression along z with lateral expansion and
    # shear 0.2 (the shear's spin, a drift across the processor boundary); affine, so every site's
    # F is the path's gradient exactly, whatever bond re-forms: the term's energy is known in closed
    # form (volreform_affine_energy)
    "reform": dict(neighbour=0, stretch=0.01, stage1=100, steps=400, compression=0.1, shear=0.2, noise=0.0),
    # new neighbours: stretch 1 %, then neighbours_path's 40 % compression with shear 0.2, with a
    # non-affine part (random velocities, 1 % of R over the path) so that a site's change moves
    # energy that the booking has to catch
    "neighbours": dict(neighbour=-1, stretch=0.01, stage1=100, steps=500, compression=0.4, shear=0.2, noise=0.01),
}
# Bars (tests/test_liggghts_volumetric_reform.py uses them too), about 10x the value measured
# 2026-12-15 (beside each); the issue asks for 1e-9 (YADE) and 1e-10 (np 2 vs np 1, restart).
VR_TOL = {
    "yade_force": 2e-12, "yade_dp": 2e-12, "yade_atom": 2e-12,  # measured 2.0e-13, 2.2e-13, 1.2e-13 (reform); 4.8e-14, 7.5e-14, 8.1e-14 (neighbours)
    "yade_energy": 2e-13,                                      # each term along the path, of the largest: 2.0e-14 (term's own 2.7e-16)
    "np": 3e-15,                                               # np 2 vs np 1 and restart: 2.8e-16 (per-atom forces: the sums' order; bonds 0.0)
    "np_energy": 1e-13,                                        # 1.5e-14
    "affine_energy": 3e-11,                                    # the term's energy against its closed form: 2.9e-12
    "balance": 1e-5,                                           # past step 20, of the work: 7.2e-7 (reform), 2.6e-6 (neighbours), both engines
    "balance_yade": 1e-13,                                     # LIGGGHTS' against YADE's: 1.0e-14
    "unbooked": 100,                                           # without the booking / with it (neighbours): 328
}


def volreform_path(stretch=0.01, stage1=100, steps=400, compression=0.0, shear=0.2, noise=0.0, dt=1e-9, seed=11, drift=0.35, **_):
    """neighbours_path's cluster moved at prescribed velocities in two stages: steps 1..stage1 a
    uniaxial stretch along z (v = G1 (x0 - x_c) / T1, G1_zz = stretch; no spin), then to `steps`
    the neighbours_path gradient about the stretched positions (compression along z with lateral
    expansion, simple shear G_xy = shear, spin -shear / (2 T2)), with a drift along x of `drift`
    of the cluster width over the whole path; noise: a random velocity of noise R / T per atom
    and component (the same in both stages: a non-affine part). Returns a dict."""
    p = fcc_packing(cells=3, periodic=False, seed=seed, factor=NEIGH_DET)
    rng = np.random.default_rng(seed)
    R = p["radius"][0]
    x = np.asarray(p["pos"]) + 0.02 * R * rng.normal(size=(len(p["pos"]), 3))
    p["pos"] = x.tolist()
    p["bonds"] = bond_list(p)
    width = x[:, 0].max() - x[:, 0].min()
    p["box"] = [[lo - 6e-3, hi + 6e-3] for lo, hi in p["box"]]
    T, T1, T2 = steps * dt, stage1 * dt, (steps - stage1) * dt
    xc = x.mean(axis=0)
    rand = noise * R / T * rng.normal(size=x.shape)
    v1 = (x - xc) @ np.diag([0.0, 0.0, stretch]).T / T1 + rand
    v1[:, 0] += drift * width / T
    x1 = x + stage1 * dt * v1
    G = np.array([[0.5 * compression, shear, 0.0], [0.0, 0.5 * compression, 0.0], [0.0, 0.0, -compression]])
    v2 = (x1 - x1.mean(axis=0)) @ G.T / T2 + rand
    v2[:, 0] += drift * width / T
    w1, w2 = np.zeros_like(x), np.zeros_like(x)
    w2[:, 2] = -0.5 * shear / T2
    return dict(p=p, v1=v1, v2=v2, w1=w1, w2=w2, stage1=stage1, steps=steps, dt=dt)


def volreform_positions(path, step):
    """positions of the prescribed path after `step` steps"""
    x0 = np.asarray(path["p"]["pos"])
    n1 = min(step, path["stage1"])
    return x0 + path["dt"] * (n1 * path["v1"] + (step - n1) * path["v2"])


def _vel_lines(v, w):
    return [f"set atom {i + 1} vx {g(a[0])} vy {g(a[1])} vz {g(a[2])} omegax {g(b[0])} omegay {g(b[1])} omegaz {g(b[2])}"
            for i, (a, b) in enumerate(zip(v, w))]


def volreform_runs(path, start, every, restart_at=None, stop=None):
    """deck lines from step `start` to the end: runs of `every` steps with the bond and atom dumps
    (vr.<step>.bonds, vr.<step>.atoms: id fx fy fz tqx tqy tqz), the stage-2 velocities after
    step stage1 (a checkpoint), write_restart vr.restart at restart_at"""
    out = []
    for c in range(start + every, (stop or path["steps"]) + 1, every):
        out += [f"run {every}", f"variable bname string vr.{c}.bonds", "include bonddump.in",
                f'write_dump all custom vr.{c}.atoms id fx fy fz tqx tqy tqz modify sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g"']
        if c == path["stage1"]:
            out.append("include stage2.in")
        if restart_at == c:
            out.append("write_restart vr.restart")
    return out


def volreform_energy_lines(fix="vol"):
    """the compute's nine energies, the power of all forces on the moving atoms (bonds, contacts
    and the term) and the fix's booked swap energy and site changes, every step (energy.txt)"""
    extra = ["variable s equal step", "compute pa all property/atom omegax omegay omegaz tqx tqy tqz",
             "variable pw atom fx*vx+fy*vy+fz*vz+c_pa[1]*c_pa[4]+c_pa[2]*c_pa[5]+c_pa[3]*c_pa[6]",
             "compute P all reduce sum v_pw", "variable pp equal c_P", f"variable vsw equal f_{fix}[2]", f"variable vch equal f_{fix}[3]"]
    extra += [f"variable e{k} equal c_E[{k}]" for k in range(1, 10)]
    cols = " ".join(["${s}"] + [f"${{e{k}}}" for k in range(1, 10)] + ["${pp}", "${vsw}", "${vch}"])
    return extra + [f'fix pr all print 1 "{cols}" file energy.txt screen no']


def volreform_read(work, path, start=0, energy=True, stop=None):
    """checkpoints {step: {bonds: neighbour_bonds, atoms: (n, 6) force, torque by tag}} and the
    energy table of a run directory"""
    cps = {}
    for c in range(start + VR_EVERY, (stop or path["steps"]) + 1, VR_EVERY):
        a = read_dump(os.path.join(work, f"vr.{c}.atoms"))
        a = a[np.argsort(a[:, 0])]
        cps[c] = dict(bonds=neighbour_bonds(canonical_bonds(read_dump(os.path.join(work, f"vr.{c}.bonds")))), atoms=a[:, 1:7])
    r = dict(checkpoints=cps)
    if energy:
        a = np.loadtxt(os.path.join(work, "energy.txt"), comments="#", ndmin=2)
        r["energy"] = dict(step=a[:, 0].astype(int), E={n: a[:, 1 + k] for k, n in enumerate(ENERGY_NAMES)}, power=a[:, 10],
                           swap=a[:, 11], changes=a[:, 12])
    return r


def volreform_liggghts(work, case="reform", nproc=1, path=None, restart_at=None, lambdaV=VR_LAMBDA, stop=None):
    """LIGGGHTS along volreform_path(**VR_PATHS[case]) with fix aniso_bond/volumetric (ID vol) and
    compute aniso_bond/energy: checkpoints every VR_EVERY steps, energies every step; stop: end
    the run at that step of the path."""
    c = VR_PATHS[case]
    path = path or volreform_path(**c)
    os.makedirs(work, exist_ok=True)
    open(os.path.join(work, "stage2.in"), "w").write("\n".join(_vel_lines(path["v2"], path["w2"])) + "\n")
    extra = ["unfix integr", "fix integr all nve/noforce", f"fix vol all aniso_bond/volumetric lambdaV {lambdaV!r} volume_factor {SLIP_VF!r}"]
    extra += volreform_energy_lines() + volreform_runs(path, 0, VR_EVERY, restart_at, stop)
    bondopts = (f"bond_distance_factor {NEIGH_DET} contact_distance_factor {NEIGH_CDF} volume_factor {SLIP_VF!r}"
                + (f" neighbour_distance {c['neighbour']}" if c["neighbour"] else ""))
    add = lambda t: t if "create_box" in t else t + "\ncompute E all aniso_bond/energy\n"
    r = run_liggghts(path["p"], NEIGH_MAT, work, nproc, steps=0, dt=path["dt"], vel=path["v1"], omega=path["w1"], bondopts=bondopts,
                     extra=extra, edit_scene=add)
    r.update(volreform_read(work, path, stop=stop))
    r["counts"] = neighbour_counts(r["stdout"])
    r.update(path=path, bondopts=bondopts, dir=work, case=case, lambdaV=lambdaV)
    return r


VR_RESTARTED = "processors   * 1 1\nread_restart vr.restart\n" + RESTART_SETTINGS + """fix mat all crystal/material {kw}
compute      E all aniso_bond/energy
pair_style   gran model off tangential off cohesion aniso_bond bond_step 0 {bondopts}
pair_coeff   * *
compute      bonds all pair/gran/local id force torque history
fix          integr all nve/noforce
fix          {fix} all aniso_bond/volumetric lambdaV {lv!r} volume_factor {vf!r}
timestep     {dt!r}
{energy}
{runs}
"""


def volreform_continue(A, work, nproc=2, restart_at=300, fix="vol"):
    """The continuation of run A (volreform_liggghts with restart_at) from its write_restart, in a
    fresh process on nproc processes: its checkpoints and energies (the compute's and the fix's
    dissipation tallies start from zero again; the stored energies do not). fix: the volumetric
    fix's ID; another than 'vol' gets none of the saved references (LIGGGHTS gives a fix its
    restart data by ID), so its sites start from the bonds' arms: the check that can fail."""
    path = A["path"]
    d = os.path.join(work, f"continued{nproc}{'' if fix == 'vol' else '-' + fix}")
    os.makedirs(d, exist_ok=True)
    for name in ("vr.restart", "bonddump.in", "stage2.in"):
        with open(os.path.join(A["dir"], name), "rb") as f:
            open(os.path.join(d, name), "wb").write(f.read())
    kw = "type 1 " + " ".join(f"{k} {v}" for k, v in NEIGH_MAT.items())
    deck = VR_RESTARTED.format(kw=kw, bondopts=A["bondopts"], lv=A["lambdaV"], vf=SLIP_VF, dt=path["dt"], fix=fix,
                               energy="\n".join(volreform_energy_lines(fix)), runs="\n".join(volreform_runs(path, restart_at, VR_EVERY)))
    open(os.path.join(d, "in"), "w").write(deck)
    pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(nproc), "-in", "in", "-log", "log.liggghts"], cwd=d,
                        capture_output=True, text=True, errors="replace", timeout=900, stdin=subprocess.DEVNULL)
    if pr.returncode != 0:
        raise RuntimeError(f"LIGGGHTS failed (rc={pr.returncode}) in {d}:\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    r = volreform_read(d, path, start=restart_at)
    r["stdout"] = pr.stdout
    return r


def volreform_yade(work, case="reform", path=None, lambdaV=VR_LAMBDA, timeout=1800):
    """YADE along the same path (fixed bodies at the prescribed velocities, AnisoBondSlip with
    neighbourDistance, AnisoBondVolumetric): the same checkpoints and energies (YADE's iteration
    m+1 computes the forces of LIGGGHTS' step m)."""
    c = VR_PATHS[case]
    path = path or volreform_path(**c)
    arr = lambda a: np.asarray(a).tolist()
    r = launch_yade_side(work, "CROSSCHECK_VOLREFORM_IN",
                  dict(packing=path["p"], mat=NEIGH_MAT, v1=arr(path["v1"]), v2=arr(path["v2"]), w1=arr(path["w1"]), w2=arr(path["w2"]),
                       stage1=path["stage1"], steps=path["steps"], dt=path["dt"], every=VR_EVERY, neighbour=c["neighbour"],
                       volume_factor=SLIP_VF, lambdaV=lambdaV), timeout)
    cps = {}
    for cstep, d in r["checkpoints"].items():
        bonds = {(a, b): dict(force=np.array(f), dp=np.array(dp), gamma=gm, reforms=rc) for a, b, f, dp, gm, rc in d["bonds"]}
        cps[int(cstep)] = dict(bonds=bonds, atoms=np.array(d["atoms"]))
    e = r["energy"]
    return dict(checkpoints=cps, counts={int(k): v for k, v in r["counts"].items()}, power2=r["power2"], path=path,
                energy=dict(step=np.array(e["step"]), power=np.array(e["power"]), swap=np.array(e["swap"]), changes=np.array(e["changes"]),
                            E={n: np.array(e["E"].get(n, [0.0] * len(e["step"]))) for n in ENERGY_NAMES}))


def volreform_yade_side():
    """Runs inside YADE (CROSSCHECK_VOLREFORM_IN): the path of volreform_yade."""
    from yade import O, Vector3, AnisoBondVolumetric
    d = json.load(open(os.environ["CROSSCHECK_VOLREFORM_IN"]))
    vol = AnisoBondVolumetric(lambdaV=d["lambdaV"], volumeFactor=d["volume_factor"], label="vrvol")
    ids, runner, slip = prescribed_cluster_scene(d, "volreform_probe()", "vr", before=[vol])

    def set_vel(v, w):
        for i, a, b in zip(ids, v, w):
            O.bodies[i].state.vel = Vector3(*a)
            O.bodies[i].state.angVel = Vector3(*b)

    set_vel(d["v1"], d["w1"])
    O.dt = d["dt"]
    every, steps = d["every"], d["steps"]
    res = dict(checkpoints={}, counts={}, power2=None, energy=dict(step=[], power=[], swap=[], changes=[], E={n: [] for n in ENERGY_NAMES}))

    def power():
        return float(sum(O.forces.f(i).dot(O.bodies[i].state.vel) + O.forces.t(i).dot(O.bodies[i].state.angVel) for i in ids))

    def volreform_probe():
        s = O.iter - 1  # LIGGGHTS' step whose forces this iteration computed
        e = res["energy"]
        e["step"].append(s)
        e["power"].append(power())
        e["swap"].append(float(vol.swapEnergy))
        e["changes"].append(float(vol.siteChangeCount))
        have = dict(O.energy.items())
        for n in ENERGY_NAMES:
            e["E"][n].append(float(have.get(n, 0.0)))
        if s > 0 and s % every == 0:
            rows = bonded_rows()
            atoms = [list(O.forces.f(i)) + list(O.forces.t(i)) for i in ids]
            res["checkpoints"][s] = dict(bonds=rows, atoms=atoms)
            res["counts"][s] = [int(slip.newBondCount), int(slip.releasedCount), int(slip.reformedCount)]
        if s == d["stage1"]:  # the second stage moves from this step on (before NewtonIntegrator)
            set_vel(d["v2"], d["w2"])
            res["power2"] = power()
    globals()["volreform_probe"] = volreform_probe
    runner.dead = False
    O.run(steps + 1, True)
    if O.iter < steps + 2:
        raise RuntimeError(f"YADE stopped at iteration {O.iter}")
    json.dump(res, open(os.environ["CROSSCHECK_OUT"], "w"))


def volreform_power2(run):
    """the power at step stage1 with the second stage's velocities (the interval after it): from the
    LIGGGHTS checkpoint there, or YADE's probe"""
    if run.get("power2") is not None:
        return run["power2"]
    path, a = run["path"], run["checkpoints"][run["path"]["stage1"]]["atoms"]
    return float(np.sum(a[:, :3] * path["v2"]) + np.sum(a[:, 3:] * path["w2"]))


def volreform_balance(run, booked=True):
    """(stored + dissipated - W) / W along the path, W the work of all forces (bonds, contacts, the
    term) on the moving atoms, trapezoidal per step with the velocity of each step's interval (the
    second stage's from step stage1 on). booked=False: without the term's booked swap energy (what
    the balance would be if the fix did not book it). Returns (steps, relative gap, W)."""
    e, path = run["energy"], run["path"]
    s, P = e["step"], e["power"].copy()
    total = sum(e["E"][n] for n in ENERGY_NAMES)
    if not booked:
        total = total - e["swap"]
    if s[0] == 1:  # LIGGGHTS prints from step 1: at step 0 the bonds formed unstrained (no force, no energy)
        s, P, total = np.concatenate([[0], s]), np.concatenate([[0.0], P]), np.concatenate([[0.0], total])
    Pn = P.copy()
    Pn[s == path["stage1"]] = volreform_power2(run)
    dW = -path["dt"] * 0.5 * (Pn[:-1] + P[1:])
    W = np.concatenate([[0.0], np.cumsum(dW)])
    late = s > 20
    return s[late], ((total - W) / np.maximum(np.abs(W), 1e-300))[late], W[late]


def volreform_affine_energy(run):
    """The term's energy in closed form along an affine path (the 'reform' case): every site's
    least-squares F is the path's gradient A(t) exactly, whatever bond re-forms, so E = sum over
    the sites of 1/2 lambdaV V_i (ln det A)^2 (sites: atoms with >= 3 bonds spanning 3D at formation:
    all 108 of the cluster). Returns (steps, E)."""
    path = run["path"]
    p = path["p"]
    R = p["radius"][0]
    n = len(p["pos"])
    coeff = run["lambdaV"] * SLIP_VF * 4.0 / 3.0 * np.pi * R ** 3
    s = run["energy"]["step"]
    x0, x1 = np.asarray(p["pos"]), volreform_positions(path, path["stage1"])
    E = []
    for k in s:
        x = volreform_positions(path, int(k))
        # the gradient from the positions (affine by construction): A = (X^T X0)(X0^T X0)^-1 about the centroids
        X0 = x0 - x0.mean(axis=0)
        A = ((x - x.mean(axis=0)).T @ X0) @ np.linalg.inv(X0.T @ X0)
        E.append(n * 0.5 * coeff * np.log(np.linalg.det(A)) ** 2)
    return s, np.array(E)


def compare_volreform(A, B):
    """largest per-bond force, d_p, Gamma (of the largest) and per-atom force (bonds + term, of the
    largest) differences over the common checkpoints; bonds in one only; re-forming counts differing"""
    bonds = {c: v["bonds"] for c, v in A.items()}
    err, only, reforms = compare_neighbour_checkpoints(bonds, {c: v["bonds"] for c, v in B.items()})
    atom = 0.0
    for c in sorted(set(A) & set(B)):
        fa, fb = A[c]["atoms"][:, :3], B[c]["atoms"][:, :3]
        atom = max(atom, float(np.max(np.linalg.norm(fa - fb, axis=1)) / np.max(np.linalg.norm(fa, axis=1))))
    err["atom"] = atom
    return err, only, reforms


def volreform_energy_diff(A, B):
    """largest difference of each energy term along the path (common steps), of the largest energy of A"""
    scale = max(np.max(np.abs(v)) for v in A["energy"]["E"].values())
    out = {}
    for n in ENERGY_NAMES:
        b = dict(zip(B["energy"]["step"], B["energy"]["E"][n]))
        out[n] = max(abs(a - b[st]) for a, st in zip(A["energy"]["E"][n], A["energy"]["step"]) if st in b) / scale
    return out


def volreform_main(work, yade=True, json_out=None, restart_at=300):
    """Prints the volumetric-with-re-forming cross-check (VR_TOL); non-zero exit when a bar fails."""
    check = CheckTable()
    for case in ("reform", "neighbours"):
        A = volreform_liggghts(os.path.join(work, case, "np1"), case, 1, restart_at=restart_at if case == "neighbours" else None)
        nb, rf = A["counts"]
        tag = f"[{case}] "
        extra = (f"{sum(r for r, _ in nb)} released, {sum(n for _, n in nb)} new, {sum(rf)} re-formings, "
                 f"{int(A['energy']['changes'][-1])} site changes, swap {A['energy']['swap'][-1]:.3e} J")
        s, gap, W = volreform_balance(A)
        check(tag + "balance (stored + dissipated - W) / W", float(np.max(np.abs(gap))), VR_TOL["balance"], extra)
        s2, gap2, _ = volreform_balance(A, booked=False)
        if case == "neighbours":
            check(tag + "  booked / without the booking", float(np.max(np.abs(gap)) / np.max(np.abs(gap2))), 1.0 / VR_TOL["unbooked"],
                  f"without: {np.max(np.abs(gap2)):.2e}")
        if case == "reform":
            se, Ea = volreform_affine_energy(A)
            Ev = A["energy"]["E"]["volumetricElastic"]
            check(tag + "term's energy vs closed form (affine path)", float(np.max(np.abs(Ev - Ea)) / np.max(Ea)), VR_TOL["affine_energy"],
                  f"E_vol end {Ev[-1]:.4e} J")
        B = volreform_liggghts(os.path.join(work, case, "np2"), case, 2)
        err, only, reforms = compare_volreform(A["checkpoints"], B["checkpoints"])
        check(tag + "np2 vs np1: per-bond force, d_p, Gamma, per-atom force", max(err.values()), VR_TOL["np"],
              f"{only} bonds in one only, counts equal: {A['counts'] == B['counts']}")
        check(tag + "np2 vs np1: bonds or counts differ", float(only + reforms + (A["counts"] != B["counts"])), 0)
        check(tag + "np2 vs np1: energies", max(volreform_energy_diff(A, B).values()), VR_TOL["np_energy"])
        if case == "neighbours":
            C = volreform_continue(A, os.path.join(work, case), nproc=2, restart_at=restart_at)
            err, only, reforms = compare_volreform({c: v for c, v in A["checkpoints"].items() if c > restart_at}, C["checkpoints"])
            check(tag + f"restart at {restart_at} (np 2) vs uninterrupted", max(err.values()) + only + reforms, VR_TOL["np"])
            ev = A["energy"]["E"]["volumetricElastic"]
            cv = dict(zip(C["energy"]["step"], C["energy"]["E"]["volumetricElastic"]))
            check(tag + "restart: term's energy", max(abs(a - cv[st]) for a, st in zip(ev, A["energy"]["step"]) if st in cv) / np.max(ev),
                  VR_TOL["np_energy"])
            D = volreform_continue(A, os.path.join(work, case), nproc=2, restart_at=restart_at, fix="fresh")
            err, _, _ = compare_volreform({c: v for c, v in A["checkpoints"].items() if c > restart_at}, D["checkpoints"])
            dv = dict(zip(D["energy"]["step"], D["energy"]["E"]["volumetricElastic"]))
            dd = max(abs(a - dv[st]) for a, st in zip(ev, A["energy"]["step"]) if st in dv) / np.max(ev)
            check(tag + "  the same without the saved references", dd, np.inf, f"(information: the check can fail) per-atom force {err['atom']:.2e}")
        if yade:
            Y = volreform_yade(os.path.join(work, case, "yade"), case)
            err, only, reforms = compare_volreform(A["checkpoints"], Y["checkpoints"])
            for k, name in (("force", "per-bond force"), ("dp", "per-bond d_p"), ("atom", "per-atom force (bonds + term)")):
                check(tag + f"YADE vs LIGGGHTS: {name}", err[k], VR_TOL["yade_" + k])
            check(tag + "YADE vs LIGGGHTS: bonds differ", float(only + reforms), 0, f"{len(A['checkpoints'])} checkpoints")
            ed = volreform_energy_diff(A, Y)
            check(tag + "YADE vs LIGGGHTS: term's energy", ed["volumetricElastic"], VR_TOL["yade_energy"])
            check(tag + "YADE vs LIGGGHTS: every energy", max(ed.values()), VR_TOL["yade_energy"])
            ys_ = dict(zip(Y["energy"]["step"], Y["energy"]["swap"]))
            sw = max(abs(a - ys_[st]) for a, st in zip(A["energy"]["swap"], A["energy"]["step"]) if st in ys_)
            check(tag + "YADE vs LIGGGHTS: booked swap [J]", sw, VR_TOL["yade_energy"] * max(1e-300, np.max(np.abs(A["energy"]["E"]["volumetricElastic"]))))
            sY, gY, _ = volreform_balance(Y)
            yg = dict(zip(sY, gY))
            check(tag + "YADE vs LIGGGHTS: balance", max(abs(gg - yg[st]) for st, gg in zip(s, gap) if st in yg), VR_TOL["balance_yade"])
    return check.report(json_out, width=60), check.rows


if __name__ == "__main__":
    if os.environ.get("CROSSCHECK_VOLREFORM_IN") and os.environ.get("CROSSCHECK_OUT"):
        volreform_yade_side()
    elif os.environ.get("CROSSCHECK_NEIGHBOURS_IN") and os.environ.get("CROSSCHECK_OUT"):
        neighbours_yade_side()
    elif os.environ.get("CROSSCHECK_CREEP_IN") and os.environ.get("CROSSCHECK_OUT"):
        creep_yade_side()
    elif os.environ.get("CROSSCHECK_RVE_IN") and os.environ.get("CROSSCHECK_OUT"):
        rve_yade_side()
    elif os.environ.get("CROSSCHECK_IN") and os.environ.get("CROSSCHECK_OUT"):
        yade_side()
    else:
        sys.exit(main())
