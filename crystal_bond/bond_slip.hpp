// crystal_bond/bond_slip.hpp -- slip of one bond, driven by the local stress around it.
//
// Why the local stress and not the bond's own force: a criterion on one bond's traction
// cannot follow Schmid's law. Measured on an affine FCC lattice of imposed bonds (Ni 600 C
// constants, 12 <110> bonds), the largest bond-level resolved shear (f.s)(n.m)/A gives
// sigma_y[111]/sigma_y[001] = 0.85 and its symmetrised form 0.99, against Schmid's 1.50:
// one bond carries three force components and cannot know the six of the stress. The
// stress of the material around the bond can: each particle's Love-Weber stress
//     sigma_i = (1/V_i) sum over its bonds of 1/2 D_b,     D_b = -sym(f_b (x) l_b)
// (f_b the bond force on its particle b, l_b = x_b - x_a; each bond's dipole is shared by
// its two particles, so sum_i V_i sigma_i is the stress of the whole assembly times its
// volume), and the bond uses the mean of its two particles, sigma = (sigma_a + sigma_b)/2.
// In a homogeneously stressed crystal this is the applied stress, so the onset of slip is
// exactly Schmid's.
//
// Slip moves the bond's plastic displacement: slips delta gamma_a on systems (s_a, m_a)
// are the plastic strain eps_p = sum delta gamma_a sym(s_a (x) m_a) of the material, and
// the two ends of a bond of branch l0 move apart by eps_p l0. The bond's elastic force is
// then K (d - d_p). Only the symmetric part of the plastic distortion beta_p = sum delta
// gamma s (x) m enters: its skew part (plastic spin) is a rotation of the material relative
// to the lattice, which a bond would wrongly resist as shear. So the lattice here turns
// with the particles, not with the particles minus the plastic spin: texture evolution at
// large strain is not modelled (a documented limit). The return mapping
// (slip.hpp) uses the local elastic moduli C of the crystal: when every bond around slips
// alike, their forces drop by exactly C : eps_p, so the local stress lands on the yield
// surface; elsewhere the stress of the next step shows what is left, and since the
// response of part of the bonds is softer than C the correction never overshoots.
// Everything here is in the bond's reference frame (the global frame at formation, rotated
// with the bond's mid-rotation R): local stress R^T sigma R, systems of the grains'
// orientations at formation.
#pragma once

#include "reform.hpp"
#include "slip.hpp"

#include <memory>
#include <vector>

namespace crystal_bond {

// the evolving slip state of a bond
struct SlipBondState {
	Vec3   plasticDisp = Vec3::Zero(); // d_p, reference frame [m]
	double Gamma       = 0;            // accumulated slip sum |delta gamma| (dimensionless)
};

// D_b = -sym(f_b (x) l): add D_b / (2 V_i) to each of the two particles' stresses.
inline Mat3 bondDipole(const Vec3& forceOnB, const Vec3& branch)
{
	const Mat3 fl = forceOnB * branch.transpose();
	return -0.5 * (fl + fl.transpose());
}

// One slip step of a bond: return mapping of the local stress (reference frame, Voigt),
// then the plastic displacement and accumulated slip it implies. l0: branch x_b - x_a at
// formation (reference frame). Returns the projection (elastic, active systems, slips).
// warm: the guessed-set warm start (slip.hpp detail::guessActiveSet; 0: none), r.set the set
// accepted (to keep for the bond's next step).
inline SlipProjection slipStep(SlipBondState& st, const Vec6& localStress, const Eigen::LLT<Mat6>& C, const SlipSet& set, const Hardening& h,
                               const Vec3& l0, uint64_t warm = 0)
{
	SlipProjection r = slipReturn(localStress, C, set, h, st.Gamma, warm);
	if (!r.elastic) {
		const Mat3 B = plasticDistortion(r, set);
		st.plasticDisp += 0.5 * (B + B.transpose()) * l0;
		st.Gamma += r.dGammaSum;
	}
	return r;
}

// Voigt matrix of a cubic crystal of orientation Q (crystal -> frame): C'_ijkl =
// Q_ia Q_jb Q_kc Q_ld C_abcd, through the 6x6 Bond transformation matrix M: C' = M C M^T.
inline Mat6 rotatedCubicVoigt(const CubicConstants& c, const Mat3& Q)
{
	Mat6      M;
	const int idx[6][2] = { { 0, 0 }, { 1, 1 }, { 2, 2 }, { 1, 2 }, { 0, 2 }, { 0, 1 } };
	for (int I = 0; I < 6; ++I) {
		const int i = idx[I][0], j = idx[I][1];
		for (int J = 0; J < 6; ++J) {
			const int k = idx[J][0], l = idx[J][1];
			// stress transformation: sigma'_ij = Q_ik Q_jl sigma_kl (kl and lk both for shears)
			M(I, J) = (J < 3) ? Q(i, k) * Q(j, k) : Q(i, k) * Q(j, l) + Q(i, l) * Q(j, k);
		}
	}
	return M * voigt(c) * M.transpose();
}

// The mean of two grains' rotated moduli, (C(Qa) + C(Qb)) / 2 (= rotatedCubicVoigt's, to
// round-off), from the cubic form C(Q) = C12 1 (x) 1 + 2 C44 I + A sum_k n_k (x) n_k (x) n_k (x) n_k,
// A = C11 - C12 - 2 C44, n_k = Q e_k the crystal axes: in Voigt the isotropic part plus
// (A / 2) sum over both grains' six axes of w w^T, w = (n1^2, n2^2, n3^2, n2 n3, n1 n3, n1 n2).
// A grain-boundary bond needs it every slip step; six rank-one terms instead of four 6 x 6 products.
inline Mat6 meanRotatedCubicVoigt(const CubicConstants& c, const Mat3& Qa, const Mat3& Qb)
{
	Mat6         C = Mat6::Zero();
	const double A = 0.5 * (c.C11 - c.C12 - 2 * c.C44);
	for (const Mat3* Q : { &Qa, &Qb })
		for (int k = 0; k < 3; ++k) {
			const double n0 = (*Q)(0, k), n1 = (*Q)(1, k), n2 = (*Q)(2, k);
			const double w[6] = { n0 * n0, n1 * n1, n2 * n2, n1 * n2, n0 * n2, n0 * n1 };
			for (int I = 0; I < 6; ++I)
				for (int J = I; J < 6; ++J) C(I, J) += A * w[I] * w[J];
		}
	for (int I = 0; I < 3; ++I) {
		C(I, I) += c.C12 + 2 * c.C44;
		C(I + 3, I + 3) += c.C44;
		for (int J = I + 1; J < 3; ++J) C(I, J) += c.C12;
	}
	for (int I = 0; I < 6; ++I)
		for (int J = 0; J < I; ++J) C(I, J) = C(J, I);
	return C;
}

// The 12 FCC systems in the crystal frame with the crystal's moduli: the same for every
// one-grain bond of a crystal, so prepared once per thread and crystal (SlipBasis, slip.hpp:
// Cholesky factor, transformed systems, cached face operators of the active sets met). A
// few crystals (materials) are kept; more than that and the oldest is rebuilt when needed.
struct CrystalSlipBasisEntry {
	CubicConstants             c;
	std::unique_ptr<SlipBasis> basis;
};
// crystalSlipBasis for a crystal met for the first time (out of line: slip.hpp CRYSTAL_BOND_COLD)
CRYSTAL_BOND_COLD inline SlipBasis& newCrystalSlipBasis(const CubicConstants& crystal, std::vector<CrystalSlipBasisEntry>& cache, size_t& next)
{
	typedef CrystalSlipBasisEntry Entry;
	SlipSet s;
	s.addFcc(Mat3::Identity());
	Entry e{ crystal, std::make_unique<SlipBasis>(s, voigt(crystal)) };
	constexpr size_t kCrystals = 8;
	if (cache.size() < kCrystals) {
		cache.push_back(std::move(e));
		return *cache.back().basis;
	}
	Entry& slot = cache[next];
	next        = (next + 1) % kCrystals;
	slot        = std::move(e);
	return *slot.basis;
}

inline SlipBasis& crystalSlipBasis(const CubicConstants& crystal)
{
	typedef CrystalSlipBasisEntry Entry;
	thread_local std::vector<Entry> cache;
	thread_local size_t             next = 0;
	for (Entry& e : cache)
		if (e.c.C11 == crystal.C11 && e.c.C12 == crystal.C12 && e.c.C44 == crystal.C44) return *e.basis;
	return newCrystalSlipBasis(crystal, cache, next);
}

// a grain-boundary bond: both grains' 24 systems with the mean of their rotated moduli
CRYSTAL_BOND_COLD inline SlipProjection grainBoundarySlipStep(SlipBondState& st, const Mat3& sigmaRef, const Mat3& Qa, const Mat3& Qb,
                                                              const CubicConstants& crystal, const Hardening& h, const Vec3& l0, uint64_t warm = 0)
{
	SlipSet set;
	set.addFcc(Qa);
	set.addFcc(Qb);
	const Eigen::LLT<Mat6> C(meanRotatedCubicVoigt(crystal, Qa, Qb));
	return slipStep(st, stressToVoigt(sigmaRef), C, set, h, l0, warm);
}

// The stress sigma (any 3x3, the symmetric part of a local stress) seen in the frame of the
// rotation W (that frame -> sigma's frame), W^T sigma W, in Voigt order (xx yy zz yz xz xy:
// the upper triangle, as stressToVoigt takes it), on plain doubles.
inline Vec6 rotatedStressVoigt(const Mat3& sigma, const Mat3& W)
{
	double T[3][3]; // sigma W
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j) T[i][j] = sigma(i, 0) * W(0, j) + sigma(i, 1) * W(1, j) + sigma(i, 2) * W(2, j);
	auto e = [&](int i, int j) { return W(0, i) * T[0][j] + W(1, i) * T[1][j] + W(2, i) * T[2][j]; };
	Vec6 v;
	v << e(0, 0), e(1, 1), e(2, 2), e(1, 2), e(0, 2), e(0, 1);
	return v;
}

// The slip step of a one-grain bond in its grain's crystal frame: sc, the local stress in that
// frame (Voigt); Qa: the grain's orientation (crystal -> reference frame). The projection on
// the crystal's prepared basis (slip.hpp SlipBasis: cached face operators), then the plastic
// displacement Qa eps_p Qa^T l0 with eps_p = sum_j dgamma_j sym(s_j (x) m_j) (crystal frame,
// from the Schmid rows p_j, which are its engineering Voigt components), on plain doubles.
// The returned projection carries the slips, not the returned stress (r.stress is the trial).
// warm: the guessed-set warm start (as slipStep above).
inline SlipProjection crystalFrameSlipStep(SlipBondState& st, const Vec6& sc, const Mat3& Qa, SlipBasis& basis, const Hardening& h, const Vec3& l0,
                                           uint64_t warm = 0)
{
	BasisTrial tr;
	resolveTrial(basis, sc, tr);
	// perfect plasticity: slipReturn's one projection (slipReturnWith's first) directly (no copies
	// of the 24-system projection on the way; either branch initialises r in place)
	SlipProjection r = h.law == HardeningLaw::Perfect || h.h0 == 0 ? detail::projectBasis(tr, basis, h.tauC(st.Gamma), false, warm)
	                                                                 : slipReturn(tr, basis, h, st.Gamma, false, warm);
	if (r.elastic) return r;
	// eps_p, engineering Voigt, over the systems that slipped (listed without branches: which
	// ones differs from bond to bond; the same sums in the same order as skipping the others)
	int nz[SlipSet::kMax], k = 0;
	for (int j = 0; j < basis.set.n; ++j) nz[k] = j, k += r.dGamma[j] != 0;
	double e[6] = { 0, 0, 0, 0, 0, 0 };
	for (int q = 0; q < k; ++q) {
		const double  g = r.dGamma[nz[q]];
		const double* p = basis.P[nz[q]];
		for (int i = 0; i < 6; ++i) e[i] += g * p[i];
	}
	// lc = Qa^T l0, v = eps_p lc, dp += Qa v
	const double lc0 = Qa(0, 0) * l0[0] + Qa(1, 0) * l0[1] + Qa(2, 0) * l0[2];
	const double lc1 = Qa(0, 1) * l0[0] + Qa(1, 1) * l0[1] + Qa(2, 1) * l0[2];
	const double lc2 = Qa(0, 2) * l0[0] + Qa(1, 2) * l0[1] + Qa(2, 2) * l0[2];
	const double v0 = e[0] * lc0 + 0.5 * (e[5] * lc1 + e[4] * lc2);
	const double v1 = e[1] * lc1 + 0.5 * (e[5] * lc0 + e[3] * lc2);
	const double v2 = e[2] * lc2 + 0.5 * (e[4] * lc0 + e[3] * lc1);
	for (int i = 0; i < 3; ++i) st.plasticDisp[i] += Qa(i, 0) * v0 + Qa(i, 1) * v1 + Qa(i, 2) * v2;
	st.Gamma += r.dGammaSum;
	return r;
}

// Whether a bond lies within one grain: its two grains' orientations at formation coincide.
inline bool oneGrainBond(const Mat3& Qa, const Mat3& Qb) { return (Qa - Qb).norm() <= 1e-12; }

// The slip step of a bond as both engines run it. sigmaRef: local stress in the bond's
// reference frame; Qa, Qb: orientations (crystal -> reference frame) of the two grains at
// formation; crystal: the crystal's C11, C12, C44 (local moduli of the return mapping).
// A bond within one grain is solved in that grain's crystal frame, where the systems and
// the moduli are the same for every bond (no per-bond rotation of 12 systems and of C, no
// per-bond factorisation: crystalFrameSlipStep). A grain-boundary bond
// resolves on both grains' systems with the mean of their rotated moduli. (YADE, elastic
// check of 5184 bonds: 972 ns per bond-step with per-bond systems and factorisation, 619 with
// this shortcut; docs/performance.md.) The returned projection of a one-grain bond carries
// the slips, not the returned stress.
inline SlipProjection bondSlipStep(SlipBondState& st, const Mat3& sigmaRef, const Mat3& Qa, const Mat3& Qb, const CubicConstants& crystal,
                                   const Hardening& h, const Vec3& l0)
{
	if (oneGrainBond(Qa, Qb)) return crystalFrameSlipStep(st, rotatedStressVoigt(sigmaRef, Qa), Qa, crystalSlipBasis(crystal), h, l0);
	return grainBoundarySlipStep(st, sigmaRef, Qa, Qb, crystal, h, l0);
}

} // namespace crystal_bond
