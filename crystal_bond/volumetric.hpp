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

#include <stdexcept>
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

// --- Reference state of a site across bond changes (issue 8: re-forming with the term) ---
// docs/theory.md, "Re-forming with the volumetric term". A site's references l0_j are its own
// state, keyed by the neighbour (id, periodic shift), not its bonds' formation arms:
//   * a re-forming keeps the pair, so the neighbour set is the same and the site is kept as it
//     is: energy and forces are those of the site never re-based, exactly;
//   * a change of the neighbour set (a bond released, broken or formed between new
//     neighbours) changes the site so that its deformation gradient F, hence J and the energy,
//     is continuous at that instant (the forces change: a genuine change of the site):
//       - the kept neighbours K are re-based through their own gradient, l0'_k = M l0_k with
//         M = F^-1 F_K, F_K = (sum_K l_k (x) l0_k)(sum_K l0_k (x) l0_k)^-1 the least-squares
//         gradient of the kept neighbours alone; then F'(l) = F_K(l) F_K(t*)^-1 F(t*), which is
//         F at t* (M = I when no neighbour leaves);
//       - a new neighbour gets l0_n = F^-1 l_n (a zero residual: F is still the least-squares
//         gradient);
//       - if the kept neighbours do not span 3D, every reference is re-based, l0'_k = F^-1 l_k
//         (F' = F at t* as well); a set that does not span 3D ends the site;
//   * a particle that becomes a site (>= 3 spanning bonds) starts at its current vectors
//     (F = I, no energy).
// The engines book the energy a change moves (volumetricSwapEnergy) as a swap.
struct VolumetricKey {
	long id       = 0;
	int  shift[3] = { 0, 0, 0 }; // periodic shift of the neighbour relative to the site
	bool operator<(const VolumetricKey& o) const
	{
		if (id != o.id) return id < o.id;
		for (int d = 0; d < 3; ++d)
			if (shift[d] != o.shift[d]) return shift[d] < o.shift[d];
		return false;
	}
	bool operator==(const VolumetricKey& o) const { return id == o.id && shift[0] == o.shift[0] && shift[1] == o.shift[1] && shift[2] == o.shift[2]; }
	bool operator!=(const VolumetricKey& o) const { return !(*this == o); }
};

// Least-squares deformation gradient F = (sum l_j (x) l0_j) A^-1, A = sum l0_j (x) l0_j, as
// the site evaluates it (F = sum l_j (x) g_j). False when l0 does not span 3D.
inline bool leastSquaresGradient(const std::vector<Vec3>& l, const std::vector<Vec3>& l0, Mat3& F)
{
	std::vector<Vec3> g;
	if (!prepareVolumetricSite(l0, g)) return false;
	F = Mat3::Zero();
	for (size_t j = 0; j < l.size(); ++j) F += l[j] * g[j].transpose();
	return true;
}

enum class VolumetricSiteUpdate {
	Same,    // neighbour set unchanged: references kept
	Changed, // neighbour set changed: F continuous, references re-based (rule above)
	Started, // no site before, a site now (references at the current vectors)
	Ended,   // a site before, none now (fewer than 3 spanning neighbours)
	None     // no site before nor after
};

// The references newL0 of a site whose neighbours change from oldKeys (references oldL0,
// current vectors lOld; oldKeys empty: no site before) to newKeys (current vectors lNew).
// Both key lists sorted (operator<), without duplicates. newL0 is empty for Ended and None.
inline VolumetricSiteUpdate updateVolumetricReference(const std::vector<VolumetricKey>& oldKeys, const std::vector<Vec3>& oldL0, const std::vector<Vec3>& lOld,
                                                      const std::vector<VolumetricKey>& newKeys, const std::vector<Vec3>& lNew, std::vector<Vec3>& newL0)
{
	std::vector<Vec3> g;
	Mat3              F;
	if (oldKeys.empty() || !leastSquaresGradient(lOld, oldL0, F)) { // no site before
		newL0 = lNew;
		if (prepareVolumetricSite(newL0, g)) return VolumetricSiteUpdate::Started;
		newL0.clear();
		return VolumetricSiteUpdate::None;
	}
	if (oldKeys == newKeys) {
		newL0 = oldL0;
		return VolumetricSiteUpdate::Same;
	}
	if (!(F.determinant() > 0)) throw std::runtime_error("volumetric term: particle neighbourhood inverted or degenerate (det F <= 0) at a change of its neighbours");
	const Mat3 Fi = F.inverse();
	// kept neighbours: index into the old lists for each new key (-1: new neighbour)
	std::vector<long> from(newKeys.size(), -1);
	std::vector<Vec3> lK, l0K;
	for (size_t i = 0, j = 0; i < oldKeys.size() && j < newKeys.size();) {
		if (oldKeys[i] < newKeys[j]) ++i;
		else if (newKeys[j] < oldKeys[i]) ++j;
		else {
			from[j] = long(i);
			lK.push_back(lOld[i]);
			l0K.push_back(oldL0[i]);
			++i, ++j;
		}
	}
	newL0.assign(newKeys.size(), Vec3::Zero());
	Mat3 FK;
	if (lK.size() == oldKeys.size()) { // only new neighbours: the old references stay as they are
		for (size_t j = 0; j < newKeys.size(); ++j) newL0[j] = from[j] >= 0 ? oldL0[from[j]] : Vec3(Fi * lNew[j]);
	} else if (leastSquaresGradient(lK, l0K, FK)) {
		const Mat3 M = Fi * FK;
		for (size_t j = 0; j < newKeys.size(); ++j) newL0[j] = from[j] >= 0 ? Vec3(M * oldL0[from[j]]) : Vec3(Fi * lNew[j]);
	} else {
		for (size_t j = 0; j < newKeys.size(); ++j) newL0[j] = Fi * lNew[j];
	}
	if (prepareVolumetricSite(newL0, g)) return VolumetricSiteUpdate::Changed;
	newL0.clear();
	return VolumetricSiteUpdate::Ended;
}

// The energy a change of a site books as dissipated (like a bond swap, docs/theory.md). The
// change is made between two force evaluations of the leapfrog: the old site applied its forces
// at the previous positions, the new one applies its forces from the current positions on. With
// E_old, f_old and E_new, f_new both sites' energies and forces on the neighbours at the current
// vectors, and dl the change of each vector since the previous evaluation,
//     D = E_old - E_new + 1/2 sum_old f_old . dl - 1/2 sum_new f_new . dl
// makes the trapezoid work of the applied forces equal to the change of the stored energy plus D
// to the trapezoid's own order (the site changes at mid-step). gOld / gNew empty: no site.
// dlOld / dlNew empty: no previous evaluation known (after a load): the force terms are left out.
inline double volumetricSwapEnergy(double coeff, const std::vector<Vec3>& gOld, const std::vector<Vec3>& lOld, const std::vector<Vec3>& dlOld,
                                   const std::vector<Vec3>& gNew, const std::vector<Vec3>& lNew, const std::vector<Vec3>& dlNew)
{
	double            D = 0;
	std::vector<Vec3> f;
	if (!gOld.empty()) {
		D += evaluateVolumetricSite(lOld, gOld, coeff, f).energy;
		if (dlOld.size() == f.size())
			for (size_t j = 0; j < f.size(); ++j) D += 0.5 * f[j].dot(dlOld[j]);
	}
	if (!gNew.empty()) {
		D -= evaluateVolumetricSite(lNew, gNew, coeff, f).energy;
		if (dlNew.size() == f.size())
			for (size_t j = 0; j < f.size(); ++j) D -= 0.5 * f[j].dot(dlNew[j]);
	}
	return D;
}

} // namespace crystal_bond
