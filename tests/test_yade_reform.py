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


# --- new neighbours (issue 8 item 3) ---
def test_new_neighbours_follow_the_geometric_coordination(yade):
    # 108-sphere crystal sheared to gamma = 0.6 with slip and re-forming (case_reform_neighbours.py;
    # 19 s CPU, 51-63 s wall on the shared machine; was 36 s CPU, 114 s wall in the same run
    # with the pair scan at every step, identical results)
    r = yade("tests/yade/case_reform_neighbours.py")
    rows = r["rows"]
    assert rows[-1]["strain"] > 0.5 and r["new"] > 0 and r["released"] > 0, {k: r[k] for k in ("new", "released", "reformed")}
    assert r["broken"] == 0, r["broken"]
    # bonded coordination against the geometric one within the bonding distance, measured from
    # the positions alone: they start equal (bondNow) and the bonded one follows
    assert rows[0]["Zb"] == rows[0]["Zg"], rows[0]
    assert max(abs(x["Zb"] - x["Zg"]) for x in rows) < 0.3, [(x["strain"], x["Zb"], x["Zg"]) for x in rows]
    # (measured: at most 0.13 apart, at 10 % strain where the geometry changes fastest) while
    # the geometry changed: Z_g from 11.98 to 6.09 (measured)
    assert max(abs(x["Zg"] - rows[0]["Zg"]) for x in rows) > 5, [x["Zg"] for x in rows]
    # energy balance through the swaps and releases: measured at most 8.2e-7 of the work along
    # the path (at the end; 1.3e-7 or less up to gamma = 0.55), sampled before AnisoBondSlip.
    # Sampled after it (as until 2026-12-15) it was 1.1e-5: the swaps of the sample's own step
    # were booked while the stored energy they change enters only with the next law step (a
    # timing artifact of the probe, not an energy error). Issue's bar 1e-3
    assert abs(r["max_abs_residual"]) < 4e-6, r["max_abs_residual"]
    # force continuity of new bonds: the pair's normal force in the bond's first step against the
    # step before (contact or gap), relative to the median bond force. All 82 formed on pairs
    # with a gap (zero force before), so the first force is one step's relative motion through
    # the bond, K v dt: about 3.5e8 N/m x 4e-7 m (the cell's shear per step over 2R, plus the
    # spheres' vibration) = 0.05-0.1 of the median 2.9 kN; measured 0.096 (on the merged HEAD
    # d497fe5, 2026-12-15: 73 new bonds, 392 released, max jump 0.119, balance 1.10e-5)
    assert r["new_on_contacts"] == 0 and r["new_bond_events"] == r["new"], r
    assert r["max_jump"] < 0.15, r["max_jump"]
