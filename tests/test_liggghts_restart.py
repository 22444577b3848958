"""LIGGGHTS aniso_bond across write_restart/read_restart (issue 4, issue 7 items 2 and 15).

Scene: a bonded, spinning FCC slab (108 atoms, periodic in x and y, every atom with its own
random crystal orientation) and, far above it, a loose pair of atoms (109, 110; both crystals
have a cube axis along the pair, turned differently about it) that approach each other and
come within bond distance only later.

* Deck A: bonds form at step 0 (the slab), 100 steps, write_restart, 100 more steps (the
  uninterrupted reference for the slab; the loose pair never bonds in it).
* Deck U: the same scene, one run of 200 steps with bond_step 150: the uninterrupted reference
  for the loose pair, whose bond forms at step 150 (the two subsystems never interact).
* Deck B: read_restart at step 100, bond_step 150, 100 steps (on 1 and on 2 processes). Bonds
  restored from the file and the bond that forms after the restart must both continue exactly. The new bond's stiffness
  comes from the crystal orientations restored from the restart file (the fix property/atom
  keeps its ID): deck L, the same as B with another fix ID (orientations lost, every atom at the
  fix's default, the identity), must give a clearly different force on the new bond, which
  shows that this test would catch a lost orientation.
* Time step after a restart: the critical step is recomputed from the restored bonds in the
  setup of the run; the restarted deck is refused at 1.5x it and runs at 0.9x it.
"""
import importlib.util
import os
import re
import subprocess

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

R = 0.5e-3
DT = 5e-9
MAT = dict(C11=221e9, C12=145e9, C44=102e9)
DUMP = ('write_dump   all custom {name} id x y z fx fy fz tqx tqy tqz modify format '
        '"%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g" sort id')

HEAD = """atom_style   sphere
atom_modify  map array sort 0 0
newton       off
communicate  single vel yes
units        si
"""
# first decks (A, U): the scene from include files written by crosscheck.write_liggghts_inputs
FRESH = HEAD + """include      scene.in
neighbor     1e-4 bin
neigh_modify delay 0
fix          integr all nve/sphere
timestep     {dt!r}
run          0
include      orient.in
include      disp.in
pair_style   gran model off tangential off cohesion aniso_bond bond_step {bstep}
pair_coeff   * *
"""
RESTARTED = """read_restart r.100
newton       off
communicate  single vel yes
neighbor     1e-4 bin
neigh_modify delay 0
fix {fixid} all property/atom crystalOrientation vector yes yes no 1 0 0 0
fix mat all crystal/material type 1 C11 221e9 C12 145e9 C44 102e9
pair_style   gran model off tangential off cohesion aniso_bond bond_step {bstep}
pair_coeff   * *
fix          integr all nve/sphere
timestep     {dt!r}
run          {steps}
"""


def unit(v):
    return np.asarray(v, float) / np.linalg.norm(v)


def qmul(p, q):
    w1, v1, w2, v2 = p[0], np.asarray(p[1:]), q[0], np.asarray(q[1:])
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def cube_axis_along(n, phi):
    """Orientation (crystal -> global) that puts the crystal's [100] along n, turned by phi
    about n: along a cube axis the longitudinal modulus is C11 (221 GPa), while along n in the
    identity orientation it is C11 + 2 (2 C44 + C12 - C11) sum n_i^2 n_j^2 (295 GPa here)."""
    ex = np.array([1.0, 0, 0])
    ax = np.cross(ex, n)
    th = np.arccos(ex @ n)
    q1 = np.concatenate([[np.cos(th / 2)], np.sin(th / 2) * ax / np.linalg.norm(ax)])
    q2 = np.concatenate([[np.cos(phi / 2)], np.sin(phi / 2) * n])
    return qmul(q2, q1)


def scene():
    """FCC slab (3x3x3 cells, periodic in x, y) + a loose pair 2 mm above it."""
    p = cc.fcc_packing(cells=3, R=R, periodic=True)
    L = p["box"][0][1]
    rng = np.random.default_rng(15)
    n = unit([0.3, -0.4, 0.2])
    # relative speed 2 m/s along n: 1.0012 (2R) apart at step 0 (not bonded at bond_step 0),
    # 0.9997 (2R) at step 150 (within bond_distance_factor 1.001: bonds then)
    vrel = 2.0
    d0 = 2 * R * 1.0012
    c = np.array([0.5 * L, 0.5 * L, L + 2e-3])
    pos = np.vstack([p["pos"], c - 0.5 * d0 * n, c + 0.5 * d0 * n])
    vel = rng.normal(scale=1.0, size=pos.shape)
    vel[-2:] = [0.5 * vrel * n, -0.5 * vrel * n]
    omega = rng.normal(scale=1000.0, size=pos.shape)
    ori = [list(unit(rng.normal(size=4))) for _ in range(len(pos))]  # every atom its own crystal
    ori[-2:] = [list(cube_axis_along(n, 0.3)), list(cube_axis_along(n, 1.1))]  # the loose pair
    q = dict(box=[[0.0, L], [0.0, L], [0.0, L + 4e-3]], periodic=[True, True, False], pos=pos.tolist(),
             radius=[R] * len(pos), ori=ori, density=8400.0, factor=1.001)
    return q, vel, omega


def lmp(deck, d, expect_ok=True, np_=1):
    (d / "deck.in").write_text(deck)
    p = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-np", str(np_), "-in", "deck.in", "-log", "none"], cwd=d,
                       capture_output=True, text=True, errors="replace", timeout=600, stdin=subprocess.DEVNULL)
    if expect_ok:
        assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    return p.returncode, p.stdout


def crit_printed(out):
    return [float(v) for v in re.findall(r"critical time step ([0-9.eE+-]+)", out)]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("restart")
    p, vel, omega = scene()
    cc.write_liggghts_inputs(p, MAT, str(d), vel=vel, omega=omega)
    out = {}
    _, out["A"] = lmp(FRESH.format(dt=DT, bstep=0) + "run 100\nwrite_restart r.100\nrun 100\n" + DUMP.format(name="A.atoms"), d)
    _, out["U"] = lmp(FRESH.format(dt=DT, bstep=150) + "run 200\n" + DUMP.format(name="U.atoms"), d)
    _, out["B"] = lmp(RESTARTED.format(fixid="ori", dt=DT, steps=100, bstep=150) + DUMP.format(name="B.atoms"), d)
    _, out["L"] = lmp(RESTARTED.format(fixid="ori_lost", dt=DT, steps=100, bstep=150) + DUMP.format(name="L.atoms"), d)
    # the restart read by 2 processes (bonds and orientations distributed over them)
    _, out["B2"] = lmp(RESTARTED.format(fixid="ori", dt=DT, steps=100, bstep=150) + DUMP.format(name="B2.atoms"), d, np_=2)
    atoms = {k: np.loadtxt(d / f"{k}.atoms", skiprows=9) for k in ("A", "U", "B", "L", "B2")}
    return dict(d=d, p=p, out=out, atoms=atoms)


def test_bonds_from_the_restart_file_continue_exactly(runs):
    out, at = runs["out"], runs["atoms"]
    nslab = len(cc.bond_list(runs["p"]))  # the loose pair is not within bond distance at step 0
    assert nslab > 500  # FCC, periodic in x and y, free surfaces in z (576)
    assert f"{nslab} bonds formed at step 0" in out["A"]
    a = at["A"][:108]
    fmax, tmax = np.max(np.abs(a[:, 4:7])), np.max(np.abs(a[:, 7:10]))
    assert fmax > 1.0  # the slab is strained by then (forces of order 100 N)
    for k in ("B", "B2"):  # restarted on 1 and on 2 processes
        assert "bonds formed at step 0" not in out[k]  # nothing re-formed from the restart
        assert f"{nslab} bonds at the setup of the run at step 100" in out[k]  # all restored
        b = at[k][:108]
        assert len(at["A"]) == len(at[k]) == 110
        # after the restart the neighbour lists are in another order, so forces are summed in
        # another order: measured (np 1 and np 2) positions 0 (bit-identical), forces 3.3e-16
        # of the largest, torques 1.0e-15 of the largest
        assert np.max(np.abs(a[:, 1:4] - b[:, 1:4])) < 1e-15 * 2 * R, k
        assert np.max(np.abs(a[:, 4:7] - b[:, 4:7])) < 1e-14 * fmax, k
        assert np.max(np.abs(a[:, 7:10] - b[:, 7:10])) < 3e-14 * tmax, k


def test_bond_formed_after_the_restart_equals_uninterrupted_run(runs):
    out, at = runs["out"], runs["atoms"]
    assert "bonds formed at step 150" in out["U"]  # the slab and the pair (the slab is not compared)
    u = at["U"][108:]
    f = np.max(np.abs(u[:, 4:7]))
    assert f > 1.0, u  # the new bond carries a real force (compressed 0.5 um in 50 steps, spinning)
    for k in ("B", "B2"):
        assert "1 bonds formed at step 150" in out[k]  # the loose pair, after the restart
        b = at[k][108:]
        # both runs integrate the pair the same way from the same state: measured 0 (bit-identical)
        assert np.max(np.abs(u[:, 4:7] - b[:, 4:7])) < 1e-14 * f, k
        assert np.max(np.abs(u[:, 7:10] - b[:, 7:10])) < 1e-14 * np.max(np.abs(u[:, 7:10])), k
    # the restored orientations matter: with them lost (deck L, identity) the new bond is
    # stiffer along n (295 instead of 221 GPa) and its force differs by far more than the
    # tolerances above (measured: 24 % of the largest force component)
    lost = at["L"][108:]
    assert "1 bonds formed at step 150" in out["L"]
    assert np.max(np.abs(lost[:, 4:7] - u[:, 4:7])) > 0.1 * f
    # ... while the bonds restored from the file do not depend on it (stored in the history)
    assert np.max(np.abs(at["L"][:108, 4:10] - at["B"][:108, 4:10])) == 0


def test_time_step_is_checked_after_the_restart(runs):
    """Before issue 7 the critical step was only known at bond_step, so after read_restart any
    time step ran. Now it is recomputed from the restored bonds at the setup of the run."""
    d, out = runs["d"], runs["out"]
    crit = crit_printed(out["A"])[0]
    assert 1e-9 < crit < 1e-6
    # the restarted deck prints the bound of the restored bonds: the same as at formation
    # (same bonds, same masses; measured identical to all 17 digits)
    assert abs(crit_printed(out["B"])[0] / crit - 1) < 1e-14
    # the bond formed at step 150 is added to the bound of all bonds (its two atoms have one
    # bond each, the largest row stays the slab's): unchanged. Before issue 7 the bound at a
    # formation covered only the bonds formed then: 3.9x too large (unsafe) here.
    m = re.search(r"1 bonds formed at step 150; critical time step ([0-9.eE+-]+)", out["B"])
    assert abs(float(m.group(1)) / crit - 1) < 1e-14, m.group(0)
    for np_ in (1, 2):  # np 2: the bound is reduced over the processors (MPI_Allreduce MAX)
        rc, o = lmp(RESTARTED.format(fixid="ori", dt=1.5 * crit, steps=10, bstep=150), d, expect_ok=False, np_=np_)
        assert rc != 0 and "exceeds the critical time step" in o, o[-2000:]
        m = re.search(r"time step ([0-9.eE+-]+) exceeds the critical time step ([0-9.eE+-]+)", o)
        assert abs(float(m.group(2)) / crit - 1) < 1e-5  # printed with %g
    # bond_step 0 lies in the past here, but the bonds came from the restart file: no warning
    for np_ in (1, 2):
        rc, o = lmp(RESTARTED.format(fixid="ori", dt=0.9 * crit, steps=10, bstep=0), d, np_=np_)
        assert "exceeds" not in o and "WARNING: aniso_bond" not in o, o[-2000:]
        assert abs(crit_printed(o)[0] / crit - 1) < 1e-14
