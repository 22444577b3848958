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


# ----------------------------------------------------------------------------- creep with re-forming
# The block under its constant load with creep, rate-independent slip and re-forming
# (crosscheck.py CREEP_REFORM_MAT, reformDistance 0.004 bond radii): a bond whose d_p - d_p0
# passes the distance re-forms at the current geometry, carrying its force, inheriting s and
# Gamma; its creepDisp and viscousDisp restart at zero (docs/theory.md "Creep with re-forming").

# Bars from the measured values (2026-12-15, deterministic runs; docs/liggghts.md "Creep with
# re-forming"): np2 vs np1 at most 1.7e-12 (d_p), restart at most 9.0e-13: asserted 10x above,
# which covers another compiler's round-off; YADE vs LIGGGHTS see docs/validation.md.
REFORM_MIN = 40  # re-formings during the run (measured 54)
REFORM_BAR = {"yade": 1e-10, "np": 2e-11, "restart": 1e-11}
BEND_MIN_BREAKS = 15  # measured 24 (15 bending, 9 twisting) at creep steps 19-21
BEND_BAR = {"yade": 1e-9}


@pytest.fixture(scope="module")
def reform_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("creepreform")
    rc, out, rows = cc.creep_reform_main(str(d), yade=cc.yade_available(), restart_at=cc.CREEP_REFORM_CYCLES // 2)
    return dict(rc=rc, out=out, by={r["name"]: r for r in rows})


def test_creep_reforms_bonds_and_keeps_their_creep_state(reform_runs):
    out = reform_runs["out"]
    L1 = out["L1"]
    last = L1["reforms"][max(L1["reforms"])]
    first = min(j for j, d in L1["reforms"].items() if j > 0 and sum(d.values()) > 0)
    # creep moves d_p past the re-forming distance while the load is constant: re-formings go on
    # creep step after creep step, not only while the load settles
    per_step = [sum(L1["reforms"][j].values()) - sum(L1["reforms"][j - 1].values()) for j in range(first + 1, max(L1["reforms"]) + 1)]
    assert sum(last.values()) >= REFORM_MIN and sum(1 for n in per_step if n > 0) >= len(per_step) // 2, (sum(last.values()), per_step)
    R = cc.creep_block_scene()[0]["radius"][0]  # the bond radius (radius_factor 1, equal spheres)
    lim = cc.CREEP_REFORM_MAT["reformDistance"] * R
    for k, v in L1["bonds"].items():
        # the creep and dashpot parts restart at each re-forming, so they stay within about one
        # re-forming distance (plus the last steps' increments), while Gamma and s run on
        assert np.linalg.norm(v["creepDisp"] + v["viscousDisp"]) < 2 * lim, (k, v)
        assert v["gamma"] > 0 and v["s"] >= cc.CREEP_LAW["s0"]
    reformed = [v["gamma"] for k, v in L1["bonds"].items() if last.get(k, 0) > 0]
    never = [v["gamma"] for k, v in L1["bonds"].items() if last.get(k, 0) == 0]
    # the accumulated creep slip is inherited: re-formed bonds carry at least the slip that took
    # them past the distance (no reset to zero)
    assert np.median(reformed) > 0.5 * np.median(never), (np.median(reformed), np.median(never))


def test_yade_and_liggghts_creep_and_reform_alike(reform_runs):
    by = _yade(reform_runs)
    for name in ("creep displacement YADE vs LIGGGHTS", "creep time YADE vs LIGGGHTS", "per-bond d_p YADE vs LIGGGHTS"):
        r = by[f"creep+reform: {name}"]
        assert r["value"] <= REFORM_BAR["yade"], r
    assert by["creep+reform: (bond, creep step) re-forming counts differing YADE / LIGGGHTS"]["value"] == 0


def test_np2_equals_np1_with_reforming(reform_runs):
    by = reform_runs["by"]
    r = by["creep+reform: creep displacement np2 vs np1"]
    assert r["value"] <= REFORM_BAR["np"] and int(r["extra"].split(",")[1].split()[0]) > 0, r  # re-formings across the processors
    for k in ("creep time", "per-bond dp", "per-bond creepDisp", "per-bond viscousDisp", "per-bond s", "per-bond gamma", "per-bond slipGamma"):
        assert by[f"creep+reform: {k} np2 vs np1"]["value"] <= REFORM_BAR["np"], by[f"creep+reform: {k} np2 vs np1"]
    assert by["creep+reform: (bond, creep step) re-forming counts differing np2 / np1"]["value"] == 0
    assert by["creep+reform: bonds lost np1/np2"]["value"] == 0


def test_restart_of_creep_with_slip_and_reforming(reform_runs):
    # goal 3 (creep with slip, restarted) on the re-forming scene: the pair's slip state (the
    # Love-Weber stresses in fix property/atom aniso_bond_stress, d_p, Gamma), the creep state
    # and the re-forming state all come back from the file
    by = reform_runs["by"]
    for k in ("restart creep displacement", "restart creep time", "restart per-bond state (largest)"):
        assert by[f"creep+reform: {k}"]["value"] <= REFORM_BAR["restart"], by[f"creep+reform: {k}"]
    r = by["creep+reform: restart re-forming counts differing"]
    assert r["value"] == 0 and int(r["extra"].split()[0]) > 0, r  # bonds re-formed after the restart


# ----------------------------------------------------------------------------- creep to the bending and twisting limits
# The block loaded sideways (crosscheck.py creep_bend_scene, CREEP_BEND_MAT): creep lets the
# particles rotate further at constant load until bonds reach their bending or twisting
# strength (plastic rotation, moment capped) and break at the rotation limit.

@pytest.fixture(scope="module")
def bend_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("creepbend")
    rc, out, rows = cc.creep_bend_main(str(d), yade=cc.yade_available())
    return dict(rc=rc, out=out, by={r["name"]: r for r in rows})


def test_creep_drives_bonds_to_their_bending_and_twisting_limits(bend_runs):
    out = bend_runs["out"]
    L1, scene = out["L1"], out["scene"]
    br = _breaks(L1, scene)
    assert len(br) >= BEND_MIN_BREAKS and min(br.values()) > 1, br  # creep, not the load itself, breaks them
    broken = {k: v for k, v in L1["bonds"].items() if v["flag"] != 1}
    assert set(broken) == set(br) and all(v["mode"] in (2, 3) for v in broken.values()), broken  # bending or twisting only
    lim = cc.CREEP_BEND_MAT["rotationLimit"]
    # a broken bond passed its rotation limit; an intact one has not (within one step's increment)
    assert all(v["pracc"] > lim for v in broken.values())
    assert all(v["pracc"] <= lim for v in L1["bonds"].values() if v["flag"] == 1)
    # an intact bond that yielded carries at most its yield moments: bending sigma_b pi R^3/4,
    # twisting tau_t pi R^3/2 (R the bond radius): the return mapping caps them exactly
    R = scene[0]["radius"][0]
    Mb, Mt = cc.CREEP_BEND_MAT["bendingStrength"] * np.pi * R ** 3 / 4, cc.CREEP_BEND_MAT["twistingStrength"] * np.pi * R ** 3 / 2
    at_cap = 0
    L = cc.creep_history_layout(True)
    for k, v in L1["bonds"].items():
        if v["flag"] != 1:
            continue
        m = v["moment"]
        ax = np.asarray(scene[0]["pos"][k[1] - 1]) - np.asarray(scene[0]["pos"][k[0] - 1])
        ax = ax / np.linalg.norm(ax)  # (the formation axis: the rotations here are ~1e-4 rad)
        tw = abs(m.dot(ax))
        bd = np.linalg.norm(m - m.dot(ax) * ax)
        assert bd <= Mb * (1 + 1e-3) and tw <= Mt * (1 + 1e-3), (k, bd / Mb, tw / Mt)
        at_cap += v["pracc"] > 0
    assert at_cap > 0


def test_yade_and_liggghts_creep_to_the_moment_limits_alike(bend_runs):
    by = _yade(bend_runs)
    for k, r in by.items():
        if "YADE" in k:
            assert r["value"] <= r["tol"], r
    assert by["creep+bending: bonds broken at a different creep step YADE / LIGGGHTS"]["value"] == 0
    assert by["creep+bending: bonds broken in a different mode YADE / LIGGGHTS"]["value"] == 0
    assert by["creep+bending: per-bond moment of the intact bonds YADE vs LIGGGHTS"]["value"] <= BEND_BAR["yade"]


def test_np2_equals_np1_to_the_moment_limits(bend_runs):
    by = bend_runs["by"]
    for k, r in by.items():
        if "np2" in k:
            assert r["value"] <= r["tol"], r
    assert by["creep+bending: bonds lost or in another state np1/np2"]["value"] == 0


def test_energy_closes_with_creep_and_plastic_bending_and_twisting(tmp_path):
    # The free block of test_energy_closes_with_creep_and_breakage, started with particle spins
    # growing along z (crosscheck.creep_energy_free spin: the layers twist and bend against each
    # other) instead of a stretch, CREEP_BEND_MAT's moment strengths, a creep step every step.
    # Measured 2026-12-15: the bonds turn plastic in bending (2.3 % of the dissipated energy) and
    # twisting (3.7 %), creep dissipates 94 %; stored + time-centred kinetic + dissipated +
    # creepDissip constant to 1.9e-7 of the dissipated energy (deterministic run). Without
    # creepDissip the residual would be the creep share: the test can fail.
    r = cc.creep_energy_free(str(tmp_path), rate=0.0, spin=4e6, mat_extra=cc.CREEP_BEND_MAT, max_strain=1e-7)
    e = r["energy"]
    res, D = cc.creep_energy_residual(e)
    bend, twist, creep = e[-1, 5] / D, e[-1, 6] / D, e[-1, 14] / D
    assert bend > 0.01 and twist > 0.01 and creep > 0.5, (bend, twist, creep)
    worst = float(np.max(np.abs(res))) / D
    assert worst < 1e-6, worst
    assert float(np.max(np.abs(res - (e[:, 14] - e[0, 14])))) / D > 0.5 * creep  # the creep term is needed
