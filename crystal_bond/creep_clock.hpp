// crystal_bond/creep_clock.hpp -- the creep clock's arithmetic, engine-neutral: what an engine
// adapter (YADE's AnisoBondCreep, LIGGGHTS' fix) needs besides the bond law itself
// (crystal_bond/creep.hpp) to advance creep by one quasi-static step. Equations and why:
// docs/theory.md "The creep clock (time scaling)".
//
// One creep step of an assembly, in the order an adapter calls it:
//   1. per bond, the step bound's inputs at the current state and stress: the creep slip rate
//      (creepBondRate, creep.hpp) and the elastic strain the dashpot relaxes (dashpotStrain);
//      the adapter reduces them to their maxima over the bonds (an OpenMP max or an MPI
//      allreduce: the maxima do not depend on the order);
//   2. creepStepSize: the adaptive dt_creep, the largest step in which no bond's inelastic
//      strain grows by more than maxStrainIncrement, at most growth x the last step, <= dtMax;
//   3. per bond, creepBondStep: creep slip and dashpot over dt_creep at the fixed stress; the
//      returned displacement goes into the bond's plastic displacement;
//   4. CreepMeanStrain: the least-squares mean inelastic strain of the step over the bonds,
//      the affine deformation a stress-controlled cell needs to follow the creep (summed in a
//      fixed bond order, so the same numbers for any thread count);
//   5. CreepClockState::record(dt): creep time, last step, cycle count (what a restart needs,
//      with every bond's CreepBondState).
#pragma once

#include "creep.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace crystal_bond {

// The clock's step control (the parameters of the time scaling, not of the material).
struct CreepClock {
	double maxStrainIncrement = 4e-5; // bound on any bond's inelastic strain growth in one creep step, > 0
	double growth             = 2.0;  // dt_creep grows by at most this factor from one step to the next, >= 1
	double dtMax              = 1e6;  // largest creep step [s], > 0
};

inline void validate(const CreepClock& k, const std::string& who = "creep clock")
{
	if (!(k.maxStrainIncrement > 0) || !(k.growth >= 1) || !(k.dtMax > 0))
		throw std::invalid_argument(who + ": maxStrainIncrement and dtMax must be > 0 and growth >= 1 (got " + std::to_string(k.maxStrainIncrement)
		                            + ", " + std::to_string(k.dtMax) + ", " + std::to_string(k.growth) + ")");
}

// What advances with the clock and must survive a restart (besides the bonds' creep states).
struct CreepClockState {
	double creepTime = 0; // physical creep time advanced [s]
	double lastDt    = 0; // the last creep step [s] (0: none yet; bounds the next by growth x it)
	long   cycles    = 0; // creep steps done
	void   record(double dt)
	{
		lastDt = dt;
		creepTime += dt;
		++cycles;
	}
};

// The dashpot's input to the step bound: the elastic strain |e| / L0 of a bond (e the elastic
// displacement, L0 the bond length). Over dt the dashpot moves by at most |e| dt / tau_min
// (its displacement relaxes e exponentially), so dt <= maxStrainIncrement tau_min / max(|e|/L0)
// bounds the dashpot's strain growth by maxStrainIncrement.
inline double dashpotStrain(const Vec3& e, double length0) { return e.norm() / length0; }

// The adaptive creep step from the largest creep slip rate rateMax [1/s] and the largest
// dashpot strain viscMax over the bonds (step 1), and the last step. Slip: the bound uses the
// rate at the start of the step; in primary creep s rises within the step and the rate falls,
// so rateMax dt bounds the slip increment; at steady state the rate is constant; where
// recovery lowers s (an unloaded bond) the growth factor limits how far the start rate lags.
inline double creepStepSize(const CreepClock& k, const CreepLaw& c, double rateMax, double viscMax, double lastDt)
{
	double dt = k.dtMax;
	if (rateMax > 0) dt = std::min(dt, k.maxStrainIncrement / rateMax);
	if (viscMax > 0) dt = std::min(dt, k.maxStrainIncrement / viscMax * maxwellShortestTime(c));
	if (lastDt > 0) dt = std::min(dt, k.growth * lastDt);
	if (!std::isfinite(dt) || !(dt > 0))
		throw std::runtime_error("creep time step is not finite and > 0 (" + std::to_string(dt) + " s; rate " + std::to_string(rateMax) + " 1/s)");
	return dt;
}

// One bond's creep step over dt at its fixed local stress sigmaRef (reference frame):
// thermally activated slip (creepBondSlip, with lRef the bond's current branch in the
// reference frame) and the series dashpot (maxwellIncrement, with K, n0 the bond's stiffness
// and axis and e its elastic displacement, reference frame). Updates st (slip resistance,
// accumulated slip, creep and viscous displacements) and returns the inelastic displacement
// increment (reference frame) to add to the bond's plastic displacement.
inline Vec3 creepBondStep(CreepBondState& st, const CreepLaw& c, const Mat3& sigmaRef, const Mat3& Qa, const Mat3& Qb, const Vec3& lRef, const Mat3& K,
                          const Vec3& n0, const Vec3& e, double dt)
{
	Vec3 dd = Vec3::Zero();
	if (c.slips()) dd += creepBondSlip(st, sigmaRef, Qa, Qb, c, lRef, dt);
	if (c.viscous()) {
		const Vec3 dv = maxwellIncrement(K, n0, e, c, dt);
		st.viscousDisp += dv;
		dd += dv;
	}
	if (!dd.allFinite()) throw std::runtime_error("non-finite creep displacement");
	return dd;
}

// The dissipation of one bond's creep increment dd (reference frame), taken by the creep step
// between the law's force of step n, fr (old d_p), and that of step n+1 (new d_p). What became
// of the bond in between decides which rule applies (docs/theory.md "Creep: the clock's
// increment is a plastic increment" and "Creep with re-forming"); both adapters call this, so
// YADE's AnisoBondCreep and LIGGGHTS' fix aniso_bond/creep book the same numbers:
//   Same      the bond is the same and its law ran at n+1: dd . (fr + frNext)/2 (second order);
//   Broke     it broke at n+1: dd . fr/2, the rest is in its breakage release, which energy.hpp
//             measures from the plastic state the law knew (the new one);
//   Reformed  it was re-formed between the two law steps (reform.hpp): frNext is the new bond's
//             force in the new bond's reference frame, in which dd means nothing, so the
//             increment is booked at the force it was taken at, dd . fr (first order: the
//             error, dd . (frNext' - fr)/2 with frNext' the old bond's next force, is one
//             creep increment times one step's force change, per re-forming);
//   Stale     the adapter did not see the next law step: dd . fr (first order).
enum class CreepBooking : int { Same = 0, Broke = 1, Reformed = 2, Stale = 3 };

inline double creepDissipation(const Vec3& dd, const Vec3& fr, const Vec3& frNext, CreepBooking b)
{
	switch (b) {
		case CreepBooking::Same: return 0.5 * dd.dot(fr + frNext);
		case CreepBooking::Broke: return 0.5 * dd.dot(fr);
		default: return dd.dot(fr);
	}
}

// Least-squares mean inelastic strain of a creep step: the E minimising sum |dd_b - E l_b|^2
// over the bonds (dd_b the bond's inelastic displacement increment, l_b its current branch,
// both in the global frame) is (sum dd l^T)(sum l l^T)^-1; its symmetric part is the strain
// (the antisymmetric part, a rotation, is not a cell deformation a stress servo imposes).
// Exact when every bond creeps affinely (dd_b = E l_b). Add the bonds in a fixed order.
struct CreepMeanStrain {
	Mat3 DL = Mat3::Zero(), LL = Mat3::Zero();
	long n  = 0;
	// the dyad dd l^T of one bond (computed in parallel; add() them in a fixed order)
	static Mat3 dyad(const Vec3& ddGlobal, const Vec3& l) { return ddGlobal * l.transpose(); }
	void        add(const Mat3& dl, const Vec3& l)
	{
		DL += dl;
		LL += l * l.transpose();
		++n;
	}
	Mat3 strain() const
	{
		const Mat3 E = n > 0 && std::abs(LL.determinant()) > 0 ? Mat3(DL * LL.inverse()) : Mat3::Zero();
		return 0.5 * (E + E.transpose());
	}
};

} // namespace crystal_bond
