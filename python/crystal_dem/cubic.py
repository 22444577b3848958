"""Cubic elasticity in numpy: Voigt/Mandel conversions, rotation, projection onto cubic
symmetry, Christoffel tensor. Used to analyse virtual tests and as the independent oracle
in tests of the C++ core (same formula written from the textbook, not from the core)."""
import numpy as np

# Voigt index pairs (11, 22, 33, 23, 13, 12)
VOIGT = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]


def voigt_cubic(C11, C12, C44):
    V = np.full((3, 3), C12, float)
    np.fill_diagonal(V, C11)
    out = np.zeros((6, 6))
    out[:3, :3] = V
    out[3:, 3:] = np.eye(3) * C44
    return out


def voigt_to_tensor(V):
    C = np.zeros((3, 3, 3, 3))
    for I, (i, j) in enumerate(VOIGT):
        for J, (k, l) in enumerate(VOIGT):
            for a, b in {(i, j), (j, i)}:
                for c, d in {(k, l), (l, k)}:
                    C[a, b, c, d] = V[I, J]
    return C


def tensor_to_voigt(C):
    V = np.zeros((6, 6))
    for I, (i, j) in enumerate(VOIGT):
        for J, (k, l) in enumerate(VOIGT):
            V[I, J] = C[i, j, k, l]
    return V


def rotate_voigt(V, Q):
    """C'_ijkl = Q_ia Q_jb Q_kc Q_ld C_abcd (Q maps old frame -> new frame)."""
    C = voigt_to_tensor(V)
    return tensor_to_voigt(np.einsum("ia,jb,kc,ld,abcd->ijkl", Q, Q, Q, Q, C, optimize=True))


def christoffel(C11, C12, C44, m):
    m = np.asarray(m, float)
    C = voigt_to_tensor(voigt_cubic(C11, C12, C44))
    return np.einsum("ijkl,j,l->ik", C, m, m)


def cubic_projection(V):
    """Project a 6x6 stiffness (crystal frame, Voigt with engineering shear) onto cubic
    symmetry. Returns (C11, C12, C44, remainder) where remainder is the Frobenius norm of the
    non-cubic part of the 4th-order tensor relative to the whole tensor's norm."""
    C11 = np.mean([V[0, 0], V[1, 1], V[2, 2]])
    C12 = np.mean([V[0, 1], V[0, 2], V[1, 2], V[1, 0], V[2, 0], V[2, 1]])
    C44 = np.mean([V[3, 3], V[4, 4], V[5, 5]])
    T = voigt_to_tensor(V)
    Tc = voigt_to_tensor(voigt_cubic(C11, C12, C44))
    rem = np.linalg.norm(T - Tc) / np.linalg.norm(T)
    return C11, C12, C44, rem


def quat_to_matrix(w, x, y, z):
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
