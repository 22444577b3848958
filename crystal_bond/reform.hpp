// crystal_bond/reform.hpp -- re-forming a slipped bond (the "slip bond").
//
// Why: a bond that has slipped far carries a large plastic displacement on a geometry that
// no longer exists (its reference arms and axis are those of formation). Past a slip
// distance (a fraction of the bond radius) the bond is formed anew at the current
// positions and orientations, so large plastic strain is carried by a chain of bonds
// instead of by one ever more distorted bond, as dislocations glide through a lattice.
// What the new bond keeps (the seeds' open problem was forces that jumped here):
//   * force continuity: the new bond's plastic displacement is chosen so that it carries
//     the old bond's force on b at the new reference, d_p = K_new^-1 f_b (at formation
//     d = 0 and R = I, so the force on b is K_new d_p);
//   * moment continuity likewise, psi_p from the moment on b through the new bending and
//     twisting stiffnesses;
//   * the hardening state: accumulated slip Gamma and plastic rotation are inherited.
#pragma once

#include "bond.hpp"

namespace crystal_bond {

// The plastic displacement and rotation of a freshly formed bond nb that carry the force
// and moment (on b, global frame = nb's reference frame) of the bond it replaces.
template <class Bond>
void carryOver(const Bond& nb, const Vec3& forceOnB, const Vec3& momentOnB, Vec3& plasticDisp, Vec3& plasticRot)
{
	plasticDisp        = nb.stiffness.ldlt().solve(forceOnB);
	const double twist = momentOnB.dot(nb.normal0);
	const Vec3   bend  = momentOnB - twist * nb.normal0;
	plasticRot         = (nb.kTwist > 0 ? twist / nb.kTwist : 0.0) * nb.normal0 + (nb.kBend > 0 ? 1.0 / nb.kBend : 0.0) * bend;
}

inline void validateReformDistance(double f, const std::string& who)
{
	if (!(f >= 0) || !std::isfinite(f))
		throw std::invalid_argument(who + ": reformDistance must be finite and >= 0 (a fraction of the bond radius; 0 = never re-form), got " + std::to_string(f));
}

} // namespace crystal_bond
