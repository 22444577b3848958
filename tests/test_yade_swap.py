"""Swap invariance of slip with re-forming and new neighbours (issue 8 hard case: "swap the two
particles of every bond: identical results"). tests/yade/case_swap.py runs the 108-sphere
crystal of case_reform_neighbours.py as built and with its ids reversed (every bond's
particles swap roles, every sum over bonds and particles runs in another order), and with
ulp-sized perturbations of the positions. docs/validation.md, "Swap invariance"."""
import numpy as np


def test_swap_is_round_off_when_the_motion_is_prescribed(yade):
    # Every sphere moves with the cell (no dynamics to amplify round-off): 300 steps, about
    # 2300 re-formings and 87 released bonds. Measured (2026-12-15): stress at most 1.7e-13 of
    # its largest component over the path, final plastic displacements 3.4e-14, forces 3.6e-14,
    # slip 2.1e-14 of their largest; every ulp of every position gives 3.9e-14 / 1.1e-14. An
    # order dependence (a decision, a sum, a sign that depends on which particle is id1) would
    # show at the size of a slip increment, percents. Bar 1e-12.
    r = yade("tests/yade/case_swap.py", args=("kinematic", "steps=300", "runs=reversed"))
    f = r["final_reversed"]
    assert r["first_count_change_reversed"] == -1  # re-formed, slipping, new, released: every step
    assert f["same_bond_set"] and f["reform_count_differs"] == 0, f
    assert f["reforms"] > 2000 and r["counts_base"][-1][3] > 50, (f, r["counts_base"][-1])  # it re-formed and released
    assert max(r["dstress_reversed"]) < 1e-12, max(r["dstress_reversed"])
    assert max(f["dplastic"], f["dforce"], f["dgamma"]) < 1e-12, f


def test_swap_difference_of_the_dynamic_scene_is_amplified_round_off(yade):
    # Undamped, the same scene amplifies any round-off about tenfold every 14 steps while most
    # bonds slip (before any re-forming: the first is at step ~105). The reversed run leaves
    # the base run exactly as a run with every position moved by one ulp does. Measured
    # (2026-12-15, 150 steps): growth 0.0726 (reversed) and 0.0730 (ulp) decades per step over
    # steps 20-150; their ratio 0.84-3.5 over those steps; up to step 10 both at 5e-14 / 2e-14 of
    # the largest stress; at step 150, 3.3e-3 / 3.9e-3.
    r = yade("tests/yade/case_swap.py", args=("steps=150", "runs=reversed,ulp_all"))
    sw, ul = np.array(r["dstress_reversed"]), np.array(r["dstress_ulp_all"])
    assert sw[:10].max() < 5e-13 and ul[:10].max() < 5e-13, (sw[:10].max(), ul[:10].max())  # round-off at first
    assert sw[-1] > 1e-4 and ul[-1] > 1e-4, (sw[-1], ul[-1])  # then amplified a billionfold
    st = np.arange(1, len(sw) + 1)
    m = st >= 20
    g_sw, g_ul = np.polyfit(st[m], np.log10(sw[m]), 1)[0], np.polyfit(st[m], np.log10(ul[m]), 1)[0]
    assert abs(g_sw / g_ul - 1) < 0.1, (g_sw, g_ul)  # the same growth (measured 0.5 % apart)
    q = sw[m] / ul[m]
    assert 0.3 < q.min() and q.max() < 10, (q.min(), q.max())  # and the same size throughout
