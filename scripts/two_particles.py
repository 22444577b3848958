# Two bonded spheres of one nickel crystal: the bond's stiffness tensor, reconstructed from
# the forces of three small displacements, against the analytical A/L Q Gamma(Q^T n) Q^T.
#   scripts/yade scripts/two_particles.py
import numpy as np
from yade import O, utils, Quaternion, Vector3

from crystal_dem import cubic
from crystal_dem import yadescene as ys

C = (221e9, 145e9, 102e9)  # contact-level constants, Pa (here simply Ni at 600 C)
R = 1e-3
n = np.array([1.0, 2.0, 2.0]) / 3.0  # bond direction (global)
q = Quaternion(Vector3(1, 1, 0).normalized(), 0.3)  # crystal orientation
O.materials.append(ys.material(*C))
O.bodies.append([utils.sphere((0, 0, 0), R, fixed=True), utils.sphere(tuple(2 * R * n), R, fixed=True)])
for b in O.bodies:
    b.state.ori = q
O.engines = ys.engines()
O.dt = 1e-9
ys.bond_now()
K = np.zeros((3, 3))
x0 = Vector3(O.bodies[1].state.pos)
for k in range(3):
    u = Vector3(0, 0, 0)
    u[k] = 1e-9
    O.bodies[1].state.pos = x0 + u
    O.step()
    f = O.forces.f(1)
    K[:, k] = [-f[0] / 1e-9, -f[1] / 1e-9, -f[2] / 1e-9]
O.bodies[1].state.pos = x0
Q = np.array([[q.toRotationMatrix()[i, j] for j in range(3)] for i in range(3)])
Kref = np.pi * R ** 2 / (2 * R) * Q @ cubic.christoffel(*C, Q.T @ n) @ Q.T
np.set_printoptions(precision=4, suppress=False)
print("bond stiffness from forces [N/m]:\n", K)
print("analytical A/L Q Gamma(Q^T n) Q^T [N/m]:\n", Kref)
print(f"relative difference {np.linalg.norm(K - Kref) / np.linalg.norm(Kref):.2e}")
w = np.linalg.eigvalsh(0.5 * (K + K.T))
print(f"eigen-stiffnesses {w} N/m: soft and stiff directions within one bond")
for b in O.bodies:
    b.state.blockedDOFs = ""  # free both to get a finite critical time step
print(f"critical time step of the free pair: {ys.guard().computeCriticalDt():.3e} s")
