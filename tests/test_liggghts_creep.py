"""Creep in LIGGGHTS (issue 10, item 5): the time-dependent bond law of crystal_bond/creep.hpp
through fix crystal/material (the law per type) and fix aniso_bond/creep (the creep clock),
against YADE's AnisoBondCreep on the same scenes (scripts/crosscheck.py, creep_*): a single
bond and a small two-grain block under constant load, creep displacement against creep time
cycle by cycle; -np 2 against -np 1 on the block; a restart in the middle of creep; bad input.
Creep with failure (issue 10 item 5): the block with a tensile strength that creep brings bonds
to (crosscheck.py creep_fail_*): YADE vs LIGGGHTS up to the first break and the same bonds
breaking at the same creep step, -np 2 vs -np 1, a restart with broken bonds, and the energy
balance with creepDissip (f_creep[8]) of a free block that creeps and breaks."""
import importlib.util
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

CYCLES = 30


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("creep")
    rc, out, rows = cc.creep_main(str(d), yade=cc.yade_available(), cycles=CYCLES)
    return dict(rc=rc, out=out, by={r["name"]: r for r in rows}, dir=d)


def test_creep_happens_and_decelerates(runs):
    # the clock took its steps, the loaded atoms crept, and the creep rate fell (primary creep:
    # hardening outpaces recovery early on), in both scenes
    for name in ("bond", "block"):
        c = np.array([r[1:] for r in runs["out"][name]["L1"]["curve"] if r[2] > 0])
        assert len(c) == CYCLES and np.array_equal(c[:, 1], np.arange(1, CYCLES + 1)), c
        t, u = c[:, 0], c[:, 2] - c[0, 2]
        assert u[-1] > 0 and np.all(np.diff(u) > 0), u
        rate = np.diff(u) / np.diff(t)
        assert np.all(rate > 0) and rate[-1] < 0.8 * rate[0], rate  # measured 0.63 (bond), 0.06 (block)
        bonds = runs["out"][name]["L1"]["bonds"]
        assert all(v["gamma"] > 0 and v["s"] >= cc.CREEP_LAW["s0"] for v in bonds.values())
        # the dashpots moved too, and d_p is the sum of creep slip and dashpot displacement
        for v in bonds.values():
            assert np.linalg.norm(v["viscousDisp"]) > 0
            assert np.allclose(v["dp"], v["creepDisp"] + v["viscousDisp"], rtol=0, atol=1e-12 * np.linalg.norm(v["dp"]))


def _yade(runs):
    if not cc.yade_available():
        pytest.skip("YADE not built (no build/yade-launcher.txt)")
    return runs["by"]


@pytest.mark.parametrize("name", ["bond", "block"])
def test_yade_and_liggghts_creep_alike(runs, name):
    # measured: the single bond bit-identical (0.0), the block 4.8e-12 on the creep
    # displacement (tolerance in crosscheck.CREEP_TOL; the issue asks 1e-8)
    by = _yade(runs)
    for k in ("creep displacement YADE vs LIGGGHTS", "creep time YADE vs LIGGGHTS", "per-bond d_p YADE vs LIGGGHTS",
              "mean creep slip YADE vs LIGGGHTS"):
        r = by[f"{name}: {k}"]
        assert r["value"] <= cc.CREEP_TOL["yade"], r
    assert by[f"{name}: same bonds YADE / LIGGGHTS"]["value"] == 0


def test_np2_equals_np1_on_the_block(runs):
    by = runs["by"]
    r = by["block: creep displacement np2 vs np1"]
    assert r["value"] <= cc.CREEP_TOL["np"] and int(r["extra"].split()[0]) > 0, r  # bonds cross the processor boundary
    for k in ("creep time", "per-bond dp", "per-bond creepDisp", "per-bond viscousDisp", "per-bond s", "per-bond gamma"):
        assert by[f"block: {k} np2 vs np1"]["value"] <= cc.CREEP_TOL["np"], by[f"block: {k} np2 vs np1"]
    assert by["block: bonds lost np1/np2"]["value"] == 0


def test_restart_in_the_middle_of_creep_continues(tmp_path):
    scene = cc.creep_block_scene()
    a, b = cc.creep_restart(str(tmp_path), scene, 1, cycles=12, restart_at=6)
    ca = [r for r in a["curve"] if r[2] > 6]
    cb = [r for r in b["curve"] if r[2] > 6]
    assert [r[2] for r in ca] == [r[2] for r in cb] == list(range(7, 13)), (ca, cb)
    d = cc.creep_curve_diff([r for r in a["curve"] if r[2] > 0], [r for r in a["curve"] if r[2] > 0][:6] + cb)
    # the continuation is not bit for bit (LIGGGHTS sums forces in neighbour-list order, which
    # a restart changes): measured displacement 3.8e-12, d_p 3.0e-15, viscousDisp 3.6e-11
    tol = cc.CREEP_TOL["restart"]
    assert d["time"] <= tol and d["disp"] <= tol, d
    e, o1, o2 = cc.creep_bond_diff(a["bonds"], b["bonds"], ("dp", "creepDisp", "viscousDisp", "s", "gamma"))
    assert o1 == o2 == 0 and max(e.values()) <= tol, e


@pytest.mark.parametrize("edit, message", [
    ({"T": 0.0}, "temperature T must be finite and > 0 K"),
    ({"Q": -1.0}, "activation energy Q must be finite and >= 0"),
    ({"gamma0Dot": -1e-10}, "rate constant gamma0Dot must be finite and >= 0"),
    ({"gamma0Dot": 0.0, "tauN": 0.0, "tauS": 0.0}, "do nothing"),
    ({"tau0": 100e6, "tensileStrength": 340e6, "reformDistance": 0.004}, "re-forming bonds .reformDistance > 0. together with creep is not supported in LIGGGHTS yet"),
])
def test_bad_creep_parameters_are_refused(tmp_path, edit, message):
    p, fixed, loads = cc.creep_bond_scene()
    mat = dict(cc.NI600, **dict(cc.CREEP_LAW, **edit))
    with pytest.raises(RuntimeError, match=message):  # (the clock checks re-forming at its init)
        cc.run_liggghts(p, mat, str(tmp_path), 1, extra=["fix creep all aniso_bond/creep"])


@pytest.mark.parametrize("creep", [False, True])
def test_history_size_with_and_without_creep(tmp_path, creep):
    # a scene without creep parameters keeps its 33 history values per bond (flag, step, the
    # Force block); one with creep stores Force, Slip and Creep: 2 + 31 + 19 + 8 = 60. Column
    # 9 + n of compute pair/gran/local exists, 9 + n + 1 does not.
    p, fixed, loads = cc.creep_bond_scene()
    mat = dict(cc.NI600, **(cc.CREEP_LAW if creep else {}))
    n = 60 if creep else 33
    assert cc.creep_history_layout()["_size"] == 60 and cc.history_layout(slip=False)["_size"] == 33
    cc.run_liggghts(p, mat, str(tmp_path / "ok"), 1, extra=[f"write_dump all local probe.dump c_bonds[{9 + n}]"])
    with pytest.raises(RuntimeError, match="out-of-range|out of range"):
        cc.run_liggghts(p, mat, str(tmp_path / "bad"), 1, extra=[f"write_dump all local probe.dump c_bonds[{9 + n + 1}]"])


# ----------------------------------------------------------------------------- creep with failure
# The block under its constant load with the creep law AND a tensile strength (crosscheck.py
# CREEP_FAIL_MAT, 120 MPa, friction 0.4) that creep brings bonds to: YADE vs LIGGGHTS, -np 2 vs
# -np 1, a restart after the first breaks, and the energy balance of a free block that creeps
# and breaks (docs/liggghts.md, "Creep with failure").

@pytest.fixture(scope="module")
def fail_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("creepfail")
    rc, out, rows = cc.creep_fail_main(str(d), yade=cc.yade_available())
    return dict(rc=rc, out=out, by={r["name"]: r for r in rows})


def _breaks(run, scene):
    return cc.creep_breaks(run["intact"], [tuple(b) for b in scene[0]["bonds"]])


def test_creep_breaks_bonds_and_the_broken_ones_stop_creeping(fail_runs):
    out = fail_runs["out"]
    L1, scene = out["L1"], out["scene"]
    br = _breaks(L1, scene)
    # creep, not the loading, brings the bonds to their strength: none broke at the first creep
    # steps; a cascade follows (measured: the first 2 at creep step 23, 24 of 108 by step 28)
    assert min(br.values()) >= 15 and len(br) >= 10, br
    assert max(br.values()) < cc.CREEP_FAIL_CYCLES - 3, br  # the block then holds: no break in the last creep steps
    intact = {k: v for k, v in L1["bonds"].items() if v["flag"] == 1}
    broken = {k: v for k, v in L1["bonds"].items() if v["flag"] != 1}
    assert set(broken) == set(br) and all(v["mode"] == 1 for v in broken.values())  # tension
    # the creep fix counts the intact bonds only: f_creep[7] of the last step would be len(intact);
    # a broken bond's creep state is frozen at its break while the intact ones go on creeping
    g_broken = max(v["gamma"] for v in broken.values())
    assert np.median([v["gamma"] for v in intact.values()]) > g_broken, (g_broken,)


def test_yade_and_liggghts_creep_and_break_alike(fail_runs):
    by = _yade(fail_runs)
    tol = cc.CREEP_FAIL_TOL["yade"]  # measured values beside it (the bar is 1e-8)
    pre = by["creep+failure: creep displacement YADE vs LIGGGHTS to 1st break"]
    assert pre["value"] <= tol and int(pre["extra"].split()[0]) >= 15, pre  # measured 8.7e-13 over 23 creep steps
    assert by["creep+failure: creep time YADE vs LIGGGHTS to 1st break"]["value"] <= tol
    # the same bonds break at the same creep step in both engines
    assert by["creep+failure: bonds broken at a different creep step YADE / LIGGGHTS"]["value"] == 0
    assert by["creep+failure: same intact bonds YADE / LIGGGHTS"]["value"] == 0
    whole = by["creep+failure: creep displacement YADE vs LIGGGHTS, whole run"]
    assert whole["value"] <= tol, whole  # measured 4.3e-14 over the whole run, breaks included
    assert by["creep+failure: creep time YADE vs LIGGGHTS, whole run"]["value"] <= tol
    assert by["creep+failure: per-bond d_p of the intact bonds YADE vs LIGGGHTS"]["value"] <= tol


def test_np2_equals_np1_with_breakage(fail_runs):
    by, NP_BAR = fail_runs["by"], cc.CREEP_FAIL_TOL["np"]  # measured 6.5e-14 .. 6.0e-12 (crosscheck.py)
    r = by["creep+failure: creep displacement np2 vs np1"]
    assert r["value"] <= NP_BAR and int(r["extra"].split()[0]) > 0, r
    assert int(r["extra"].split(",")[1].split()[0]) > 0, r  # bonds across the processors broke
    for k in ("creep time", "per-bond dp", "per-bond creepDisp", "per-bond viscousDisp", "per-bond s", "per-bond gamma",
              "per-bond force of the intact bonds"):
        assert by[f"creep+failure: {k} np2 vs np1"]["value"] <= NP_BAR, by[f"creep+failure: {k} np2 vs np1"]
    assert by["creep+failure: bonds broken at a different creep step np2 / np1"]["value"] == 0
    assert by["creep+failure: bonds lost, duplicated or in another state np1/np2"]["value"] == 0
    # both history copies of the broken cross-processor bonds broke at the same step: else the
    # forces on their two atoms would differ from np 1 at O(1)
    assert by["creep+failure: per-atom force np2 vs np1"]["value"] <= NP_BAR, by["creep+failure: per-atom force np2 vs np1"]


def test_restart_with_broken_bonds_continues(tmp_path):
    scene = cc.creep_fail_scene()
    n, at = 30, 25  # breaks at creep steps 23-28: 5 before the restart, 19 after
    a, b = cc.creep_restart(str(tmp_path), scene, 1, cycles=n, restart_at=at, clock=cc.CREEP_FAIL_CLOCK, mat_extra=cc.CREEP_FAIL_MAT)
    allb = [tuple(x) for x in scene[0]["bonds"]]
    ba = cc.creep_breaks(a["intact"], allb)
    assert sum(1 for j in ba.values() if j <= at) > 0 and sum(1 for j in ba.values() if j > at) > 0, ba  # breaks before and after
    ca = [r for r in a["curve"] if r[2] > 0]
    cb = [r for r in b["curve"] if r[2] > at]
    assert [r[2] for r in cb] == list(range(at + 1, n + 1)), cb
    d = cc.creep_curve_diff(ca, ca[:at] + cb)
    tol = cc.CREEP_FAIL_TOL["restart"]
    # not bit for bit (the restart rebuilds the neighbour lists, which changes the force
    # summation order): measured displacement 6.0e-14, time 1.9e-16
    assert d["time"] <= tol and d["disp"] <= tol, d
    assert {k: v["flag"] == 1 for k, v in a["bonds"].items()} == {k: v["flag"] == 1 for k, v in b["bonds"].items()}
    e, o1, o2 = cc.creep_bond_diff(a["bonds"], b["bonds"], ("dp", "creepDisp", "viscousDisp", "s", "gamma"))
    assert o1 == o2 == 0 and max(e.values()) <= tol, e  # measured d_p 3.3e-15, viscousDisp 3.2e-13


@pytest.mark.parametrize("rate, bar", [(20000.0, 1e-6), (10000.0, 2e-4)])
def test_energy_closes_with_creep_and_breakage(tmp_path, rate, bar):
    # A free block stretched by an initial velocity field: the tension wave breaks bonds within
    # 15 steps, the creep clock steps every step (so every break comes in the step after a creep
    # step: the case where the fix books only dd . f_n / 2), compute aniso_bond/energy.
    # stored + time-centred kinetic + dissipated + creepDissip (f_creep[8]) is conserved.
    # Measured 2026-12-15: rate 20000 1/s, 72 breaks, creep 1.7 % of the dissipated energy:
    # worst residual 1.1e-7 of it; rate 10000 1/s, 57 breaks, creep 30 %, friction 0.8 % (broken
    # faces touch and slide): 2.7e-5, the leapfrog's error where contacts switch on between
    # steps (as in test_liggghts_energy; it falls with dt). Without creepDissip the residual is
    # the whole creep share (1.7e-2 and 0.30): the test can fail.
    r = cc.creep_energy_free(str(tmp_path), rate=rate)
    e = r["energy"]
    intact, seen, broke, reformed = r["counts"]
    assert broke > 40 and e[-1, 15] == 3000, (r["counts"], e[-1, 15])  # breaks, a creep step every step
    res, D = cc.creep_energy_residual(e)
    share = e[-1, 14] / D
    assert share > 0.01, share  # creep dissipated a real part
    worst = float(np.max(np.abs(res))) / D
    assert worst < bar, worst
    assert float(np.max(np.abs(res - (e[:, 14] - e[0, 14])))) / D > 0.5 * share  # the creep term is needed


@pytest.fixture(scope="module")
def slip_fail_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("creepslipfail")
    rc, out, rows = cc.creep_fail_main(str(d), yade=cc.yade_available(), mat_extra=cc.CREEP_SLIP_FAIL_MAT, label="creep+slip+failure",
                                       tag="slipfail")
    return dict(rc=rc, out=out, by={r["name"]: r for r in rows})


def test_creep_with_slip_and_breakage_in_both_engines(slip_fail_runs):
    # issue 10 item 5 with rate-independent slip (tau0 40 MPa, linear hardening) as well: the
    # creep slip and the Schmid slip both move d_p; bonds slip, creep and break
    out, by = slip_fail_runs["out"], slip_fail_runs["by"]
    bonds = out["L1"]["bonds"]
    assert sum(v["slipGamma"] > 0 for v in bonds.values()) > 80, "slip is active"  # measured: 101 of 108 within 12 creep steps
    br = _breaks(out["L1"], out["scene"])
    assert len(br) >= 10 and min(br.values()) > 1, br  # measured 26, at creep steps 4-17
    # every check of the cross-check within its tolerance (measured: YADE vs LIGGGHTS 5.7e-13
    # to the first break, 2.1e-14 whole run, d_p 1.2e-12; np2 vs np1 at most 7.2e-12), the same
    # bonds broken at the same creep step in YADE, -np 1 and -np 2, none lost
    names = [n for n in by if "YADE" not in n] if not cc.yade_available() else list(by)
    assert len(names) >= 18 if cc.yade_available() else len(names) >= 10
    for n in names:
        assert by[n]["value"] <= by[n]["tol"], by[n]


def test_creep_energy_np2_equals_np1(tmp_path):
    # each bond's creep dissipation is booked once, by the owner of its lower-tag atom, also for
    # the bonds across the processors and those that break: measured 1.2e-14 of the largest
    # energy at any step (creepDissip 3.9e-14 of its total), the same counts
    a, b = (cc.creep_energy_free(str(tmp_path / f"np{n}"), n) for n in (1, 2))
    assert a["counts"] == b["counts"] and a["counts"][2] > 40, (a["counts"], b["counts"])
    ea, eb = a["energy"], b["energy"]
    assert ea.shape == eb.shape
    diff = float(np.max(np.abs(ea[:, 1:15] - eb[:, 1:15])) / np.max(np.abs(ea[:, 1:15])))
    assert diff < 1e-12, diff
