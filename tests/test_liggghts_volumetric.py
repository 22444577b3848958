"""LIGGGHTS fix aniso_bond/volumetric (issue 11, item 1): the many-body volumetric term of
crystal_bond/volumetric.hpp on the calibrated Ni 600 C RVE (1000 random spheres, periodic,
calibration/params/ni_600C_imposed.json), against the analytical affine response, -np 2
against -np 1, and YADE's AnisoBondVolumetric on the same packing (scripts/crosscheck.py
rve_volumetric; figures in docs/liggghts.md)."""
import importlib.util
import os
import subprocess

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

AMP = 1e-5


@pytest.fixture(scope="module")
def rve(tmp_path_factory):
    return cc.rve_volumetric(str(tmp_path_factory.mktemp("rve")), amp=AMP, yade=cc.yade_available())


def sites(radii, box, pos, factor=1.05):
    """Which spheres have a volumetric site: >= 3 bonds spanning 3D (the core's rule in
    prepareVolumetricSite), from the packing's bond list (min image)."""
    n = len(pos)
    A = np.zeros((n, 3, 3))
    cnt = np.zeros(n, int)
    for i in range(n):
        d = pos[i + 1:] - pos[i]
        d -= box * np.round(d / box)
        r = np.linalg.norm(d, axis=1)
        for j in np.nonzero(r <= factor * (radii[i] + radii[i + 1:]))[0]:
            l = d[j]
            A[i] += np.outer(l, l)
            A[i + 1 + j] += np.outer(l, l)
            cnt[i] += 1
            cnt[i + 1 + j] += 1
    tr = np.trace(A, axis1=1, axis2=2)
    return (cnt >= 3) & (np.abs(np.linalg.det(A)) > 1e-9 * tr ** 3), int(cnt.sum() // 2)


def test_bonds_and_sites(rve):
    L = rve["L1"]["cube"]
    pos, _, _ = cc.rve_packing()
    has, nb = sites(L["radii"], L["box"], pos)
    assert L["bonds"] == nb == 4137  # the packing's bond list, every bond formed
    rve["site_mask"] = has
    assert 0.99 < has.mean() < 1  # a few rattlers with < 3 bonds carry no term


def test_adds_lambdaV_site_fraction_to_C11_C12_and_nothing_to_shear(rve):
    # affine: the term adds lambdaV sum_sites V_i / V to every entry of the normal block and
    # nothing to the shear rows (crystal_bond/volumetric.hpp; docs/theory.md)
    L, L0 = rve["L1"]["cube"], rve["L0"]
    pos, _, _ = cc.rve_packing()
    has, _ = sites(L["radii"], L["box"], pos)
    V = L["volume_factor"] * 4 / 3 * np.pi * L["radii"] ** 3
    frac = V[has].sum() / L["box"] ** 3
    d = (L["C"] - L0["C"]) / L["lambdaV"]
    # measured: normal block = frac (1 - 9.7e-6): second order in the strain (ln(1+e)/(1+e)^3 / e)
    assert np.abs(d[:3] / frac - 1).max() < 2 * AMP
    assert np.abs(d[:3] / frac - 1).max() > 0.5 * AMP  # the strain's own second order is seen: the numbers are real
    # shear rows: measured 7.4e-17 of lambdaV (round-off)
    assert np.abs(d[3:]).max() < 1e-14


def test_energy_is_the_core_formula(rve):
    # E = 1/2 lambdaV sum_sites V_i (ln J)^2 with J = 1 + amp (affine, F exact); measured 3e-12
    L = rve["L1"]["cube"]
    has = rve.get("site_mask")
    if has is None:
        has, _ = sites(L["radii"], L["box"], cc.rve_packing()[0])
    V = L["volume_factor"] * 4 / 3 * np.pi * L["radii"] ** 3
    E = 0.5 * L["lambdaV"] * V[has].sum() * np.log1p(AMP) ** 2
    for m in ("xx", "yy", "zz"):
        assert abs(L["energy"][m] / E - 1) < 1e-9, (m, L["energy"][m], E)
    assert abs(L["energy"]["ref"]) < 1e-12 * E  # stress-free reference: J = 1 to round-off


def test_np2_equals_np1(rve):
    # the domain is cut in x: sites whose neighbours are ghosts on the other processor, forces
    # reverse-communicated. Measured 3.8e-15 (6x3 block), energies 4.7e-15; the issue asks 1e-10
    a, b = rve["L1"]["cube"], rve["L2"]
    assert b["bonds"] == a["bonds"]
    assert np.abs(b["C"] - a["C"]).max() / np.abs(a["C"]).max() < 1e-13
    for m in ("xx", "yy", "zz"):
        assert abs(b["energy"][m] / a["energy"][m] - 1) < 1e-13
    assert b["dt_crit"] == pytest.approx(a["dt_crit"], rel=1e-14)


def test_yade_agrees(rve):
    if "Y" not in rve:
        pytest.skip("YADE not built (no build/yade-launcher.txt)")
    Y, L = rve["Y"], rve["L1"]
    for o in cc.RVE_ORIS:
        assert Y["bonds"][o] == L[o]["bonds"]
        # normal stresses under the normal strains (all that C11 C12 C44 use). The shear rows
        # are not compared: LIGGGHTS' pair virial tallies l_x f_y unsymmetrised, YADE's bond
        # stress symmetrises, and the affine state is not in moment balance (they differ by
        # 2e-3 of the largest entry, in the entries whose shear plane contains the strained
        # axis; the volumetric term's own virial is symmetric and adds nothing there)
        err = np.abs(Y["C"][o][:3] - L[o]["C"][:3]).max() / np.abs(L[o]["C"][:3]).max()
        rve.setdefault("yade_err", {})[o] = err
        assert err < 1e-9, (o, err)  # measured 9.2e-11 (cube); the issue asks 1e-4 of C11 C12 C44
    for k in ("C11", "C12", "C44"):
        assert abs(rve["lig_cubic"][k] / rve["yade_cubic"][k] - 1) < 1e-9, k
    # the time-step bound includes the term the same way in both engines (Gershgorin rows per atom)
    assert Y["dt_crit"]["cube"] == pytest.approx(rve["L1"]["cube"]["dt_crit"], rel=1e-12)


def test_bad_lambdaV_is_refused(tmp_path):
    deck = tmp_path / "bad.in"
    deck.write_text("\n".join([
        "atom_style sphere", "atom_modify map array", "newton off", "communicate single vel yes", "units si",
        "region box block 0 1 0 1 0 1 units box", "create_box 1 box",
        "fix vol all aniso_bond/volumetric lambdaV -1e9 volume_factor 1"]) + "\n")
    pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-in", str(deck)], cwd=tmp_path, capture_output=True,
                        text=True, errors="replace", timeout=120, stdin=subprocess.DEVNULL)
    assert pr.returncode != 0
    assert "lambdaV must be finite and >= 0 (got -1e+09 Pa)" in pr.stdout + pr.stderr


def test_time_step_bound_includes_the_term(tmp_path):
    # at the calibrated lambdaV the largest Gershgorin row is a light sphere the term barely
    # touches (dt_crit equal with and without it, in both engines); with lambdaV = 1e14 Pa the
    # term dominates: measured dt_crit 6.87e-9 s vs 6.36e-8 without it, YADE's bound identical (0.0)
    L = cc.run_rve_liggghts(str(tmp_path / "lig"), lambdaV=1e14)
    L0 = cc.run_rve_liggghts(str(tmp_path / "lig0"), lambdaV=0.0)
    assert L["dt_crit"] < 0.2 * L0["dt_crit"]
    if not cc.yade_available():
        pytest.skip("YADE not built (no build/yade-launcher.txt)")
    Y = cc.run_rve_yade(str(tmp_path / "yade"), lambdaV=1e14, oris=("cube",))
    assert Y["dt_crit"]["cube"] == pytest.approx(L["dt_crit"], rel=1e-12)


def test_np2_equals_np1_in_free_dynamics(tmp_path):
    # 100 free steps, smooth velocity field 0.5 m/s and a drift of 200 m/s along x: 40 spheres
    # change processor, 7 neighbour-list rebuilds (the sites are rebuilt after each), no bond
    # lost. Measured: positions 5.2e-15 of a diameter; per-atom forces 3.6e-10 of the largest,
    # the same as without the term (3.4e-10: the bonds' own round-off growth along the
    # trajectory, see docs/liggghts.md "Verification")
    a = cc.rve_dynamic(str(tmp_path / "np1"), 1, steps=100, drift=200.0)
    b = cc.rve_dynamic(str(tmp_path / "np2"), 2, steps=100, drift=200.0)
    A, B = a["atoms"], b["atoms"]
    dx = B[:, 1:4] - A[:, 1:4]
    dx -= a["box"] * np.round(dx / a["box"])
    assert np.abs(dx).max() / 2e-3 < 1e-13
    assert np.abs(B[:, 7:10] - A[:, 7:10]).max() / np.abs(A[:, 7:10]).max() < 3e-9
    x0 = cc.rve_packing()[0]
    migrated = ((x0[:, 0] % a["box"]) < a["box"] / 2) != ((A[:, 1] % a["box"]) < a["box"] / 2)
    assert migrated.sum() >= 20
    assert "4137 bonds at the setup of the run at step 100" in b["stdout"]


@pytest.mark.parametrize("nproc", [1, 2])
def test_restart_continues(tmp_path, nproc):
    # 50 steps, write_restart, 50 more, against a fresh process that reads the file and runs
    # the last 50 (nothing of the fix is saved: the sites come back from the bond history).
    # Measured np 1: bit-identical (0.0); np 2: positions 2.6e-15 of a diameter, forces 1.9e-10
    # of the largest (read_restart redistributes the atoms, so sums run in another order, which
    # the trajectory amplifies as in test_np2_equals_np1_in_free_dynamics)
    a, b = cc.rve_restart(str(tmp_path), nproc=nproc, steps=100, write_at=50)
    A, B = a["atoms"], b["atoms"]
    dx = B[:, 1:4] - A[:, 1:4]
    dx -= a["box"] * np.round(dx / a["box"])
    df = np.abs(B[:, 7:10] - A[:, 7:10]).max() / np.abs(A[:, 7:10]).max()
    if nproc == 1:
        assert np.abs(dx).max() == 0 and df == 0
    else:
        assert np.abs(dx).max() / 2e-3 < 1e-13 and df < 3e-9
    assert "4137 bonds at the setup of the run at step 50" in b["stdout"]


def test_the_bound_with_the_term_is_safe_and_needed(tmp_path):
    # lambdaV = 1e14 Pa: dt_crit 6.87e-9 s with the term's rows, 6.36e-8 s from the bonds alone.
    # Undamped, 2000 steps from a 0.5 m/s velocity field: at 0.99 dt_crit the kinetic energy never
    # exceeds its start (measured: the start is the maximum, 6.67e-3 J, 6.5e-4 J at the end); at
    # 2 dt_crit (a step the bonds alone would allow; check_timestep no) the run blows up
    # (a site inverts: "fix aniso_bond/volumetric, atom 790: ... det F <= 0"; at 5 dt_crit a
    # bond is stretched past the contact distance first)
    dtc = 6.8701231334002015e-09
    r = cc.run_rve_liggghts(str(tmp_path / "b"), lambdaV=1e14)
    assert r["dt_crit"] == pytest.approx(dtc, rel=1e-12)
    ok = cc.rve_dynamic(str(tmp_path / "ok"), steps=2000, lambdaV=1e14, dt=0.99 * dtc, drift=0.0)
    assert len(ok["ke"]) >= 20 and max(ok["ke"][1:]) <= ok["ke"][1] * (1 + 1e-9)
    bad = cc.rve_dynamic(str(tmp_path / "bad"), steps=2000, lambdaV=1e14, dt=2 * dtc, drift=0.0, check=False, allow_error=True)
    err = bad.get("error", "")
    # measured: atom 790's site inverted; since the sites keep their own references (issue 8), the
    # blow-up is caught one check earlier: a bond's partner jumps to another periodic image ("atom
    # 346: its former neighbour 769 (shift 1 0 0) is not in the neighbour list")
    assert "det F <= 0" in err or "stretched to r" in err or "is not in the neighbour list" in err, err[-2000:]


def test_without_aniso_bond_is_refused(tmp_path):
    deck = tmp_path / "nopair.in"
    deck.write_text("\n".join([
        "atom_style sphere", "atom_modify map array", "newton off", "communicate single vel yes", "units si",
        "region box block 0 1 0 1 0 1 units box", "create_box 1 box", "create_atoms 1 single 0.5 0.5 0.5 units box",
        "set atom 1 diameter 0.1 density 8400",
        "fix vol all aniso_bond/volumetric lambdaV 1e11", "run 0"]) + "\n")
    pr = subprocess.run([os.path.join(ROOT, "scripts", "liggghts"), "-in", str(deck)], cwd=tmp_path, capture_output=True,
                        text=True, errors="replace", timeout=120, stdin=subprocess.DEVNULL)
    assert pr.returncode != 0
    assert "fix aniso_bond/volumetric needs pair_style gran ... cohesion aniso_bond" in pr.stdout + pr.stderr
