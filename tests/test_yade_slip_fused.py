"""The fused slip step (AnisoBondSlip.fused, issue 8 "Speed"; docs/theory.md "In the engines:
the order of a step").

Fused, the slip step of step n (return mapping, hardening, re-forming) runs in the law's force
pass of step n+1, on each bond just before its force, with the particles' stresses and the
bodies' orientations (and positions, for re-forming) of step n kept by the engine. It is the
same function on the same inputs, so every step's forces must be bit for bit those of the
default order. tests/yade/case_slip_fused.py runs both orders on two copies of one scene in one
process (108 spheres, 432 bonds... slip with linear hardening and re-forming, sheared by the
cell, O.trackEnergy) in blocks of 2-11 steps and writes the largest differences after every block.
"""
import numpy as np
import pytest

from conftest import run_yade

STATE = ("pos", "vel", "angVel", "pairs", "force", "moment", "plasticDisp", "slipGamma", "tauC", "reformCount", "counters", "energy")
SLIP = ("plasticDisp", "slipGamma", "tauC", "reformCount")


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run_yade("tests/yade/case_slip_fused.py", tmp_path_factory.mktemp("fused1"), args=("steps=300",))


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
