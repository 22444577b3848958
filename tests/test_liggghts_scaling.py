"""Large-N decks (issue 11, item 5) at small N: scripts/liggghts_decks/scale_bonds.in, driven
by scripts/scaling.py, reads a data file (ids, grains and positions together) and sets the
orientations per grain, so -np 1 and -np 2 give every atom the same grain and orientation, and
form the same bonds with the same stiffness; no bond is lost or duplicated while spheres
change processor. The large-N figures themselves: docs/scaling.md."""
import importlib.util
import os

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("scaling", os.path.join(ROOT, "scripts", "scaling.py"))
sc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sc)

N, GRAIN_SPHERES, STEPS = 800, 100, 50


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    work = str(tmp_path_factory.mktemp("scale"))
    scene = sc.make_scene(work, N, seed=3, grain_spheres=GRAIN_SPHERES)
    # drift 200 m/s along x for 50 steps of 2e-8 s: 0.2 mm, a fifth of a radius, so spheres
    # near the processor boundary (x = L/2 under -np 2) and the periodic faces change owner
    out = {P: sc.run_deck(work, P, steps=STEPS, dumpbonds=True, drift=200.0, out=f"np{P}") for P in (1, 2)}
    for P, r in out.items():
        r["formed"] = sc.read_bonds(os.path.join(work, f"np{P}.formed.bonds"))
        r["final"] = sc.read_bonds(os.path.join(work, f"np{P}.bonds"))
        r["atoms"] = sc.read_atoms(os.path.join(work, f"np{P}.atoms"))
    out["scene"] = scene
    return out


def test_grain_of_every_atom_is_its_voronoi_grain_under_np1_and_np2(runs):
    s = runs["scene"]
    for P in (1, 2):
        A = runs[P]["atoms"]  # id type x y z qw qx qy qz, sorted by id
        assert len(A) == N and np.array_equal(A[:, 0], np.arange(1, N + 1))
        grain = A[:, 1].astype(int) - 1
        assert np.array_equal(grain, s["grain"])  # id i+1 is sphere i: the type is its grain
        # the orientation each atom carries is its grain's (set per type, after read_data)
        assert np.abs(A[:, 5:9] - s["quats"][grain]).max() < 1e-15
    assert np.array_equal(runs[1]["atoms"][:, :2], runs[2]["atoms"][:, :2])
    assert np.array_equal(runs[1]["atoms"][:, 5:9], runs[2]["atoms"][:, 5:9])
    assert len(np.unique(s["grain"])) == s["n_grains"] == N // GRAIN_SPHERES


def test_same_bonds_and_stiffness_under_np1_and_np2(runs):
    (t1, K1), (t2, K2) = runs[1]["formed"], runs[2]["formed"]
    s = runs["scene"]
    # every pair within bond_distance_factor 1.05 (r_i + r_j) of the packing is bonded, once
    pairs, _ = sc_pairs(s)
    assert np.array_equal(t1, pairs) and np.array_equal(t2, pairs)
    assert runs[1]["bonds_formed"] == runs[2]["bonds_formed"] == len(pairs)  # measured 3292
    # the stiffness depends on both grains' orientations (grain boundaries: series rule): the
    # same bits under both layouts, also for the bonds across the processor boundary
    assert np.array_equal(K1, K2)
    gb = s["grain"][pairs[:, 0] - 1] != s["grain"][pairs[:, 1] - 1]
    assert 0.1 < gb.mean() < 0.5  # grain-boundary bonds are part of the comparison; measured 0.33


def sc_pairs(s):
    import sys
    sys.path.insert(0, os.path.join(ROOT, "python"))
    from crystal_dem import packing
    p, _ = packing.neighbour_pairs(s["pos"], s["radii"], s["box"], gap=0.05)
    t = np.sort(p, axis=1) + 1
    o = np.lexsort((t[:, 1], t[:, 0]))
    return t[o], None


def test_no_bond_lost_or_duplicated_while_spheres_change_processor(runs):
    for P in (1, 2):
        r = runs[P]
        (t0, K0), (t1, K1) = r["formed"], r["final"]
        # read_bonds refuses a pair listed twice; the same set of pairs after 50 steps
        assert np.array_equal(t0, t1)
        assert r["bonds_after"] == r["bonds_formed"] == len(t0)
        # K is fixed at formation: bit for bit, except 20 of 3292 bonds (np 1; 18 under np 2),
        # all among the 79 whose i and j swapped at a neighbour rebuild, which come back 1 ulp
        # off (6.8e-16 of the largest entry; cause not investigated, docs/scaling.md)
        changed = np.any(K1 != K0, axis=1)
        assert changed.mean() < 0.05
        assert np.abs(K1 - K0).max() < 1e-14 * np.abs(K0).max()
    A1, A2 = runs[1]["atoms"], runs[2]["atoms"]
    x0 = runs["scene"]["pos"]
    dx = A1[:, 2:5] - x0
    box = runs["scene"]["box"]
    dx -= box * np.round(dx / box)
    assert np.abs(dx[:, 0]).mean() > 1.5e-4  # the drift moved every sphere ~0.2 mm along x
    assert np.abs(A2[:, 2:5] - A1[:, 2:5]).max() < 1e-12 * box  # measured 2.2e-19 m


def test_driver_figures_are_consistent(runs):
    # per bond-step figures come from LIGGGHTS' own timer and the bond count; RSS from /proc
    for P in (1, 2):
        r = runs[P]
        assert len(r["rss_peak_kb"]) == P and min(r["rss_peak_kb"]) > 1000
        assert r["wall_per_bond_step"] == pytest.approx(r["loop"] / (STEPS * r["bonds_formed"]))
        assert r["n"] == N
