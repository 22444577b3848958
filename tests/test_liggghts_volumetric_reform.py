"""The volumetric term with re-forming and new neighbours in LIGGGHTS (issue 8, "the same law in
both engines"): fix aniso_bond/volumetric keeps each site's own references (partner tag and
periodic shift -> l0, per atom, migrating with it and written to restart files), keeps them across
re-formings, re-bases them at a change of the neighbour set through crystal_bond::
updateVolumetricReference and books the energy the change moves (crystal_bond::volumetricSwapEnergy)
as reformDissip, as YADE's AnisoBondVolumetric does.

Scenes (scripts/crosscheck.py, VR_PATHS; `scripts/crosscheck.py --volumetric-reform`): the 108-atom
two-grain cluster of neighbours_path (slip, re-forming past 0.02 of the bond radius), lambdaV 100 GPa,
moved at prescribed velocities: a stretch of 1 % along z, then
  * 'reform' (no new neighbours): 10 % compression with lateral expansion and a shear of 0.2, affine;
  * 'neighbours' (neighbour_distance -1): 40 % compression with shear 0.2 and a random non-affine
    part, so that bonds are released and formed and the sites change.
Measured 2026-12-15 (shared machine; the runs are deterministic), asserted near them with the bars of
scripts/crosscheck.py VR_TOL (about 10x; docs/liggghts.md "With re-forming and new neighbours"):
  * reform: 4116 re-formings, 0 site changes; the term's energy against its closed form 2.9e-12;
    balance 7.2e-7 of the work;
  * neighbours: 150 released, 72 new, 9861 re-formings, 442 site changes, 0.0544 J booked;
    balance 2.6e-6 of the work, 8.5e-4 without the booking;
  * np 2 vs np 1: bonds bit-identical, per-atom forces 2.8e-16 (the sums' order), energies 1.5e-14;
  * restart at step 300, continued on np 2: bonds bit-identical, per-atom forces 2.3e-16, the term's
    energy 1.4e-15 (204 site changes after it); the same continuation with a fix of another ID (no
    saved references: sites from the re-formed bonds' arms) is off by 0.30 in per-atom force;
  * YADE vs LIGGGHTS: per-bond force 2.0e-13 / 4.8e-14, d_p 2.2e-13 / 7.5e-14, per-atom force
    (bonds + term) 1.2e-13 / 8.1e-14, every energy 2.0e-14 / 4.2e-15 of the largest, the same site
    changes at every step, booked energy 2.8e-14 J apart, balances 1.0e-14 apart.
"""
import importlib.util
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

HALF = 300  # write_restart step of the 'neighbours' run
needs_yade = pytest.mark.skipif(not cc.yade_available(), reason="YADE with our plugin is not built (build/yade-launcher.txt)")
T = cc.VR_TOL


@pytest.fixture(scope="module")
def reform(tmp_path_factory):
    return cc.volreform_liggghts(str(tmp_path_factory.mktemp("vr_reform")), "reform", 1)


@pytest.fixture(scope="module")
def neighbours(tmp_path_factory):
    return cc.volreform_liggghts(str(tmp_path_factory.mktemp("vr_nb")), "neighbours", 1, restart_at=HALF)


def totals(run):
    nb, rf = run["counts"]
    return sum(r for r, _ in nb), sum(n for _, n in nb), sum(rf)


def test_re_forming_keeps_the_sites(reform):
    released, new, reformed = totals(reform)
    assert (released, new) == (0, 0) and reformed == 4116, totals(reform)  # measured 4116
    # no site changes: every re-forming keeps its pair
    assert reform["energy"]["changes"][-1] == 0 and reform["energy"]["swap"][-1] == 0
    # on the affine path every site's F is the path's gradient, whatever re-forms: the term's
    # energy in closed form (a site rebuilt from the re-formed bonds' arms would lose it)
    s, Ea = cc.volreform_affine_energy(reform)
    Ev = reform["energy"]["E"]["volumetricElastic"]
    # the term is loaded while bonds re-form: 0.247 J at step 250 (0.378 J at the end of the stretch),
    # by when 1847 re-formings have happened (the compression brings J back to 1.002 at the end)
    k = list(s).index(250)
    assert Ev[k] > 0.5 * np.max(Ea) and sum(reform["counts"][1][:10]) > 1000, (Ev[k], reform["counts"][1][:10])
    assert np.max(np.abs(Ev - Ea)) / np.max(Ea) < T["affine_energy"]
    # work = stored + dissipated, the term included
    _, gap, W = cc.volreform_balance(reform)
    assert np.max(np.abs(gap)) < T["balance"], np.max(np.abs(gap))


def test_new_neighbours_re_base_the_sites_and_the_balance_closes(neighbours):
    released, new, reformed = totals(neighbours)
    assert (released, new) == (150, 72) and reformed == 9861, totals(neighbours)  # measured
    e = neighbours["energy"]
    assert e["changes"][-1] == 442 and abs(e["swap"][-1] - 0.05444) < 1e-4, (e["changes"][-1], e["swap"][-1])  # measured 442, 0.054442 J
    _, gap, W = cc.volreform_balance(neighbours)
    _, gap_unbooked, _ = cc.volreform_balance(neighbours, booked=False)
    assert np.max(np.abs(gap)) < T["balance"], np.max(np.abs(gap))
    # the booking is what closes it
    assert np.max(np.abs(gap_unbooked)) > T["unbooked"] * np.max(np.abs(gap)), (np.max(np.abs(gap_unbooked)), np.max(np.abs(gap)))


def test_np2_equals_np1(neighbours, tmp_path):
    # to step HALF on -np 2 (238 of the 442 site changes; test_restart_continues_exactly runs the
    # rest of the path on -np 2)
    B = cc.volreform_liggghts(str(tmp_path / "np2"), "neighbours", 2, stop=HALF)
    A = {c: v for c, v in neighbours["checkpoints"].items() if c <= HALF}
    assert set(B["checkpoints"]) == set(A)
    err, only, reforms = cc.compare_volreform(A, B["checkpoints"])
    n = len(B["counts"][1])
    assert only == 0 and reforms == 0 and B["counts"][1] == neighbours["counts"][1][:n]
    assert B["counts"][0] == neighbours["counts"][0][:len(B["counts"][0])]
    assert B["energy"]["changes"][-1] > 200  # measured 238
    assert max(err.values()) < T["np"], err
    assert max(cc.volreform_energy_diff(B, neighbours).values()) < T["np_energy"]
    # the drift moves atoms across the processor boundary (the domain is cut at the middle of x)
    path = neighbours["path"]
    x0, x1 = np.asarray(path["p"]["pos"])[:, 0], cc.volreform_positions(path, HALF)[:, 0]
    mid = 0.5 * sum(path["p"]["box"][0])
    assert np.sum((x0 < mid) != (x1 < mid)) > 10


def test_restart_continues_exactly(neighbours, tmp_path):
    C = cc.volreform_continue(neighbours, str(tmp_path), nproc=2, restart_at=HALF)
    A = {c: v for c, v in neighbours["checkpoints"].items() if c > HALF}
    assert set(C["checkpoints"]) == set(A)
    err, only, reforms = cc.compare_volreform(A, C["checkpoints"])
    assert only == 0 and reforms == 0 and max(err.values()) < T["np"], err
    ev = dict(zip(neighbours["energy"]["step"], neighbours["energy"]["E"]["volumetricElastic"]))
    cv = C["energy"]["E"]["volumetricElastic"]
    assert max(abs(v - ev[s]) for s, v in zip(C["energy"]["step"], cv)) < T["np_energy"] * max(ev.values())
    # the sites change after the restart too (their references came from the file)
    assert C["energy"]["changes"][-1] > 100
    # the check can fail: the same continuation with a fix of another ID gets no saved references
    # (its sites start from the re-formed bonds' arms): measured 0.30 in per-atom force
    D = cc.volreform_continue(neighbours, str(tmp_path), nproc=1, restart_at=HALF, fix="fresh")
    err, _, _ = cc.compare_volreform(A, D["checkpoints"])
    assert err["atom"] > 0.03, err


@needs_yade
@pytest.mark.parametrize("case", ["reform", "neighbours"])
def test_yade_and_liggghts_agree(case, reform, neighbours, tmp_path):
    L = reform if case == "reform" else neighbours
    Y = cc.volreform_yade(str(tmp_path / "yade"), case)
    err, only, reforms = cc.compare_volreform(L["checkpoints"], Y["checkpoints"])
    assert only == 0 and reforms == 0
    assert err["force"] < T["yade_force"] and err["dp"] < T["yade_dp"] and err["atom"] < T["yade_atom"], err
    ed = cc.volreform_energy_diff(L, Y)
    assert max(ed.values()) < T["yade_energy"], ed
    ys = dict(zip(Y["energy"]["step"], Y["energy"]["changes"]))
    assert all(ys[s] == c for s, c in zip(L["energy"]["step"], L["energy"]["changes"]) if s in ys)
    sL, gL, _ = cc.volreform_balance(L)
    sY, gY, _ = cc.volreform_balance(Y)
    yg = dict(zip(sY, gY))
    assert max(abs(g - yg[s]) for s, g in zip(sL, gL) if s in yg) < T["balance_yade"]
