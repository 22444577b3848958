# Two bonded particles: reconstruct the bond stiffness from three independent small
# displacements and compare with the analytical tensors; cubic symmetry; grain boundary.
import numpy as np
from common import *
from crystal_dem import calibrate

rng = np.random.default_rng(20261214)
res = {"imposed": [], "emergent": [], "grain_boundary": [], "cubic_symmetry": [], "swap": []}
A = np.pi * R ** 2
L = 2 * R
U = 1e-9  # displacement [m] = 5e-7 L: the law is exactly linear in translations


def measure_K(ids, mover=1):
    """Columns of K from forces on body `mover` when it moves by U e_k (others fixed)."""
    b = O.bodies[ids[mover]]
    x0 = Vector3(b.state.pos)
    K = np.zeros((3, 3))
    for k in range(3):
        e = np.zeros(3); e[k] = U
        b.state.pos = x0 + Vector3(*e)
        O.step()
        K[:, k] = -vec(O.forces.f(ids[mover])) / U
        b.state.pos = x0
    return K


def emergent_T(m, C11, C44, an, as_):
    kn, ks = calibrate.emergent_moduli(m, C11, C44, an, as_)
    P = np.outer(m, m)
    return kn[0] * P + ks[0] * (np.eye(3) - P)


for trial in range(5):
    n = random_unit(rng)
    q = random_quat(rng)
    Q = qmat(q)
    # imposed: K = A/L Q Gamma(Q^T n) Q^T
    ids = pair_scene(n, q, q)
    K = measure_K(ids)
    Kref = A / L * Q @ cubic.christoffel(*NI600, Q.T @ n) @ Q.T
    res["imposed"].append(float(np.linalg.norm(K - Kref) / np.linalg.norm(Kref)))
    # the stored tensor is the same
    Kst = mat3(O.interactions[ids[0], ids[1]].phys.stiffness)
    res["imposed"].append(float(np.linalg.norm(Kst - Kref) / np.linalg.norm(Kref)))
    # cubic symmetry: rotate the crystal by 90 deg about a <100> axis -> same forces
    qS = q * Quaternion(Vector3(*np.eye(3)[trial % 3]), np.pi / 2)
    ids = pair_scene(n, qS, qS)
    K90 = measure_K(ids)
    res["cubic_symmetry"].append(float(np.linalg.norm(K90 - K) / np.linalg.norm(K)))
    # emergent
    an, as_ = 2.0, 0.5
    ids = pair_scene(n, q, q, dict(formulation="emergent", aspectN=an, aspectS=as_))
    K = measure_K(ids)
    Kref = A / L * Q @ emergent_T(Q.T @ n, NI600[0], NI600[2], an, as_) @ Q.T
    res["emergent"].append(float(np.linalg.norm(K - Kref) / np.linalg.norm(Kref)))
    # grain boundary: each grain owns the part of the bond up to the contact point, i.e.
    # fractions ra/(ra+rb) and rb/(ra+rb) of its length, in series (unequal radii here,
    # so the fractions matter); symmetric under exchanging the bodies
    q2 = random_quat(rng)
    Q2 = qmat(q2)
    rb = 0.5 * R
    ids = pair_scene(n, q, q2, rb=rb)
    K = measure_K(ids)
    Ta = Q @ cubic.christoffel(*NI600, Q.T @ n) @ Q.T
    Tb = Q2 @ cubic.christoffel(*NI600, Q2.T @ n) @ Q2.T
    fa = R / (R + rb)
    Rc = 2 * R * rb / (R + rb)
    Kref = np.pi * Rc ** 2 / (R + rb) * np.linalg.inv(fa * np.linalg.inv(Ta) + (1 - fa) * np.linalg.inv(Tb))
    res["grain_boundary"].append(float(np.linalg.norm(K - Kref) / np.linalg.norm(Kref)))
    Kswap = measure_K(ids, mover=0)
    res["swap"].append(float(np.linalg.norm(Kswap - K) / np.linalg.norm(K)))

write({k: max(v) for k, v in res.items()})
