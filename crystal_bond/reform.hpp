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

// --- New neighbours (issue 8, item 3) --------------------------------------------------
// Re-forming alone keeps a bond's pair for ever, so the network's topology is that of the
// first bondNow however far the crystal flows (measured: coordination 8.19 from 0 to 45 %
// strain). When a particle re-forms one of its bonds its neighbourhood is updated as a whole
// (docs/theory.md, "New neighbours"):
//   * a bond of that particle whose pair is now beyond the bonding distance is released (no
//     crack: the pair may bond again when it comes back within the distance);
//   * an unbonded pair of that particle within the bonding distance is bonded, unless the
//     pair is a broken bond (the crack rule of failure.hpp: never across a crack);
//   * the new bond starts stress-free in shear and carries the normal force the pair's
//     contact had (zero for a pair with a gap), so the pair's normal force is continuous;
//   * its accumulated slip is inherited from the particles' bonds: the mean over the two
//     particles of each particle's mean slip Gamma (a particle without slipping bonds
//     contributes the other's; none: 0).
// The bonding distance is the formation rule's: the centres within factor (r_a + r_b), with
// the factor by which the first bonds were detected (YADE: interactionDetectionFactor).
inline bool withinBondingDistance(double L, double ra, double rb, double factor) { return L <= factor * (ra + rb); }

// Inherited accumulated slip: nA, sumA the number of slipping bonds of particle a and the sum
// of their Gamma (likewise b). Symmetric in a and b.
inline double inheritedSlip(int nA, double sumA, int nB, double sumB)
{
	if (nA > 0 && nB > 0) return 0.5 * (sumA / nA + sumB / nB);
	if (nA > 0) return sumA / nA;
	if (nB > 0) return sumB / nB;
	return 0.0;
}

// The start of a bond nb formed at the current positions on a pair whose contact applied the
// force contactForceOnB (global frame; zero for a pair with a gap) in this step and stores
// contactEnergy in its springs. The swap, like a re-forming, happens after the step's force
// evaluation and the new bond acts from the next one (energy.hpp, carryEnergyMemory):
//   plasticDisp   K^-1 (F.n0) n0: the new bond carries the contact's normal force, no shear;
//   memoryForce   the force the pair applied in this step, in the bond's convention (on a,
//                 reference frame = global now): -F;
//   slipIncrement K^-1 ((F.n0) n0 - F) = -K^-1 F_t: the released shear, seen from the new
//                 bond as a plastic increment between the two steps, charged by the next law
//                 step against the mean of the forces like any slip;
//   swapEnergy    contactEnergy - 1/2 F.K^-1 F: what the exchange of the contact's springs
//                 for a bond carrying F changes in the stored energy.
// With these the leapfrog balance stays exact (docs/theory.md, "New neighbours").
struct NeighbourBondStart {
	Vec3   plasticDisp   = Vec3::Zero();
	Vec3   memoryForce   = Vec3::Zero();
	Vec3   slipIncrement = Vec3::Zero();
	double swapEnergy    = 0;
};

template <class Bond>
NeighbourBondStart neighbourBondStart(const Bond& nb, const Vec3& contactForceOnB, double contactEnergy)
{
	NeighbourBondStart s;
	const auto   K   = nb.stiffness.ldlt();
	const Vec3   fn  = contactForceOnB.dot(nb.normal0) * nb.normal0;
	const Vec3   dpF = K.solve(contactForceOnB);
	s.plasticDisp    = K.solve(fn);
	s.memoryForce    = -contactForceOnB;
	s.slipIncrement  = s.plasticDisp - dpF;
	s.swapEnergy     = contactEnergy - 0.5 * contactForceOnB.dot(dpF);
	return s;
}

inline void validateNeighbourDistance(double f, const std::string& who)
{
	if (!std::isfinite(f))
		throw std::invalid_argument(who + ": neighbourDistance must be finite (< 0: the detection factor of the formation rule; 0: off; > 0: a factor on r_a + r_b)");
}

} // namespace crystal_bond
