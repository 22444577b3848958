"""Smoke test of the interleaved law benchmark (scripts/bench_law.py --quick, 300 spheres):
the two laws run on the same bonds with the same engines apart from the law, and every
block gives a finite positive time. Not a speed test: no ratio is asserted."""
import math


def test_bench_law_quick_compares_like_with_like(yade):
    r = yade("scripts/bench_law.py", args=["--quick", "--out", "/dev/null"], timeout=300)
    b = r["bonds"]
    # same packing, same detection factor: both laws carry the same bonds, none lost in the run
    assert b["ours"] == b["cohfrict"] > 3 * r["n"], b
    assert b["ours_after"] == b["ours"] and b["cohfrict_after"] == b["cohfrict"], b
    assert r["finite"] == {"ours": True, "cohfrict": True}
    # the guard-free variant has exactly the CohFrict engine list except the physics and law functors
    e = r["engines"]
    assert len(e["ours_noguard"]) == len(e["cohfrict"]) == len(e["ours"]) - 1
    assert "AnisoBondGuard" in e["ours"] and "AnisoBondGuard" not in e["ours_noguard"]
    for a, c in zip(e["ours_noguard"], e["cohfrict"]):
        if isinstance(c, dict):
            ga, gc = a["InteractionLoop"], c["InteractionLoop"]
            assert ga[0] == gc[0] == "Ig2_Sphere_Sphere_ScGeom6D"
            assert ga[1:] == ["Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys", "Law2_ScGeom6D_AnisoBondPhys_AnisoBond"]
            assert gc[1:] == ["Ip2_CohFrictMat_CohFrictMat_CohFrictPhys", "Law2_ScGeom6D_CohFrictPhys_CohesionMoment"]
        else:
            assert a == c
    # C G C N ... C: every block of ours sits between two CohFrict blocks
    assert r["rounds"] == 3 and len(r["blocks"]) == 4 * 3 + 1
    assert [b["variant"] for b in r["blocks"]] == ["cohfrict"] + ["ours", "cohfrict", "ours_noguard", "cohfrict"] * 3
    for blk in r["blocks"]:
        for m in ("loop_ns", "step_ns", "cpu_ns"):
            assert math.isfinite(blk[m]) and blk[m] > 0, blk
        assert blk["loop_ns"] <= blk["step_ns"], blk  # the loop is part of the step (per step, so also the medians)
        assert (blk["guard_ns"] > 0) == (blk["variant"] == "ours"), blk
    for s in r["ratios"].values():
        assert 0 < s["min"] <= s["median"] <= s["max"] < math.inf
