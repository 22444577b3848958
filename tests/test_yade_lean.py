"""The lean bond path (AnisoBondLoop, issue 11 item 2) gives the InteractionLoop path's results
(tests/yade/case_lean.py; docs/usage.md "Lean bond path", docs/performance.md): the same runs
with and without the engine, serial and with 2 OpenMP threads, on an elastic scene, a slip
scene (slip, plastic bending, re-forming) and a failure scene (bonds break, broken pairs go on
as contacts); O.save / O.load with the lean path continues bit for bit; a wrong engine order
is refused.

What "the same" means, measured 2026-12-15: the lean path sums each body's forces in the order
of its bond list (sorted by body ids), the InteractionLoop in the interaction container's
order. Run in the lean path's order (loopOnSortedInteractions) the InteractionLoop gives the
lean path's numbers bit for bit (serial, no contacts); in its own order it differs from both by
round-off grown over the 400 steps, and the lean path differs from it by exactly what
reordering the loop's own sums gives."""

SCENES = ("elastic", "slip", "failure")
# 'slip': slip and plastic bending, no breakage; 'failure': bonds break, contacts, re-forming


def _check(r, serial):
    for name in SCENES:
        c = r[name]
        assert c["same_pairs"], (name, c)  # same interactions, bonded/broken flags, failure modes
        assert c["ref"] == {k: v for k, v in c["lean"].items() if k != "lean_bond_count"}, (name, c)
        assert c["lean"]["lean_bond_count"] > 100, (name, c)  # the engine computed the bonds
        assert c["max_disp_over_R"] > 1e-2, c  # the bodies really moved
        # positions relative to the largest displacement of the run (measured <= 6e-13)
        assert c["pos"] < 1e-12 and c["ori"] < 1e-13, (name, c)
        # bond forces relative to the largest (measured 2e-12 .. 4e-12: round-off of the
        # force sums' order grown over 400 steps, as the InteractionLoop's against itself)
        assert c["bond_force"] < 2e-11 and c["bond_moment"] < 5e-11, (name, c)
    for name in ("elastic", "slip"):  # no contact mixes in: the lean path is the sorted loop
        c = r[name]
        if serial:
            assert c["vs_sorted_bodies"] == 0.0 and c["vs_sorted_bonds"] == 0.0, (name, c)
            assert c["pos"] == c["loop_orders_pos"] and c["bond_force"] == c["loop_orders_bond_force"], (name, c)
    s, f = r["slip"], r["failure"]
    assert s["ref"]["slipping"] > 300 and s["ref"]["broken"] == 0, s  # measured 564 of 599 slipping
    assert f["ref"]["broken"] > 5 and f["ref"]["contacts"] > 0 and f["ref"]["reformed"] > 0, f  # measured 18, 180, 5
    for c in (s, f):
        assert c["plastic_disp"] < 2e-11 and c["gamma"] < 2e-11 and c["reform_counts_equal"], c


def test_lean_path_equals_the_interaction_loop_serial_and_save_load(yade):
    r = yade("tests/yade/case_lean.py")
    _check(r, serial=True)
    c = r["save_load"]["elastic"]
    assert c["bodies_diff"] == 0.0 and c["bonds_diff"] == 0.0 and c["lean_after_load"], c
    # with breakage and contacts, neither path continues bit for bit after a load (measured
    # 2026-12-15; docs/performance.md): the lean path no worse than the InteractionLoop path
    f, fl = r["save_load"]["failure"], r["save_load"]["failure_loop"]
    assert f["lean_after_load"] and fl["lean_after_load"], r["save_load"]
    assert f["bodies_diff"] <= 2 * fl["bodies_diff"], r["save_load"]  # measured 2.0e-8 and 2.0e-8
    assert "must come before the InteractionLoop" in r["wrong_order"], r["wrong_order"]


def test_lean_path_equals_the_interaction_loop_two_threads(yade):
    r = yade("tests/yade/case_lean.py", args=["--no-save-load"], threads=2)
    assert r["threads"] == 2
    _check(r, serial=False)
