// crystal_bond/slip_pending.hpp -- what an engine's slip step can decide once per bond instead
// of every step (YADE's AnisoBondSlip keeps it in its per-bond slip table; docs/performance.md
// "YADE slip: the slip table").
#pragma once

#include "bond_slip.hpp"

namespace crystal_bond {

// bondSlipStep (bond_slip.hpp) with the bond's one-grain test made once, when the bond formed:
// oneGrain must be oneGrainBond(Qa, Qb) (the grains' frames at formation, fixed until the bond
// re-forms). The same branches, so the same numbers; it saves the norm of Qa - Qb (a square
// root) per bond and step.
inline SlipProjection bondSlipStep(SlipBondState& st, const Mat3& sigmaRef, const Mat3& Qa, const Mat3& Qb, bool oneGrain, const CubicConstants& crystal,
                                   const Hardening& h, const Vec3& l0)
{
	if (oneGrain) return crystalFrameSlipStep(st, rotatedStressVoigt(sigmaRef, Qa), Qa, crystalSlipBasis(crystal), h, l0);
	return grainBoundarySlipStep(st, sigmaRef, Qa, Qb, crystal, h, l0);
}

// The same step from the global-frame stress sigma (the mean of the two particles' Love-Weber
// stresses, any 3x3: its symmetric part is used) and the bond's mid-rotation R (reference ->
// global frame), for an engine that would otherwise form R^T sigma R first: a one-grain bond
// rotates sigma into its crystal frame in one sandwich, W = R Qa, as LIGGGHTS' slipStep
// (state.hpp) does; a grain-boundary bond gets R^T sigma R as before. Not bit for bit the
// two-stage rotation (another order of the same products: round-off, test_slip_lean
// RotationInOneStepIsTheTwoStageOneToRoundOff); an entry point for YADE's slipBond
// (yade_plugins/Engines.cpp), which does not call it yet (docs/performance.md "Leaner one-grain
// slip arithmetic").
inline SlipProjection bondSlipStepGlobal(SlipBondState& st, const Mat3& sigma, const Mat3& R, const Mat3& Qa, const Mat3& Qb, bool oneGrain,
                                         const CubicConstants& crystal, const Hardening& h, const Vec3& l0)
{
	if (oneGrain) return crystalFrameSlipStep(st, rotatedStressVoigt(sigma, R * Qa), Qa, crystalSlipBasis(crystal), h, l0);
	return grainBoundarySlipStep(st, R.transpose() * sigma * R, Qa, Qb, crystal, h, l0);
}

} // namespace crystal_bond
