"""Re-forming of slipped bonds in YADE (issue 8): a single bond sheared through 20 and more
re-formings stays on the yield surface with no force jump."""


def test_single_bond_sheared_through_reformings(yade):
    r = yade("tests/yade/case_reform.py")
    assert r["reforms"] >= 20 and r["bonded"], r
    # on the yield surface within 1 % from yield on (measured 0.995-1.007: the one-step lag
    # of the slip behind the force)
    assert 0.99 < r["tau_plateau_min"] and r["tau_plateau_max"] < 1.01, r
    # force continuity: a re-forming changes the force by no more than an ordinary step does
    # (measured 6.1e-6 against a typical 5.5e-6 of the force per step)
    assert r["force_jump_at_reforms"] < 3 * r["force_step_typical"], r
    assert r["force_jump_at_reforms"] < 1e-4, r
    assert r["gamma"] > 0.1, r  # it really slipped (accumulated slip 0.2)
