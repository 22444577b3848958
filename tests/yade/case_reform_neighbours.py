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
mat, spheres = perturbed_fcc_crystal(TAU0, REFORM, a0)
spheres = [(Vector3(*x), qq) for x, qq in spheres]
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
# the energy is sampled before AnisoBondSlip (energy_runner): the slip engine books a swap's
# energy change (reformDissip) at once, while the stored energy changes with the next law step,
# so a sample taken after it would be off by the swaps of its own step; the pair scan runs after it
energy_runner = PyRunner(command="probe_energy()", iterPeriod=1, label="energy_runner")
runner = PyRunner(command="probe()", iterPeriod=1, label="runner")
O.engines = ys.engines(detection=DET, extra=[energy_runner, slip, runner])
runner.dead = energy_runner.dead = True
O.dt = 1e-12
nb0 = ys.bond_now()
# the step the bars below were measured at (the Gershgorin bound: the new bonds' first-step
# force jump is K v dt); bonds re-form every few steps, where the bound is the cheaper estimate
ys.guard().estimate = "gershgorin"
dt = ys.set_critical_dt(FRACTION)
rate = STRAIN / (FULL * dt)
L = np.zeros((3, 3))
L[0, 1] = rate
DISS = ENERGY_DISS
ids = list(range(N))
K = KineticProbe(ids, dt, L)  # time-centred kinetic energy, cell work (common.py)
work = CellWork(dt, L)
state = {"rows": [], "bonded": set(), "counts": None, "watch": [], "jumps": [], "on_contacts": 0, "rescan": False}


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


def bonded_pairs():
    return {tuple(sorted((orig[i.id1], orig[i.id2]))): i for i in O.interactions if i.isReal and i.phys.bonded}


def probe_energy():
    work.step()
    if (O.iter - state["start"]) % 250 == 0 or O.iter == state["start"] + STEPS - 1:
        state["energy"] = energy_sample(K, work.W)


def probe():
    # force continuity of new bonds: the pair's normal force (along the branch) in the step the
    # bond first acts (this runner runs after AnisoBondSlip, so a bond formed in step n acts
    # first in step n+1) against the pair's force before it, relative to the median bond force
    # of the crystal. Before: zero for a pair with a gap at the formation step (no contact
    # force); a pair that was a touching contact is counted in on_contacts (none measured).
    # The pairs are scanned only in steps where the plugin's counts changed (not every step).
    for k, I in state["watch"]:
        if I.isReal and I.phys.bonded:
            f = vec(I.phys.normalForce + I.phys.shearForce)
            l = vec(O.bodies[I.id2].state.pos - O.bodies[I.id1].state.pos + O.cell.hSize * I.cellDist)
            state["jumps"].append((O.iter, k, 0.0, float(f.dot(l) / np.linalg.norm(l))))
    state["watch"] = []
    counts = (slip.newBondCount, slip.releasedCount)
    # a released bond leaves in the next law step: scan the step after a change as well
    if counts != state["counts"] or state["rescan"]:
        state["rescan"] = counts != state["counts"]
        cur = bonded_pairs()
        if state["counts"] is not None:
            for k in sorted(set(cur) - state["bonded"]):
                I = cur[k]
                l = vec(O.bodies[I.id2].state.pos - O.bodies[I.id1].state.pos + O.cell.hSize * I.cellDist)
                if np.linalg.norm(l) < 2 * R:  # overlapping at formation: it was a contact
                    state["on_contacts"] += 1
                else:
                    state["watch"].append((k, I))
        state["bonded"], state["counts"] = set(cur), counts
    if (O.iter - state["start"]) % 250 == 0 or O.iter == state["start"] + STEPS - 1:
        x = K.positions()
        cur = pair_forces()
        nbonds = sum(1 for v in cur.values() if v[2])
        state["rows"].append({"iter": O.iter, "strain": float(O.cell.trsf[0, 1]), "bonds": nbonds, "Zb": 2.0 * nbonds / N,
                              "Zg": 2.0 * geometric_pairs(x) / N, "new": slip.newBondCount, "released": slip.releasedCount,
                              "reformed": slip.reformedCount, **state["energy"], "tau": float(utils.getStress()[0, 1]),
                              "fmed": float(np.median([v[1] for v in cur.values() if v[2]]))})


globals().update(locals())
O.trackEnergy = True
O.cell.velGrad = Matrix3(*L.flatten())
O.step()
state["start"] = O.iter
runner.dead = energy_runner.dead = False
it0 = O.iter
O.run(STEPS, True)
assert O.iter == it0 + STEPS, (O.iter, it0)  # O.wait() may return without raising (YADE quirk)
rows = state["rows"]
a, e = rows[0], rows[-1]
resid = [balance_residual(r, a) for r in rows]
fmed = float(np.median([r["fmed"] for r in rows]))
jumps = [abs(j[3] - j[2]) / fmed for j in state["jumps"]]
final = sorted((k, v[3].tolist()) for k, v in pair_forces().items() if v[2])
res = {"off": OFF, "reverse": REVERSE, "N": N, "bonds0": nb0, "steps": STEPS, "dt": dt, "crit": ys.guard().criticalDt,
       "rows": rows, "residual": resid[-1], "max_abs_residual": float(max(abs(x) for x in resid[1:])),
       "new": slip.newBondCount, "released": slip.releasedCount, "reformed": slip.reformedCount,
       "new_bond_events": len(state["jumps"]), "max_jump": float(max(jumps)) if jumps else 0.0,
       "new_on_contacts": state["on_contacts"], "fmed": fmed,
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
