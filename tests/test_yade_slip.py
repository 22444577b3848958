"""Crystallographic slip in YADE (issue 8): single-crystal tension along four axes through
AnisoBondSlip; the plateau stresses must follow Schmid's law."""
import pytest
from conftest import run_yade


@pytest.fixture(scope="module")
def slip_runs(tmp_path_factory):
    return run_yade("tests/yade/case_slip.py", tmp_path_factory.mktemp("slip"))  # one run, ~50 s


def test_single_crystal_yield_follows_schmid_factors(slip_runs):
    r = slip_runs
    p = {}
    for ax in ("001", "011", "111", "123"):
        assert r[f"{ax}_bonds"] == 648, r  # 108-sphere periodic FCC: 12 neighbours each
        # elastic at first (0.01 % strain), then every bond slips on the plateau
        assert r[f"{ax}_stress_early"] > 1e6 and r[f"{ax}_slipping_early"] == 0, r
        assert r[f"{ax}_slipping_end"] == 648 and r[f"{ax}_gamma_max"] > 1e-3, r
        # uniaxial: lateral stresses held below 0.5 % of the axial one (measured <= 0.16 %)
        assert r[f"{ax}_lateral"] < 5e-3, r
        # perfectly plastic: flat plateau at tau0 / Schmid factor (measured within 0.5 %:
        # the one-step lag of the slip behind the force, and the particle volumes taken at
        # formation)
        assert r[f"{ax}_plateau_spread"] < 1e-2, r
        p[ax] = r[f"{ax}_plateau"]
        assert abs(p[ax] * r[f"{ax}_schmid"] / 100e6 - 1) < 1e-2, (ax, r)
    # Schmid ratios (issue bar 10 %; measured within 0.4 %); an isotropic criterion gives ~1
    assert abs(p["111"] / p["001"] / 1.5 - 1) < 1e-2, p
    assert abs(p["011"] / p["001"] - 1) < 1e-2, p
    assert abs(p["123"] / p["001"] / 0.875 - 1) < 1e-2, p
    assert min(p, key=p.get) == "123", p  # single slip yields first
    # the same crystal with the ids in reverse order (every bond's two particles swap roles):
    # identical to round-off while elastic (measured 5e-13); on the perfectly plastic plateau
    # round-off grows (the lattice has no plastic tangent stiffness), measured 1.2e-5
    assert r["123_swapped_bonds"] == 648
    assert abs(r["123_swapped_elastic_sum"] / r["123_elastic_sum"] - 1) < 5e-12, r
    assert abs(r["123_swapped_plateau"] / r["123_plateau"] - 1) < 1e-4, r


def test_hard_anisotropy_zener8_same_schmid_plateaus(slip_runs):
    # Zener ratio 8 (C11 221, C12 200, C44 84 GPa): elastic anisotropy does not change where
    # the crystal yields; measured plateaus 0.998 tau0/m along [001] and [111]
    r = slip_runs
    for ax in ("001", "111"):
        k = f"{ax}_zener8"
        # slipping on the plateau (in a given step some bonds sit just inside the yield
        # surface because slip lags the force by a step: 331 and 645 of 648 slipped in the
        # last step); accumulated slip 0.018 and 0.026, flat plateau
        assert r[f"{k}_bonds"] == 648 and r[f"{k}_slipping_end"] > 0 and r[f"{k}_gamma_max"] > 1e-2, r
        assert r[f"{k}_plateau_spread"] < 1e-2 and r[f"{k}_lateral"] < 5e-3, r
        assert abs(r[f"{k}_plateau"] * r[f"{k}_schmid"] / 100e6 - 1) < 1e-2, r
    assert abs(r["111_zener8_plateau"] / r["001_zener8_plateau"] / 1.5 - 1) < 1e-2, r
