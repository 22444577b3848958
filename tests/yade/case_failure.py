# Bond failure and contact in YADE (issue 8): a bond pulled apart breaks at its tensile
# strength and the pieces then push back by contact; a bond bent at constant rate holds the
# yield moment and breaks at the rotation limit; unbonded spheres slide with Coulomb
# friction; bad strengths are refused.
import math

import numpy as np
from common import *

SIGT, SIGB, ROTLIM = 400e6, 300e6, 0.01
out = {}


def two(mat_kwargs, rb=R):
    """Sphere 0 fixed at the origin, sphere 1 along z with prescribed velocities, bonded."""
    ids = pair_scene(np.array([0, 0, 1.0]), Quaternion(1, 0, 0, 0), Quaternion(1, 0, 0, 0), mat_kwargs=mat_kwargs)
    b = O.bodies[ids[1]]
    b.state.blockedDOFs = "xyzXYZ"  # moves with the velocities we set
    return b


# (a) tension: constant pulling velocity
b = two(dict(tensileStrength=SIGT))
i = O.interactions[0, 1]
A = i.phys.area
O.dt = 1e-8  # both bodies prescribed: no dynamic limit
kn = i.phys.kn
v = SIGT * A / kn / (2000 * O.dt)  # reaches the strength in ~2000 steps
b.state.vel = Vector3(0, 0, v)
F = []
for k in range(3000):
    O.step()
    ii = O.interactions[0, 1] if O.interactions.has(0, 1) and O.interactions[0, 1].isReal else None
    F.append(-(ii.phys.normalForce[2]) if ii is not None else 0.0)
    if ii is not None and ii.phys.broken and "break_step" not in out:
        out["break_step"] = k
        out["mode"] = ii.phys.failureMode
F = np.array(F)
out["peak_over_strength"] = float(F.max() / (SIGT * A))
out["step_force_over_strength"] = float(v * O.dt * kn / (SIGT * A))
out["force_after_break"] = float(np.abs(F[out["break_step"] + 1:]).max())
# (b) push the pieces back together: a contact, repulsive, k_n * overlap
b.state.vel = Vector3(0, 0, -v)
minGap, contactErr, repulsive = 1.0, 0.0, True
for k in range(6000):
    gap = (b.state.pos[2] - 2 * R) / R  # at the force evaluation of the coming step
    O.step()
    minGap = min(minGap, gap)
    if O.interactions.has(0, 1) and O.interactions[0, 1].isReal and gap < -1e-9:
        p = O.interactions[0, 1].phys
        fz = O.forces.f(1)[2]
        repulsive &= fz > 0
        if gap < -1e-4:  # well into contact
            contactErr = max(contactErr, abs(fz / (p.kn * (-gap * R)) - 1))
        out["contact_bonded"] = p.bonded
out["min_gap_over_R"] = float(minGap)
out["contact_force_err"] = float(contactErr)
out["contact_repulsive"] = bool(repulsive)

# (c) bending at constant angular velocity about x: yield moment, then breakage
b = two(dict(bendingStrength=SIGB, rotationLimit=ROTLIM))
i = O.interactions[0, 1]
Rb = math.sqrt(i.phys.area / math.pi)
My = SIGB * math.pi * Rb ** 3 / 4
O.dt = 1e-8  # both bodies prescribed: no dynamic limit
w = (My / i.phys.kBend) / (1000 * O.dt)  # elastic limit in 1000 steps
b.state.angVel = Vector3(w, 0, 0)
M, theta = [], []
for k in range(20000):
    O.step()
    if not i.phys.bonded:
        out["bend_mode"] = i.phys.failureMode
        out["bend_break_rot"] = float(i.phys.plasticRotAcc)
        break
    M.append(i.phys.moment.norm())
    theta.append(w * O.dt * k)  # rotation at the force evaluation of step k
M, theta = np.array(M), np.array(theta)
plastic = theta > 1.05 * My / i.phys.kBend
out["moment_plateau_err"] = float(np.abs(M[plastic] / My - 1).max())
el = (theta > 0) & (theta < 0.9 * My / i.phys.kBend)
out["moment_elastic_err"] = float(np.abs(M[el] / (i.phys.kBend * theta[el]) - 1).max())
out["rot_step"] = float(w * O.dt)

# (d) unbonded spheres, overlapping, sliding: Coulomb
O.reset()
mat = O.materials.append(ys.material(*NI600, friction=0.3))
O.bodies.append([utils.sphere((0, 0, 0), R, material=mat, fixed=True), utils.sphere((0, 0, 2 * R - 1e-3 * R), R, material=mat)])
b = O.bodies[1]
b.state.blockedDOFs = "xyzXYZ"
O.engines = ys.engines(detection=1.0)
O.dt = 1e-9
b.state.vel = Vector3(5.0, 0, 0)  # sticks for ~130 steps, then slides
ratio = []
for k in range(400):
    O.step()
    f = O.forces.f(1)
    ratio.append(abs(f[0]) / f[2])
out["friction_ratio_end"] = float(ratio[-1])
out["friction_ratio_max"] = float(max(ratio))
out["friction_bonds"] = len(ys.bonds())

# (e) bad input
out["bad_tensile"] = errtext(lambda: ys.material(*NI600, tensileStrength=-1.0))
out["bad_friction"] = errtext(lambda: ys.material(*NI600, friction=-0.1))
out["bad_rotlim"] = errtext(lambda: ys.material(*NI600, rotationLimit=float("nan")))
write(out)
