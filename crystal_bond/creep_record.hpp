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

} // namespace crystal_bond
