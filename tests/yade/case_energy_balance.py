# Energy balance of a quasi-static simple shear with slip (issue 8, item 6): a periodic FCC
# single crystal (108 spheres, positions perturbed by 1 % of R before bonding, so the response
# is not affine and the spheres move and spin), bonds that slip (linear hardening) and whose
# moments turn plastic, sheared by the cell to 0.8 %: velGrad = gammaDot e_x (x) e_y, undamped.
#
# External work, midpoint rule in the stress (the stress at mid-step taken as the mean of the
# two end steps):
#     W = sum_n dt * 1/2 (V_n sigma_n + V_{n+1} sigma_{n+1}) : L,
#     sigma = -(1/V) sum_bonds f_b (x) l_ab   (full, not symmetrised: yade's utils.getStress()),
# which is the work the cell does on a periodic system whose particle velocities are
# fluctuations u = v - L x plus the mean field (YADE's homoDeform=2 makes du/dt = F/m exactly).
# Kinetic energy at the instant of the positions (step n, forces F_n): the time-centred form
#     K_n = 1/2 m u_{n-1/2} . u_{n+1/2} + 1/2 I w_{n-1/2} . w_{n+1/2},   u_{n+1/2} = u_{n-1/2} + dt F_n/m,
# with u_{n-1/2} = v_{n-1/2} - L x_{n-1} (the discrete fluctuation that the leapfrog advances
# by dt F/m exactly). Leapfrog work then telescopes exactly (docs/theory.md, "Energy").
# The probe (KineticProbe, CellWork, energy_sample) is in common.py.
# Also written: the naive K from the half-step velocities (what NewtonIntegrator reports as
# "kinetic") and the average of the two half-step velocities.
import sys

import numpy as np
from common import *
from yade import AnisoBondSlip, PyRunner, Matrix3

TAU0 = 60e6
a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4.0 / 3.0 * np.pi * R ** 3)  # sum V_i = cell volume
STEPS, STRAIN, FRACTION = 2500, 0.008, 0.3
# argument "reform": slipped bonds re-form past 0.3 % of the bond radius (several times each)
REFORM = 3e-3 if "reform" in sys.argv[1:] else 0.0

O.reset()
O.periodic = True
O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
# bending and twisting strengths low enough that the (small) relative rotations of a shear
# turn some moments plastic: they are booked, though they carry little energy here
mat = O.materials.append(ys.material(*NI600, tau0=TAU0, hardening="linear", h0=2e9, crystalConstants=NI600,
                                     bendingStrength=1e6, twistingStrength=0.5e6, reformDistance=REFORM))
rng = np.random.default_rng(7)
q = random_quat(rng)
ys.fcc_lattice(3, a0, R, mat, orientation=q)
for b in O.bodies:
    b.state.pos = b.state.pos + Vector3(*(0.01 * R * rng.normal(size=3)))
slip = AnisoBondSlip(volumeFactor=vf, label="slip")
runner = PyRunner(command="probe()", iterPeriod=1, label="runner")  # after the law and slip, before Newton
O.engines = ys.engines(detection=1.05, extra=[slip, runner])
runner.dead = True
O.dt = 1e-12
nb = ys.bond_now()
dt = ys.set_critical_dt(FRACTION)
rate = STRAIN / (STEPS * dt)
L = np.zeros((3, 3))
L[0, 1] = rate
DISS = ENERGY_DISS
ids = [b.id for b in O.bodies]
K = KineticProbe(ids, dt, L)  # time-centred, half-step and averaged kinetic energy (common.py)
work = CellWork(dt, L)
state = {"rows": []}


def snapshot():
    return {"iter": O.iter, "strain": float(O.cell.trsf[0, 1]), **energy_sample(K, work.W, forms=True),
            "slipping": slip.slippingCount, "tau": float(utils.getStress()[0, 1])}


def probe():
    work.step()
    if (O.iter - state["start"]) % 250 == 0:
        state["rows"].append(snapshot())


globals().update(locals())  # yade runs the script with separate locals: make its names visible to PyRunner and the functions
O.trackEnergy = True
O.cell.velGrad = Matrix3(*L.flatten())
O.step()  # the step that switches the mean field on (velocities get L x, spins the skew part)
state["start"] = O.iter
runner.dead = False
O.run(STEPS, True)
rows = state["rows"]
a, e = rows[0], rows[-1]
diss = {d: e[d] - a[d] for d in DISS}
D = sum(diss.values())
dE = e["stored"] - a["stored"]
res = lambda K: (e["W"] - (dE + (e[K] - a[K]) + D)) / e["W"]
curve = [(r["strain"], (r["W"] - (r["stored"] - a["stored"] + r["K"] - a["K"] + sum(r[d] - a[d] for d in DISS))) / max(r["W"], 1e-300),
          r["W"], r["stored"], r["K"], r["K_naive"], sum(r[d] for d in DISS), r["tau"]) for r in rows]
write({"bonds": nb, "dt": dt, "crit": ys.guard().criticalDt, "steps": STEPS, "W": e["W"], "stored": e["stored"], "dE": dE, "dK": e["K"] - a["K"],
       "K_end": e["K"], "K_naive_end": e["K_naive"], "diss": diss, "D": D, "residual": res("K"), "residual_naive": res("K_naive"),
       "residual_avg": res("K_avg"), "max_abs_residual_curve": float(max(abs(c[1]) for c in curve[4:])), "curve": curve,
       "slipping_end": e["slipping"], "gamma_max": float(max(i.phys.slipGamma for i in ys.bonds())),
       "plastic_rot_max": float(max(i.phys.plasticRotAcc for i in ys.bonds())), "broken": sum(1 for i in O.interactions if i.isReal and i.phys.broken),
       "energy_names": sorted(O.energy.keys()), "reformed": slip.reformedCount})
print("residual", res("K"), "naive", res("K_naive"), "avg", res("K_avg"), diss, flush=True)

# figure for docs/theory.md ("Energy"): ENERGY_PLOT=docs/figures/energy_balance.png scripts/yade tests/yade/case_energy_balance.py
if __import__("os").environ.get("ENERGY_PLOT"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    c = np.array(curve)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    g = 100 * c[:, 0]
    ax.plot(g, c[:, 2], "k-", lw=2, label="work of the cell W")
    ax.plot(g, c[:, 3] - c[0, 3] + c[:, 6] - c[0, 6] + c[:, 4] - c[0, 4], "r--", label="stored + kinetic + dissipated")
    ax.plot(g, c[:, 6] - c[0, 6], "b-", label="dissipated (slip, bending, twisting)")
    ax.plot(g, c[:, 3] - c[0, 3], "g-", label="stored in the bonds")
    ax.set_ylabel("energy [J]")
    ax.legend(fontsize=8)
    ax.set_title("simple shear of a 108-sphere crystal with slip, dt = 0.3 critical", fontsize=9)
    bx.semilogy(g[1:], np.abs(c[1:, 1]), "k.-", label="time-centred kinetic energy")
    nv = [(r["W"] - (r["stored"] - a["stored"] + r["K_naive"] - a["K_naive"] + sum(r[d] - a[d] for d in DISS))) / max(r["W"], 1e-300) for r in rows]
    bx.semilogy(g[1:], np.abs(nv[1:]), "r.-", label="half-step kinetic energy")
    bx.axhline(1e-3, color="gray", ls=":", label="issue's bar 1e-3")
    bx.set_xlabel("shear strain gamma_xy [%]")
    bx.set_ylabel("|balance residual| / W")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(__import__("os").environ["ENERGY_PLOT"], dpi=110)
