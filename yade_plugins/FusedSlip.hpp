// The fused slip step (AnisoBondSlip.fused; docs/theory.md "In the engines: the order of a step",
// docs/performance.md "Fused slip step"). Included by Engines.cpp and BondLaw.cpp only.
//
// Default order, per step n: the law's pass computes every bond's force F(n) with d_p(n-1);
// AnisoBondSlip sums the particles' Love-Weber stresses sigma(n) and, in a second pass over the
// bonds, runs their slip steps (return mapping, hardening, re-forming) with sigma(n) and the
// bodies' orientations of step n, giving d_p(n). The second pass loads every slipping bond's
// phys a second time, which the profile showed as most of what slip costs on top of the law.
// Fused: AnisoBondSlip keeps sigma(n), the orientations (and, where bonds may re-form, the
// positions and the cell) of step n here, and the law's pass of step n+1 runs each bond's
// pending slip step just before its force, when its phys is in cache anyway. The slip step is
// the same function on the same inputs (slipBond below), so the forces of every step are bit
// for bit those of the default order; only the state seen between two steps lags by one step.
#pragma once
#include "CubicCrystal.hpp"

#include <lib/base/openmp-accu.hpp>

#include <mutex>
#include <string>
#include <vector>

namespace yade {
namespace aniso_bond {

	// The slip steps of step `iter` left to the law's next pass: what they read of that step.
	struct PendingSlip {
		long                     iter = -1; // the step whose slip steps wait; -1: none
		std::vector<Matrix3r>    sig;       // the particles' Love-Weber stresses of that step
		std::vector<Quaternionr> oris;      // the bodies' orientations of that step
		std::vector<Vector3r>    pos;       // their positions (empty when no bond of the scene re-forms)
		Matrix3r                 hSize = Matrix3r::Identity(); // the periodic cell of that step
		bool                     periodic    = false;
		bool                     trackEnergy = false;
		// what the law's pass reports back (AnisoBondSlip reads it at its next step)
		OpenMPAccumulator<int> slipped, reformed; // (YADE has ZeroInitializer for int, not long)
		std::mutex              errorMutex;
		std::string             error; // the first error of a pending step
	};

	// the bond's slip constants from its phys (the same numbers AnisoBondSlip keeps per bond)
	SlipConstants slipConstants(const AnisoPlasticBondPhys& pp);
	// the same for the fused law: with pp.slipOneGrain known, a one-grain bond's Qb is not built
	// (Qb = Qa then, a placeholder: only the grain-boundary branch of the slip step reads Qb)
	void lawSlipConstants(const AnisoPlasticBondPhys& pp, SlipConstants& c);

	struct SlipOutcome {
		bool slipped  = false;
		bool reformed = false;
	};
	// One bond's slip step, for a bond whose local stress (sig[id1] + sig[id2])/2 passed the
	// screen: return mapping in its reference frame (mid-rotation of oris[id1] invOriA0 and
	// oris[id2] invOriB0), hardening, and re-forming when its slip since formation exceeds the
	// re-forming distance (crystal_bond/reform.hpp) at the bodies' positions pos[] (shifted by
	// the cell hSize when periodic), or, pos == nullptr, their current positions. iter: the step
	// the slip belongs to (the energy bookkeeping's memory). Writes only the bond's phys; may
	// throw (the callers collect the error).
	SlipOutcome slipBond(Scene* scene, Interaction& I, AnisoPlasticBondPhys& phys, const SlipConstants& c, const Matrix3r* sig,
	                     const Quaternionr* oris, const Vector3r* pos, const Matrix3r& hSize, bool periodic, long iter, bool trackEnergy,
	                     int& reformIx);

	// The law's call for a bond whose slip step of P.iter is pending (its slip-table entry's
	// dipole is of step P.iter): the screen, then slipBond with P's inputs and the bond's
	// constants (lawSlipConstants); counts and errors into P.
	void runPendingSlip(Scene* scene, Interaction& I, AnisoPlasticBondPhys& pp, PendingSlip& P, int& reformIx);

} // namespace aniso_bond
} // namespace yade
