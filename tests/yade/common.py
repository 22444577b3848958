"""Shared bits of the YADE test cases (run inside YADE through scripts/yade)."""
import json
import os

import numpy as np
from yade import O, utils, Quaternion, Vector3

from crystal_dem import yadescene as ys
from crystal_dem import cubic

NI600 = (221e9, 145e9, 102e9)  # Pa, Ni at 600 C (reference.toml)
R = 1e-3


def write(result):
    """Write the case's measured figures to $CASE_OUT (JSON) for pytest to judge."""
    with open(os.environ["CASE_OUT"], "w") as f:
        json.dump(result, f, indent=1)


def errtext(fn):
    """Call fn; "no error", or "<ExceptionType>: <message>" of what it raised, for the JSON."""
    try:
        fn()
        return "no error"
    except Exception as e:
        return f"{type(e).__name__}: {e}"


def random_unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def random_quat(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return Quaternion(*q)  # (w, x, y, z)


def mat3(m):
    return np.array([[m[i, j] for j in range(3)] for i in range(3)])


def qmat(q):
    return mat3(q.toRotationMatrix())


def vec(v):
    return np.array([v[0], v[1], v[2]])


def pair_scene(n, qa, qb, mat_kwargs=None, fixed=True, constants=NI600, r=R, rb=None):
    """Two spheres of radii r and rb (default r) touching along unit n, bonded; returns their ids."""
    rb = r if rb is None else rb
    O.reset()
    mat = O.materials.append(ys.material(*constants, **(mat_kwargs or {})))
    a = utils.sphere((0, 0, 0), r, material=mat, fixed=fixed)
    b = utils.sphere(tuple((r + rb) * np.asarray(n)), rb, material=mat, fixed=fixed)
    ids = O.bodies.append([a, b])
    O.bodies[ids[0]].state.ori = qa
    O.bodies[ids[1]].state.ori = qb
    O.engines = ys.engines(detection=1.01)  # touching to round-off: detect with a margin
    O.dt = 1e-9
    nb = ys.bond_now()
    assert nb == 1, nb
    return ids


def fcc_cluster(a0, cells=1):
    """Positions of an FCC block (lattice constant a0) with nearest neighbours 2R apart."""
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    pts = []
    for i in range(cells + 1):
        for j in range(cells + 1):
            for k in range(cells + 1):
                for b in base:
                    p = (np.array([i, j, k]) + b)
                    if np.all(p <= cells + 1e-9):
                        pts.append(p * a0)
    return np.unique(np.round(np.array(pts), 12), axis=0)


# --- Energy probe (issue 8, item 6; docs/theory.md "Energy") -----------------------------
# Run from a PyRunner placed after the law and AnisoBondSlip and before NewtonIntegrator
# (O.engines = ys.engines(extra=[..., runner])): the forces F_n of the step are complete, the
# velocities are still the half-step v_{n-1/2}. Used by case_energy_balance.py,
# case_reform_neighbours.py and case_energy_breakage.py.
ENERGY_DISS = ("slipDissip", "bendingDissip", "twistingDissip", "breakageRelease", "frictionDissip", "reformDissip", "nonviscDamp")


def energy_of(name):
    """O.energy[name], 0 when the tally does not exist (yet)."""
    return O.energy[name] if name in O.energy.keys() else 0.0


def stored_energy():
    return energy_of("bondElastic") + energy_of("contactElastic") + energy_of("volumetricElastic")


class KineticProbe:
    """Kinetic energy at the instant of the positions x_n, for the leapfrog: the time-centred
        K_n = 1/2 m u_{n-1/2} . u_{n+1/2} + 1/2 I w_{n-1/2} . w_{n+1/2},  u_{n+1/2} = u_{n-1/2} + dt F_n/m,
    with u = v - L x the fluctuation of a periodic cell of velocity gradient L (u_{n-1/2} =
    v_{n-1/2} - L x_{n-1}, which the leapfrog advances by dt F/m exactly; L = 0 without a cell),
    and two O(dt^2)-offset forms for comparison: YADE's half-step "kinetic" and the mean of the
    two half-step velocities. One vectorised pass over the bodies (numpy)."""

    def __init__(self, ids, dt, L=None):
        self.ids, self.dt = list(ids), dt
        self.L = np.zeros((3, 3)) if L is None else np.asarray(L, float)
        self.mass = np.array([O.bodies[i].state.mass for i in self.ids])
        self.inert = np.array([O.bodies[i].state.inertia[0] for i in self.ids])

    def positions(self):
        return np.array([vec(O.bodies[i].state.pos) for i in self.ids])

    def __call__(self, x=None, forms=False):
        """K_c, or (K_c, K_naive, K_avg) with forms=True."""
        dt, L, m, I = self.dt, self.L, self.mass[:, None], self.inert
        x = self.positions() if x is None else x
        st = [O.bodies[i].state for i in self.ids]
        v = np.array([vec(s.vel) for s in st])
        w = np.array([vec(s.angVel) for s in st])
        F = np.array([vec(O.forces.f(i, sync=True)) for i in self.ids])
        T = np.array([vec(O.forces.t(i)) for i in self.ids])
        um = v - (x - dt * v) @ L.T
        up = um + dt * F / m
        wp = w + dt * T / I[:, None]
        K_c = 0.5 * np.sum(m[:, 0] * np.sum(um * up, axis=1)) + 0.5 * np.sum(I * np.sum(w * wp, axis=1))
        if not forms:
            return K_c
        un = v - x @ L.T  # YADE's fluctuation velocity (NewtonIntegrator's "kinetic")
        K_naive = 0.5 * np.sum(m[:, 0] * np.sum(un * un, axis=1)) + 0.5 * np.sum(I * np.sum(w * w, axis=1))
        ua, wa = 0.5 * (um + up), 0.5 * (w + wp)
        K_avg = 0.5 * np.sum(m[:, 0] * np.sum(ua * ua, axis=1)) + 0.5 * np.sum(I * np.sum(wa * wa, axis=1))
        return K_c, K_naive, K_avg


class CellWork:
    """Work of a periodic cell of constant velocity gradient L on the particles, midpoint rule in
    the stress (the mid-step stress taken as the mean of the two end steps):
        W = sum_n dt 1/2 (V_n sigma_n + V_{n+1} sigma_{n+1}) : L,  sigma = utils.getStress()
    (the full, non-symmetric Love-Weber sum: the spin of L works on its skew part). Call step()
    once per step from the probe."""

    def __init__(self, dt, L):
        self.dt, self.L, self.W, self.p = dt, np.asarray(L, float), 0.0, None

    def step(self):
        S = utils.getStress()
        p = O.cell.volume * sum(S[i, j] * self.L[i, j] for i in range(3) for j in range(3))
        if self.p is not None:
            self.W += 0.5 * (self.p + p) * self.dt
        self.p = p
        return self.W


def energy_sample(K, W=0.0, x=None, forms=False):
    """One row of the balance: work W, stored, time-centred K (and the other forms), every
    dissipation tally of ENERGY_DISS."""
    row = {"W": W, "stored": stored_energy(), **{d: energy_of(d) for d in ENERGY_DISS}}
    if forms:
        row["K"], row["K_naive"], row["K_avg"] = K(x, forms=True)
    else:
        row["K"] = K(x)
    return row


def balance_residual(row, start, Kname="K", scale=None):
    """(W - (d stored + d K + d dissipated)) between the rows start and row, divided by scale
    (default: the work W of row)."""
    lhs = row["W"] - start["W"]
    rhs = row["stored"] - start["stored"] + row[Kname] - start[Kname] + sum(row[d] - start[d] for d in ENERGY_DISS)
    s = scale if scale is not None else max(abs(lhs), 1e-300)
    return (lhs - rhs) / s


# --- state snapshots and free bonded clusters (time-step cases: case_timestep*.py) ---
def state():
    """Copies of every body's position, orientation, velocity and angular velocity."""
    return [(Vector3(b.state.pos), Quaternion(b.state.ori), Vector3(b.state.vel), Vector3(b.state.angVel)) for b in O.bodies]


def restore(s):
    """Put back a state() snapshot (the bonds, their formation state and O.iter are kept)."""
    for b, (x, q, v, w) in zip(O.bodies, s):
        b.state.pos, b.state.ori, b.state.vel, b.state.angVel = x, q, v, w


def zener_constants(A, C11=221e9):
    """(C11, C12, C44) of a cubic crystal of Zener ratio A = 2 C44/(C11 - C12): C44 = 120 GPa
    for A > 1, 40 GPa otherwise (the hard-anisotropy clusters of the time-step cases)."""
    C44 = 120e9 if A > 1 else 40e9
    return C11, C11 - 2 * C44 / A, C44


def rotated_fcc(q, cells=1):
    """FCC block of nearest neighbours 2R (fcc_cluster), turned with the crystal orientation q."""
    return [qmat(q) @ p for p in fcc_cluster(2 * np.sqrt(2) * R, cells=cells)]


def bonded_cluster(A, positions, quats, extra=()):
    """O.reset(), then a free cluster of spheres of radius R at positions with orientations
    quats, of the Zener-A material, engines ys.engines(detection=1.01, extra=extra),
    O.dt = 1e-12 and all touching pairs bonded; returns the number of bonds."""
    O.reset()
    mat = O.materials.append(ys.material(*zener_constants(A)))
    for p, q in zip(positions, quats):
        b = utils.sphere(tuple(p), R, material=mat)
        b.state.ori = q
        O.bodies.append(b)
    O.engines = ys.engines(detection=1.01, extra=list(extra))
    O.dt = 1e-12
    return ys.bond_now()


def perturbed_fcc_crystal(tau0, reform, a0, seed=11, cells=3, perturbation=0.02):
    """The periodic FCC single crystal of the slip and re-forming cases (case_reform_neighbours,
    case_swap, case_slip_fused): a cell of `cells` lattice constants a0, spheres of radius R
    (4 cells^3 of them) with one random orientation drawn from `seed`, the Ni 600 C constants,
    tau0 [Pa] with linear hardening (h0 2 GPa) and re-forming at `reform` of the bond radius.
    Builds the lattice into the current (reset) scene and returns (mat, spheres): spheres =
    [(x, q)] in id order, x the lattice position (numpy) plus `perturbation` R times a normal
    draw from the same generator, q the orientation. The bodies are left at the lattice
    positions: each case places them (in order, reversed, moved by an ulp)."""
    O.periodic = True
    O.cell.setBox(cells * a0, cells * a0, cells * a0)
    mat = O.materials.append(ys.material(*NI600, tau0=tau0, hardening="linear", h0=2e9, crystalConstants=NI600,
                                         reformDistance=reform))
    rng = np.random.default_rng(seed)
    q = random_quat(rng)
    ys.fcc_lattice(cells, a0, R, mat, orientation=q)
    pert = perturbation * R * rng.normal(size=(len(O.bodies), 3))
    return mat, [(np.array(vec(b.state.pos)) + pert[b.id], Quaternion(b.state.ori)) for b in O.bodies]
