# Crystallographic slip in YADE (issue 8): a periodic FCC single crystal (108 spheres, one
# orientation that turns the crystal axis [hkl] onto the loading axis z) pulled in uniaxial
# tension through the cell, lateral stresses servo-controlled to zero, perfectly plastic
# bonds (tau0). The plateau stress must be tau0 / Schmid factor.
import sys

import numpy as np
from common import *
from yade import AnisoBondSlip, PyRunner

TAU0 = 100e6
a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4.0 / 3.0 * np.pi * R ** 3)  # sum V_i = cell volume
STEPS, BLOCK, STRAIN = 4000, 10, 0.008
out = {}


axis_to_z = ys.axis_to_z


ZENER8 = (221e9, 200e9, 84e9)  # 2 C44 / (C11 - C12) = 8


def pull(hkl, reverse=False, constants=NI600, tag=""):
    O.reset()
    O.periodic = True
    O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
    mat = O.materials.append(ys.material(*constants, tau0=TAU0, crystalConstants=constants))
    ys.fcc_lattice(3, a0, R, mat, orientation=axis_to_z(hkl))
    if reverse:  # the same spheres in the opposite id order: every bond's two particles swap roles
        spheres = [(Vector3(b.state.pos), Quaternion(b.state.ori)) for b in O.bodies][::-1]
        O.bodies.clear()
        for x, q in spheres:
            sph = utils.sphere(x, R, material=mat)
            sph.state.ori = q
            O.bodies.append(sph)
    slip = AnisoBondSlip(volumeFactor=vf, label="slip")
    O.engines = ys.engines(detection=1.01, extra=[slip])
    O.dt = 1e-12
    nb = ys.bond_now()
    # the step this case's bars were measured at (the Gershgorin bound): with the Lanczos
    # default (2.2-2.9x larger, so a slower strain rate per step) 596 of the 648 bonds slip in
    # the last step instead of all of them
    ys.guard().estimate = "gershgorin"
    ys.set_critical_dt(0.5)
    rate = STRAIN / (STEPS * O.dt)
    curve = []
    integral = np.zeros((3, 3))

    def servo():
        # lateral stresses to zero by a proportional-integral servo on the cell's velocity
        # gradient (the integral term carries the steady lateral flow of plastic strain)
        nonlocal integral
        s = ys.bond_stress()
        curve.append((O.cell.trsf[2, 2] - 1, s[2, 2], np.abs(s - np.diag([0, 0, s[2, 2]])).max(), slip.slippingCount))
        integral -= 0.05 * s
        L = (-0.5 * s + integral) / (150e9 * BLOCK * O.dt)
        L[2, 2] = rate
        L = 0.5 * (L + L.T)
        O.cell.velGrad = Matrix3(*L.flatten())

    globals()["servo"] = servo
    O.engines = O.engines + [PyRunner(command="servo()", iterPeriod=BLOCK)]
    O.run(STEPS, True)
    c = np.array(curve)
    tail = c[int(0.8 * len(c)):]
    m = cubic_max_schmid(hkl)
    key = "".join(map(str, hkl)) + ("_swapped" if reverse else "") + tag
    out[f"{key}_bonds"] = nb
    out[f"{key}_plateau"] = float(tail[:, 1].mean())
    out[f"{key}_plateau_spread"] = float(np.ptp(tail[:, 1]) / tail[:, 1].mean())
    out[f"{key}_lateral"] = float(tail[:, 2].max() / tail[:, 1].mean())
    out[f"{key}_schmid"] = m
    out[f"{key}_slipping_end"] = int(c[-1, 3])
    out[f"{key}_gamma_max"] = float(max(i.phys.slipGamma for i in ys.bonds()))
    out[f"{key}_curve_sum"] = float(c[:, 1].sum())
    out[f"{key}_elastic_sum"] = float(c[:10, 1].sum())  # before yield
    out[f"{key}_stress_early"] = float(c[5, 1])  # at 0.01 % strain, well below yield
    out[f"{key}_slipping_early"] = int(c[5, 3])
    print(key, out[f"{key}_plateau"] * m / TAU0, out[f"{key}_lateral"], flush=True)


def cubic_max_schmid(hkl):
    """largest Schmid factor of the 12 systems of the reference data (computed, not read)"""
    from crystal_dem import reference
    a = np.array(hkl, float) / np.linalg.norm(hkl)
    best = 0
    for n, d in reference.slip_systems():
        n = np.array(n, float) / np.linalg.norm(n)
        d = np.array(d, float) / np.linalg.norm(d)
        best = max(best, abs((a @ n) * (a @ d)))
    return best


for hkl in ((0, 0, 1), (0, 1, 1), (1, 1, 1), (1, 2, 3)):
    pull(hkl)
pull((1, 2, 3), reverse=True)
pull((0, 0, 1), constants=ZENER8, tag="_zener8")  # hard anisotropy: the same Schmid plateau
pull((1, 1, 1), constants=ZENER8, tag="_zener8")
write(out)
