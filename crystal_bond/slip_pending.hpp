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

} // namespace crystal_bond
