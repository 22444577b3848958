# Re-forming together with the volumetric term (issue 8; docs/theory.md "Re-forming with the
# volumetric term"). A periodic FCC single crystal (108 spheres, random orientation, positions
# perturbed by 1 % of R before bonding, so the response is not affine) with slipping bonds that
# re-form, and AnisoBondVolumetric (lambdaV 100 GPa), sheared by the cell, undamped.
# Modes (first argument):
#   shear       an extension along z to 0.3 % (so that the term is loaded: a simple shear alone
#               keeps J = 1), then simple shear to 0.8 % at constant volume, 0.3 of the critical step,
#               re-forming past 0.3 % of the bond radius (the scene of case_energy_balance.py
#               "reform" plus the term and the extension):
#               energy balance W = dPhi + dK + D with the term's energy and stress; the term's
#               stress step by step (does it jump where bonds re-form?); the energy the term
#               would have had, at the end, if its sites were rebuilt from the re-formed bonds'
#               arms (the former refusal's reason)
#   neighbours  the same crystal with new neighbours on (neighbourDistance -1, re-forming past 2 %,
#               the same extension, then shear to gamma = 0.2): the sites' neighbour sets change, the rule re-bases them and
#               books the energy; balance as above (sampled before AnisoBondSlip, as
#               case_reform_neighbours.py)
#   saveload    as case_save_load.py "full" with re-forming: run A N1 + N2 steps; run B N1 steps,
#               O.save, O.load, N2 steps; compared bit for bit
import os
import sys
import tempfile

import numpy as np
from common import *
from yade import AnisoBondSlip, AnisoBondVolumetric, PyRunner, Matrix3

MODE = sys.argv[1] if len(sys.argv) > 1 else "shear"
# studies (not used by the tests): lambdaV=, tau0=, reform=, steps= override the shear's values
OPT = dict(a.split("=", 1) for a in sys.argv[2:] if "=" in a)
a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4.0 / 3.0 * np.pi * R ** 3)  # sum V_i = cell volume
LAMBDA_V = float(OPT.get("lambdaV", 100e9))


def crystal(mat, seed, pert):
    O.reset()
    O.periodic = True
    O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
    mat = O.materials.append(mat)
    rng = np.random.default_rng(seed)
    ys.fcc_lattice(3, a0, R, mat, orientation=random_quat(rng))
    for b in O.bodies:
        b.state.pos = b.state.pos + Vector3(*(pert * R * rng.normal(size=3)))


def naive_site_energy(vol):
    """The term's energy if every site were rebuilt now from its bonds' formation arms (the
    re-formed bonds' arms are their current vectors): sum 1/2 lambdaV V_i (ln det F_i)^2."""
    H = mat3(O.cell.hSize)
    x = np.array([vec(b.state.pos) for b in O.bodies])
    nb = {i: ([], []) for i in range(len(O.bodies))}
    for I in ys.bonds():
        l0 = vec(I.phys.armA - I.phys.armB)
        l = x[I.id2] + H @ np.array([I.cellDist[k] for k in range(3)], float) - x[I.id1]
        nb[I.id1][0].append(l), nb[I.id1][1].append(l0)
        nb[I.id2][0].append(-l), nb[I.id2][1].append(-l0)
    E = 0.0
    for i, (l, l0) in nb.items():
        if len(l) < 3:
            continue
        l, l0 = np.array(l), np.array(l0)
        F = (l.T @ l0) @ np.linalg.inv(l0.T @ l0)
        E += 0.5 * vol.lambdaV * vol.volumeFactor * 4 / 3 * np.pi * R ** 3 * np.log(np.linalg.det(F)) ** 2
    return E


class Work:
    """Cell work with the bonds' Love-Weber stress plus the term's (its forces are not in the
    interactions): W = sum dt 1/2 (V_n s_n + V_{n+1} s_{n+1}) : L (as common.CellWork)."""

    def __init__(self, dt, L, vol):
        self.dt, self.L, self.vol, self.W, self.p = dt, L, vol, 0.0, None

    def step(self):
        S = mat3(utils.getStress()) + mat3(self.vol.stress)
        p = O.cell.volume * float(np.sum(S * self.L))
        if self.p is not None:
            self.W += 0.5 * (self.p + p) * self.dt
        self.p = p


def shear(neighbours):
    TAU0 = float(OPT.get("tau0", 60e6))
    if neighbours:
        STEPS, STRAIN, REFORM, DET, SEED, PERT = 1000, 0.2, 0.02, 1.05, 11, 0.02
        kw = {}
    else:
        STEPS, STRAIN, REFORM, DET, SEED, PERT = 2500, 0.008, 3e-3, 1.05, 7, 0.01
        kw = dict(bendingStrength=1e6, twistingStrength=0.5e6)
    REFORM = float(OPT.get("reform", REFORM))
    STRAIN *= int(OPT.get("steps", STEPS)) / STEPS  # a shorter or longer run at the same rate
    STEPS = int(OPT.get("steps", STEPS))
    crystal(ys.material(*NI600, tau0=TAU0, hardening="linear", h0=2e9, crystalConstants=NI600, reformDistance=REFORM, **kw), SEED, PERT)
    vol = AnisoBondVolumetric(lambdaV=LAMBDA_V, volumeFactor=vf, label="vol")
    slip = AnisoBondSlip(volumeFactor=vf, label="slip", neighbourDistance=-1 if neighbours else 0)
    runner = PyRunner(command="probe()", iterPeriod=1, label="runner")
    # the energy is sampled before AnisoBondSlip: it books a swap (reformDissip) at once, while the
    # stored energy changes with the next law step (docs/theory.md "New neighbours": sampled after
    # it, this shear shows spikes of 2.3e-6 of the work at two of its 26 samples, -1e-11 at the others)
    O.engines = ys.engines(detection=DET, extra=[vol, runner, slip])
    runner.dead = True
    O.dt = 1e-12
    nb = ys.bond_now()
    ys.guard().estimate = "gershgorin"  # bonds re-form every step: the cheaper bound
    dt = ys.set_critical_dt(0.3)
    L = np.zeros((3, 3))
    L[0, 1] = STRAIN / (STEPS * dt)
    O.trackEnergy = True
    # first an extension along z to 0.3 % (500 steps), so that the term is loaded (a simple shear
    # alone keeps J = 1), then the shear at constant volume, where the balance is taken: the
    # midpoint cell work of common.py is exact for the leapfrog at constant volume, while with the
    # cell's volume changing it is off by 2.7e-7 of the work (measured with the bonds alone,
    # elastic, no term)
    Lz = np.zeros((3, 3))
    Lz[2, 2] = 0.003 / (500 * dt)
    O.cell.velGrad = Matrix3(*Lz.flatten())
    O.run(500, True)
    K = KineticProbe(list(range(len(O.bodies))), dt, L)
    work = Work(dt, L, vol)
    st = {"rows": [], "sv": [], "reformed": [], "sites": []}

    def probe():
        work.step()
        st["sv"].append(mat3(vol.stress).flatten())
        st["reformed"].append(slip.reformedCount)
        st["sites"].append(vol.siteChangeCount)
        if (O.iter - st["start"]) % 100 == 0 or O.iter == st["start"] + STEPS - 1:
            st["rows"].append({"iter": O.iter, "strain": float(O.cell.trsf[0, 1]), **energy_sample(K, work.W), "vol": vol.energy,
                               "swap": vol.swapEnergy})

    globals().update(locals())
    O.cell.velGrad = Matrix3(*L.flatten())
    O.step()
    st["start"] = O.iter
    runner.dead = False
    O.run(STEPS, True)
    assert O.iter == st["start"] + STEPS, O.iter
    rows = st["rows"]
    a = rows[0]
    curve = [(r["strain"], balance_residual(r, a) if r is not a else 0.0) for r in rows]
    # the same without the sites' swap energy (what a change of neighbours moves, left unbooked)
    unbooked = [balance_residual(r, a) + (r["swap"] - a["swap"]) / r["W"] for r in rows[2:]]
    e = rows[-1]
    # the term's stress, step by step: relative size of its second difference, in steps right
    # after a re-forming (the sites are (re)built at the next evaluation) and in the others
    sv = np.array(st["sv"])
    ref = np.array(st["reformed"])
    d2 = np.linalg.norm(sv[2:] - 2 * sv[1:-1] + sv[:-2], axis=1) / np.linalg.norm(sv[1:-1], axis=1).clip(1e-300)
    d1 = np.linalg.norm(sv[1:] - sv[:-1], axis=1) / np.linalg.norm(sv[1:], axis=1).clip(1e-300)
    after = ref[1:-1] > ref[:-2]  # a re-forming in the step before the middle one
    out = {"mode": MODE, "bonds": nb, "bonds_end": len(ys.bonds()), "dt": dt, "steps": STEPS, "W": e["W"], "vol_energy_end": e["vol"],
           "residual": curve[-1][1], "max_abs_residual_curve": float(max(abs(c[1]) for c in curve[2:])), "curve": curve,
           "max_abs_residual_unbooked": float(max(abs(u) for u in unbooked)), "reformed": slip.reformedCount, "new_bonds": slip.newBondCount, "released": slip.releasedCount,
           "site_changes": vol.siteChangeCount, "swap_energy": vol.swapEnergy, "reformDissip": e["reformDissip"] - a["reformDissip"],
           "slipDissip": e["slipDissip"] - a["slipDissip"], "stored_end": e["stored"], "sites": vol.siteCount,
           "steps_after_reform": int(after.sum()), "d2_after_reform_max": float(d2[after].max()) if after.any() else None,
           "d2_other_max": float(d2[~after].max()) if (~after).any() else None, "d1_median": float(np.median(d1[5:])),
           "vol_stress_end": float(np.linalg.norm(sv[-1]))}
    if not neighbours:
        out["naive_energy_end"] = naive_site_energy(vol)
        out["reformed_bonds_end"] = sum(1 for i in ys.bonds() if i.phys.reformCount > 0)
    return out


def saveload():
    N1, N2 = 300, 300

    def build():
        crystal(ys.material(*NI600, tau0=30e6, hardening="linear", h0=2e9, crystalConstants=NI600, reformDistance=1e-3), 2, 0.01)
        vol = AnisoBondVolumetric(lambdaV=LAMBDA_V, volumeFactor=vf, label="vol")
        slip = AnisoBondSlip(volumeFactor=vf, label="slip")
        O.engines = ys.engines(detection=1.01, extra=[vol, slip])
        O.dt = 1e-12
        ys.bond_now()
        ys.guard().estimate = "gershgorin"
        ys.set_critical_dt(0.5)
        O.cell.velGrad = Matrix3(0, 0, 0, 0, 0, 0, 0, 0, 3e-3 / ((N1 + N2) * O.dt))

    def snap():
        bodies = np.array([[*b.state.pos, *b.state.ori, *b.state.vel, *b.state.angVel] for b in O.bodies])
        bonds = sorted((i.id1, i.id2, *i.phys.normalForce, *i.phys.shearForce, *i.phys.plasticDisp, i.phys.slipGamma, i.phys.reformCount)
                       for i in ys.bonds())
        f = np.array([[*O.forces.f(b.id, sync=True)] for b in O.bodies])
        return bodies, np.array(bonds), f

    build()
    O.run(N1 + N2, True)
    ref = snap()
    vol = [e for e in O.engines if isinstance(e, AnisoBondVolumetric)][0]
    ref_vol = (vol.energy, np.array(mat3(vol.stress)))
    reformed_total = sum(i.phys.reformCount for i in ys.bonds())
    build()
    O.run(N1, True)
    reformed_at_save = sum(i.phys.reformCount for i in ys.bonds())
    path = os.path.join(tempfile.mkdtemp(), "mid.bin.gz")
    O.save(path)
    O.load(path)
    O.run(N2, True)
    cur = snap()
    vol = [e for e in O.engines if isinstance(e, AnisoBondVolumetric)][0]
    vol_state = (vol.energy, np.array(mat3(vol.stress)), vol.siteChangeCount)
    # the same load without the saved references (taken from the bonds' arms again, as a site
    # rebuilt from its re-formed bonds would be): the check can fail
    O.load(path)
    [e for e in O.engines if isinstance(e, AnisoBondVolumetric)][0].resetReferences()
    O.run(N2, True)
    reset = snap()
    d = np.abs(cur[0] - ref[0]).max(axis=0)
    return {"mode": MODE, "pos": float(d[:3].max()), "ori": float(d[3:7].max()), "vel": float(d[7:10].max()), "angvel": float(d[10:].max()),
            "bonds": float(np.abs(cur[1] - ref[1]).max()) if cur[1].shape == ref[1].shape else None,
            "forces": float(np.abs(cur[2] - ref[2]).max()), "vol_energy": abs(vol_state[0] - ref_vol[0]), "vol_energy_ref": ref_vol[0],
            "vol_stress": float(np.abs(vol_state[1] - ref_vol[1]).max()), "bond_count": [len(ref[1]), len(cur[1])],
            "reformed_at_save": int(reformed_at_save), "reformed_total": int(reformed_total), "site_changes": vol_state[2],
            "reset_pos": float(np.abs(reset[0] - ref[0])[:, :3].max()), "reset_forces": float(np.abs(reset[2] - ref[2]).max()),
            "iter": O.iter, "force_scale": float(np.abs(ref[2]).max())}


if MODE == "saveload":
    write(saveload())
else:
    r = shear(MODE == "neighbours")
    print({k: v for k, v in r.items() if k != "curve"}, flush=True)
    write(r)
