"""Energy balance with creep in YADE: AnisoBondCreep books its dissipation as "creepDissip",
dd . (f_n + f_n+1) / 2 per creep step (docs/theory.md "Energy"; the same rule as LIGGGHTS' fix
aniso_bond/creep, whose twin of this scene is test_liggghts_creep.py
test_energy_closes_with_creep_and_breakage). tests/yade/case_creep_energy.py: a free 32-sphere
block stretched by an initial velocity field, bonds breaking in tension, the creep clock every
step (so every break comes in the step after a creep step)."""
import pytest


@pytest.mark.parametrize("rate, bar", [(20000.0, 1e-6), (10000.0, 2e-4)])
def test_energy_closes_with_creep_and_breakage(yade, rate, bar):
    # Measured 2026-12-15 (-j1 and -j2 identical): rate 20000 1/s, 72 breaks, creep 1.7 % of the
    # dissipated energy, worst residual 1.12e-7 of it; rate 10000 1/s, 57 breaks, creep 30 %,
    # friction 0.8 % (broken faces touch and slide): 2.67e-5, the leapfrog's error where contacts
    # switch on between steps. LIGGGHTS on the same scene: 1.1e-7 and 2.7e-5, the same breaks.
    # Without creepDissip the residual is the whole creep share (1.7e-2, 0.30): the test can fail.
    r = yade("tests/yade/case_creep_energy.py", args=(f"rate={rate}",))
    assert r["creep_cycles"] == r["steps"] + 1 and r["breaks"] > 40, r
    share = r["creep"] / r["D"]
    assert share > 0.01, share
    assert "creepDissip" in r["energy_names"]
    assert r["max_abs_residual"] < bar, r["max_abs_residual"]
    assert r["max_abs_residual_without_creep"] > 0.5 * share, r  # the creep term is needed
