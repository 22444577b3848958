"""Calibration: a fast predictor of assembly constants from contact parameters, and its
inverse (plain numpy/scipy; no YADE needed).

Affine predictor. Under uniform strain a bond of direction n, length L, area A and tensor
K = (A/L) T(m) contributes L^2 K_ik n_j n_l / V to C_ijkl (symmetrised). For the imposed
formulation T = Gamma(C*) and a statistically isotropic fabric the average over directions
is closed form (using <n_p n_q n_j n_l> = (d_pq d_jl + d_pj d_ql + d_pl d_qj)/15):
    C11 = rho (3 C11* + 2 C44*) / 15
    C12 = rho (C12* + C44*) / 15
    C44 = rho (C11* + C12* + 5 C44*) / 30
with rho = sum_b A_b L_b / V (a packing property). The many-body term adds lambda_v to C11
and C12. C12 - C44 = -rho ((C11* - C12*)/30 + C44*/10) < 0 for any stable C*: the affine
bound that only the volumetric term (or non-affine relaxation) overcomes.

The DEM result differs from the affine one by the non-affine relaxation of the particles;
the calibration multiplies the affine prediction by per-constant correction factors
measured in a DEM run (C_DEM / C_affine, same packing and parameters), and iterates.
"""
import numpy as np
from scipy.optimize import minimize_scalar

M_IMPOSED = np.array([[3 / 15, 0, 2 / 15], [0, 1 / 15, 1 / 15], [1 / 30, 1 / 30, 5 / 30]])


def affine_imposed(Cstar, rho, lam=0.0):
    """(C11, C12, C44) of the assembly, affine, isotropic fabric."""
    return rho * M_IMPOSED @ np.asarray(Cstar, float) + lam * np.array([1.0, 1.0, 0.0])


def born_margin(c):
    C11, C12, C44 = c
    return min(C44, C11 - C12, C11 + 2 * C12) / max(abs(C11), 1e-30)


def solve_imposed(target, rho, correction=(1.0, 1.0, 1.0), lam=None):
    """Contact constants C* and lambda_v giving `target` (C11, C12, C44) after correction:
    target = correction * affine(C*, lambda). One equation short, so lambda_v is free: with
    lam=None it is chosen to make C* as stable as possible (largest Born margin, so the
    bonds are well-conditioned), found with scipy's bounded scalar minimiser."""
    t = np.asarray(target, float) / np.asarray(correction, float)

    def cstar(l):
        return np.linalg.solve(rho * M_IMPOSED, t - l * np.array([1.0, 1.0, 0.0]))

    if lam is None:
        grid = np.linspace(0.0, 1.5 * t[0], 301)  # the margin is not unimodal: bracket first
        k = int(np.argmax([born_margin(cstar(l)) for l in grid]))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        res = minimize_scalar(lambda l: -born_margin(cstar(l)), bounds=(lo, hi), method="bounded",
                              options=dict(xatol=1e-9 * t[0]))
        lam = float(res.x)
    c = cstar(lam)
    if born_margin(c) <= 0:
        raise ValueError(f"target {tuple(target)} unreachable with the imposed formulation: no lambda_v leaves C* stable")
    return c, lam


def rho_from_bonds(A, L, V):
    return float(np.sum(np.asarray(A) * np.asarray(L)) / V)


# ---- general affine predictor (any formulation) by quadrature over bond directions ----
# The numpy modulus tensors below mirror crystal_bond/stiffness.hpp; tests/yade/
# case_two_particles.py checks them against the engine's bond forces to 1e-8.
D111 = np.array([[1, 1, 1], [-1, 1, 1], [1, -1, 1], [1, 1, -1]]) / np.sqrt(3.0)


def fibonacci_sphere(n=6000):
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    ph = np.pi * (1 + 5 ** 0.5) * i
    return np.c_[r * np.cos(ph), r * np.sin(ph), z]


def spheroid_radius(m, d, a):
    c2 = np.clip((m @ d) ** 2, 0, 1)
    return a ** (2 / 3) / np.sqrt(c2 + (1 - c2) * a * a)


def emergent_moduli(m, C11, C44, aspectN=1.0, aspectS=1.0):
    """k_n, k_s (Pa) for unit directions m (n,3) in the crystal frame."""
    m = np.atleast_2d(m)
    rn = np.max([spheroid_radius(m, d, aspectN) for d in D111], axis=0)
    rs = np.max([spheroid_radius(m, e, aspectS) for e in np.eye(3)], axis=0)
    return C11 * rn, C44 * rs


def affine_general(params, rho, dirs=None):
    """(C11, C12, C44) affine, isotropic fabric, either formulation, plus lambda_v."""
    m = fibonacci_sphere() if dirs is None else dirs
    if params.get("formulation", "imposed") == "imposed":
        return affine_imposed([params["C11"], params["C12"], params["C44"]], rho, params.get("lambdaV", 0.0))
    kn, ks = emergent_moduli(m, params["C11"], params["C44"], params.get("aspectN", 1.0), params.get("aspectS", 1.0))
    # C_ijkl = rho < (kn - ks) m_i m_k m_j m_l + ks d_ik m_j m_l >, then symmetrised
    C = (np.einsum("p,pi,pk,pj,pl->ijkl", kn - ks, m, m, m, m, optimize=True)
         + np.einsum("p,ik,pj,pl->ijkl", ks, np.eye(3), m, m, optimize=True)) * rho / len(m)
    C = 0.25 * (C + C.transpose(1, 0, 2, 3) + C.transpose(0, 1, 3, 2) + C.transpose(1, 0, 3, 2))
    from .cubic import cubic_projection, tensor_to_voigt
    c11, c12, c44, _ = cubic_projection(tensor_to_voigt(C))
    lam = params.get("lambdaV", 0.0)
    return np.array([c11 + lam, c12 + lam, c44])
