"""Creep virtual test: constant uniaxial stress on a periodic bonded RVE at temperature T,
lateral stresses zero, time advanced by the creep clock (AnisoBondCreep, docs/theory.md
"Creep"). The pure-Python parts (the law's closed forms, calibration, curve analysis) need
no YADE; run_creep() must run inside YADE (scripts/yade).
"""
import math
import time

import numpy as np

from . import reference

R_GAS = 8.314462618  # J/(mol K), as crystal_bond::kGasConstant

# Default bond creep law of Nimonic 75 at 600 C. n = m p/(m+p) = 5 and Q = 276 kJ/mol are the
# Ni values of [creep.norton]; s0, h, r0 are modelling choices (a primary stage of about
# 0.5 % strain); gamma0Dot is calibrated by default_law() (calibrate_gamma0) so that a [001]
# single crystal creeps at the minimum rate of [creep.target_600C_160MPa], which is NOT
# certified data (re-run with any measured rate: default_law(target_rate=...)).
BASE_LAW = dict(T=873.15, Tref=873.15, Q=276e3, m=10.0, p=10.0, s0=40e6, h=1.67e9, r0=0.0708,
                gamma0Dot=1e-10, tauN=0.0, tauS=0.0)
LAW_KEYS = tuple(BASE_LAW)


POLY_CALIBRATION = "calibration/params/creep_polycrystal.json"  # written by calibration/creep_sweep.py --calibrate-polycrystal

# The default specimen of the creep virtual test (scripts/creep.py, since session 6 of 15 Dec
# 2026; the [001] single crystal before): the polycrystal on which the polycrystal's rate
# constant and bond strength (POLY_CALIBRATION) were calibrated, the tensile test's solid
# (grain-boundary rule polycrystal.VIRTUAL_TEST_GB_RULE).
POLY_SPECIMEN = dict(grains=30, n=500, seed=1)
# The creep clock's default bound (maxStrainIncrement) of each specimen, each chosen from its
# own speed-against-error study (docs/validation.md: "Creep clock" for the single crystal,
# "The polycrystal as the default specimen" for the polycrystal, whose most loaded bonds slip
# about 3 x the mean, so that a bound gives it 3 x the single crystal's cycles per strain).
DEFAULT_MAX_STRAIN_INCREMENT = dict(single_crystal=4e-5, polycrystal=6.4e-4)


def default_law(T=None, target_rate=None, axis=(0, 0, 1), polycrystal=False):
    """BASE_LAW with gamma0Dot calibrated to the reference minimum creep rate (at its T and
    stress, [creep.target_600C_160MPa]), then set to temperature T (K). polycrystal=True: the
    rate constant times the polycrystal's factor from POLY_CALIBRATION (measured on a Voronoi
    polycrystal, which creeps slower than the [001] single crystal at the same law); without
    that file, the single crystal's law."""
    ref = reference.load()["creep"]["target_600C_160MPa"]
    law = dict(BASE_LAW, T=float(ref["T"]), Tref=float(ref["T"]))
    rate = float(ref["min_creep_rate_per_s"]) if target_rate is None else float(target_rate)
    law["gamma0Dot"] = calibrate_gamma0(law, rate, float(ref["stress"]) * 1e6, axis)
    if polycrystal:
        law["gamma0Dot"] *= polycrystal_factor()
    if T is not None:
        law["T"] = float(T)
    return law


SINGLE_CRYSTAL_TENSILE_STRENGTH = 270e6  # Pa: a [001] lattice specimen strength of 741 MPa, near the RT Rm (docs/validation.md)


def default_tensile_strength(polycrystal=False):
    """Bond tensile strength [Pa] of the creep virtual test. Single crystal: 270 MPa. Polycrystal:
    the value in POLY_CALIBRATION ('tensile_strength_Pa'), chosen so that the polycrystal's own
    specimen strength (first bond to break, elastic estimate) is the 600 C Rm of
    [tensile.nimonic75_600C] (band centre): the bond-level strength does not transfer from the
    lattice to a random packing, whose most loaded bond carries 1.13 x the applied stress against
    the lattice's 0.36 x (docs/validation.md "Polycrystal creep: which bonds break")."""
    import json
    import os
    if not polycrystal:
        return SINGLE_CRYSTAL_TENSILE_STRENGTH
    path = os.path.join(reference.REPO_ROOT, POLY_CALIBRATION)
    data = json.load(open(path)) if os.path.exists(path) else {}
    return float(data.get("tensile_strength_Pa", SINGLE_CRYSTAL_TENSILE_STRENGTH))


def polycrystal_factor():
    """gamma0Dot of the polycrystal over that of the single crystal (1 without a calibration)."""
    import json
    import os
    path = os.path.join(reference.REPO_ROOT, POLY_CALIBRATION)
    return float(json.load(open(path))["gamma0_factor"]) if os.path.exists(path) else 1.0


def validate_law(law):
    """Clear errors for bad creep parameters (the engine checks them again)."""
    T = law.get("T", 0)
    if not (T > 0) or not math.isfinite(T):
        raise ValueError(f"temperature T must be finite and > 0 K (got {T} K)")
    if not (law.get("Tref", 873.15) > 0):
        raise ValueError(f"reference temperature Tref must be > 0 K (got {law.get('Tref')})")
    for k, what in (("Q", "activation energy Q [J/mol]"), ("gamma0Dot", "rate constant gamma0Dot [1/s]"),
                    ("r0", "recovery rate r0 [Pa/s]"), ("h", "hardening modulus h [Pa]"),
                    ("tauN", "dashpot time tauN [s]"), ("tauS", "dashpot time tauS [s]")):
        v = law.get(k, 0.0)
        if not (v >= 0) or not math.isfinite(v):
            raise ValueError(f"{what} must be finite and >= 0 (got {v})")
    if law.get("gamma0Dot", 0) > 0 and not (law.get("s0", 0) > 0):
        raise ValueError(f"slip resistance s0 must be > 0 Pa (got {law.get('s0')})")


def arrhenius(law):
    return math.exp(-law["Q"] / R_GAS * (1.0 / law["T"] - 1.0 / law["Tref"]))


def schmid(axis):
    """Signed Schmid factors (a.m)(a.s) of the 12 {111}<110> systems for a unit axis in the
    crystal frame (from the reference data)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    out = []
    for n, d in reference.slip_systems():
        n = np.asarray(n, float) / np.linalg.norm(n)
        d = np.asarray(d, float) / np.linalg.norm(d)
        out.append((a @ n) * (a @ d))
    return np.array(out)


def steady_rate_single_crystal(law, stress, axis=(0, 0, 1)):
    """Closed-form minimum (steady) creep rate of a single crystal under uniaxial stress
    `stress` [Pa] along `axis` (crystal frame), every bond at the applied stress: the strain
    rate along the axis, sum_a gamma_dot_a (a.s_a)(a.m_a), at the steady slip resistance."""
    f = schmid(axis)
    tau = stress * f
    arr = arrhenius(law)
    A, r = law["gamma0Dot"] * arr, law["r0"] * arr
    w = (np.abs(tau) / law["s0"]) ** law["m"]
    Sp = w.sum()
    if r > 0:
        x = max(1.0, (law["h"] * A * Sp / r) ** (1.0 / (law["m"] + law["p"])))
    else:
        x = 1.0
    rate_gamma = (r / law["h"]) * x ** law["p"] if x > 1 else A * Sp
    return float(rate_gamma * (w / Sp * np.abs(f)).sum())


def calibrate_gamma0(law, target_rate, stress, axis=(0, 0, 1)):
    """gamma0Dot that gives the single crystal the minimum creep rate target_rate [1/s]
    (at law['T']). The steady rate scales as gamma0Dot^(p/(m+p)) once s rises above s0."""
    law = dict(law)
    for _ in range(50):
        rate = steady_rate_single_crystal(law, stress, axis)
        expo = (law["m"] + law["p"]) / law["p"] if law["r0"] > 0 else 1.0
        law["gamma0Dot"] *= (target_rate / rate) ** expo
        if abs(rate / target_rate - 1) < 1e-13:
            break
    return law["gamma0Dot"]


def analyse(t, eps, levels=(0.02, 0.04), primary_factor=1.1, points=400):
    """Quantities of a creep curve: creep strain eps(t) (t in s, eps from 0 at load).

    The rate is the slope of eps against t resampled on `points` equal time intervals (the
    cycles' own increments carry the servo's noise); minimum rate: the smallest of these after
    the first interval; end of primary: the first time the rate is within primary_factor of
    the minimum; times to the strain levels: linear interpolation (None if not reached)."""
    t = np.asarray(t, float)
    eps = np.asarray(eps, float)
    if len(t) < 3 or t[-1] <= t[0]:
        raise ValueError("creep curve too short to analyse")
    tg = np.linspace(t[0], t[-1], points + 1)
    eg = np.interp(tg, t, eps)
    rate = np.diff(eg) / np.diff(tg)
    tm = 0.5 * (tg[1:] + tg[:-1])
    i = 1 + int(np.argmin(rate[1:]))
    rmin = float(rate[i])
    ip = int(np.argmax(rate <= primary_factor * rmin))
    out = dict(min_rate_per_s=rmin, min_rate_time_s=float(tm[i]), end_of_primary_s=float(tm[ip]),
               end_of_primary_strain=float(np.interp(tm[ip], t, eps)))
    for lv in levels:
        key = f"time_to_{lv * 100:g}pct_s"
        if eps[-1] >= lv:
            j = int(np.argmax(eps >= lv))
            out[key] = float(np.interp(lv, eps[j - 1:j + 1], t[j - 1:j + 1])) if j > 0 else float(t[0])
        else:
            out[key] = None
    out["rate_curve"] = (tm.tolist(), rate.tolist())
    return out


# ---------------------------------------------------------------------------------------
# inside YADE
def axis_to_z(hkl):
    """Quaternion (YADE) that turns the crystal axis hkl onto the global z axis."""
    from . import yadescene
    return yadescene.axis_to_z(hkl)


def build_single_crystal(cells=3, axis=(0, 0, 1), constants=(221e9, 145e9, 102e9), radius=1e-3, tensile_strength=270e6,
                         law=None, cycle_steps=40, max_strain_increment=1e-5, damping=0.3):
    """Periodic FCC single crystal (4 cells^3 spheres) with its crystal axis `axis` along z,
    bonded, with the creep clock; returns (creep engine, volume factor)."""
    from yade import O
    from . import yadescene as ys
    from yade import AnisoBondCreep
    law = dict(default_law() if law is None else law)
    validate_law(law)
    a0 = 2 * math.sqrt(2) * radius
    vf = (a0 ** 3 / 4) / (4.0 / 3.0 * math.pi * radius ** 3)  # sum V_i = cell volume
    O.reset()
    O.periodic = True
    O.cell.setBox(cells * a0, cells * a0, cells * a0)
    mat = O.materials.append(ys.material(*constants, tensileStrength=tensile_strength))
    ys.fcc_lattice(cells, a0, radius, mat, orientation=axis_to_z(axis))
    # dead: the driver (run_creep) calls creep.cycle() itself, between its re-equilibrations
    creep = AnisoBondCreep(volumeFactor=vf, dead=True, maxStrainIncrement=max_strain_increment, label="creep",
                           **{k: float(law[k]) for k in LAW_KEYS})
    O.engines = ys.engines(detection=1.01, damping=damping, extra=[creep])
    O.engines[1].verletDist = 0.05 * radius  # small cells (2 unit cells: 32 spheres) need a tight sweep margin
    O.dt = 1e-12
    ys.bond_now()
    ys.set_critical_dt(0.5)
    return creep, vf


def build_polycrystal(n=500, grains=30, seed=1, law=None, contact=None, radius=1e-3, tensile_strength=270e6, gap=0.05,
                      max_strain_increment=4e-5, damping=0.3, material="ni_600C", gb_rule=None, gb_strength=1.0):
    """Periodic polycrystal: a random packing of n spheres (crystal_dem.packing, seed) cut into
    `grains` periodic Voronoi grains with uniform orientations (crystal_dem.polycrystal, as
    scripts/tensile.py --grains), the calibrated contact constants of `material`
    (calibration/params/<material>_imposed.json, volumetric term included), bonded, with the
    creep clock; no rate-independent slip (tau0 = 0: at 160 MPa the creep law carries all of the
    inelastic strain, as on the single crystal). gb_rule: grain-boundary rule of the bonds between
    grains; None: polycrystal.virtual_test_gb_rule(contact), the rule of the tensile and elasticity
    polycrystals ('dominant'), so the creep specimen is the same solid (before 15 Dec 2026, session
    5, it was the material's 'series'). Returns (creep engine, volume factor, volumetric
    engine or None, grain statistics)."""
    import json
    import os
    from yade import O, utils, Quaternion, AnisoBondCreep, AnisoBondVolumetric
    from . import packing, polycrystal
    from . import yadescene as ys
    law = dict(default_law() if law is None else law)
    validate_law(law)
    if not (grains >= 1 and n >= 2 * grains):
        raise ValueError(f"a polycrystal needs grains >= 1 and at least 2 spheres per grain (got {n} spheres, {grains} grains)")
    if contact is None:
        cfile = os.path.join(reference.REPO_ROOT, "calibration", "params", f"{material}_imposed.json")
        contact = json.load(open(cfile))
    pos, radii, box = packing.random_packing(n, seed=seed, radius=radius)
    pc = polycrystal.voronoi_grains(pos, box, n_grains=grains, seed=seed, radii=radii)
    O.reset()
    O.periodic = True
    O.cell.setBox(box, box, box)
    gb_rule = polycrystal.virtual_test_gb_rule(contact, gb_rule)
    mat = O.materials.append(ys.material(
        contact["C11"], contact["C12"], contact["C44"], contact.get("formulation", "imposed"),
        aspectN=contact.get("aspectN", 1.0), aspectS=contact.get("aspectS", 1.0),
        bendingFactor=contact.get("bendingFactor", 1.0), twistingFactor=contact.get("twistingFactor", 1.0),
        tensileStrength=tensile_strength, grainBoundaryRule=gb_rule, grainBoundaryStrength=gb_strength))
    for x, r, q in zip(pos, radii, pc.quats):
        b = utils.sphere(tuple(x), r, material=mat)
        b.state.ori = Quaternion(*map(float, q))
        O.bodies.append(b)
    vf = float(box ** 3 / np.sum(4 / 3 * np.pi * radii ** 3))  # sum V_i = cell volume
    creep = AnisoBondCreep(volumeFactor=vf, dead=True, maxStrainIncrement=max_strain_increment, label="creep",
                           **{k: float(law[k]) for k in LAW_KEYS})
    extra = [creep]
    vol = None
    lambdaV = float(contact.get("lambdaV", 0.0))
    if lambdaV > 0:
        vol = AnisoBondVolumetric(lambdaV=lambdaV, volumeFactor=vf, label="volumetric")
        extra = [vol, creep]
    O.engines = ys.engines(detection=1 + gap, damping=damping, extra=extra)
    O.dt = 1e-12
    ys.bond_now()
    ys.set_critical_dt(0.5)
    return creep, vf, vol, pc.stats()


class StressServo:
    """Holds the periodic cell at a target stress (tension positive) through its velocity
    gradient: each block of `block` steps, L = gain (target - sigma) / (E block dt), plus an
    affine predictor (a strain increment spread over the next block)."""

    def __init__(self, modulus, block=10, gain=0.5, integral=0.0, volumetric=None):
        self.E, self.block, self.gain, self.ki = modulus, block, gain, integral
        self.acc = np.zeros((3, 3))  # integral of the stress error: carries the steady creep flow
        self.vol = volumetric  # AnisoBondVolumetric engine whose stress adds to the bonds' (or None)

    def stress(self):
        """Cauchy stress of the cell (tension positive): YADE's Love-Weber sum over the
        interactions (all bonds here), symmetrised; the same as yadescene.bond_stress, in C++;
        plus the volumetric term's, if any."""
        from yade import utils
        S = utils.getStress()
        S = np.array([[S[i, j] for j in range(3)] for i in range(3)])
        S = 0.5 * (S + S.T)
        if self.vol is not None:
            S = S + np.array([[self.vol.stress[i, j] for j in range(3)] for i in range(3)])
        return S

    dt_fraction = 0.5  # of the guard's critical step, as build_single_crystal / build_polycrystal set it
    dt_reductions = 0

    def step(self):
        """One dynamic step. When bonds break, the guard (AnisoBondGuard, timeStepPolicy 'error')
        recomputes the critical step and refuses a step above it, leaving no force behind
        (docs/validation.md, issue 11); the creep dynamics only re-equilibrate, so the step is
        then lowered to dt_fraction of the new critical step and taken again. Without this a
        polycrystal run stopped at 3.8 % creep strain, 8525 h, 174 bonds broken (critical step
        1.72e-8 s against O.dt 5.92e-8 s: docs/validation.md, session 5)."""
        from yade import O
        try:
            O.step()
        except RuntimeError as e:
            if "exceeds the critical time step" not in str(e):
                raise
            from . import yadescene as ys
            crit = ys.guard().criticalDt
            if not (0 < crit < O.dt):
                raise
            O.dt = self.dt_fraction * crit
            self.dt_reductions += 1
            O.step()

    def run(self, target_fn, blocks, predictor=None, tol=None):
        from yade import O, Matrix3
        err = math.inf
        for k in range(blocks):
            s = self.stress()
            tgt = target_fn()
            self.acc += self.ki * (tgt - s)
            L = (self.gain * (tgt - s) + self.acc) / (self.E * self.block * O.dt)
            if predictor is not None and k == 0:
                L = L + predictor / (self.block * O.dt)
            L = 0.5 * (L + L.T)
            O.cell.velGrad = Matrix3(*L.flatten())
            for _ in range(self.block):  # O.step: O.run(n, True) costs ~40 ms of thread hand-over per call
                self.step()
            s = self.stress()
            err = np.abs(s - target_fn()).max()
            if tol is not None and k > 0 and err < tol:
                break
        O.cell.velGrad = Matrix3(*np.zeros(9))
        return err


def run_creep(stress=160e6, law=None, axis=(0, 0, 1), cells=3, mode="engineering", hours=1000.0, max_strain=None,
              max_strain_increment=4e-5, equil_blocks=8, block=10, servo_tol=1e-5, tensile_strength=270e6, max_cycles=200000,
              progress=lambda msg: print(msg, flush=True), progress_every=10.0, grains=None, n=500, seed=1, save_at=None,
              gb_rule=None, gb_strength=1.0, on_cycle=None):
    """Constant uniaxial stress along z on a single crystal (crystal axis `axis` along z, 4
    cells^3 spheres) or, with `grains`, on a polycrystal of n spheres in that many Voronoi
    grains (build_polycrystal, seed), lateral and shear stresses zero, for `hours` of creep
    time (or until `max_strain` creep strain). mode: 'engineering' (the force on the initial
    section is constant) or 'true' (the Cauchy stress is constant). Returns a dict with the
    curve and its analysis. save_at: (cycle, path): O.save the scene after that creep cycle.
    gb_rule, gb_strength: the
    polycrystal's grain-boundary rule and strength factor (CubicCrystalMat.grainBoundaryRule,
    grainBoundaryStrength); gb_rule None: the polycrystal virtual tests' rule
    (polycrystal.VIRTUAL_TEST_GB_RULE, as tensile and elasticity). on_cycle(creep, times, strains): called once after the elastic
    loading (times == [0]) and after every creep cycle (diagnostics, calibration/creep_breakage.py)."""
    from yade import O
    from . import yadescene as ys
    if mode not in ("engineering", "true"):
        raise ValueError(f"mode must be 'engineering' or 'true' (got {mode!r})")
    law = dict(default_law() if law is None else law)
    validate_law(law)
    if not (stress > 0):
        raise ValueError(f"stress must be > 0 (got {stress} Pa)")
    vol = grain_stats = None
    if grains is None:
        creep, vf = build_single_crystal(cells, axis, tensile_strength=tensile_strength, law=law,
                                         max_strain_increment=max_strain_increment)
    else:
        creep, vf, vol, grain_stats = build_polycrystal(n, grains, seed, law=law, tensile_strength=tensile_strength,
                                                        max_strain_increment=max_strain_increment, gb_rule=gb_rule,
                                                        gb_strength=gb_strength)
    h0 = np.array([[O.cell.hSize[i, j] for j in range(3)] for i in range(3)])
    A0 = h0[0, 0] * h0[1, 1]
    servo = StressServo(modulus=150e9, block=block, volumetric=vol)

    def target():
        s = stress
        if mode == "engineering":
            h = O.cell.hSize
            s = stress * A0 / (h[0, 0] * h[1, 1])  # Cauchy stress of a constant force on the initial section
        return np.diag([0.0, 0.0, s])

    # 1. elastic loading (the creep clock stopped), then the strength check: elastic, so the
    #    largest bond traction scales with the load and the specimen's tensile strength
    #    (the stress at which the first bond breaks) is stress * strength / max traction
    ramp = 20
    nb0 = len(ys.bonds())
    for k in range(1, ramp + 1):
        f = k / ramp
        servo.run(lambda: f * target(), 3)
        tr = max_bond_traction()
        if tr >= tensile_strength or len(ys.bonds()) < nb0:  # bonds at or past their strength break in the law
            raise ValueError(f"the specimen would fail at once: {f * stress / 1e6:.1f} MPa already breaks bonds "
                             f"(bond tensile strength {tensile_strength / 1e6:.0f} MPa)")
    servo.run(target, 30, tol=1e-4 * stress)
    tr = max_bond_traction()
    strength = stress * tensile_strength / tr
    if len(ys.bonds()) < nb0:  # the estimate below would then be of the network left after the break
        raise ValueError(f"the specimen would fail at once: {nb0 - len(ys.bonds())} bonds broke while loading to "
                         f"{stress / 1e6:.1f} MPa (bond tensile strength {tensile_strength / 1e6:.0f} MPa)")
    if strength <= stress:
        raise ValueError(f"the specimen would fail at once: stress {stress / 1e6:.1f} MPa is above its tensile strength "
                         f"{strength / 1e6:.1f} MPa")
    eps0 = strain(h0, mode)
    # 2. creep: one creep step, then the dynamics re-equilibrate at the load
    t_end = hours * 3600.0
    ts, es, dts, serr, epl = [0.0], [0.0], [], [], [0.0]
    nbonds = [len(ys.bonds())]
    wall0 = last = time.time()
    cpu0 = time.process_time()
    cpu_clock = cpu_equil = 0.0  # CPU time in the creep steps and in the re-equilibrations (where a run spends it)
    steps0 = O.iter
    steps = []  # dynamic steps of each cycle's re-equilibration
    V0 = float(np.linalg.det(h0))
    if on_cycle is not None:
        on_cycle(creep, ts, es)
    while creep.creepTime < t_end and creep.cycles < max_cycles:
        # the particles' Love-Weber volumes follow the cell's volume (elastic dilatation under
        # load: +2.3e-4 at 160 MPa, which a fixed volume would turn into +1e-3 on the rate)
        creep.volumeFactor = vf * float(np.linalg.det(np.array([[O.cell.hSize[i, j] for j in range(3)] for i in range(3)]))) / V0
        c0 = time.process_time()
        creep.cycle()
        c1 = time.process_time()
        it0 = O.iter
        de = np.array([[creep.strainIncrement[i, j] for j in range(3)] for i in range(3)])
        err = servo.run(target, equil_blocks, predictor=de, tol=servo_tol * stress)
        cpu_clock += c1 - c0
        cpu_equil += time.process_time() - c1
        steps.append(O.iter - it0)
        ts.append(creep.creepTime)
        es.append(strain(h0, mode) - eps0)
        dts.append(creep.lastDt)
        serr.append(err / stress)
        epl.append(epl[-1] + float(de[2, 2]))
        nbonds.append(len(ys.bonds()))
        if on_cycle is not None:
            on_cycle(creep, ts, es)
        if save_at is not None and creep.cycles == save_at[0]:
            O.save(save_at[1])
        if not math.isfinite(es[-1]):
            raise FloatingPointError("creep strain is not finite")
        if max_strain is not None and es[-1] >= max_strain:
            break
        if time.time() - last > progress_every:
            last = time.time()
            progress(f"creep: t = {creep.creepTime / 3600:8.1f} h, strain {es[-1] * 100:6.3f} %, rate "
                     f"{(es[-1] - es[-2]) / dts[-1]:.3e} 1/s, dt {dts[-1]:.3g} s, cycle {creep.cycles}, "
                     f"wall {time.time() - wall0:.0f} s, CPU {time.process_time() - cpu0:.0f} s")
    wall = time.time() - wall0
    cpu = time.process_time() - cpu0
    res = analyse(ts, es)
    # the mean inelastic strain along the load (the sum of the clock's least-squares strain
    # increments), whose rate is the creep rate the law gives without the specimen's elastic
    # strain changing under it (docs/validation.md "Creep": the offset from the closed form)
    res["inelastic"] = {k: v for k, v in analyse(ts, epl).items() if k != "rate_curve"}
    # the intact network: the curve up to the first bond break (after it the breaks drive the
    # rate, and late in a long run the broken bonds, frictional contacts that do not creep, slow
    # it below the intact rate: docs/validation.md, polycrystal t(2 %) / t(4 %))
    ib = next((k for k, nb in enumerate(nbonds) if nb < nbonds[0]), None)
    ib = len(ts) if ib is None else ib
    res["intact"] = ({k: v for k, v in analyse(ts[:ib], es[:ib]).items() if k != "rate_curve"} if ib >= 10 else None)
    res.update(stress_Pa=stress, mode=mode, axis=list(axis) if grains is None else None, cells=cells if grains is None else None,
               grains=grains, seed=seed if grains is not None else None, grain_stats=grain_stats,
               grain_boundary_rule=str(O.materials[0].grainBoundaryRule) if grains is not None else None,
               spheres=len(O.bodies), bonds=creep.bondCount,
               T_K=law["T"], law=law, cycles=int(creep.cycles), creep_time_s=float(creep.creepTime), wall_s=wall,
               cpu_s=cpu, cpu_clock_s=cpu_clock, cpu_equilibration_s=cpu_equil, dynamic_steps=int(O.iter - steps0),
               equil_blocks=equil_blocks, servo_tol=servo_tol, steps_per_cycle_mean=float(np.mean(steps)) if steps else 0.0,
               servo_error_curve=serr,
               elastic_strain=float(eps0), tensile_strength_specimen_Pa=float(strength),
               servo_error_max=float(max(serr)), servo_error_mean=float(np.mean(serr)),
               dt_reductions=servo.dt_reductions, dt_final_s=float(O.dt),
               max_strain_increment=max_strain_increment, final_strain=float(es[-1]), bonds_broken=int(nb0 - len(ys.bonds())),
               closed_form_min_rate_per_s=steady_rate_single_crystal(law, stress, axis) if mode == "true" and grains is None else None,
               curve=(ts, es), inelastic_curve=epl, bonds_curve=nbonds,
               first_break_s=next((t for t, nb in zip(ts, nbonds) if nb < nbonds[0]), None))
    return res


def strain(h0, mode):
    from yade import O
    h = O.cell.hSize[2, 2]
    return math.log(h / h0[2, 2]) if mode == "true" else h / h0[2, 2] - 1


def max_bond_traction():
    """Largest normal tensile traction of the bonds, F_n / A_b [Pa] (tension positive)."""
    from . import yadescene as ys
    from yade import O, Vector3
    best = 0.0
    for i in ys.bonds():
        ph = i.phys
        x1, x2 = O.bodies[i.id1].state.pos, O.bodies[i.id2].state.pos + O.cell.hSize * Vector3(*i.cellDist)
        n = (x2 - x1).normalized()
        fn = -ph.normalForce.dot(n)  # the force on body 2 points back to body 1 in tension
        best = max(best, fn / ph.area)
    return best
