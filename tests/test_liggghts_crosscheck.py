"""LIGGGHTS aniso_bond on a bonded FCC packing (issue 4): np 1 vs np 2 with bonds across the
processor boundary, statically and with migration through processors and the periodic box;
YADE vs LIGGGHTS on the same packing and displacement field when YADE is built."""
import importlib.util
import json
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    d = tmp_path_factory.mktemp("crosscheck")
    rc = cc.main(["--cells", "3", "--steps", "300", "--workdir", str(d), "--json", str(d / "r.json")])
    r = json.loads((d / "r.json").read_text())
    r["rc"] = rc
    r["by"] = {row["name"]: row for row in r["rows"]}
    return r


def row(r, prefix):
    return next(v for k, v in r["by"].items() if k.startswith(prefix))


# Tolerances: scripts/crosscheck.py TOL (one table, 10-50x above the measured values written
# there and repeated here).
TOL = cc.TOL


def test_bonds_form_on_the_packing_bond_list(result):
    assert result["atoms"] == 108 and result["bonds"] == 648  # FCC: 12 neighbours per atom
    assert row(result, "bonds formed == packing bond list (np1)")["value"] == 0
    assert row(result, "bonds formed == packing bond list (np2)")["value"] == 0


def test_np1_equals_np2_static(result):
    r = row(result, "static: bonds across the processor boundary")
    assert r["value"] == 0 and int(r["extra"].split()[0]) > 100, r  # 144 of 648 bonds cross
    assert row(result, "static: per-bond force np1 vs np2")["value"] <= TOL["static_bond_np"]  # measured 0 (bit-identical)
    assert row(result, "static: per-atom force+torque")["value"] <= TOL["static_atom_np"]  # measured 1.3e-16
    assert row(result, "static: bonds lost")["value"] == 0


def test_np1_equals_np2_after_migration(result):
    assert row(result, "dynamic (")["value"] <= TOL["dynamic_bond_np"]  # measured 1.1e-11 (300 steps)
    assert row(result, "dynamic: bonds lost")["value"] == 0
    assert row(result, "dynamic: positions")["value"] <= TOL["dynamic_pos_np"]  # measured 2.6e-15
    # the run really rotated the particles (the rotation integration was exercised)
    assert row(result, "dynamic: largest |D - I|")["value"] > 1e-7


def test_yade_agrees(result):
    if not cc.yade_available():
        pytest.skip("YADE not built (no build/yade-launcher.txt)")
    assert row(result, "YADE vs LIGGGHTS: same bond set")["value"] == 0
    assert row(result, "YADE vs LIGGGHTS: per-bond force")["value"] <= TOL["yade_bond"]  # measured 2.08e-10
    assert row(result, "YADE vs LIGGGHTS: per-atom torque")["value"] <= TOL["yade_torque"]  # measured 7.84e-11
    # 200 free steps from random velocities and spins: both engines integrate positions and
    # particle rotations, the bond forces still agree (measured 2.4e-11)
    assert row(result, "YADE vs LIGGGHTS: per-bond force after 200 free steps")["value"] <= TOL["yade_dynamic"]


def test_slip_np1_equals_np2(result):
    """Issue 8: a two-grain cluster on a prescribed path past yield (crosscheck.slip_path), np 1
    against np 2: per-bond force, plastic displacement and accumulated slip bit-identical
    (measured 0.0; the issue asks for 1e-10), every bond slipped, none lost, 60 of the 450
    bonds across the processor boundary."""
    assert row(result, "slip: bonds that slipped")["value"] == 0
    r = row(result, "slip: bonds across the processor boundary")
    assert r["value"] == 0 and int(r["extra"].split()[0]) > 50, r
    assert row(result, "slip: bonds lost np1/np2")["value"] == 0
    for k in ("force", "dp", "gamma"):
        assert row(result, f"slip: per-bond {k} np1 vs np2")["value"] <= TOL["slip_np"]


def test_slip_yade_agrees(result):
    """The same path in YADE (AnisoBondSlip) and LIGGGHTS (aniso_bond with tau0): per-bond
    force, d_p and Gamma measured 1.2e-13, 1.5e-13, 4.0e-14 (the issue asks for 1e-9); a one-step
    offset of the slip sequence gives 1e-2."""
    if not cc.yade_available():
        pytest.skip("YADE not built (no build/yade-launcher.txt)")
    assert row(result, "slip: YADE vs LIGGGHTS same bond set")["value"] == 0
    for k in ("force", "dp", "gamma"):
        assert row(result, f"slip: YADE vs LIGGGHTS per-bond {k}")["value"] <= TOL["slip_yade"]


def test_exit_code_reflects_tolerances(result):
    assert result["rc"] == (0 if result["ok"] else 1)
    assert result["ok"], [r for r in result["rows"] if r["result"] == "FAIL"]


def test_fail_np1_equals_np2(result):
    """Issue 8, MPI: slip AND breakage on one prescribed path (crosscheck.fail_path: 450 bonds,
    tension, bending and twisting breaks, drift across the processor boundary), np 1 against
    np 2: the same bonds intact and broken with the same modes, none lost or duplicated, the
    printed counts equal, per-bond force, d_p, Gamma, psi_p and accumulated plastic rotation
    within 1e-10 (the issue's figure; measured 0.0, bit-identical)."""
    for name in ("fail: bonds broke in tension and in bending or twisting", "fail: intact bonds that slipped",
                 "fail: intact + broken == formed", "fail: printed counts np1 == np2", "fail: atoms that changed processor",
                 "fail: bond state (intact/broken, mode, re-formings) np1 vs np2", "fail: bonds re-formed"):
        assert row(result, name)["value"] == 0, row(result, name)
    for k in ("force", "dp", "gamma", "prot", "pracc"):
        assert row(result, f"fail: per-bond {k} np1 vs np2")["value"] <= TOL["fail_np"]


def test_fail_yade_agrees(result):
    """The same slip + breakage path in YADE (AnisoBondSlip, Law2 with strengths) and LIGGGHTS:
    the same bonds break, in the same modes; per-bond state within 1e-9 (the issue's figure)."""
    if not cc.yade_available():
        pytest.skip("YADE not built (no build/yade-launcher.txt)")
    assert row(result, "fail: YADE vs LIGGGHTS same bonds")["value"] == 0, row(result, "fail: YADE vs LIGGGHTS same bonds")
    for k in ("force", "dp", "gamma", "prot", "pracc"):
        assert row(result, f"fail: YADE vs LIGGGHTS per-bond {k}")["value"] <= TOL["fail_yade"]


def test_free_tension_to_failure_np1_equals_np2(result):
    """Issue 8, MPI, free dynamics: the cluster pulls itself apart (crosscheck.fail_dynamic_path:
    53 of 450 bonds break, slip, plastic bending, broken faces in contact), np 1 against np 2:
    same counts and states, none lost, per-bond state within 1e-10 (measured 1.2e-11)."""
    assert row(result, "fail dynamic (free particles")["value"] == 0, row(result, "fail dynamic (free particles")
    assert row(result, "fail dynamic: bond state")["value"] == 0, row(result, "fail dynamic: bond state")
    assert row(result, "fail dynamic: per-bond force, d_p")["value"] <= TOL["fail_dyn_np"]
    assert row(result, "fail dynamic: positions")["value"] <= TOL["dynamic_pos_np"]
