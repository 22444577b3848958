# New neighbours at large strain (issue 8, item 3): a periodic FCC single crystal (108 spheres,
# random orientation, positions perturbed by 2 % of R before bonding) with slipping, re-forming
# bonds, sheared by the cell to gamma_xy = 0.6, undamped. When a particle re-forms a bond, its
# bonds beyond the bonding distance are released and its unbonded pairs within it are bonded
# (crystal_bond/reform.hpp, docs/theory.md "New neighbours"). Measured along the path:
#   * the bonded coordination Z_b = 2 bonds / N and the packing's geometric coordination within
#     the bonding distance, Z_g = 2 #{pairs: |x_b - x_a| <= f (r_a + r_b)} / N, computed here
#     from the positions alone (all periodic images), independently of the plugin;
#   * the energy balance W = dPhi + dK + D (time-centred K, midpoint work of the cell, as
#     case_energy_balance.py), with reformDissip booking the swaps and releases;
#   * the force of every new bond over its first steps against the pair's force before.
# Arguments: "off" (neighbourDistance = 0: re-forming keeps its pairs, the old behaviour),
# "reverse" (the same spheres in the opposite id order: every pair's particles swap roles),
# "steps=N" (shorter run), "plot=FILE" (figure of Z against strain).
import sys

import numpy as np
from common import *
from yade import AnisoBondSlip, PyRunner, Matrix3

args = dict(a.split("=", 1) if "=" in a else (a, "1") for a in sys.argv[1:])
OFF, REVERSE = "off" in args, "reverse" in args
TAU0, REFORM, DET = 60e6, 0.02, 1.05
STRAIN = 0.6
STEPS = int(args.get("steps", 3000))
FULL = 3000  # the rate is that of the full run, so a shorter run is its beginning
FRACTION = 0.3
a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4.0 / 3.0 * np.pi * R ** 3)

O.reset()
O.periodic = True
O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
mat = O.materials.append(ys.material(*NI600, tau0=TAU0, hardening="linear", h0=2e9, crystalConstants=NI600, reformDistance=REFORM))
rng = np.random.default_rng(11)
q = random_quat(rng)
ys.fcc_lattice(3, a0, R, mat, orientation=q)
pert = 0.02 * R * rng.normal(size=(len(O.bodies), 3))
spheres = [(Vector3(b.state.pos) + Vector3(*pert[b.id]), Quaternion(b.state.ori)) for b in O.bodies]
if REVERSE:
    spheres = spheres[::-1]
O.bodies.clear()
for x, qq in spheres:
    s = utils.sphere(x, R, material=mat)
    s.state.ori = qq
    O.bodies.append(s)
N = len(O.bodies)
orig = list(range(N))[::-1] if REVERSE else list(range(N))  # id -> index in the unreversed scene
slip = AnisoBondSlip(volumeFactor=vf, label="slip", neighbourDistance=0 if OFF else -1)
runner = PyRunner(command="probe()", iterPeriod=1, label="runner")
O.engines = ys.engines(detection=DET, extra=[slip, runner])
runner.dead = True
O.dt = 1e-12
nb0 = ys.bond_now()
# the step the bars below were measured at (the Gershgorin bound: the new bonds' first-step
# force jump is K v dt); bonds re-form every few steps, where the bound is the cheaper estimate
ys.guard().estimate = "gershgorin"
dt = ys.set_critical_dt(FRACTION)
rate = STRAIN / (FULL * dt)
L = np.zeros((3, 3))
L[0, 1] = rate
DISS = ("slipDissip", "bendingDissip", "twistingDissip", "breakageRelease", "frictionDissip", "reformDissip", "nonviscDamp")
ids = list(range(N))
mass = np.array([O.bodies[i].state.mass for i in ids])
inert = np.array([O.bodies[i].state.inertia[0] for i in ids])
state = {"W": 0.0, "p": None, "rows": [], "prev": {}, "watch": {}, "jumps": []}


def energy(name):
    return O.energy[name] if name in O.energy.keys() else 0.0


def positions():
    return np.array([vec(O.bodies[i].state.pos) for i in ids])


def geometric_pairs(x):
    """pairs within DET (r_a + r_b), over all periodic images of the (sheared) cell"""
    H = mat3(O.cell.hSize)
    n = 0
    for i in range(N):
        d = x - x[i]
        for sx in (-1, 0, 1):
            for sy in (-1, 0, 1):
                for sz in (-1, 0, 1):
                    dd = d + H @ np.array([sx, sy, sz], float)
                    r = np.linalg.norm(dd, axis=1)
                    n += int(np.sum((r <= DET * 2 * R) & (r > 0)))
    return n // 2


def kinetic(x):
    v = np.array([vec(O.bodies[i].state.vel) for i in ids])
    w = np.array([vec(O.bodies[i].state.angVel) for i in ids])
    F = np.array([vec(O.forces.f(i, sync=True)) for i in ids])
    T = np.array([vec(O.forces.t(i)) for i in ids])
    um = v - (x - dt * v) @ L.T
    up = um + dt * F / mass[:, None]
    wp = w + dt * T / inert[:, None]
    return 0.5 * np.sum(mass * np.sum(um * up, axis=1)) + 0.5 * np.sum(inert * np.sum(w * wp, axis=1))


def pair_forces():
    """force on body 2 of every real pair (bond or contact), keyed by the pair's original indices"""
    out = {}
    for i in O.interactions:
        if not i.isReal:
            continue
        k = tuple(sorted((orig[i.id1], orig[i.id2])))
        f = vec(i.phys.normalForce + i.phys.shearForce)
        l = vec(O.bodies[i.id2].state.pos - O.bodies[i.id1].state.pos + O.cell.hSize * i.cellDist)
        out[k] = (f.dot(l) / np.linalg.norm(l), np.linalg.norm(f), bool(i.phys.bonded), f if orig[i.id1] < orig[i.id2] else -f)
    return out


def probe():
    S = utils.getStress()
    p = O.cell.volume * sum(S[i, j] * L[i, j] for i in range(3) for j in range(3))
    if state["p"] is not None:
        state["W"] += 0.5 * (state["p"] + p) * dt
    state["p"] = p
    # force continuity of new bonds: the pair's normal force (along the branch) in the step the
    # bond first acts against the step before (a contact's, or zero for a gap), relative to
    # the bond forces of the crystal (the median bond force)
    cur = pair_forces()
    # a bond formed in the last step acts first in this one (the runner runs after AnisoBondSlip)
    for k, before in state.get("pending", []):
        if k in cur and cur[k][2]:
            state["jumps"].append((O.iter, k, before, cur[k][0]))
    state["pending"] = []
    for k, (fn, fm, bonded, _) in cur.items():
        before = state["prev"].get(k)
        if bonded and (before is None or not before[2]):
            state["pending"].append((k, 0.0 if before is None else before[0]))
    state["prev"] = cur
    if (O.iter - state["start"]) % 250 == 0 or O.iter == state["start"] + STEPS - 1:
        x = positions()
        bonds = ys.bonds()
        state["rows"].append({"iter": O.iter, "strain": float(O.cell.trsf[0, 1]), "bonds": len(bonds), "Zb": 2.0 * len(bonds) / N,
                              "Zg": 2.0 * geometric_pairs(x) / N, "new": slip.newBondCount, "released": slip.releasedCount,
                              "reformed": slip.reformedCount, "W": state["W"], "stored": energy("bondElastic") + energy("contactElastic"),
                              "K": kinetic(x), **{d: energy(d) for d in DISS}, "tau": float(utils.getStress()[0, 1]),
                              "fmed": float(np.median([v[1] for v in cur.values() if v[2]]))})


globals().update(locals())
O.trackEnergy = True
O.cell.velGrad = Matrix3(*L.flatten())
O.step()
state["start"] = O.iter
state["prev"] = pair_forces()
runner.dead = False
it0 = O.iter
O.run(STEPS, True)
assert O.iter == it0 + STEPS, (O.iter, it0)  # O.wait() may return without raising (YADE quirk)
rows = state["rows"]
a, e = rows[0], rows[-1]
resid = [(r["W"] - (r["stored"] - a["stored"] + r["K"] - a["K"] + sum(r[d] - a[d] for d in DISS))) / max(r["W"], 1e-300) for r in rows]
fmed = float(np.median([r["fmed"] for r in rows]))
jumps = [abs(j[3] - j[2]) / fmed for j in state["jumps"]]
final = sorted((k, v[3].tolist()) for k, v in pair_forces().items() if v[2])
res = {"off": OFF, "reverse": REVERSE, "N": N, "bonds0": nb0, "steps": STEPS, "dt": dt, "crit": ys.guard().criticalDt,
       "rows": rows, "residual": resid[-1], "max_abs_residual": float(max(abs(x) for x in resid[1:])),
       "new": slip.newBondCount, "released": slip.releasedCount, "reformed": slip.reformedCount,
       "new_bond_events": len(state["jumps"]), "max_jump": float(max(jumps)) if jumps else 0.0,
       "new_on_contacts": sum(1 for j in state["jumps"] if j[2] != 0.0), "fmed": fmed,
       "broken": sum(1 for i in O.interactions if i.isReal and i.phys.broken),
       "final_bond_pairs": [k for k, _ in final], "final_forces": [f for _, f in final],
       "gamma_new_max": float(max([i.phys.slipGamma for i in ys.bonds()] or [0]))}
write(res)
print({k: v for k, v in res.items() if k not in ("rows", "final_bond_pairs", "final_forces")}, flush=True)
for r in rows:
    print(f"{r['strain']:.3f} Zb {r['Zb']:.2f} Zg {r['Zg']:.2f} new {r['new']} rel {r['released']} reformed {r['reformed']}", flush=True)

if "plot" in args:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4))
    g = [r["strain"] for r in rows]
    ax.plot(g, [r["Zb"] for r in rows], "k-", lw=2, label="bonded coordination 2 bonds / N")
    ax.plot(g, [r["Zg"] for r in rows], "r--", label=f"geometric: pairs within {DET} (r_a + r_b)")
    for off in ([args["off_json"]] if "off_json" in args else []):
        import json
        ro = json.load(open(off))["rows"]
        ax.plot([r["strain"] for r in ro], [r["Zb"] for r in ro], "b:", label="bonded, re-forming without new neighbours")
    ax.set_xlabel("shear strain gamma_xy")
    ax.set_ylabel("coordination")
    ax.legend(fontsize=8)
    ax.set_title("108-sphere crystal, slip + re-forming, simple shear", fontsize=9)
    fig.tight_layout()
    fig.savefig(args["plot"], dpi=110)
