"""The fused slip step (AnisoBondSlip.fused, issue 8 "Speed"; docs/theory.md "In the engines:
the order of a step").

Fused, the slip step of step n (return mapping, hardening, re-forming) runs in the law's force
pass of step n+1, on each bond just before its force, with the particles' stresses and the
bodies' orientations (and positions, for re-forming) of step n kept by the engine. It is the
same function on the same inputs, so every step's forces must be bit for bit those of the
default order. tests/yade/case_slip_fused.py runs both orders on two copies of one scene in one
process (108 spheres, 647 bonds, slip with linear hardening and re-forming, sheared by the cell,
O.trackEnergy) in blocks of 2-11 steps and writes the largest differences after every block.
Measured 2026-12-15 (-j1, two runs): every quantity equal (0.0) after every block but the
reformDissip tally, which the two orders sum over the re-forming bonds in different orders
(the engine's bond order, the law's interaction order): at most 8.4e-16 of it (bar 1e-14).
-j2 (from one saved state, 45 steps, 24 re-formings): the two orders 3.3e-12 apart at most
(angular velocities; forces 2.2e-12), a second default copy 1.1e-12 from the first: YADE's
guided schedule varies each thread's force sums and this undamped crystal amplifies the
round-off ~1e7-fold in 40 steps; bar 1e-10 (a race would show O(1)), counts exactly equal.
Runtime 20 s (4 tests, 2026-12-15 15:12, load 5).
"""
import numpy as np
import pytest

from conftest import run_yade

STATE = ("pos", "vel", "angVel", "pairs", "force", "moment", "plasticDisp", "slipGamma", "tauC", "reformCount", "counters", "energy")
COUNTS = ("pairs", "reformCount", "counters")
SLIP = ("plasticDisp", "slipGamma", "tauC", "reformCount")


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run_yade("tests/yade/case_slip_fused.py", tmp_path_factory.mktemp("fused1"), args=("steps=200",))


def test_fused_forces_are_bit_for_bit_those_of_the_default_order(serial):
    r = serial
    # the scene is what the mode is for: slip on most bonds, hardening, re-forming
    assert r["reformed"] > 50, r["reformed"]
    assert r["slipGamma_max"] > 1e-3, r["slipGamma_max"]
    assert "reformDissip" in r["energy_keys"] and "slipDissip" in r["energy_keys"]
    # every block but its last step deferred: blocks of 2, 3, 5, 7, 11 -> 1, 2, 4, 6, 10 of them
    n = len(r["blocks"])
    assert r["deferred"] == sum((1, 2, 4, 6, 10)[k % 5] for k in range(n)), (r["deferred"], n)
    for b in r["blocks"]:
        for k in STATE:
            assert b["diff"][k] == 0.0, (b["steps"], k, b["diff"][k])
        assert b["diff"]["reformDissip"] < 1e-14, (b["steps"], b["diff"]["reformDissip"])


@pytest.mark.parametrize("how", ["flush", "save"])
def test_state_between_steps_lags_one_step_until_flushed(serial, how):
    r = serial[how]
    assert r["deferred"] > 10, r
    d = r["stale_vs_step_before"]
    # paused inside O.run: the slip state is that of the step before (the last slip step waits
    # for the next force pass) ...
    for k in ("plasticDisp", "slipGamma", "tauC"):
        assert d[k] == 0.0, (k, d)
        assert r["stale_vs_same_step"][k] > 0, (k, r["stale_vs_same_step"])
    # ... the forces are this step's; flush() (or O.save) brings the slip state to this step
    assert r["stale_vs_same_step"]["force"] == 0.0
    for k in STATE:
        assert r["flushed_vs_same_step"][k] == 0.0, (k, r["flushed_vs_same_step"])
        assert r["after"][k] == 0.0, (k, r["after"])
    assert r["flushed_vs_same_step"]["reformDissip"] < 1e-14


def test_fused_with_two_threads_agrees_to_round_off(tmp_path):
    r = run_yade("tests/yade/case_slip_fused.py", tmp_path, args=("steps=40", "j2"), threads=2)
    assert r["reformed_in_blocks"] > 5, r["reformed_in_blocks"]  # re-forming inside the parallel law pass
    assert r["deferred"] > 20, r["deferred"]
    for b in r["blocks"]:
        for k in STATE + ("reformDissip",):
            if k in COUNTS:
                assert b["diff"][k] == 0.0, (b["steps"], k, b["diff"][k])
            else:
                assert b["diff"][k] < 1e-10, (b["steps"], k, b["diff"][k], b["noise"][k])


@pytest.mark.parametrize("env,fused", [(None, True), ("0", False)])
def test_fused_is_the_default_and_the_environment_can_turn_it_off(tmp_path, monkeypatch, env, fused):
    """AnisoBondSlip() as a user writes it runs the fused order (the default since 2026-12-15):
    in O.run(20) every step but the last is deferred to the next force pass (19), and nothing
    with CRYSTAL_DEM_SLIP_FUSED=0 in the environment (the default order everywhere). The scene
    slips (most bonds), so the order matters there."""
    if env is None:
        monkeypatch.delenv("CRYSTAL_DEM_SLIP_FUSED", raising=False)
    else:
        monkeypatch.setenv("CRYSTAL_DEM_SLIP_FUSED", env)
    r = run_yade("tests/yade/case_slip_fused_default.py", tmp_path)
    assert r["fused"] is fused
    assert r["deferred"] == (19 if fused else 0), r
    assert r["slipped"] > r["bonds"] // 2, r
