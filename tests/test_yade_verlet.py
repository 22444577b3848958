"""The collider's sweep margin of ys.engines (yadescene.VERLET = 0.05 of the smallest radius,
YADE's own default 0.5; docs/performance.md "The tight Verlet margin as the default") costs no
contact: in a periodic gas of colliding unbonded spheres (tests/yade/case_verlet.py) every pair
that overlaps at the start of a checked step is a real interaction after it, although the
spheres travel far more than the margin."""


def test_default_margin_misses_no_contact_of_a_colliding_gas(yade):
    # Measured (2026-12-15, 600 steps, every 3rd checked): 0 of 4193 overlapping pairs missed
    # at 0.05 r with 205 collider runs (a median sphere travels 1.57 R, 31 margins); at YADE's
    # 0.5 r 0 of 4235 with 21 runs, and 2.4x the idle candidate pairs (2899 against 1233).
    r = yade("tests/yade/case_verlet.py")
    d, y = r["default"], r["yade"]
    assert r["verlet_const"] == 0.05 and abs(d["verletDist_over_R"] - 0.05) < 1e-12 and abs(y["verletDist_over_R"] - 0.5) < 1e-12
    for run in (d, y):
        assert run["finite"] and run["checked_contacts"] > 3000 and run["contacts_max"] > 30, run  # a real gas of collisions
        assert run["missed"] == 0, run
    # the margin was exercised: spheres travel tens of margins, the collider re-runs often
    assert d["travel_median_over_R"] > 20 * 0.05 and d["collider_runs"] > 100, d
    assert y["collider_runs"] < d["collider_runs"] / 4, (y["collider_runs"], d["collider_runs"])
    # and the tight margin carries fewer idle candidate pairs (what the InteractionLoop visits for nothing)
    assert d["idle_pairs_median"] < 0.6 * y["idle_pairs_median"], (d["idle_pairs_median"], y["idle_pairs_median"])
