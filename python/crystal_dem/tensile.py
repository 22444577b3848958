"""Tensile virtual test on a periodic bonded RVE (runs inside YADE; docs/usage.md, "Tensile
virtual test").

Procedure:
  1. specimen: either an FCC lattice of spheres (``lattice``: a single crystal whose bonds are
     the 12 nearest neighbours, the block of tests/yade/case_slip.py, exact Schmid response)
     or a dense random packing (``packing``: the elastic RVE of the elasticity test, with the
     calibrated contact constants) with one orientation or one per sphere (polycrystal);
  2. the loading axis is the global z axis; a single crystal is turned so that its axis
     [hkl] lies along z;
  3. uniaxial tension at a constant TRUE strain rate: the cell's velocity gradient has
     L_zz = rate (so ln(l/l0) = rate t exactly), and every other component is set by a
     proportional-integral servo that drives the other five stress components to zero
     (lateral stresses and shears free, so single slip can shear the cell). We use our own
     velocity-gradient control rather than PeriTriaxController because (i) it controls the
     shear components too (PeriTriaxController holds only the diagonal, a [123] crystal in
     single slip would be constrained), (ii) its integral term carries the steady lateral
     plastic flow (a pure proportional law lags it and leaves a lateral stress proportional
     to the rate) and (iii) it is the control tests/yade/case_slip.py measured: lateral
     stresses below 0.2 % of the axial one on the plastic plateau;
  4. stress from the bonds (Love-Weber sum, crystal_dem.yadescene.bond_stress) plus the
     volumetric term; engineering stress = true stress x current area / initial area
     (area = V / l, l the cell length along z).

Results (analyse): E from the elastic part, Rp0.2 and Rp0.5 by the offset method
(intersection of the curve with E (e - offset), engineering values as in a tensile test),
Rm = the largest engineering stress, the uniform elongation (engineering strain at Rm), bond
counts against strain. scripts/tensile.py adds the first Considere maximum (d sigma_true /
d eps_true = sigma_true, calibration/tensile_considere.py first_maximum) as Rm_first: on
polycrystals that is the model's Rm (docs/validation.md), the largest stress being the fixed
network's late rise.
"""
import math
import os
import time

import numpy as np
from yade import (O, utils, Vector3, Matrix3, Quaternion, AnisoBondSlip, AnisoBondVolumetric, PyRunner, InsertionSortCollider,
                  PeriCollideTrigger)

from . import packing, polycrystal, reference
from . import yadescene as ys

DEFAULT_GB_RULE = polycrystal.VIRTUAL_TEST_GB_RULE  # 'dominant': docs/theory.md, "Which rule for a polycrystal" (measured in docs/validation.md)
AXES = {"001": (0, 0, 1), "011": (0, 1, 1), "111": (1, 1, 1), "123": (1, 2, 3)}
PLASTIC_KEYS = ("tau0", "hardening", "h0", "tauSat", "reformDistance", "tensileStrength", "bendingStrength",
                "twistingStrength", "rotationLimit", "friction")


def parse_axis(s):
    """'001' | '011' | '111' | '123' | 'h,k,l' -> integer-ish triple; ValueError otherwise."""
    s = str(s).strip()
    if s in AXES:
        return AXES[s]
    try:
        v = tuple(float(x) for x in s.split(","))
    except ValueError:
        v = ()
    if len(v) != 3 or not all(math.isfinite(x) for x in v) or np.linalg.norm(v) == 0:
        raise ValueError(f"axis '{s}': give 001, 011, 111, 123 or three numbers h,k,l (not all zero)")
    return v


def axis_label(hkl):
    return "".join(str(int(x)) if float(x).is_integer() else f"{x:g}," for x in hkl).rstrip(",")


axis_to_z = ys.axis_to_z  # one definition (yadescene.py)


def schmid_factor(hkl):
    """Largest Schmid factor of the 12 {111}<110> systems of data/reference.toml for uniaxial
    stress along hkl (computed from the systems, not read from the table)."""
    a = np.array(hkl, float) / np.linalg.norm(hkl)
    best = 0.0
    for n, d in reference.slip_systems():
        n = np.array(n, float) / np.linalg.norm(n)
        d = np.array(d, float) / np.linalg.norm(d)
        best = max(best, abs((a @ n) * (a @ d)))
    return best


def check_plastic(p):
    """Validate the plastic parameters (the material raises too; this names the option)."""
    for k in p:
        if k not in PLASTIC_KEYS:
            raise ValueError(f"unknown plastic parameter '{k}'; known: {', '.join(PLASTIC_KEYS)}")
    for k in ("tau0", "h0", "tauSat", "reformDistance", "tensileStrength", "bendingStrength", "twistingStrength",
              "rotationLimit", "friction"):
        if k in p and (not isinstance(p[k], (int, float)) or not math.isfinite(p[k]) or p[k] < 0):
            raise ValueError(f"plastic parameter {k} = {p[k]!r}: must be a finite number >= 0")
    if p.get("hardening", "perfect") not in ("perfect", "linear", "voce"):
        raise ValueError(f"hardening '{p['hardening']}': perfect, linear or voce")
    if p.get("hardening") == "voce" and p.get("tauSat", 0) < p.get("tau0", 0):
        raise ValueError(f"voce hardening needs tauSat >= tau0 (got {p.get('tauSat')} < {p.get('tau0')})")
    if not p.get("tau0", 0) > 0:
        raise ValueError("tau0 must be > 0 for a tensile test (bonds that never slip only break)")
    return p


def self_reforms(p):
    return p.get("reformDistance", 0) > 0


def _m3(a):
    return Matrix3(*[float(v) for v in np.asarray(a).ravel()])


def _np3(m):
    return np.array([[m[i, j] for j in range(3)] for i in range(3)])


class Specimen:
    """A bonded periodic specimen with slip (and optionally re-forming and breakage).

    kind='lattice': FCC lattice of cells^3 unit cells, one crystal turned so that its axis
    hkl is along z; contact constants = crystal constants (the 12-neighbour lattice of
    imposed bonds reproduces them exactly, docs/theory.md).
    kind='packing': random packing of n spheres (crystal_dem.packing, seed), contact
    parameters `contact` (a calibration/params file: C11, C12, C44, lambdaV, ...), one
    orientation for all spheres (quaternion) or a list per sphere.
    gb_rule: grain-boundary rule of the bonds between grains (default: the contact file's
    'grainBoundaryRule', else DEFAULT_GB_RULE = 'dominant', the rule that keeps the
    polycrystal's K and E at the Hill average with single-crystal parameters: docs/theory.md,
    "Which rule for a polycrystal"; the material's own default 'series' gives E 8.8 % low).
    """

    def __init__(self, crystal, plastic, kind="lattice", axis=(0, 0, 1), cells=3, n=1000, seed=1, contact=None,
                 orientations=None, gap=0.05, damping=0.2, radius=1e-3, dt_fraction=0.5, gb_rule=None,
                 neighbour_distance=0.0, log=print, dt_estimate=None, collider_trigger=True):
        self.log = log
        if not math.isfinite(neighbour_distance):
            raise ValueError(f"neighbour distance {neighbour_distance}: must be finite (-1: the detection factor, 0: off)")
        if neighbour_distance != 0 and not self_reforms(plastic):
            raise ValueError("new neighbours (neighbour distance != 0) act only when bonds re-form: give a re-forming "
                             "distance > 0 (--reform) as well")
        self.kind = kind
        self.gb_rule = None  # a lattice is one crystal: no boundary bonds
        self.crystal = tuple(float(c) for c in crystal)
        self.plastic = check_plastic(dict(plastic))
        O.reset()
        O.periodic = True
        extra_mat = dict(crystalConstants=Vector3(*self.crystal), **self.plastic)
        lambdaV = 0.0
        if kind == "lattice":
            a0 = 2 * math.sqrt(2) * radius
            O.cell.setBox(cells * a0, cells * a0, cells * a0)
            mat = O.materials.append(ys.material(*self.crystal, **extra_mat))
            q = axis_to_z(axis)
            ys.fcc_lattice(cells, a0, radius, mat, orientation=q)
            self.solid_fraction = (4 * 4 / 3 * math.pi * radius ** 3) / a0 ** 3
            detection = 1.01
            self.orientation_kind = f"single crystal, [{axis_label(axis)}] along z"
        elif kind == "packing":
            if contact is None:
                raise ValueError("kind='packing' needs contact parameters (a calibration/params file)")
            pos, radii, box = packing.random_packing(n, seed=seed, radius=radius)
            O.cell.setBox(box, box, box)
            mat = O.materials.append(ys.material(
                contact["C11"], contact["C12"], contact["C44"], contact.get("formulation", "imposed"),
                aspectN=contact.get("aspectN", 1.0), aspectS=contact.get("aspectS", 1.0),
                bendingFactor=contact.get("bendingFactor", 1.0), twistingFactor=contact.get("twistingFactor", 1.0),
                grainBoundaryRule=gb_rule or contact.get("grainBoundaryRule", DEFAULT_GB_RULE),
                **extra_mat))
            self.gb_rule = gb_rule or contact.get("grainBoundaryRule", DEFAULT_GB_RULE)
            if orientations is None:
                orientations = [axis_to_z(axis)] * len(pos)
                self.orientation_kind = f"single crystal, [{axis_label(axis)}] along z"
            elif isinstance(orientations, Quaternion):
                orientations = [orientations] * len(pos)
                self.orientation_kind = "single crystal, given orientation"
            else:
                if len(orientations) != len(pos):
                    raise ValueError(f"{len(orientations)} orientations for {len(pos)} spheres")
                self.orientation_kind = "polycrystal"
            for p, r, q in zip(pos, radii, orientations):
                b = utils.sphere(tuple(p), r, material=mat)
                b.state.ori = q if isinstance(q, Quaternion) else Quaternion(*[float(c) for c in q])
                O.bodies.append(b)
            self.solid_fraction = float(np.sum(4 / 3 * np.pi * radii ** 3) / box ** 3)
            detection = 1 + gap
            lambdaV = float(contact.get("lambdaV", 0.0))
        else:
            raise ValueError(f"specimen kind '{kind}': lattice or packing")
        # new neighbours (issue 8 item 3, docs/theory.md "New neighbours"): -1 = the detection
        # factor the first bonds were formed within, 0 = off (each pair bonded for ever)
        self.neighbour_distance = float(neighbour_distance)
        self.slip = AnisoBondSlip(volumeFactor=1 / self.solid_fraction, label="slip",
                                  neighbourDistance=self.neighbour_distance)
        extra = [self.slip]
        self.vol = None
        if lambdaV > 0:
            self.vol = AnisoBondVolumetric(lambdaV=lambdaV, volumeFactor=1 / self.solid_fraction, label="volumetric")
            extra = [self.vol, self.slip]
        O.engines = ys.engines(detection=detection, damping=damping, extra=extra)
        # collider_trigger: YADE runs its collider in every step in which the cell's edge moves
        # faster than 1 m/s (every step of this test on 10,000 spheres); PeriCollideTrigger runs it
        # only when the Verlet margin requires it (docs/performance.md, "The tensile test's step").
        # False: YADE's own test (every tensile run made before PeriCollideTrigger landed, 2026-12-15 14:17 UTC; results differ by round-off).
        self.trigger = None
        if collider_trigger:
            self.trigger = PeriCollideTrigger(label="collider_trigger")
            k = next(i for i, e in enumerate(O.engines) if isinstance(e, InsertionSortCollider))
            O.engines = O.engines[:k] + [self.trigger] + O.engines[k:]
        O.dt = 1e-12
        self.nbonds0 = ys.bond_now()
        self.n = len(O.bodies)
        if dt_estimate is not None:  # the guard's estimate ('lanczos' default, 'gershgorin'); None: the guard's default
            ys.guard().estimate = dt_estimate
        self.dt = ys.set_critical_dt(dt_fraction)
        self.V0 = O.cell.volume
        self.l0 = O.cell.hSize[2, 2]
        self.damping = damping
        # which critical-step estimate the guard used ('gershgorin' or 'lanczos', docs/performance.md):
        # the number of steps per strain follows it, and the runs of docs/validation.md name it
        self.dt_estimate = str(getattr(ys.guard(), "estimate", "gershgorin"))
        log(f"specimen: {self.orientation_kind}, {kind}, {self.n} spheres, {self.nbonds0} bonds "
            f"(coordination {2 * self.nbonds0 / self.n:.2f}), dt {self.dt:.3e} s ({dt_fraction} x critical, "
            f"{self.dt_estimate} estimate)" + (f", new neighbours on (neighbourDistance {self.neighbour_distance:g})"
                                               if self.neighbour_distance != 0 else ""))

    def stress(self):
        """Cauchy stress (tension positive): YADE's utils.getStress (the Love-Weber sum over
        every interaction, in C++; symmetrised here, equal to yadescene.bond_stress for bonds
        to round-off, and it also counts the contact forces of broken pairs), plus the
        volumetric term. The Python sum of bond_stress cost 70 ms per call for 648 bonds."""
        S = _np3(utils.getStress())
        S = 0.5 * (S + S.T)
        if self.vol is not None:
            S += _np3(self.vol.stress)
        return S

    def bond_counts(self):
        """intact bonds, bonds broken so far, bonds that slipped in the last step, mean
        accumulated slip of the intact bonds. Broken = bonds formed at the start, plus bonds
        formed between new neighbours, minus bonds released by them, minus intact ones (a
        broken bond's interaction is dropped once its pieces separate; re-forming keeps the
        count)."""
        intact = slipping = 0
        gsum = 0.0
        for i in O.interactions:
            if not i.isReal:
                continue
            ph = i.phys
            if ph.bonded and not ph.broken:
                intact += 1
                if ph.slipping:
                    slipping += 1
                gsum += ph.slipGamma
        formed = self.nbonds0 + int(self.slip.newBondCount) - int(self.slip.releasedCount)
        return intact, formed - intact, slipping, gsum / max(intact, 1)


def run_tension(spec, strain=0.45, dstrain=2e-6, block=10, record_every=None, progress_every=30.0, vtk_dir=None,
                vtk_strains=(0.002, 0.01, 0.05, 0.1, 0.2, 0.3, 0.45), fail_fraction=0.05, count_every=20, sphere_data=None,
                log=print, dstrain_late=None, late_from=None, dense_to=0.01):
    """Pull the specimen along z at the constant true strain rate dstrain / dt to the true
    strain ln(1 + strain) (strain is engineering). Returns the recorded curve (dict of lists).

    dstrain: true-strain increment per time step (the rate is dstrain / dt in 1/s).
    The test stops early when the specimen has failed: after the maximum, the engineering
    stress falls below fail_fraction of it (bonds broken through).
    sphere_data: {name: per-sphere array} written to the VTK snapshots (e.g. grain ids).
    dstrain_late, late_from: a second, larger strain per step from the engineering strain
    late_from on (None: one rate throughout). Why two: the yield (Rp0.2, Rp0.5) converges
    with the strain per step (slip's lag at the onset of yield), which damping does not
    shorten, while the flow stress and the first maximum converge with how far the network
    relaxes between increments, which damping speeds up (docs/validation.md "The tensile test at a converged
    rate": 4e-6 to 1 %, then 8e-6 with damping 0.8: Rp0.2 within 0.6 %, the first maximum +0.3 to +2.1 %).
    """
    dt = O.dt
    rate = dstrain / dt
    eps_end = math.log1p(strain)
    two_rates = dstrain_late is not None and late_from is not None and dstrain_late != dstrain and 0 < late_from < strain
    if two_rates:
        if not 0 < dstrain_late < 1e-3:
            raise ValueError(f"dstrain_late {dstrain_late}: must be in (0, 1e-3)")
        # on a servo call (every `block` steps), which is where the rate is set
        steps_early = int(math.ceil(math.log1p(late_from) / dstrain / block)) * block
        steps_late = int(math.ceil((eps_end - steps_early * dstrain) / dstrain_late))
        total_steps = steps_early + steps_late
    else:
        steps_early = total_steps = int(math.ceil(eps_end / dstrain))
    record_every = record_every or max(block, (total_steps // 400) // block * block)
    # Up to the engineering strain dense_to every servo call is recorded (every `block` steps),
    # whatever the run's length: E is fitted on the records before the first slip and Rp0.2 /
    # Rp0.5 are read off them, so with the spacing of a long run (about 400 records, one every
    # 0.1 % of strain on a 45 % run) E came from two points past the onset of slip and the yields
    # of a 30 % run lay about +0.5 % above those of a 0.8 % run of the same RVE (docs/validation.md,
    # "Room temperature at a converged rate"; the trajectory is the same: recording does not act on it).
    dense_to = float(dense_to or 0.0)
    M = 0.7 * spec.crystal[0]  # servo modulus scale (case_slip.py: 150 GPa for Ni 600 C)
    state = dict(integral=np.zeros((3, 3)), calls=0, rate=rate)
    rec = {k: [] for k in ("step", "eps_true", "sigma_true", "e_eng", "s_eng", "lateral", "slipping", "reformed")}
    # bond counts need a Python loop over the interactions (slow): every count_every records
    counts = {k: [] for k in ("e_eng", "intact", "broken", "slipping", "reformed", "gamma_mean", "coordination",
                              "new_bonds", "released")}
    rec["counts"] = counts
    count_every = max(1, int(count_every))
    t0 = time.time()
    last = [t0]
    vtk = None
    vtk_left = sorted(v for v in vtk_strains if v <= strain)
    if vtk_dir:
        from yade import export
        os.makedirs(vtk_dir, exist_ok=True)
        vtk = export.VTKExporter(os.path.join(vtk_dir, "tensile"))
    smax = [0.0]
    failed = [None]

    def record(s, final=False):
        e_true = math.log(O.cell.hSize[2, 2] / spec.l0)
        lam = math.exp(e_true)
        J = O.cell.volume / spec.V0
        sig = s[2, 2]
        s_eng = sig * J / lam
        nrec = len(rec["step"])
        for k, v in zip(rec, (O.iter, e_true, sig, lam - 1, s_eng,
                              float(np.abs(s - np.diag([0, 0, sig])).max() / max(abs(sig), 1e-30)),
                              int(spec.slip.slippingCount), int(spec.slip.reformedCount))):
            rec[k].append(v)
        if nrec % count_every == 0 or final:
            intact, broken, slipping, gmean = spec.bond_counts()
            for k, v in zip(counts, (lam - 1, intact, broken, slipping, int(spec.slip.reformedCount), gmean,
                                     2 * intact / spec.n, int(spec.slip.newBondCount), int(spec.slip.releasedCount))):
                counts[k].append(v)
        intact, broken = counts["intact"][-1], counts["broken"][-1]
        slipping = int(spec.slip.slippingCount)
        smax[0] = max(smax[0], s_eng)
        if smax[0] > 0 and s_eng < fail_fraction * smax[0] and O.iter > 0:
            failed[0] = (lam - 1, s_eng, broken)
        now = time.time()
        if now - last[0] > progress_every:
            last[0] = now
            done = (e_true) / eps_end
            left = (now - t0) * (1 - done) / max(done, 1e-9)
            log(f"  strain {lam - 1:7.4f}  stress {s_eng / 1e6:8.1f} MPa (true {sig / 1e6:8.1f})  bonds {intact} intact, "
                f"{broken} broken, {slipping} slipping, {int(spec.slip.reformedCount)} re-formed"
                + (f", {int(spec.slip.newBondCount)} new, {int(spec.slip.releasedCount)} released"
                   if spec.neighbour_distance != 0 else "") + "  "
                f"coordination {2 * intact / spec.n:.2f}  [{100 * done:.0f} %, {now - t0:.0f} s, ~{left:.0f} s left]",
                flush=True)
        # a snapshot at the first record past each strain (0.2 % of it early, so the last
        # record of a run to exactly that strain counts)
        while vtk is not None and vtk_left and lam - 1 >= vtk_left[0] * (1 - 2e-3):
            e = vtk_left.pop(0)
            what = dict(slipGamma="_particle_gamma(b.id)", ori="b.state.ori.toRotationMatrix()")
            for name in (sphere_data or {}):
                what[name] = f"_tensile_sphere_data[{name!r}][b.id]"
            vtk.exportSpheres(what=what,
                              comment=f"engineering strain {lam - 1:.4f}")
            vtk.exportInteractions(what=dict(
                state="(2 if i.phys.broken else (1 if i.phys.slipping else 0)) if hasattr(i.phys,'slipping') else 0",
                slipGamma="getattr(i.phys,'slipGamma',0.0)", force="i.phys.normalForce+i.phys.shearForce"),
                comment=f"bonds at engineering strain {lam - 1:.4f}: state 0 intact, 1 slipping, 2 broken")
            log(f"  VTK snapshot at strain {lam - 1:.4f} in {vtk_dir}")

    gamma_cache = {}

    def _particle_gamma(bid):
        if not gamma_cache:
            acc = np.zeros(spec.n)
            cnt = np.zeros(spec.n)
            for i in O.interactions:
                if i.isReal and hasattr(i.phys, "slipGamma"):
                    for j in (i.id1, i.id2):
                        acc[j] += i.phys.slipGamma
                        cnt[j] += 1
            gamma_cache["g"] = acc / np.maximum(cnt, 1)
        return float(gamma_cache["g"][bid])

    import builtins
    builtins._particle_gamma = _particle_gamma  # VTKExporter evaluates its expressions in its own namespace
    builtins._tensile_sphere_data = {k: [float(x) for x in v] for k, v in (sphere_data or {}).items()}

    def servo():
        s = spec.stress()
        state["integral"] -= 0.05 * s
        L = (-0.5 * s + state["integral"]) / (M * block * dt)
        L[2, 2] = state["rate"]
        L = 0.5 * (L + L.T)
        O.cell.velGrad = _m3(L)
        state["calls"] += 1
        if (state["calls"] * block) % record_every == 0 or O.cell.hSize[2, 2] < spec.l0 * (1 + dense_to):
            gamma_cache.clear()
            record(s)

    import __main__
    __main__._tensile_servo = servo
    O.engines = O.engines + [PyRunner(command="import __main__; __main__._tensile_servo()", iterPeriod=block,
                                      label="tensile_servo")]
    log(f"tension to engineering strain {strain} (true {eps_end:.4f}) at true strain rate {rate:.3e} 1/s "
        f"({dstrain:.1e} per step, {steps_early} steps" + (f"; from engineering strain {late_from:g} on "
                                                           f"{dstrain_late / dt:.3e} 1/s, {dstrain_late:.1e} per step, "
                                                           f"{total_steps - steps_early} steps" if two_rates else "")
        + f"), damping {spec.damping}")
    record(spec.stress(), final=True)
    steps = 0
    chunk = record_every * 10
    while steps < total_steps and failed[0] is None:
        if two_rates and steps == steps_early:
            state["rate"] = dstrain_late / dt
        n = min(chunk, (steps_early if steps < steps_early else total_steps) - steps)
        O.run(n, True)
        steps += n
    record(spec.stress(), final=True)
    if failed[0] is not None:
        e, s, nb = failed[0]
        log(f"SPECIMEN FAILED at engineering strain {e:.4f}: stress fell to {s / 1e6:.1f} MPa "
            f"(< {100 * fail_fraction:.0f} % of the maximum {smax[0] / 1e6:.1f} MPa), {nb} bonds broken; stopped.")
    rec["failed"] = failed[0] is not None
    rec["wall_s"] = time.time() - t0
    rec["steps"] = steps
    rec["rate"] = rate
    rec["dstrain"] = dstrain
    if two_rates:
        rec["late"] = dict(dstrain=dstrain_late, rate=dstrain_late / dt, from_strain=late_from, from_step=steps_early)
    return rec


def offset_stress(e, s, E, offset):
    """Stress where the curve s(e) crosses the line E (e - offset) (first crossing), linear
    interpolation between records; None if it never does."""
    e = np.asarray(e)
    s = np.asarray(s)
    g = s - E * (e - offset)
    idx = np.nonzero((g[:-1] > 0) & (g[1:] <= 0))[0]
    if len(idx) == 0:
        return None
    k = idx[0]
    t = g[k] / (g[k] - g[k + 1])
    return float(s[k] + t * (s[k + 1] - s[k]))


def analyse(rec, e_fit=None):
    """E, Rp0.2, Rp0.5, Rm, uniform elongation from a recorded curve (engineering values).

    E: least-squares slope through the origin of the points recorded before the first bond
    slipped (at least two points; else the first two points)."""
    e = np.array(rec["e_eng"])
    s = np.array(rec["s_eng"])
    slipping = np.array(rec["slipping"])
    el = np.nonzero(slipping > 0)[0]
    k_el = el[0] if len(el) else len(e)
    k_el = max(k_el, 3)
    ee, ss = e[1:k_el], s[1:k_el]
    if e_fit is not None:
        mask = e <= e_fit
        ee, ss = e[mask][1:], s[mask][1:]
    E = float(np.sum(ee * ss) / np.sum(ee * ee))
    k_m = int(np.argmax(s))
    out = dict(E=E, Rp02=offset_stress(e, s, E, 0.002), Rp05=offset_stress(e, s, E, 0.005), Rm=float(s[k_m]),
               uniform_elongation=float(e[k_m]), Rm_at_end=bool(k_m >= len(s) - 2 or s[-1] > 0.999 * s[k_m]),
               max_strain=float(e[-1]), elastic_points=int(len(ee)))
    return out


def plot(rec, res, png, title="", ref=None):
    """Engineering and true curve, Rp0.2/Rp0.5/Rm marked, reference values (dict) marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    e = np.array(rec["e_eng"])
    ax.plot(100 * e, np.array(rec["s_eng"]) / 1e6, label="engineering")
    ax.plot(100 * np.array(rec["eps_true"]), np.array(rec["sigma_true"]) / 1e6, "--", label="true")
    for k, mk in (("Rp02", "o"), ("Rp05", "s")):
        if res.get(k):
            ax.axhline(res[k] / 1e6, color="gray", lw=0.5)
            ax.plot([], [], mk, label=f"{k.replace('Rp0', 'Rp0.')} = {res[k] / 1e6:.0f} MPa")
    if res.get("Rm_first"):  # Rm: the first Considere maximum (scripts/tensile.py); the largest stress beside it
        ax.plot(100 * res["Rm_first_at"], res["Rm_first"] / 1e6, "rv", ms=8,
                label=f"Rm = {res['Rm_first'] / 1e6:.0f} MPa (first Considere maximum)")
        if res["uniform_elongation"] > res["Rm_first_at"] + 0.01:
            ax.plot(100 * res["uniform_elongation"], res["Rm"] / 1e6, "k^", mfc="none",
                    label=f"largest {res['Rm'] / 1e6:.0f} MPa" + (" (at end)" if res["Rm_at_end"] else ""))
    else:
        ax.plot(100 * res["uniform_elongation"], res["Rm"] / 1e6, "r^",
                label=(f"largest {res['Rm'] / 1e6:.0f} MPa, no Considere maximum" if "Rm_first" in res else
                       f"Rm = {res['Rm'] / 1e6:.0f} MPa") + (" (at end: not reached)" if res["Rm_at_end"] else ""))
    if ref:
        for name, (lo, hi) in ref.items():
            ax.axhspan(lo, hi, alpha=0.15, color="C3" if "Rm" in name else "C2", label=f"reference {name}")
    ax.set_xlabel("strain (%)")
    ax.set_ylabel("stress (MPa)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    c = rec["counts"]
    ec = 100 * np.array(c["e_eng"])
    ax2.plot(ec, c["intact"], label="intact bonds")
    ax2.plot(ec, c["broken"], label="broken")
    ax2.plot(100 * e, rec["slipping"], label="slipping (last step)")
    ax2.plot(100 * e, rec["reformed"], label="re-formings (cumulative)")
    if any(c.get("new_bonds", [])) or any(c.get("released", [])):
        ax2.plot(ec, c["new_bonds"], label="new-neighbour bonds (cumulative)")
        ax2.plot(ec, c["released"], label="released bonds (cumulative)")
    ax2.set_xlabel("engineering strain (%)")
    ax2.set_ylabel("bonds")
    ax3 = ax2.twinx()
    ax3.plot(ec, c["coordination"], "k:", label="coordination")
    ax3.set_ylabel("coordination number")
    ax2.legend(fontsize=7, loc="center right")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)
