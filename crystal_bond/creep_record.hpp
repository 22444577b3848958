// crystal_bond/creep_record.hpp -- the time-dependent law of creep.hpp on a bond record of
// the state table (state.hpp, Creep block), and the step rule of the creep clock. For engines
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
// The clock's step (docs/theory.md "The creep clock"): the largest dt for which no bond's
// inelastic strain grows by more than maxStrainIncrement (creep-slip rate; dashpot
// displacement over bond length, relaxing on its shortest time), at most `growth` times the
// last step, at most dtMax.
#pragma once

#include "creep.hpp"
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
	if (c.viscous()) out.viscous = e.norm() / r.length0;
	return out;
}

inline Mat3 localCreepStress(const Mat3& sigmaMean, const Mat3& R) { return R.transpose() * sigmaMean * R; }

// One creep step dt of the bond: creep slip and dashpot, both into plasticDisp. branch: the
// current x_b - x_a (global frame); R: current mid-rotation. Returns the increment of d_p.
inline Vec3 creepBondStep(BondRecord& r, const Mat3& sigmaLocal, const Mat3& R, const Vec3& branch, const Vec3& e, const CreepLaw& c, double dt)
{
	CreepBondState st = creepState(r);
	if (c.slips() && !(st.s > 0)) st.s = c.s0; // not started: the annealed resistance (YADE's first cycle)
	Vec3 dd = Vec3::Zero();
	if (c.slips()) dd += creepBondSlip(st, sigmaLocal, r.grainA.toRotationMatrix(), r.grainB.toRotationMatrix(), c, R.transpose() * branch, dt);
	if (c.viscous()) {
		const Vec3 dv = maxwellIncrement(r.stiffness, r.normal0, e, c, dt);
		st.viscousDisp += dv;
		dd += dv;
	}
	if (!dd.allFinite()) throw std::runtime_error("non-finite creep displacement");
	r.plasticDisp += dd;
	setCreepState(r, st);
	return dd;
}

// Parameters of the clock (YADE's AnisoBondCreep names).
struct CreepClock {
	long   cycleSteps         = 100;  // dynamic steps between two creep steps (>= 1)
	double maxStrainIncrement = 4e-5; // bound on any bond's inelastic strain increment per creep step (> 0)
	double growth             = 2.0;  // dt_creep grows by at most this factor per step (>= 1)
	double dtMax              = 1e6;  // largest creep step [s] (> 0)
};

inline void validate(const CreepClock& k, const std::string& who = "creep clock")
{
	auto fin = [](double v) { return std::isfinite(v); };
	if (k.cycleSteps < 1) throw std::invalid_argument(who + ": cycleSteps must be >= 1 (got " + std::to_string(k.cycleSteps) + ")");
	if (!(k.maxStrainIncrement > 0) || !fin(k.maxStrainIncrement))
		throw std::invalid_argument(who + ": maxStrainIncrement must be finite and > 0 (got " + std::to_string(k.maxStrainIncrement) + ")");
	if (!(k.growth >= 1) || !fin(k.growth)) throw std::invalid_argument(who + ": growth must be finite and >= 1 (got " + std::to_string(k.growth) + ")");
	if (!(k.dtMax > 0) || !fin(k.dtMax)) throw std::invalid_argument(who + ": dtMax must be finite and > 0 (got " + std::to_string(k.dtMax) + ")");
}

// The dashpot's bound on the creep step of one bond: its dashpot strain |e|/L_b may grow by at
// most maxStrainIncrement while it relaxes on its shortest time (inf without dashpot).
inline double creepViscousBound(const CreepClock& k, const CreepLaw& c, double viscous)
{
	return viscous > 0 ? k.maxStrainIncrement / viscous * maxwellShortestTime(c) : INFINITY;
}

// The clock's creep step from the largest creep-slip rate of all bonds, the smallest
// dashpot bound (creepViscousBound) of all bonds, and the last step (0 before the first).
// With one law for all bonds this is YADE's min(dtMax, maxInc/rateMax, maxInc/viscMax tmin,
// growth lastDt) bit for bit (division and the product are monotone).
inline double creepTimeStep(const CreepClock& k, double rateMax, double viscousBound, double lastDt)
{
	double dt = k.dtMax;
	if (rateMax > 0) dt = std::min(dt, k.maxStrainIncrement / rateMax);
	if (viscousBound < INFINITY) dt = std::min(dt, viscousBound);
	if (lastDt > 0) dt = std::min(dt, k.growth * lastDt);
	if (!std::isfinite(dt) || !(dt > 0))
		throw std::runtime_error("creep time step is not finite and > 0 (" + std::to_string(dt) + " s; rate " + std::to_string(rateMax) + " 1/s)");
	return dt;
}

} // namespace crystal_bond
