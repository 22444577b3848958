"""LIGGGHTS compute aniso_bond/energy (issue 8, item 6): the bond energies with the core's
bookkeeping (crystal_bond/energy.hpp), the names of YADE's O.energy.

* balance: a free two-grain cluster (scripts/crosscheck.py fail_dynamic_path: started with an
  axial velocity field and random spins; bonds slip, re-form, bend and twist plastically and
  break, broken faces touch and slide) conserves stored + kinetic + dissipated, with the
  time-centred kinetic energy of velocity Verlet, K_n = 1/2 m v_{n-1/2} . v_{n+1/2}
  = 1/2 m |v_n|^2 - dt^2/8 |f_n|^2/m (and the same for rotations): no external work; 9.6e-6 of
  the dissipated energy with 53 breaks (a bond that breaks with its faces overlapping hands
  part of its energy to the contact that takes over: energy.hpp, contactTakeover);
* balance without breakage (same cluster, no spins, slip + plastic moments + friction + re-forming):
  closes to 4.6e-8 of stored + dissipated;
* -np 2 equals -np 1 (each bond counted once, by the owner of its lower-tag atom);
* YADE vs LIGGGHTS: the prescribed slip + failure path of the cross-check (fail_path) gives the
  same energies in both engines (YADE: O.energy of tests/yade/case_liggghts_energy.py);
* an elastic scene with the compute stores nothing more in the history; a plastic scene with
  the compute defined after the pair style is refused with the reason.
"""
import importlib.util
import json
import os
import subprocess

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_spec = importlib.util.spec_from_file_location("crosscheck", os.path.join(ROOT, "scripts", "crosscheck.py"))
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)

NAMES = ["bondElastic", "contactElastic", "volumetricElastic", "slipDissip", "bendingDissip", "twistingDissip",
         "breakageRelease", "frictionDissip", "reformDissip"]
STORED = ("bondElastic", "contactElastic", "volumetricElastic")


def with_compute(text):
    """orient.in (included after packing.in's first 'run 0' and before its pair style) with the
    compute; scene.in unchanged."""
    return text if "create_box" in text else text + "\ncompute E all aniso_bond/energy\n"


def energy_print(every):
    """disp.in lines: every `every` steps, step, the compute's nine values, translational and
    rotational kinetic energy and sum |f|^2/m, sum |t|^2/I (time-centred kinetic energy)."""
    v = ["variable s equal step", "compute ke all ke", "compute er all erotate/sphere",
         "compute pa all property/atom radius tqx tqy tqz",
         "variable fm atom (fx*fx+fy*fy+fz*fz)/mass", "variable tm atom (c_pa[2]*c_pa[2]+c_pa[3]*c_pa[3]+c_pa[4]*c_pa[4])/(0.4*mass*c_pa[1]*c_pa[1])",
         "compute fs all reduce sum v_fm v_tm", "variable k equal c_ke", "variable r equal c_er",
         "variable f2 equal c_fs[1]", "variable t2 equal c_fs[2]"]
    v += [f"variable e{k} equal c_E[{k}]" for k in range(1, 10)]
    cols = " ".join(["${s}"] + [f"${{e{k}}}" for k in range(1, 10)] + ["${k}", "${r}", "${f2}", "${t2}"])
    return v + [f'fix pr all print {every} "{cols}" file energy.txt screen no']


def read_energy(d):
    a = np.loadtxt(os.path.join(d, "energy.txt"), comments="#", ndmin=2)
    return dict(step=a[:, 0], E={n: a[:, 1 + k] for k, n in enumerate(NAMES)}, ke=a[:, 10], erot=a[:, 11], f2=a[:, 12], t2=a[:, 13])


def run_dynamic(tmp, nproc):
    p, vel, omega, steps, dt = cc.fail_dynamic_path()
    d = str(tmp / f"dyn-np{nproc}")
    r = cc.run_liggghts(p, cc.FAIL_MAT, d, nproc, steps=steps, dt=dt, vel=vel, omega=omega, edit_scene=with_compute,
                        bondopts=f"bond_distance_factor {p['factor']} contact_distance_factor 1.2 volume_factor {cc.SLIP_VF!r}",
                        extra=energy_print(1))
    e = read_energy(d)
    e["dt"], e["counts"] = dt, cc.counts_line(r["stdout"])
    return e


@pytest.fixture(scope="module")
def dyn(tmp_path_factory):
    t = tmp_path_factory.mktemp("energy_dyn")
    return {n: run_dynamic(t, n) for n in (1, 2)}  # about 6 s each (2 cores shared)


def balance(e):
    """(stored + time-centred kinetic + dissipated) minus its start, and the start kinetic energy."""
    dt = e["dt"]
    K = e["ke"] + e["erot"] - dt * dt / 8 * (e["f2"] + e["t2"])
    total = K + sum(e["E"][n] for n in NAMES)
    return total - total[0], K[0]


def test_free_cluster_without_breakage_closes_the_energy_balance(tmp_path):
    # the free cluster, no spins, slip + plastic bending and twisting + friction + re-forming,
    # strengths that do not break: stored + time-centred kinetic + dissipated is conserved
    mat = dict(cc.SLIP_MAT, bendingStrength=60e6, twistingStrength=45e6, friction=0.4, reformDistance=0.004)
    p, vel, omega, steps, dt = cc.fail_dynamic_path(spin=0.0)
    d = str(tmp_path / "nobreak")
    r = cc.run_liggghts(p, mat, d, 1, steps=steps, dt=dt, vel=vel, omega=omega, edit_scene=with_compute,
                        bondopts=f"bond_distance_factor {p['factor']} contact_distance_factor 1.2 volume_factor {cc.SLIP_VF!r}",
                        extra=energy_print(1))
    e = read_energy(d)
    e["dt"] = dt
    E = {n: e["E"][n][-1] for n in NAMES}
    assert cc.counts_line(r["stdout"])[3] > 0 and E["breakageRelease"] == 0, r["stdout"][-400:]  # re-formings, no break
    assert E["slipDissip"] > 0 and E["bendingDissip"] > 0 and E["reformDissip"] != 0, E
    res, _ = balance(e)
    scale = E["bondElastic"] + sum(E[n] for n in NAMES if n not in STORED)
    # measured 2026-12-15: 4.6e-8 of stored + dissipated at worst along the run (elastic only
    # 2.3e-7: the trapezoid of the bonds' nonlinear kinematics)
    assert float(np.max(np.abs(res))) / scale < 1e-6, float(np.max(np.abs(res))) / scale


def test_free_cluster_closes_the_energy_balance(dyn):
    e = dyn[1]
    intact, broken_seen, broke, reformed = e["counts"]
    assert broke > 20 and reformed > 0, e["counts"]  # the modes are exercised: breaks, re-formings
    E = {n: e["E"][n][-1] for n in NAMES}
    for n in ("slipDissip", "bendingDissip", "twistingDissip", "breakageRelease", "frictionDissip"):
        assert E[n] > 0, (n, E)
    assert E["contactElastic"] >= 0 and E["volumetricElastic"] == 0, E
    res, K0 = balance(e)
    D = sum(E[n] for n in NAMES if n not in STORED)
    # K0 (91 J) is mostly the cluster's drift; the scale of the balance is the dissipated energy
    # (1.0e-2 J). Measured 2026-12-15: max |residual| 9.6e-6 of D (53 breaks, 51 of them in
    # bending; the spheres touch at formation, so a bond in compression breaks overlapping).
    # Before the contact's take-over was subtracted from the breakage (energy.hpp,
    # contactTakeover) it was 4.6e-2: the contact's share of a broken bond's energy was
    # counted twice. What is left falls with the step (same physical
    # time: 6.0e-6 at dt/2, 9.3e-7 at dt/4, with 81 and 104 breaks): the leapfrog's own error
    # where contacts switch on between steps, not the bookkeeping. The bar is 1e-3
    worst = float(np.max(np.abs(res)) / D)
    assert worst < 3e-5, (worst, float(res[-1] / D))


def test_np2_equals_np1(dyn):
    a, b = dyn[1], dyn[2]
    assert a["counts"] == b["counts"], (a["counts"], b["counts"])
    scale = max(abs(a["E"][n][-1]) for n in NAMES)
    diff = max(float(np.max(np.abs(a["E"][n] - b["E"][n]))) for n in NAMES) / scale
    # measured 3.9e-13 of the largest energy at any step (free dynamics: the trajectories differ
    # by summation order, as the cross-check's fail dynamic forces, 1.2e-11)
    assert diff < 1e-11, diff


def run_yade_energy(p, mat, workdir, vel, omega, steps, dt, slip):
    os.makedirs(workdir, exist_ok=True)
    inp, out = os.path.join(workdir, "yade_in.json"), os.path.join(workdir, "yade_out.json")
    json.dump(dict(packing=p, mat=mat, newpos=np.asarray(p["pos"]).tolist(), steps=steps, dt=dt, vel=np.asarray(vel).tolist(),
                   omega=np.asarray(omega).tolist(), slip=slip), open(inp, "w"))
    env = dict(os.environ, CROSSCHECK_IN=inp, CROSSCHECK_OUT=out, CRYSTAL_DEM_NO_BUILD="1")
    pr = subprocess.run([os.path.join(ROOT, "scripts", "yade"), "-j1", os.path.join(ROOT, "tests", "yade", "case_liggghts_energy.py")],
                        cwd=workdir, capture_output=True, text=True, errors="replace", timeout=1200, env=env, stdin=subprocess.DEVNULL)
    if pr.returncode != 0 or not os.path.exists(out):
        raise AssertionError(f"YADE failed (rc={pr.returncode}):\n{pr.stdout[-3000:]}\n{pr.stderr[-3000:]}")
    return json.load(open(out))


@pytest.mark.skipif(not cc.yade_available(), reason="YADE with our plugin is not built (build/yade-launcher.txt)")
def test_yade_and_liggghts_give_the_same_energies(tmp_path):
    p, vel, omega, steps, dt = cc.fail_path()
    d = str(tmp_path / "lig")
    cc.run_liggghts(p, cc.FAIL_MAT, d, 1, steps=steps, dt=dt, vel=vel, omega=omega, edit_scene=with_compute,
                    bondopts=f"bond_distance_factor {p['factor']} contact_distance_factor 1.2 volume_factor {cc.SLIP_VF!r}",
                    extra=["unfix integr", "fix integr all nve", "fix zero all setforce 0 0 0"] + energy_print(steps))
    L = {n: v[-1] for n, v in read_energy(d)["E"].items()}
    y = run_yade_energy(p, cc.FAIL_MAT, str(tmp_path / "yade"), vel, omega, steps, dt, dict(volume_factor=cc.SLIP_VF, track_broken=True))
    Y = {n: y["energy"].get(n, 0.0) for n in NAMES}
    scale = max(abs(v) for v in Y.values())
    for n in ("bondElastic", "slipDissip", "bendingDissip", "twistingDissip", "breakageRelease"):
        assert Y[n] > 0, (n, Y)
    diffs = {n: abs(L[n] - Y[n]) / scale for n in NAMES}
    # measured 2026-12-15: stored and every dissipation mode 3.3e-13 of the largest energy or
    # less (the force cross-check gives 2e-12); asserted at 1e-11
    assert max(v for n, v in diffs.items() if n != "reformDissip") < 1e-11, diffs
    # re-forming: YADE's run ends with one more slip step than LIGGGHTS' (its last iteration's
    # AnisoBondSlip re-forms the bonds LIGGGHTS would re-form at the start of its next pass),
    # and a swap is booked when it is made. Compared at the same point of the sequence, YADE's
    # tally before that last slip step. Measured 2026-12-15: 5.823393500050e-5 J in both,
    # 1.5e-16 of the largest energy (2.5e-13 of the tally; 1.8 % against the tally after
    # YADE's last slip step, 5.928e-5 J); asserted at 1e-11 of the largest energy as the others
    Yb = y["energy_before_last_slip"]["reformDissip"]
    assert Yb > 0 and abs(L["reformDissip"] - Yb) / scale < 1e-11, (L["reformDissip"], Yb, Y["reformDissip"])


def test_elastic_scene_keeps_its_history_and_late_compute_is_refused(tmp_path):
    p = cc.fcc_packing(cells=2, periodic=False, seed=3)
    p["box"] = [[lo - 2e-3, hi + 2e-3] for lo, hi in p["box"]]
    p["bonds"] = cc.bond_list(p)
    r = cc.run_liggghts(p, cc.NI600, str(tmp_path / "el"), 1, steps=20, dt=1e-9, vel=1e3 * np.asarray(p["pos"]) * [1, 0, 0],
                        edit_scene=with_compute, extra=energy_print(20))
    assert len(next(iter(r["bonds"].values()))["hist"]) == cc.history_layout(False, False)["_size_elastic"]
    e = read_energy(str(tmp_path / "el"))
    assert e["E"]["bondElastic"][-1] > 0 and all(e["E"][n][-1] == 0 for n in NAMES if n != "bondElastic"), e["E"]
    # a slipping scene needs the per-bond memory: the compute must come before the pair style
    with pytest.raises(RuntimeError, match="define the compute BEFORE the pair_style line"):
        cc.run_liggghts(p, cc.SLIP_MAT, str(tmp_path / "late"), 1, steps=1, dt=1e-9, extra=["compute E all aniso_bond/energy"])

