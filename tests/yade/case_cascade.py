# Break cascade (issue 8, hard case): a periodic FCC block (4x4x4 cells, 256 spheres) stretched
# affinely along z to just below the tensile strength of its most loaded bonds (every bond of a
# direction carries the same traction in the perfect lattice, so the block is in equilibrium),
# then one of those bonds is cut (its interaction erased). Undamped, cell held fixed: no external
# work. The neighbours of the cut take its load, pass the strength, and the crack runs.
#
# Time step 0.1 of the guard's bound: the leapfrog's own energy error at the kinks of the contact
# force (a contact switching on between two steps) is O(dt^2); measured over the same 1.4e-4 s,
# balance residual 1.7e-3 of the released energy at 0.3 and 1.9e-4 at 0.1 of the bound (ratio
# 8.8 for a step 3x smaller).
# Figures for the test: bonds broken, no NaN, the energy balance
#     Phi_0 - E_cut = Phi + K + D_breakage + D_friction (+ slip, bending, twisting: off here)
# (Phi stored in bonds and contacts, K the time-centred kinetic energy), and the largest overlap
# of any contact (broken or never-bonded pair) against the bound from energy: two spheres that
# approach with relative kinetic energy K_rel can store at most K_rel in their normal spring,
# 1/2 k_n delta^2 <= K_rel <= K_max (the largest total kinetic energy of the run), so
#     delta_max <= sqrt(2 K_max / k_n).
import numpy as np
from common import *
from yade import Matrix3, PyRunner

a0 = 2 * np.sqrt(2) * R
N_CELLS, STRETCH, STEPS, FRACTION = 4, 4e-3, 2500, 0.1


def build(tensile):
    O.reset()
    O.periodic = True
    O.cell.setBox(N_CELLS * a0, N_CELLS * a0, N_CELLS * a0)
    mat = O.materials.append(ys.material(*NI600, tensileStrength=tensile, friction=0.5))
    ys.fcc_lattice(N_CELLS, a0, R, mat)
    O.engines = ys.engines(detection=1.01)
    O.dt = 1e-12
    nb = ys.bond_now()
    # affine stretch along z, velocities zero: the perfect lattice is in equilibrium
    F = np.diag([1, 1, 1 + STRETCH])
    O.cell.hSize = Matrix3(*(F @ mat3(O.cell.hSize)).flatten())
    for b in O.bodies:
        b.state.pos = Vector3(*(F @ vec(b.state.pos)))
    O.dt = 1e-30
    O.step()  # forces at the stretched state, nothing moves
    return nb


def traction(i):
    p = i.phys
    f = p.normalForce + p.shearForce
    l = O.bodies[i.id2].state.pos + O.cell.hSize * Vector3(*i.cellDist) - O.bodies[i.id1].state.pos
    return -f.dot(l.normalized()) / p.area  # tension positive


build(0)
sig = np.array([traction(i) for i in ys.bonds()])
sig_max = float(sig.max())
strength = 1.02 * sig_max  # 2 % above the most loaded bonds
nb = build(strength)
sig0 = np.array([traction(i) for i in ys.bonds()])
# bonds break every few steps here, and each break recomputes the estimate: the Gershgorin
# bound (docs/theory.md, 'Critical time step'), which the tolerances below were measured at
ys.guard().estimate = "gershgorin"
ys.set_critical_dt(FRACTION)
dt = O.dt
kn = max(i.phys.kn for i in O.interactions if i.isReal)  # contact stiffness kn = (A/L) C11*, the same for all pairs
ids = [b.id for b in O.bodies]
mass = np.array([O.bodies[i].state.mass for i in ids])
inert = np.array([O.bodies[i].state.inertia[0] for i in ids])
DISS = ("slipDissip", "bendingDissip", "twistingDissip", "breakageRelease", "frictionDissip", "reformDissip", "nonviscDamp")


def energy(name):
    return O.energy[name] if name in O.energy.keys() else 0.0


def kinetic():
    v = np.array([vec(O.bodies[i].state.vel) for i in ids])
    w = np.array([vec(O.bodies[i].state.angVel) for i in ids])
    F = np.array([vec(O.forces.f(i, sync=True)) for i in ids])
    T = np.array([vec(O.forces.t(i)) for i in ids])
    vp, wp = v + dt * F / mass[:, None], w + dt * T / inert[:, None]
    K_c = 0.5 * np.sum(mass * np.sum(v * vp, axis=1)) + 0.5 * np.sum(inert * np.sum(w * wp, axis=1))
    K_n = 0.5 * np.sum(mass * np.sum(v * v, axis=1)) + 0.5 * np.sum(inert * np.sum(w * w, axis=1))
    return K_c, K_n


rows, worst = [], {"overlap": 0.0, "contacts": 0, "K_max": 0.0, "nan": False}
state = {"last": -1}


def probe():
    if O.iter % 10 and O.iter != state["last"]:
        return  # the full scan every 10 steps, and at the last step
    K_c, K_n = kinetic()
    worst["K_max"] = max(worst["K_max"], K_c, K_n)
    nc = 0
    for i in O.interactions:
        if not i.isReal or i.phys.bonded:
            continue
        a, b = O.bodies[i.id1], O.bodies[i.id2]
        d = (b.state.pos + O.cell.hSize * Vector3(*i.cellDist) - a.state.pos).norm()
        ov = a.shape.radius + b.shape.radius - d
        if ov > 0:
            nc += 1
            worst["overlap"] = max(worst["overlap"], ov)
    worst["contacts"] = max(worst["contacts"], nc)
    if not all(np.isfinite(vec(O.bodies[k].state.pos)).all() for k in ids):
        worst["nan"] = True
    rows.append({"iter": O.iter, "stored": energy("bondElastic") + energy("contactElastic"), "K": K_c, "K_naive": K_n,
                 **{d: energy(d) for d in DISS}, "broken": nb - len(ys.bonds())})  # broken pairs that separate are dropped


O.engines = O.engines[:-1] + [PyRunner(command="probe()", iterPeriod=1), O.engines[-1]]  # before Newton
globals().update(locals())  # yade runs the script with separate locals: make its names visible to PyRunner and the functions
O.trackEnergy = True
state["last"] = O.iter
O.step()  # the pre-stressed state, tracked: Phi_0
Phi0 = rows[-1]["stored"]
# cut the most loaded bond nearest the centre of the cell
centre = 0.5 * np.array([O.cell.hSize[k, k] for k in range(3)])
cand = [i for i in ys.bonds() if traction(i) > 0.999 * sig_max]
cut = min(cand, key=lambda i: np.linalg.norm(vec(O.bodies[i.id1].state.pos) - centre))
law = ys.law()
E_before = law.elasticEnergy()
O.interactions.erase(cut.id1, cut.id2)
E_cut = E_before - law.elasticEnergy()
state["last"] = O.iter + STEPS - 1
O.run(STEPS, True)
a, e = rows[0], rows[-1]
D = {d: e[d] - a[d] for d in DISS}
lhs = Phi0 - E_cut
released = lhs - e["stored"]
res = (lhs - (e["stored"] + e["K"] + sum(D.values()))) / released
res_naive = (lhs - (e["stored"] + e["K_naive"] + sum(D.values()))) / released
worst_res = max(abs((lhs - (r["stored"] + r["K"] + sum(r[d] - a[d] for d in DISS))) / max(lhs - r["stored"], 1e-300)) for r in rows[5:])
write({"fraction": FRACTION, "bonds": nb, "sig_max": sig_max, "sig_min": float(sig0.min()), "strength": strength, "dt": dt, "steps": STEPS,
       "E_cut": E_cut, "Phi0": Phi0, "stored_end": e["stored"], "K_end": e["K"], "D": D, "released": released,
       "residual": res, "residual_naive": res_naive, "residual_worst": worst_res, "broken": e["broken"],
       "broken_curve": [(r["iter"], r["broken"]) for r in rows[::10]], "max_overlap": worst["overlap"], "contacts_max": worst["contacts"],
       "K_max": worst["K_max"], "kn": kn, "overlap_bound": float(np.sqrt(2 * worst["K_max"] / kn)), "nan": worst["nan"],
       "R": R})
print("broken", e["broken"], "residual", res, "naive", res_naive, "worst", worst_res, "overlap", worst["overlap"],
      "bound", np.sqrt(2 * worst["K_max"] / kn), "contacts", worst["contacts"], flush=True)
