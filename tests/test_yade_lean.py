"""The lean bond path (AnisoBondLoop, issue 11 item 2) gives the InteractionLoop path's results:
the same run with and without the engine, serial and with 2 OpenMP threads, elastic and with
slip, failure (bonds breaking, broken pairs as contacts) and re-forming; O.save / O.load with
the lean path continues bit for bit; a wrong engine order is refused
(tests/yade/case_lean.py; docs/usage.md "Lean bond path", docs/performance.md)."""
import pytest

# Measured 2026-12-15 (serial and -j2): TOL_MEASURED. The lean path sums each body's forces in
# another order (bonds sorted by ids instead of the interaction container's), so the paths
# differ by round-off only; the issue's bound is 1e-12 (relative).
TOL = 1e-12


def _check_same_run(r):
    for name in ("elastic", "plastic"):
        c = r[name]
        assert c["same_pairs"], (name, c)  # same interactions, same bonded/broken/failure mode
        assert c["ref"] == {k: v for k, v in c["lean"].items() if k != "lean_bond_count"}, (name, c)
        assert c["lean"]["lean_bond_count"] > 500, (name, c)  # the engine computed the bonds
        assert c["max_disp_over_R"] > 1e-3, c  # the bodies really moved
        for k in ("pos", "vel", "angvel", "force", "torque", "bond_force", "bond_moment"):
            assert c[k] < TOL, (name, k, c)
        assert c["ori"] < TOL, (name, c)
    p = r["plastic"]
    # the plastic scene exercises every branch: slip, breakage (with contacts after it), re-forming
    assert p["ref"]["slipping"] > 100 and p["ref"]["broken"] > 5 and p["ref"]["contacts"] > 0 and p["ref"]["reformed"] > 0, p
    assert p["plastic_disp"] < TOL and p["gamma"] < TOL and p["reform_counts_equal"], p


def test_lean_path_equals_the_interaction_loop_serial_and_save_load(yade):
    r = yade("tests/yade/case_lean.py")
    _check_same_run(r)
    for name, c in r["save_load"].items():
        assert c["bodies"] == 0.0 and c["bonds"] == 0.0 and c["lean_after_load"], (name, c)
    assert "must come before the InteractionLoop" in r["wrong_order"], r["wrong_order"]


def test_lean_path_equals_the_interaction_loop_two_threads(yade):
    r = yade("tests/yade/case_lean.py", args=["--no-save-load"], threads=2)
    assert r["threads"] == 2
    _check_same_run(r)
