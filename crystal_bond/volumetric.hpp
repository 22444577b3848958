// crystal_bond/volumetric.hpp -- many-body volumetric term per particle.
//
// Why: pairwise bonds under affine strain can never give a positive Cauchy pressure
// (C12 > C44), which nickel has (docs/theory.md, 'What pairwise bonds cannot do'). In metals the positive
// Cauchy pressure comes from the many-body, volume-dependent part of the cohesive energy
// (the embedding term of EAM potentials). This is its DEM analogue: each particle i gets
//     E_i = 1/2 lambda_v V_i (ln J_i)^2,
// where J_i = det F_i and F_i is the least-squares deformation gradient of the particle's
// bond vectors:  F_i = (sum_j l_j (x) l0_j) A_i^-1,  A_i = sum_j l0_j (x) l0_j.
// F_i is exact for affine motion, so the term adds exactly lambda_v (sum V_i / V) to C11 and
// C12 and nothing to C44. J is invariant under rigid rotation (objective) and the forces
// are central sums that conserve linear and angular momentum (sum l_j x f_j = 0 because
// dE/dF F^T is symmetric). Scenes that do not need it do not pay for it.
#pragma once

#include "cubic.hpp"

#include <vector>

namespace crystal_bond {

// lambda_v < 0 would make the term destabilising (and lower the Gershgorin rows of the
// time-step bound, which would then be unsafe); V_i <= 0 has no meaning.
inline void validateVolumetric(double lambdaV, double volumeFactor, const std::string& who = "volumetric term")
{
	std::ostringstream msg;
	if (!(lambdaV >= 0) || !std::isfinite(lambdaV)) msg << who << ": lambdaV must be finite and >= 0 (got " << lambdaV << " Pa)";
	else if (!(volumeFactor > 0) || !std::isfinite(volumeFactor)) msg << who << ": volumeFactor must be finite and > 0 (got " << volumeFactor << ")";
	else return;
	throw std::invalid_argument(msg.str());
}

// Precompute g_j = A^-1 l0_j for a particle's reference bond vectors. Returns false when
// the neighbours do not span 3D (fewer than 3 non-coplanar bonds): no volumetric term then.
inline bool prepareVolumetricSite(const std::vector<Vec3>& l0, std::vector<Vec3>& g)
{
	Mat3 A = Mat3::Zero();
	for (const Vec3& l : l0) A += l * l.transpose();
	g.clear();
	if (l0.size() < 3) return false;
	const double scale = A.trace();
	if (!(scale > 0) || !(std::abs(A.determinant()) > 1e-9 * scale * scale * scale)) return false;
	const Mat3 Ai = A.inverse();
	for (const Vec3& l : l0) g.push_back(Ai * l);
	return true;
}

struct VolumetricResult {
	double J      = 1; // det F
	double energy = 0;
};

// Forces on the neighbours (fNeighbour[j]) of one site; the site's own particle gets minus
// their sum. coeff = lambda_v V_i. Throws if the site is inverted (J <= 0).
inline VolumetricResult evaluateVolumetricSite(const std::vector<Vec3>& l, const std::vector<Vec3>& g, double coeff, std::vector<Vec3>& fNeighbour)
{
	Mat3 F = Mat3::Zero();
	for (size_t j = 0; j < l.size(); ++j) F += l[j] * g[j].transpose();
	VolumetricResult r;
	r.J = F.determinant();
	if (!(r.J > 0)) throw std::runtime_error("volumetric term: particle neighbourhood inverted or degenerate (det F <= 0)");
	const double e = std::log(r.J);
	r.energy       = 0.5 * coeff * e * e;
	const Mat3 P   = coeff * e * F.inverse().transpose(); // dE/dF
	fNeighbour.resize(l.size());
	for (size_t j = 0; j < l.size(); ++j) fNeighbour[j] = -(P * g[j]);
	return r;
}

// Gershgorin contribution of one site to the translational rows of the mass-normalised
// Hessian (see accumulateFrequencyBound in bond.hpp). At the reference state the Hessian of
// E_i with respect to the bond vectors is coeff g_j g_k^T, and x_i enters every bond vector
// with -1, i.e. as a neighbour with g_i = -sum_j g_j. ism: 1/sqrt(mass), 0 for fixed bodies.
// rowCentre / rowNb[j] receive the sums of block norms (|g_a| |g_b| coeff ism_a ism_b).
inline void accumulateVolumetricFrequencyBound(
        const std::vector<Vec3>& g, double coeff, double ismCentre, const std::vector<double>& ismNb, double& rowCentre, std::vector<double*>& rowNb)
{
	Vec3 G = Vec3::Zero();
	for (const Vec3& v : g) G -= v;
	double sumNb = 0; // sum_k |g_k| ism_k
	for (size_t k = 0; k < g.size(); ++k) sumNb += g[k].norm() * ismNb[k];
	const double all = sumNb + G.norm() * ismCentre;
	rowCentre += coeff * G.norm() * ismCentre * all;
	for (size_t j = 0; j < g.size(); ++j) *rowNb[j] += coeff * g[j].norm() * ismNb[j] * all;
}

// Hessian-vector product of one site at its current state (for the time-step estimate of
// timestep.hpp). With F the current deformation gradient, P = dE/dF = coeff ln J F^-T, and
// a change dl_j = v_j - v_i of the bond vectors (dF = sum_j dl_j g_j^T),
//     dP = coeff [ tr(F^-1 dF) F^-T  -  ln J F^-T dF^T F^-T ],
// and the force on neighbour j, -P g_j, changes by -dP g_j. kvNeighbour[j] receives the
// stiffness times v on neighbour j, +dP g_j; the site's own particle gets minus their sum.
// Exact (no linearisation about the reference state): the ln J term is the geometric
// stiffness of a compressed or dilated site. Throws if the site is inverted (J <= 0).
inline void volumetricSiteHessianProduct(
        const std::vector<Vec3>& l, const std::vector<Vec3>& g, double coeff, const std::vector<Vec3>& dl, std::vector<Vec3>& kvNeighbour)
{
	Mat3 F = Mat3::Zero(), dF = Mat3::Zero();
	for (size_t j = 0; j < l.size(); ++j) {
		F += l[j] * g[j].transpose();
		dF += dl[j] * g[j].transpose();
	}
	const double J = F.determinant();
	if (!(J > 0)) throw std::runtime_error("volumetric term: particle neighbourhood inverted or degenerate (det F <= 0)");
	const Mat3 Fi  = F.inverse();
	const Mat3 FiT = Fi.transpose();
	const Mat3 dP  = coeff * ((Fi * dF).trace() * FiT - std::log(J) * FiT * dF.transpose() * FiT);
	kvNeighbour.resize(l.size());
	for (size_t j = 0; j < l.size(); ++j) kvNeighbour[j] = dP * g[j];
}

} // namespace crystal_bond
