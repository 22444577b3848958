"""AnisoBondSlip with 1 and 2 OpenMP threads (issue 8 speed work).

With 2 threads and >= 1024 bonds the particles' Love-Weber stresses are summed in parallel,
each particle adding its bonds' dipoles in the order of the bond list (the serial pass's own
additions, in its order). A wrong incidence or a missed bond would show as an O(1) difference.
The whole run is not bit for bit thread-independent, before this change either: YADE's
InteractionLoop sums per-thread force and torque buffers, and this undamped crystal at a 1 MPa
strength amplifies round-off strongly (case_slip_threads.py). Measured 2026-12-15 after 30 steps,
-j1 against -j2, largest difference over the largest value: before the parallel sum (commit
d497fe5) plastic displacement 4.7e-14, bond forces 2.1e-14; with it 1.1e-13 and 6.3e-15 in
two runs (two -j2 runs differ from each other too) and 3.2e-15 in the forces; positions equal in both. 256 spheres, 1536 bonds, 30 steps, ~8 s.
Re-measured on the merged HEAD (2026-12-15 06:35, two more -j1/-j2 pairs, the case pinned to
the Gershgorin step it was measured at): plastic displacement 4.8e-14 / 1.6e-13, forces 2.0e-14 /
6.9e-14 (the -j2 summation order varies from run to run); at the Lanczos step the CI saw 2.0e-13
in the forces. The force bar is 3e-13 (4x the largest difference seen at this step).
"""
import numpy as np
import pytest

from conftest import run_yade


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return {j: run_yade("tests/yade/case_slip_threads.py", tmp_path_factory.mktemp(f"thr{j}"), args=("30",), threads=j) for j in (1, 2)}


def test_parallel_love_weber_sum_agrees_with_the_serial_one(runs):
    s, p = runs[1], runs[2]
    assert s["bonds"] == p["bonds"] == 1536
    # slip is active (every bond slipped in some step of the 30) and the same bonds slip
    assert max(s["slipping"]) == 1536 and sum(s["slipping"]) > 3000, s["slipping"]
    assert s["slipping"] == p["slipping"]
    assert np.abs(np.array(s["plasticDisp"])).max() > 1e-8
    for k, bar in (("pos", 1e-14), ("plasticDisp", 2e-12), ("slipGamma", 2e-12), ("force", 3e-13)):
        a, b = np.array(s[k]), np.array(p[k])
        rel = float(np.abs(a - b).max() / np.abs(a).max())
        assert rel < bar, (k, rel)
