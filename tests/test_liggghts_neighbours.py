"""New neighbours in LIGGGHTS (issue 8, item 3): pair_style ... cohesion aniso_bond
neighbour_distance f, the rule of crystal_bond/reform.hpp as YADE's AnisoBondSlip.neighbourDistance
applies it. A particle that re-forms a bond updates its neighbourhood: its bonds beyond the
bonding distance are released, its unbonded pairs within it are bonded (stress-free in shear,
the contact's normal force carried over, Gamma the mean of the particles' bonds).

Scene (scripts/crosscheck.py, neighbours_path): case_reform_neighbours' material (tau0 60 MPa,
linear hardening, reformDistance 0.02, bonds detected within 1.05 (r_a + r_b) of positions
perturbed by 2 % of R) on the two-grain 108-atom cluster, moved along a prescribed path (40 %
compression along z with lateral expansion, shear 0.2, the shear's spin, a drift across the
processor boundary) in 800 steps; bonds compared every 25 steps. LIGGGHTS cannot shear a
periodic cell with bonds (docs/liggghts.md, "Limits"), and a prescribed path lets both engines
see the same positions, so bonds, releases and new bonds compare one to one. A second path
(neighbour_distance 1.0, 300 steps) bonds only touching pairs: new bonds form on contacts.

Measured 2026-12-15 (shared machine), asserted below with the margins given there:
  * 150 bonds released, 72 new bonds, 10401 re-formings; the bonded pairs follow the pairs
    within the bonding distance (counted from the positions alone): at most 3 bonds beyond it
    and 7 pairs within it unbonded at any checkpoint, against 78 at the end without the rule;
  * YADE and LIGGGHTS: the same bonds at all 32 checkpoints, the same cumulative counts of new
    bonds, releases and re-formings at each, per-bond force 1.8e-13, d_p 1.6e-13, Gamma 1.4e-14;
  * np 2 and np 1: bit-identical (0.0) at every checkpoint, energies 1.5e-14;
  * write_restart at step 400 and a fresh np 2 process: bit-identical to the end;
  * the same scene with the atom ids reversed (every pair's a and b swap): the same bonds,
    forces 2.5e-14, d_p 2.9e-14, Gamma 7.1e-15;
  * energy balance (stored + dissipated against the work on the moving atoms): at most
    5.5e-7 of the work past the first 20 steps, -1.1e-8 at the end, both engines the same to
    9e-15; the contact path 5.6e-6 (YADE the same).
"""
import importlib.util
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

HALF = 400  # write_restart step
needs_yade = pytest.mark.skipif(not cc.yade_available(), reason="YADE with our plugin is not built (build/yade-launcher.txt)")


@pytest.fixture(scope="module")
def main(tmp_path_factory):
    d = tmp_path_factory.mktemp("neighbours")
    return cc.neighbours_liggghts(str(d / "np1"), 1, restart_at=HALF)


def totals(run):
    """(released, new, re-formings) summed over the runs of a LIGGGHTS deck."""
    nb, rf = run["counts"]
    return sum(r for r, _ in nb), sum(n for _, n in nb), sum(rf)


def cumulative(run):
    """{checkpoint: [new, released, re-formed]} since the start (YADE's counters)."""
    nb, rf = run["counts"]
    out, c = {}, np.zeros(3, int)
    for k, step in enumerate(sorted(run["checkpoints"])):
        c += (nb[k][1], nb[k][0], rf[k])
        out[step] = c.tolist()
    return out


def test_the_bonds_follow_the_neighbourhood(main, tmp_path):
    released, new, reformed = totals(main)
    assert (released, new) == (150, 72) and reformed > 10000  # measured 150, 72, 10401
    p, vel, omega, steps, dt = main["path"]
    x0, R = np.asarray(p["pos"]), p["radius"][0]
    I, J = np.triu_indices(len(x0), 1)
    worst = 0
    for c, bonds in main["checkpoints"].items():
        x = x0 + c * dt * vel
        near = np.linalg.norm(x[I] - x[J], axis=1) <= cc.NEIGH_DET * 2 * R
        geo = set(zip((I[near] + 1).tolist(), (J[near] + 1).tolist()))
        worst = max(worst, len(set(bonds) - geo), len(geo - set(bonds)))
    # measured at most 7 (pairs that came within the distance since their particles' last
    # re-forming); without the rule the network keeps its 450 first bonds (378 pairs near at the end)
    assert worst <= 10, worst
    off = cc.neighbours_liggghts(str(tmp_path / "off"), 1, neighbour=0, energy=False)
    assert totals(off)[:2] == (0, 0) and len(off["checkpoints"][steps]) == len(p["bonds"])
    assert len(geo ^ set(off["checkpoints"][steps])) > 70


@needs_yade
def test_yade_and_liggghts_release_and_form_the_same_bonds(main, tmp_path):
    Y = cc.neighbours_yade(str(tmp_path / "yade"))
    assert cumulative(main) == {c: list(v) for c, v in Y["counts"].items() if c in main["checkpoints"]}
    err, only, reforms = cc.compare_neighbour_checkpoints(main["checkpoints"], Y["checkpoints"])
    assert only == 0 and reforms == 0
    # measured force 1.8e-13, d_p 1.6e-13, Gamma 1.4e-14 (round-off of the two engines' orders
    # of summation, the same along the whole path); bars 10x (cc.NEIGH_TOL)
    T = cc.NEIGH_TOL
    assert err["force"] < T["yade_force"] and err["dp"] < T["yade_dp"] and err["gamma"] < T["yade_gamma"], err
    # energy: each term along the path, and the balance (the same bookkeeping, energy.hpp)
    scale = max(np.max(np.abs(v)) for v in main["energy"]["E"].values())
    for n in cc.ENERGY_NAMES:
        y = dict(zip(Y["energy"]["step"], Y["energy"]["E"][n]))
        L = main["energy"]["E"][n]
        diff = max(abs(L[k] - y[s]) for k, s in enumerate(main["energy"]["step"]))
        assert diff < T["yade_energy"] * scale, (n, diff / scale)  # measured 1.1e-14 (slipDissip) or less
    sL, gL, _, _ = cc.energy_balance(main["energy"], main["path"][4])
    sY, gY, _, _ = cc.energy_balance(Y["energy"], main["path"][4])
    late = sL > 20
    # measured at most 5.46e-7 of the work (past the first 20 steps, where the work is small),
    # -1.1e-8 at the end, in both engines; YADE's periodic shear (tests/test_yade_reform.py):
    # 8.2e-7 at gamma 0.6. It is the O(increment^2) of the prescribed path's steps.
    assert np.max(np.abs(gL[late])) < T["balance"] and abs(gL[-1]) < T["balance_end"]
    yg = dict(zip(sY, gY))
    assert max(abs(g - yg[s]) for s, g in zip(sL, gL)) < T["balance_yade"]  # measured 9.4e-15 (all steps)


@needs_yade
def test_new_bonds_on_touching_contacts_in_both_engines(tmp_path):
    # neighbour_distance 1.0: only touching pairs are bonded, so every new bond takes over a
    # contact (its normal force carried over, its shear released), and the contacts slide
    path = cc.neighbours_path(steps=300, compression=0.15, shear=0.075)
    L = cc.neighbours_liggghts(str(tmp_path / "lig"), 1, path=path, neighbour=1.0)
    Y = cc.neighbours_yade(str(tmp_path / "yade"), path=path, neighbour=1.0)
    assert totals(L)[:2] == (273, 117)  # measured: 273 released, 117 new, 2514 re-formings
    assert L["energy"]["E"]["frictionDissip"][-1] > 1e-3 and np.max(L["energy"]["E"]["contactElastic"]) > 0
    assert cumulative(L) == {c: list(v) for c, v in Y["counts"].items() if c in L["checkpoints"]}
    err, only, reforms = cc.compare_neighbour_checkpoints(L["checkpoints"], Y["checkpoints"])
    assert only == 0 and reforms == 0
    T = cc.NEIGH_TOL  # measured 1.7e-13, 1.1e-13, 1.9e-14
    assert err["force"] < T["yade_force"] and err["dp"] < T["yade_dp"] and err["gamma"] < T["yade_gamma"], err
    s, gap, _, _ = cc.energy_balance(L["energy"], path[4])
    assert np.max(np.abs(gap[s > 20])) < 1e-5  # measured 5.6e-6 (contacts switch on between steps)


def test_np2_equals_np1_and_no_bond_is_lost(main, tmp_path):
    B = cc.neighbours_liggghts(str(tmp_path / "np2"), 2)
    assert B["counts"] == main["counts"]
    err, only, reforms = cc.compare_neighbour_checkpoints(main["checkpoints"], B["checkpoints"])
    # measured 0.0: every processor that holds a pair takes the same decision from the same inputs
    assert only == 0 and reforms == 0 and max(err.values()) < cc.NEIGH_TOL["np"], err
    scale = max(np.max(np.abs(v)) for v in main["energy"]["E"].values())
    diff = max(np.max(np.abs(main["energy"]["E"][n] - B["energy"]["E"][n])) for n in cc.ENERGY_NAMES)
    assert diff < cc.NEIGH_TOL["np_energy"] * scale  # measured 1.5e-14 (the compute sums over processors)
    # the path moves atoms across the processor boundary (the domain is cut at the middle of x)
    p, vel, omega, steps, dt = main["path"]
    x0 = np.asarray(p["pos"])[:, 0]
    mid = 0.5 * sum(p["box"][0])
    assert np.sum((x0 < mid) != (x0 + steps * dt * vel[:, 0] < mid)) > 10


def test_restart_continues_exactly(main, tmp_path):
    B = cc.neighbours_continue(main, str(tmp_path), nproc=2, restart_at=HALF)
    A = {c: v for c, v in main["checkpoints"].items() if c > HALF}
    assert set(B["checkpoints"]) == set(A)
    err, only, reforms = cc.compare_neighbour_checkpoints(A, B["checkpoints"])
    assert only == 0 and reforms == 0 and max(err.values()) < cc.NEIGH_TOL["np"], err  # measured 0.0
    k = len(main["counts"][0]) - len(B["counts"][0])
    assert B["counts"][0] == main["counts"][0][k:] and B["counts"][1] == main["counts"][1][k:]
    assert totals(B)[1] == 72  # every new bond of the path forms after the restart


def test_reversed_ids_give_the_same_bonds(main, tmp_path):
    # issue 8's swap test with re-forming and new neighbours: reverse the atom ids, so the
    # lower-tag atom a of every pair becomes b
    path, back = cc.reversed_path(main["path"])
    B = cc.neighbours_liggghts(str(tmp_path / "rev"), 1, path=path, energy=False)
    err, only, reforms = cc.compare_neighbour_checkpoints(main["checkpoints"], back(B["checkpoints"]))
    assert only == 0 and reforms == 0 and totals(B) == totals(main)
    T = cc.NEIGH_TOL  # measured 2.5e-14, 2.9e-14, 7.1e-15
    assert err["force"] < T["swap_force"] and err["dp"] < T["swap_dp"] and err["gamma"] < T["swap_gamma"], err


@pytest.mark.parametrize("opt, mat, message", [
    ("neighbour_distance nan", cc.NEIGH_MAT, "neighbourDistance must be finite"),
    ("neighbour_distance -1", dict(cc.NEIGH_MAT, reformDistance=0.0), "neighbour_distance needs re-forming bonds"),
    ("neighbour_distance 1.7", cc.NEIGH_MAT, "must be below contact_distance_factor"),
])
def test_bad_input_is_refused(tmp_path, opt, mat, message):
    p, vel, omega, steps, dt = cc.neighbours_path()
    bondopts = f"bond_distance_factor {cc.NEIGH_DET} contact_distance_factor {cc.NEIGH_CDF} volume_factor {cc.SLIP_VF!r} {opt}"
    with pytest.raises(RuntimeError) as e:
        cc.run_liggghts(p, mat, str(tmp_path), 1, bondopts=bondopts)
    assert message in str(e.value)
