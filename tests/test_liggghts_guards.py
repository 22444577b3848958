"""LIGGGHTS aniso_bond: refusals and warnings of issue 7 (items 3, 5-8).

* the critical time step follows a change of the masses made with 'set' after the bonds
  formed (it is recomputed at the setup of every run): stale before issue 7;
* a bonded atom with zero radius/mass or a NaN mass stops with a clear error (before: an
  infinite or NaN frequency bound, silently, or nothing at all after formation);
* a periodic box shorter than twice the neighbour cutoff is refused (a pair could be bonded
  twice through its image);
* a run that ends at or after bond_step with no bond in the system warns; a bond_step that is
  not a whole number is refused;
* fix crystal/material and the pair settings refuse values that are not finite numbers.
"""
import importlib.util
import math
import os
import re
import subprocess

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

MAT = dict(C11=221e9, C12=145e9, C44=102e9)
ENV = {"CRYSTAL_DEM_NO_BUILD": "1"}
HEAD = """atom_style   sphere
atom_modify  map array sort 0 0
newton       off
communicate  single vel yes
units        si
include      scene.in
neighbor     1e-4 bin
neigh_modify delay 0
fix          integr all nve/sphere
timestep     {dt!r}
run          0
include      orient.in
"""
PAIR = "pair_style   gran model off tangential off cohesion aniso_bond {opts}\npair_coeff   * *\n"
NO_BOND_WARNING = "no bond exists"


def lmp(tmp_path, p, body, dt=1e-9, opts="bond_step 0", mat=MAT, pre=""):
    """Write the scene of packing p (crosscheck include files) and run HEAD + pre + PAIR + body.
    Returns (returncode, stdout)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    cc.write_liggghts_inputs(p, mat, str(tmp_path))
    deck = HEAD.format(dt=dt) + pre + PAIR.format(opts=opts) + body
    (tmp_path / "deck.in").write_text(deck)
    pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-in", "deck.in", "-log", "none"], cwd=tmp_path,
                        capture_output=True, text=True, errors="replace", timeout=600, stdin=subprocess.DEVNULL,
                        env=dict(os.environ, **ENV))
    return pr.returncode, pr.stdout + pr.stderr


def crit(out):
    return [float(v) for v in re.findall(r"critical time step ([0-9.eE+-]+) \(", out)]


def pair():
    """Two touching spheres (one bond), no periodicity."""
    R = 0.5e-3
    return dict(box=[[-5 * R, 5 * R]] * 3, periodic=[False] * 3, pos=[[0, 0, 0], [2 * R, 0, 0]], radius=[R, R],
                ori=[[1, 0, 0, 0], [0.9238795325112867, 0, 0, 0.3826834323650898]], density=8400.0, factor=1.001)


def test_time_step_bound_follows_a_mass_change(tmp_path):
    """After the bonds formed, 'set density' makes every atom 10x lighter or heavier. The
    bound scales as sqrt(m) (omega^2 ~ 1/m, exactly: every Gershgorin row is ~ 1/m), is
    recomputed at the next run, and the old time step is refused when it became too large."""
    p = cc.fcc_packing(cells=3, periodic=True)
    rc, out = lmp(tmp_path / "probe", p, "run 0\n")
    assert rc == 0, out[-2000:]
    c0 = crit(out)[0]
    dt = 0.9 * c0
    rc, out = lmp(tmp_path / "heavy", p, "run 0\nset group all density 84000\nrun 5\n", dt=dt)
    assert rc == 0, out[-2000:]
    c = crit(out)
    assert len(c) == 2  # printed at formation (setup of run 0) and at the setup of run 5
    # measured: sqrt(10) to 2e-16
    assert abs(c[-1] / c0 / math.sqrt(10) - 1) < 1e-13, (c, c0)
    rc, out = lmp(tmp_path / "light", p, "run 0\nset group all density 840\nrun 5\n", dt=dt)
    assert rc != 0 and "exceeds the critical time step" in out, out[-2000:]
    m = re.search(r"time step ([0-9.eE+-]+) exceeds the critical time step ([0-9.eE+-]+)", out)
    assert abs(float(m.group(2)) / (c0 / math.sqrt(10)) - 1) < 1e-5  # printed with %g


# atom 2 is held (not integrated): fix nve/sphere itself refuses radius 0 for the atoms it moves
HELD = "unfix integr\ngroup one id 1\nfix integr one nve/sphere\n"


@pytest.mark.parametrize("change, opts, what", [
    # radius 0 (set diameter also sets the mass from the density: 0); with a large
    # contact_distance_factor the pair stays in the neighbour list and the bound sees it
    (HELD + "set atom 2 diameter 0", "contact_distance_factor 3", r"bond 1-2: atom 2 has mass 0 and radius 0"),
    # the same with the default factor: the pair (1 mm apart) leaves the neighbour list
    # (0.5 mm * 1.2 + skin) and the lost bond is reported
    (HELD + "set atom 2 diameter 0", "", r"1 of the 1 bonds are no longer seen at step 0"),
    # NaN through an atom-style variable (set refuses a mass <= 0, but not NaN)
    ("variable m atom exp(1000)-exp(1000)\nset atom 2 mass v_m", "", r"bond 1-2: atom 2 has mass -?nan and radius 0.0005"),
])
def test_bonded_atom_without_a_valid_mass_or_radius_is_refused(tmp_path, change, opts, what):
    """A zero or NaN mass/radius makes the frequency bound infinite or NaN (and the particle's
    motion meaningless). Changed after formation, it is caught at the setup of the next run;
    before issue 7 nothing was checked after formation."""
    rc, out = lmp(tmp_path, pair(), f"run 0\n{change}\nrun 1\n", opts="bond_step 0 " + opts)
    assert rc != 0, out[-2000:]
    assert re.search(what, out), out[-2000:]
    if "mass" in what:
        assert "needs a finite mass > 0 and radius > 0" in out


def test_periodic_box_shorter_than_twice_the_cutoff_is_refused(tmp_path):
    """FCC 2x2x2 cells (box 2.83 mm): with contact_distance_factor 1.5 the neighbour cutoff is
    1.5 * 1 mm + 0.1 mm skin = 1.6 mm > box / 2; every second neighbour (a0 = 1.41 mm away)
    then is in the neighbour list twice, once through the periodic image."""
    p = cc.fcc_packing(cells=2, periodic=True)
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, MAT, str(tmp_path / "short"), 1, extra_env=ENV,
                        bondopts="bond_distance_factor 1.001 contact_distance_factor 1.5")
    msg = str(e.value)
    L, cut = 2 * 2 * math.sqrt(2) * 0.5e-3, 1.5 * 1e-3 + 1e-4
    assert f"periodic box is {L:g} long in x, shorter than twice the neighbour cutoff 2 * {cut:g}" in msg, msg[-2000:]
    # contact_distance_factor 1.2: cutoff 1.3 mm, 2.6 mm < 2.83 mm: accepted, all bonds form
    out = cc.run_liggghts(p, MAT, str(tmp_path / "ok"), 1, extra_env=ENV,
                          bondopts="bond_distance_factor 1.001 contact_distance_factor 1.2")
    assert set(out["formed"]) == {tuple(b) for b in p["bonds"]}


def test_bond_step_that_is_never_reached_warns(tmp_path):
    p = pair()
    # the pair style comes after step 10 with bond_step 5: step 5 is in the past, nothing forms
    rc, out = lmp(tmp_path / "past", p, "run 10\n", opts="bond_step 5", pre="run 10\n")
    assert rc == 0, out[-2000:]
    assert ("WARNING: aniso_bond: the run ended at step 20, at or after bond_step 5, and " + NO_BOND_WARNING) in out, out[-2000:]
    assert "bonds formed" not in out
    # no pair within bond distance at bond_step (the pair 1 % apart, factor 1.001): warns too
    far = dict(p, pos=[[0, 0, 0], [1.01e-3, 0, 0]])
    rc, out = lmp(tmp_path / "far", far, "run 10\n", opts="bond_step 3")
    assert rc == 0 and "the run ended at step 10, at or after bond_step 3" in out, out[-2000:]
    # bond_step after the end of the first run: no warning then (bonds may form in a later
    # run), and none after the second run, in which they formed
    rc, out = lmp(tmp_path / "later", p, "run 10\nrun 10\n", opts="bond_step 15")
    assert rc == 0 and NO_BOND_WARNING not in out and "1 bonds formed at step 15" in out, out[-2000:]
    # bonds formed at bond_step: no warning
    rc, out = lmp(tmp_path / "ok", p, "run 10\n", opts="bond_step 0")
    assert rc == 0 and NO_BOND_WARNING not in out and "1 bonds formed at step 0" in out, out[-2000:]


def test_bond_step_must_be_a_whole_number(tmp_path):
    rc, out = lmp(tmp_path, pair(), "run 10\n", opts="bond_step 2.5")
    assert rc != 0 and "bond_step must be a whole number >= 0" in out, out[-2000:]


# NaN was already refused before issue 7 (crystal_bond::validate: isfinite for C and the
# aspects, !(f >= 0) for the factors); an infinite bending/twisting factor was accepted and
# gave an infinite bond moment and frequency bound. The fix now refuses any non-finite value.
@pytest.mark.parametrize("key, value", [("bending_factor", "inf"), ("twisting_factor", "inf")])
def test_fix_crystal_material_refuses_non_finite_values(tmp_path, key, value):
    rc, out = lmp(tmp_path, pair(), "run 0\n", mat=dict(MAT, formulation="emergent", **{key: value}))
    assert rc != 0 and f"fix crystal/material: value of {key} is not a finite number: '{value}'" in out, out[-2000:]


# (bond_distance_factor inf was already refused: it is not < contact_distance_factor)
@pytest.mark.parametrize("key", ["radius_factor", "contact_distance_factor"])
def test_pair_settings_refuse_non_finite_values(tmp_path, key):
    rc, out = lmp(tmp_path, pair(), "run 0\n", opts=f"bond_step 0 {key} inf")
    assert rc != 0 and key in out and "must be" in out, out[-2000:]
