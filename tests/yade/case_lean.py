# The lean bond path (AnisoBondLoop, issue 11 item 2) against the InteractionLoop path on the
# same scenes: a periodic single crystal (108 spheres, random initial velocities and spins,
# lattice perturbed so that every bond has its own history) strained by the cell,
#   elastic: elastic bonds only;
#   slip:    slip (AnisoBondSlip, linear hardening), plastic bending, no breakage;
#   failure: the same with a lower tensile strength: bonds break and the broken pairs go on as
#            contacts in the InteractionLoop, slipped bonds re-form.
# Each scene runs N steps with and without AnisoBondLoop in O.engines (same thread count,
# given by scripts/yade -jN), and with the InteractionLoop run over its interactions sorted by
# body ids (loopOnSortedInteractions: the lean path's order of the force sums, so that the
# two must agree bit for bit where no contact mixes in, serial); compared after N steps:
# positions (relative to the largest
# displacement of the run), orientations, velocities, body forces and torques, bond forces,
# plastic displacements, accumulated slip and the bond states (bonded, broken, failure mode).
# Then O.save / O.load mid-run with the lean path (serial only): must continue bit for bit.
# And the engine order: AnisoBondLoop after the InteractionLoop is refused.
import os
import sys
import tempfile

import numpy as np
from common import *
from yade import AnisoBondLoop, AnisoBondSlip, InteractionLoop, Matrix3, Vector3

a0 = 2 * np.sqrt(2) * R
vf = (a0 ** 3 / 4) / (4 / 3 * np.pi * R ** 3)
N = 400
PLASTIC = dict(tau0=30e6, hardening="linear", h0=2e9, crystalConstants=NI600, bendingStrength=200e6, reformDistance=0.02)
# scene: tensile strength of the bonds (None: elastic bonds); at 600 MPa no bond breaks in the
# run (564 of 599 slipping at the end), at 300 MPa some 40 break and the pairs go on as contacts
SCENES = {"elastic": None, "slip": 600e6, "failure": 300e6}
argv = sys.argv[1:] if sys.argv and sys.argv[0].endswith(".py") else sys.argv
save_load = "--no-save-load" not in argv


def build(plastic, lean):
    strength = plastic
    O.reset()
    O.periodic = True
    O.cell.setBox(3 * a0, 3 * a0, 3 * a0)
    mat = O.materials.append(ys.material(*NI600, **(dict(PLASTIC, tensileStrength=strength) if plastic else {})))
    ys.fcc_lattice(3, a0, R, mat, orientation=ys.axis_to_z((1, 2, 3)))
    rng = np.random.default_rng(5)
    for b in O.bodies:
        b.state.pos = b.state.pos + Vector3(*(0.01 * R * rng.normal(size=3)))
    extra = [AnisoBondSlip(volumeFactor=vf, label="slip")] if plastic else []
    O.engines = ys.engines(detection=1.01, extra=extra, lean=lean)
    O.dt = 1e-12
    ys.bond_now()
    # the step the bars below were measured at (the Gershgorin bound); the failure scene breaks
    # and re-forms bonds every few steps, where the bound is the cheaper estimate (docs/theory.md)
    ys.guard().estimate = "gershgorin"
    ys.set_critical_dt(0.5)
    for b in O.bodies:  # rotations and relative motion from the first step
        b.state.vel = Vector3(*(1e-3 * rng.normal(size=3)))
        b.state.angVel = Vector3(*(2.0 * rng.normal(size=3)))
    strain = 6e-3 if plastic else 3e-3
    O.cell.velGrad = Matrix3(0, 0.2, 0, 0, -0.3, 0, 0, 0, 1) * (strain / (N * O.dt))
    return np.array([list(b.state.pos) for b in O.bodies])


def state():
    bodies = np.array([[*b.state.pos, *b.state.ori, *b.state.vel, *b.state.angVel, *O.forces.f(b.id, True), *O.forces.t(b.id, True)]
                       for b in O.bodies])
    bonds = sorted((i.id1, i.id2, float(i.phys.bonded), float(i.phys.broken), float(getattr(i.phys, "failureMode", 0)),
                    *i.phys.normalForce, *i.phys.shearForce, *i.phys.moment, *getattr(i.phys, "plasticDisp", (0, 0, 0)),
                    getattr(i.phys, "slipGamma", 0), float(getattr(i.phys, "reformCount", 0)))
                   for i in O.interactions if i.isReal)
    return bodies, np.array(bonds)


def counts():
    real = [i for i in O.interactions if i.isReal]
    return dict(bonds=sum(1 for i in real if i.phys.bonded), broken=sum(1 for i in real if i.phys.broken),
                contacts=sum(1 for i in real if not i.phys.bonded), slipping=sum(1 for i in real if getattr(i.phys, "slipping", False)),
                reformed=int(sum(getattr(i.phys, "reformCount", 0) for i in real)))


def rel(a, b):
    scale = np.abs(a).max()
    return float(np.abs(a - b).max() / scale) if scale > 0 else float(np.abs(a - b).max())


def run(plastic, lean, n, sorted_loop=False):
    x0 = build(plastic, lean)
    for e in O.engines:  # the InteractionLoop in the lean path's order (by body ids): the same sums
        if isinstance(e, InteractionLoop):
            e.loopOnSortedInteractions = sorted_loop
    O.run(n, True)
    assert O.iter > n, "the run stopped early"  # O.wait() may return although the worker threw
    return x0


out = dict(threads=O.numThreads)
for name, plastic in SCENES.items():
    x0 = run(plastic, False, N)
    ref_bodies, ref_bonds = state()
    c_ref = counts()
    run(plastic, False, N, sorted_loop=True)
    srt_bodies, srt_bonds = state()
    run(plastic, True, N)
    bodies, bonds = state()
    c = counts()
    c["lean_bond_count"] = O.engines[2].bondCount if isinstance(O.engines[2], AnisoBondLoop) else None
    r = dict(ref=c_ref, lean=c, same_pairs=bool(bonds.shape == ref_bonds.shape and (bonds[:, :5] == ref_bonds[:, :5]).all()))
    disp = ref_bodies[:, :3] - x0
    r["pos"] = float(np.abs(bodies[:, :3] - ref_bodies[:, :3]).max() / np.abs(disp).max())
    r["max_disp_over_R"] = float(np.abs(disp).max() / R)
    r["ori"] = float(np.abs(bodies[:, 3:7] - ref_bodies[:, 3:7]).max())
    r["vel"] = rel(ref_bodies[:, 7:10], bodies[:, 7:10])
    r["angvel"] = rel(ref_bodies[:, 10:13], bodies[:, 10:13])
    r["force"] = rel(ref_bodies[:, 13:16], bodies[:, 13:16])
    r["torque"] = rel(ref_bodies[:, 16:19], bodies[:, 16:19])
    if r["same_pairs"]:
        r["bond_force"] = rel(ref_bonds[:, 5:11], bonds[:, 5:11])
        r["bond_moment"] = rel(ref_bonds[:, 11:14], bonds[:, 11:14])
        r["plastic_disp"] = rel(ref_bonds[:, 14:17], bonds[:, 14:17])
        r["gamma"] = rel(ref_bonds[:, 17], bonds[:, 17])
        r["reform_counts_equal"] = bool((ref_bonds[:, 18] == bonds[:, 18]).all())
    # against the InteractionLoop run in the same order: bit for bit where no contact mixes in
    r["sorted_same_pairs"] = bool(bonds.shape == srt_bonds.shape and (bonds[:, :5] == srt_bonds[:, :5]).all())
    r["vs_sorted_bodies"] = float(np.abs(bodies - srt_bodies).max())
    r["vs_sorted_bonds"] = float(np.abs(bonds - srt_bonds).max()) if r["sorted_same_pairs"] else None
    # the InteractionLoop against itself in the two orders: what reordering the sums alone gives
    r["loop_orders_pos"] = float(np.abs(srt_bodies[:, :3] - ref_bodies[:, :3]).max() / np.abs(disp).max())
    if bonds.shape == srt_bonds.shape == ref_bonds.shape:
        r["loop_orders_bond_force"] = rel(ref_bonds[:, 5:11], srt_bonds[:, 5:11])
    out[name] = r

# O.save / O.load with the lean path (serial runs are bit-reproducible)
if save_load:
    out["save_load"] = {}
    # (failure_loop: the InteractionLoop path on the failure scene, for comparison)
    for name, lean in (("elastic", True), ("failure", True), ("failure_loop", False)):
        plastic = SCENES[name.replace("_loop", "")]
        run(plastic, lean, N)
        ref_bodies, ref_bonds = state()
        run(plastic, lean, N // 2)
        path = os.path.join(tempfile.mkdtemp(), "mid.bin.gz")
        O.save(path)
        O.load(path)
        O.run(N - N // 2, True)
        bodies, bonds = state()
        out["save_load"][name] = dict(
            bodies_diff=float(np.abs(bodies - ref_bodies).max()),
            bonds_diff=float(np.abs(bonds - ref_bonds).max()) if bonds.shape == ref_bonds.shape else None,
            lean_after_load=(isinstance(O.engines[2], AnisoBondLoop) and O.engines[2].bondCount > 0) == lean, **counts())

# engine order: after the InteractionLoop is refused with a clear error
build(None, False)
eng = list(O.engines)
k = next(j for j, e in enumerate(eng) if isinstance(e, InteractionLoop))
O.engines = eng[:k + 1] + [AnisoBondLoop()] + eng[k + 1:]
out["wrong_order"] = errtext(lambda: O.step())
write(out)
