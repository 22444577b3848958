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
// global frame): a one-grain bond rotates sigma into its crystal frame in one sandwich,
// W = R Qa; a grain-boundary bond gets R^T sigma R (Qb is read only there). Not bit for bit the
// two-stage rotation of bondSlipStep (another order of the same products: round-off,
// test_slip_lean RotationInOneStepIsTheTwoStageOneToRoundOff). LIGGGHTS' slip steps
// (state.hpp slipStep, slipStepPacked) run it; YADE's slipBond keeps the two-stage rotation
// (switching measured no gain: docs/performance.md "YADE through bondSlipStepGlobal").
// warm: the guessed-set warm start (crystalFrameSlipStep, grainBoundarySlipStep).
inline SlipProjection bondSlipStepGlobal(SlipBondState& st, const Mat3& sigma, const Mat3& R, const Mat3& Qa, const Mat3& Qb, bool oneGrain,
                                         const CubicConstants& crystal, const Hardening& h, const Vec3& l0, uint64_t warm = 0)
{
	if (oneGrain) return crystalFrameSlipStep(st, rotatedStressVoigt(sigma, R * Qa), Qa, crystalSlipBasis(crystal), h, l0, warm);
	return grainBoundarySlipStep(st, R.transpose() * sigma * R, Qa, Qb, crystal, h, l0, warm);
}

} // namespace crystal_bond
