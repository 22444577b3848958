// crystal_bond/creep_record.hpp -- the time-dependent law of creep.hpp on a bond record of
// the state table (state.hpp, Creep block). For engines
// that keep a bond's state as plain numbers (LIGGGHTS contact history): they gather the
// bond's local stress, its current branch and its elastic displacement, call these, and
// scatter the record back. The arithmetic is YADE's AnisoBondCreep::cycle()
// (yade_plugins/Creep.cpp) step for step, so both engines give the same numbers:
//   * the local stress of a bond is R^T (sigma_a + sigma_b)/2 R (Love-Weber stresses of its
//     particles, global frame; R the mid-rotation of the particles since formation);
//   * creep slip on the bond's systems (grain orientations at formation, grainA/grainB) moves
//     d_p by eps_p (R^T l) with l the *current* branch (creep.hpp, creepBondSlip);
//   * the Maxwell dashpot relaxes the elastic displacement e = R^T d - d_p exactly over the
//     step (maxwellIncrement), with the stiffness and axis at formation;
//   * both increments go into plasticDisp (which the force law subtracts); creepDisp and
//     viscousDisp keep them apart for output.
// The clock's step rule, its parameters and its record are crystal_bond/creep_clock.hpp
// (creepStepSize, CreepClock, CreepClockState), shared with YADE.
#pragma once

#include "creep.hpp"
#include "creep_clock.hpp"
#include "state.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace crystal_bond {

// the creep state of a record as creep.hpp's CreepBondState, and back
inline CreepBondState creepState(const BondRecord& r)
{
	CreepBondState s;
	s.creepDisp   = r.creepDisp;
	s.viscousDisp = r.viscousDisp;
	s.s           = r.creepS;
	s.Gamma       = r.creepGamma;
	return s;
}

inline void setCreepState(BondRecord& r, const CreepBondState& s)
{
	r.creepDisp   = s.creepDisp;
	r.viscousDisp = s.viscousDisp;
	r.creepS      = s.s;
	r.creepGamma  = s.Gamma;
}

// What the clock needs of one bond for its step bound: the creep-slip rate at the bond's
// local stress and the dashpot's strain measure |e| / L_b.
struct CreepBondRates {
	double slipRate = 0; // accumulated creep-slip rate [1/s]
	double viscous  = 0; // |e| / length0
};

// sigmaLocal: R^T sigmaMean R (localCreepStress); e: the bond's elastic displacement
// (BondResponse::relDisp, reference frame)
inline CreepBondRates creepBondRates(const BondRecord& r, const Mat3& sigmaLocal, const Vec3& e, const CreepLaw& c)
{
	CreepBondRates out;
	if (c.slips()) out.slipRate = creepBondRate(creepState(r), sigmaLocal, r.grainA.toRotationMatrix(), r.grainB.toRotationMatrix(), c);
	if (c.viscous()) out.viscous = dashpotStrain(e, r.length0);
	return out;
}

inline Mat3 localCreepStress(const Mat3& sigmaMean, const Mat3& R) { return R.transpose() * sigmaMean * R; }

// One creep step dt of the bond (creep_clock.hpp's creepBondStep: creep slip and dashpot),
// the increment into plasticDisp. branch: the current x_b - x_a (global frame); R: current
// mid-rotation. Returns the increment of d_p.
inline Vec3 creepBondStep(BondRecord& r, const Mat3& sigmaLocal, const Mat3& R, const Vec3& branch, const Vec3& e, const CreepLaw& c, double dt)
{
	CreepBondState st = creepState(r);
	if (c.slips() && !(st.s > 0)) st.s = c.s0; // not started: the annealed resistance (YADE's first cycle)
	const Vec3 dd = creepBondStep(st, c, sigmaLocal, r.grainA.toRotationMatrix(), r.grainB.toRotationMatrix(), R.transpose() * branch, r.stiffness,
	                              r.normal0, e, dt);
	r.plasticDisp += dd;
	setCreepState(r, st);
	return dd;
}

// Re-forming of a creeping bond (reform.hpp, state.hpp reform(); docs/theory.md "Creep with
// re-forming"). The re-forming decision looks at the whole inelastic displacement since the
// last (re-)formation, d_p - d_p0, whatever moved it (Schmid slip, creep slip, dashpot), after
// both the creep step and the slip step of an engine step. The re-formed bond
//   * carries the old bond's force through its new d_p (carryOver), so the creep law sees a
//     continuous local stress and the clock's step bound needs nothing carried;
//   * inherits the hardening state: the creep law's slip resistance s and accumulated creep
//     slip Gamma, as the rate-independent slip's Gamma is inherited;
//   * starts its creep and dashpot displacements at zero. They are the parts of d_p - d_p0
//     that creep slip and the dashpot made, in the bond's reference frame; the re-forming turns
//     all of d_p - d_p0 into the new bond's geometry (new reference positions and frame) and
//     d_p0 becomes the carried d_p, so the invariant
//         d_p - d_p0 = (Schmid slip since the last formation) + creepDisp + viscousDisp
//     holds before and after (at the first formation d_p0 = 0). A cumulative sum across
//     re-formings would add vectors of different reference frames. The accumulated creep
//     slip Gamma is the frame-free measure that runs across re-formings.
// The clock's record (creep time, last step, cycles: CreepClockState) is the assembly's and is
// not touched by a bond's re-forming.
inline void creepOnReform(CreepBondState& st)
{
	st.creepDisp.setZero();
	st.viscousDisp.setZero();
}

inline void creepOnReform(BondRecord& r)
{
	r.creepDisp.setZero();
	r.viscousDisp.setZero();
}

} // namespace crystal_bond
