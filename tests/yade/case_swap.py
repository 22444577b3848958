# Swap invariance of slip with re-forming (issue 8 hard case "swap the two particles of every
# bond: identical results"). The scene of case_reform_neighbours.py (periodic FCC crystal, 108
# spheres, random orientation, positions perturbed by 2 % of R, tau0 60 MPa with linear
# hardening, re-forming at 2 % of the bond radius, new neighbours on, simple shear, undamped)
# is run up to four times in one process:
#   base     : as built;
#   reversed : the same spheres in the opposite id order, so that every bond's particles swap
#              roles (id1 <-> id2) and every sum over bonds or particles runs in another order;
#   ulp      : as built, with one coordinate of one sphere moved by one unit in the last place
#              (a perturbation the physics cannot tell from none);
#   ulp_all  : every coordinate of every sphere moved by one ulp up or down (seeded), a
#              perturbation of the size of the round-off a different summation order makes.
# Step by step, the largest position difference of each against base (in R) and the relative
# stress difference are recorded: if the reversed run departs from base like the ulp run does,
# the swap difference is round-off amplified by the scene, not an order dependence.
# Arguments: "steps=N" (default 300), "off" (neighbourDistance = 0), "damping=D",
# "rate=F" (multiplier of the shear rate), "kinematic" (every sphere moves with the cell: no
# dynamics), "runs=reversed,ulp,ulp_all" (which runs besides base), "plot=FILE" (figure;
# "kin_json=FILE" adds the reversed curve of a kinematic run).
import sys

import numpy as np
from common import *
from yade import AnisoBondSlip, Matrix3

args = dict(a.split("=", 1) if "=" in a else (a, "1") for a in sys.argv[1:])
STEPS = int(args.get("steps", 300))
OFF = "off" in args
DAMPING = float(args.get("damping", 0))
RATE = float(args.get("rate", 1))
KINEMATIC = "kinematic" in args  # every sphere moves with the cell (prescribed): no dynamics
TAU0, REFORM, DET = 60e6, 0.02, 1.05
a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4.0 / 3.0 * np.pi * R ** 3)


def run(reverse=False, ulp=False, ulp_all=False):
    O.reset()
    mat, spheres = perturbed_fcc_crystal(TAU0, REFORM, a0)
    if ulp:
        spheres[5][0][0] = np.nextafter(spheres[5][0][0], np.inf)
    if ulp_all:  # every coordinate of every sphere one ulp up or down (seeded)
        sgn = np.random.default_rng(3).choice([-np.inf, np.inf], size=(len(spheres), 3))
        for k, (x, _) in enumerate(spheres):
            x[:] = np.nextafter(x, sgn[k])
    N = len(spheres)
    order = list(range(N))[::-1] if reverse else list(range(N))  # id -> index in the base scene
    O.bodies.clear()
    for k in order:
        s = utils.sphere(Vector3(*spheres[k][0]), R, material=mat)
        s.state.ori = spheres[k][1]
        O.bodies.append(s)
    slip = AnisoBondSlip(volumeFactor=vf, label="slip", neighbourDistance=0 if OFF else -1)
    O.engines = ys.engines(detection=DET, damping=DAMPING, extra=[slip])
    O.dt = 1e-12
    ys.bond_now()
    ys.guard().estimate = "gershgorin"  # the step of case_reform_neighbours.py
    dt = ys.set_critical_dt(0.3)
    L = np.zeros((3, 3))
    L[0, 1] = RATE * 0.6 / (3000 * dt)
    O.cell.velGrad = Matrix3(*L.flatten())
    if KINEMATIC:
        for b in O.bodies:
            b.state.blockedDOFs = "xyzXYZ"
            b.state.vel = Vector3(*(L @ vec(b.state.pos)))
            b.state.angVel = Vector3(0, 0, 0)
    inv = np.argsort(order)  # base index -> id
    X, S, C = [], [], []
    for n in range(STEPS):
        O.step()
        X.append(np.array([vec(O.bodies[int(inv[k])].state.pos) for k in range(N)]))
        S.append(mat3(utils.getStress()))
        C.append((slip.reformedCount, slip.slippingCount, slip.newBondCount, slip.releasedCount))
    assert O.iter >= STEPS, O.iter  # O.wait() may return without raising (YADE quirk)
    # every bond's state keyed by its particles' base indices (k1 < k2); a swapped bond's
    # relative displacement, hence its plastic displacement, changes sign
    bonds = {}
    for i in O.interactions:
        if i.isReal and i.phys.bonded:
            k1, k2 = order[i.id1], order[i.id2]
            sgn = 1.0 if k1 < k2 else -1.0
            bonds[(min(k1, k2), max(k1, k2))] = (sgn * vec(i.phys.plasticDisp), i.phys.slipGamma, i.phys.reformCount,
                                                 sgn * vec(i.phys.normalForce + i.phys.shearForce))
    return np.array(X), np.array(S), np.array(C), bonds


RUNS = args.get("runs", "reversed,ulp,ulp_all").split(",")
Xb, Sb, Cb, Bb = run()
out = {name: run(reverse=name == "reversed", ulp=name == "ulp", ulp_all=name == "ulp_all") for name in RUNS}


def dpos(X):
    return np.abs(X - Xb).max(axis=(1, 2)) / R


def dstress(S):
    return np.abs(S - Sb).max(axis=(1, 2)) / np.abs(Sb).max()  # of the run's largest stress component


def dbonds(B):
    """final per-bond differences: same bond set, plastic displacement and force relative to
    their largest, slip, re-forming counts"""
    same = set(B) == set(Bb)
    keys = sorted(set(B) & set(Bb))
    dp = max(np.abs(B[k][0] - Bb[k][0]).max() for k in keys) / max(np.abs(Bb[k][0]).max() for k in keys)
    df = max(np.abs(B[k][3] - Bb[k][3]).max() for k in keys) / max(np.abs(Bb[k][3]).max() for k in keys)
    dg = max(abs(B[k][1] - Bb[k][1]) for k in keys) / max(Bb[k][1] for k in keys)
    nr = sum(B[k][2] != Bb[k][2] for k in keys)
    return {"same_bond_set": same, "bonds": len(Bb), "dplastic": float(dp), "dforce": float(df), "dgamma": float(dg),
            "reform_count_differs": int(nr), "reforms": int(sum(v[2] for v in Bb.values()))}


res = {"steps": STEPS, "off": OFF, "damping": DAMPING, "rate": RATE, "kinematic": KINEMATIC, "runs": RUNS,
       "counts_base": Cb.tolist(), "stress_max": float(np.abs(Sb).max())}
for name, (X, S, C, B) in out.items():
    res[f"dpos_{name}"] = dpos(X).tolist()
    res[f"dstress_{name}"] = dstress(S).tolist()
    res[f"counts_{name}"] = C.tolist()
    res[f"first_count_change_{name}"] = int(np.argmax(np.any(C != Cb, axis=1))) if np.any(C != Cb) else -1
    res[f"final_{name}"] = dbonds(B)
write(res)
for n in list(range(0, STEPS, max(1, STEPS // 30))) + [STEPS - 1]:
    print(f"step {n + 1:4d} " + "  ".join(f"{k}: dpos {res['dpos_' + k][n]:.2e} dstress {res['dstress_' + k][n]:.2e}" for k in RUNS)
          + f"  reformed {Cb[n][0]} slipping {Cb[n][1]}", flush=True)
for k in RUNS:
    print(k, "first count change", res[f"first_count_change_{k}"], res[f"final_{k}"], flush=True)

if "plot" in args:  # the figure of docs/validation.md, "Swap invariance"
    import json
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    st = np.arange(1, STEPS + 1)
    sty = {"reversed": ("k-", "ids reversed (every bond's particles swapped)"),
           "ulp": ("b--", "one coordinate of one sphere + 1 ulp"), "ulp_all": ("g:", "every coordinate +-1 ulp")}
    for k in RUNS:
        ax.semilogy(st, np.maximum(res["dstress_" + k], 1e-17), sty[k][0], label=sty[k][1] + " (dynamic)")
    if "kin_json" in args:
        rk = json.load(open(args["kin_json"]))
        ax.semilogy(np.arange(1, rk["steps"] + 1), np.maximum(rk["dstress_reversed"], 1e-17), "r-", lw=1,
                    label="ids reversed, motion prescribed (kinematic)")
    ax.set_xlabel("step")
    ax.set_ylabel("max |stress - base| / max |stress|")
    ax.set_ylim(1e-17, 1)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title("108-sphere crystal, slip + re-forming + new neighbours, simple shear", fontsize=9)
    fig.tight_layout()
    fig.savefig(args["plot"], dpi=110)
