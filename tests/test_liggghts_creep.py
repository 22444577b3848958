"""Creep in LIGGGHTS (issue 10, item 5): the time-dependent bond law of crystal_bond/creep.hpp
through fix crystal/material (the law per type) and fix aniso_bond/creep (the creep clock),
against YADE's AnisoBondCreep on the same scenes (scripts/crosscheck.py, creep_*): a single
bond and a small two-grain block under constant load, creep displacement against creep time
cycle by cycle; -np 2 against -np 1 on the block; a restart in the middle of creep; bad input."""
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
    ({"tensileStrength": 340e6}, "together with failure parameters .* not supported in LIGGGHTS yet"),
])
def test_bad_creep_parameters_are_refused(tmp_path, edit, message):
    p, fixed, loads = cc.creep_bond_scene()
    mat = dict(cc.NI600, **dict(cc.CREEP_LAW, **edit))
    with pytest.raises(RuntimeError, match=message):
        cc.run_liggghts(p, mat, str(tmp_path), 1)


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
