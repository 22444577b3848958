// The cheaper slip step (issue 8 "Speed", docs/performance.md "Cheaper slip step in the core"):
// implicit hardening solved on the guessed active set, grain-boundary bonds' moduli from the
// cubic form and their Gram solves by Cholesky, more corrections before the full solver. None
// of it may change the result beyond round-off: the return mapping is the unique closest point
// of the convex yield set at the strength that satisfies the hardening law. Asserted here on
// thousands of random cases against the Lawson-Hanson reference (slip.hpp projectPolytope, run
// at the strength the fast path ended on, and the hardening law checked at that strength) and
// against main's code as it was before these changes (tests/bench/slip_main_ref.hpp, a frozen
// copy). Bars from the measured spread (printed), with a margin of about 10.
#include "../bench/slip_main_ref.hpp"

#include <crystal_bond/bond_slip.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

using namespace crystal_bond;
namespace mr = crystal_bond::main_ref;

namespace {
const CubicConstants kNi{ 221e9, 145e9, 102e9 };

Mat3 randomRotation(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Quat(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix();
}

// a trial stress (Voigt, the frame of the systems, crystal axes Q): uniaxial along [001], [011],
// [111], [123] or a random axis of the crystal, just or far past yield (factor 1 + 10^U(-4, 0.5)),
// isotropic noise of 3e-4; every fifth one a random stress of 0.5-20x the strength
Vec6 trialStress(int t, const Mat3& Q, double tauC, std::mt19937& g)
{
	std::normal_distribution<double>       N;
	std::uniform_real_distribution<double> U(0, 1);
	if (t % 5 == 4) {
		Vec6 s;
		for (int i = 0; i < 6; ++i) s[i] = N(g);
		return s * tauC * std::pow(10.0, -0.3 + 1.6 * U(g));
	}
	const Vec3   ax[4] = { Vec3(0, 0, 1), Vec3(0, 1, 1), Vec3(1, 1, 1), Vec3(1, 2, 3) };
	const Vec3   dc    = t % 5 < 4 && (t / 5) % 5 < 4 ? ax[(t / 5) % 5].normalized() : Vec3(N(g), N(g), N(g)).normalized();
	const double s     = (1 + std::pow(10.0, -4 + 4.5 * U(g))) * tauC / maxSchmidFactor(dc);
	const Vec3   d     = Q * dc;
	Mat3         noise;
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j <= i; ++j) noise(i, j) = noise(j, i) = N(g);
	return stressToVoigt(s * (d * d.transpose() + 3e-4 * noise));
}

// the Lawson-Hanson projection at the strength t (y-space of the moduli's Cholesky factor L, systems a)
SlipProjection fullSolver(const Vec6& trial, const Mat6& L, const std::array<Vec6, SlipSet::kMax>& a, int n, double t)
{
	SlipProjection r;
	const Vec6     yTr = L.triangularView<Eigen::Lower>().solve(trial);
	Vec6           y;
	detail::projectPolytope(yTr, a, n, t, y, r.dGamma, r.active, r.iterations);
	r.stress = L * y;
	r.tauC   = t;
	for (int j = 0; j < n; ++j) r.dGammaSum += std::abs(r.dGamma[j]);
	r.elastic = false;
	return r;
}

Vec6 plasticStrain(const SlipProjection& r, const SlipSet& s)
{
	Vec6 e = Vec6::Zero();
	for (int j = 0; j < s.n; ++j) e += r.dGamma[j] * s.p[j];
	return e;
}

struct Worst {
	double stress = 0, strain = 0, law = 0, main = 0;
	int    plastic = 0, cases = 0;
};

Hardening law(int k)
{
	Hardening h;
	h.tau0 = 86.4e6;
	if (k == 1) h.law = HardeningLaw::Linear, h.h0 = 1080e6;
	if (k == 2) h.law = HardeningLaw::Voce, h.h0 = 1080e6, h.tauSat = 358e6; // the 600 C polycrystal's (calibration/params)
	if (k == 3) h.law = HardeningLaw::Voce, h.h0 = 50e9, h.tauSat = 120e6;   // steep, near saturation
	return h;
}
const char* lawName[4] = { "perfect", "linear", "voce 600 C", "voce steep" };
} // namespace

// One-grain bonds (the prepared crystal basis, stress space, cached face operators) and
// grain-boundary bonds (24 systems, y-space, per-bond factorisations), each law: the fast
// path's stress, plastic strain and strength against the full solver at that strength, the
// hardening law at the end of the step, and the slips against main's slipReturn.
TEST(SlipFast, ReturnMappingIsTheFullSolversProjectionOnThousandsOfCases)
{
	std::mt19937                           g(808);
	std::uniform_real_distribution<double> U(0, 1);
	SlipSet                                crystal;
	crystal.addFcc(Mat3::Identity());
	const Mat6 Cc = voigt(kNi);
	SlipBasis  basis(crystal, Cc);
	mr::SlipSet crystalOld;
	crystalOld.addFcc(Mat3::Identity());
	mr::SlipBasis basisOld(crystalOld, Cc);
	for (int grainBoundary = 0; grainBoundary < 2; ++grainBoundary)
		for (int k = 0; k < 4; ++k) {
			const Hardening h = law(k);
			Worst           w;
			const int       cases = grainBoundary ? 600 : 1500;
			for (int t = 0; t < cases; ++t) {
				const double G0 = k ? 0.5 * U(g) : 0;
				const double t0 = h.tauC(G0);
				Mat3         Qa = Mat3::Identity(), Qb;
				SlipSet      set = crystal;
				Mat6         Cv  = Cc;
				if (grainBoundary) {
					Qa  = randomRotation(g), Qb = randomRotation(g);
					set = SlipSet{};
					set.addFcc(Qa);
					set.addFcc(Qb);
					Cv = meanRotatedCubicVoigt(kNi, Qa, Qb);
				}
				const Vec6             trial = trialStress(t, Qa, t0, g);
				const Eigen::LLT<Mat6> C(Cv);
				SlipProjection         r, ro;
				if (grainBoundary) {
					r  = slipReturn(trial, C, set, h, G0);
					mr::SlipSet so;
					so.addFcc(Qa);
					so.addFcc(Qb);
					const mr::SlipProjection m = mr::slipReturn(trial, C, so, h, G0);
					ro.elastic = m.elastic, ro.stress = m.stress, ro.tauC = m.tauC, ro.dGammaSum = m.dGammaSum;
					for (int j = 0; j < set.n; ++j) ro.dGamma[j] = m.dGamma[j];
				} else {
					BasisTrial tr;
					resolveTrial(basis, trial, tr);
					r = slipReturn(tr, basis, h, G0, true);
					mr::BasisTrial to;
					mr::resolveTrial(basisOld, trial, to);
					const mr::SlipProjection m = mr::slipReturn(to, basisOld, h, G0, true);
					ro.elastic = m.elastic, ro.stress = m.stress, ro.tauC = m.tauC, ro.dGammaSum = m.dGammaSum;
					for (int j = 0; j < set.n; ++j) ro.dGamma[j] = m.dGamma[j];
				}
				++w.cases;
				ASSERT_EQ(r.elastic, ro.elastic) << "case " << t;
				if (r.elastic) continue;
				++w.plastic;
				const Mat6 L = C.matrixL();
				std::array<Vec6, SlipSet::kMax> a;
				for (int j = 0; j < set.n; ++j) a[j] = L.transpose() * set.p[j];
				// scales: the trial stress and its elastic strain |trial| / C44 (a step just past yield
				// relaxes by 1e-4 of the trial: relative to the relaxation itself the same round-off
				// reads 1e4 times larger, the conditioning of the problem)
				const SlipProjection ref = fullSolver(trial, L, a, set.n, r.tauC);
				const double         eel = trial.norm() / kNi.C44;
				w.stress                 = std::max(w.stress, (r.stress - ref.stress).norm() / trial.norm());
				const Vec6 eRef          = plasticStrain(ref, set);
				w.strain                 = std::max(w.strain, (plasticStrain(r, set) - eRef).norm() / eel);
				// the strength is the hardening law's at the end of the step (with the reference's slip)
				if (k) w.law = std::max(w.law, std::abs(h.tauC(G0 + ref.dGammaSum) - r.tauC) / r.tauC);
				// main's: the same plastic strain (its regula falsi stops at 1e-13 of the strength)
				w.main = std::max(w.main, (plasticStrain(r, set) - plasticStrain(ro, set)).norm() / eel);
			}
			std::printf("%s, %s: %d of %d plastic; against the full solver: stress %.1e of the trial, plastic strain %.1e of its elastic "
			            "strain, hardening law %.1e of the strength; plastic strain against main's %.1e\n",
			            grainBoundary ? "grain boundary" : "one grain", lawName[k], w.plastic, w.cases, w.stress, w.strain, w.law, w.main);
			EXPECT_GT(w.plastic, cases * 8 / 10);
			// measured 2026-12-15 over the 8 groups: stress up to 7.8e-16, plastic strain up to
			// 1.1e-15, hardening law up to 1.0e-13 (the cases that fall back to the iteration over
			// whole projections, which stops at |g| <= 1e-13 of the strength, mostly the random
			// stresses far past yield; on a guessed set up to 7.5e-15, with the reference's slip),
			// against main's up to 1.4e-13 (main's iteration)
			EXPECT_LT(w.stress, 1e-14);
			EXPECT_LT(w.strain, 1e-14);
			EXPECT_LT(w.law, 3e-13);
			EXPECT_LT(w.main, 2e-12);
		}
}

// The engines' slip step of a bond (bondSlipStep: one-grain bonds in the crystal frame, the
// others on both grains' systems; the YADE and LIGGGHTS adapters call it), new against main's:
// plastic displacement and accumulated slip, relative to the step's elastic strain
// |sigma| / C44 (times |l0| for d_p), as test_slip_lattice asserts its paths.
TEST(SlipFast, BondSlipStepMatchesMainsToRoundOff)
{
	std::mt19937                           g(909);
	std::normal_distribution<double>       N;
	std::uniform_real_distribution<double> U(0, 1);
	for (int k = 0; k < 4; ++k) {
		const Hardening h = law(k);
		double          dDp = 0, dG = 0;
		int             plastic = 0;
		for (int t = 0; t < 1200; ++t) {
			const bool   gb = t % 3 == 2;
			const Mat3   Qa = randomRotation(g), Qb = gb ? randomRotation(g) : Qa;
			const double G0 = k ? 0.5 * U(g) : 0;
			const Vec3   l0 = 2e-4 * Vec3(N(g), N(g), N(g)).normalized();
			const Mat3   s  = voigtToStress(trialStress(t, Qa, h.tauC(G0), g));
			SlipBondState     sn{ Vec3::Zero(), G0 };
			mr::SlipBondState so{ Vec3::Zero(), G0 };
			const SlipProjection     pn = bondSlipStep(sn, s, Qa, Qb, kNi, h, l0);
			const mr::SlipProjection po = mr::bondSlipStep(so, s, Qa, Qb, kNi, h, l0);
			ASSERT_EQ(pn.elastic, po.elastic);
			if (pn.elastic) continue;
			++plastic;
			const double eel = s.norm() / kNi.C44;
			dDp              = std::max(dDp, (sn.plasticDisp - so.plasticDisp).norm() / (eel * l0.norm()));
			dG               = std::max(dG, std::abs(sn.Gamma - so.Gamma) / eel);
		}
		std::printf("bondSlipStep, %s: %d plastic of 1200; against main's: d_p %.1e, Gamma %.1e of the elastic strain\n", lawName[k], plastic, dDp, dG);
		// measured 2026-12-15: d_p up to 2.6e-14, Gamma up to 9.0e-14 (Voce; 1e-15 without hardening)
		EXPECT_GT(plastic, 900);
		EXPECT_LT(dDp, 1e-12);
		EXPECT_LT(dG, 1e-12);
	}
}

// Perfect plasticity on one grain (the bench_slip scene): the same code as main, bit for bit.
TEST(SlipFast, PerfectOneGrainStepIsMainsBitForBit)
{
	std::mt19937                     g(77);
	std::normal_distribution<double> N;
	const Hardening                  h = law(0);
	int                              plastic = 0;
	for (int t = 0; t < 1000; ++t) {
		const Mat3        Q  = randomRotation(g);
		const Vec3        l0 = 2e-4 * Vec3(N(g), N(g), N(g)).normalized();
		const Mat3        s  = voigtToStress(trialStress(t, Q, h.tau0, g));
		SlipBondState     sn{ Vec3::Zero(), 0 };
		mr::SlipBondState so{ Vec3::Zero(), 0 };
		const SlipProjection pn = bondSlipStep(sn, s, Q, Q, kNi, h, l0);
		mr::bondSlipStep(so, s, Q, Q, kNi, h, l0);
		plastic += !pn.elastic;
		for (int i = 0; i < 3; ++i) ASSERT_EQ(sn.plasticDisp[i], so.plasticDisp[i]) << "case " << t;
		ASSERT_EQ(sn.Gamma, so.Gamma);
	}
	EXPECT_GT(plastic, 800);
}

// The pieces: the mean moduli of two grains from the cubic form against the rotated tensors'
// mean, and the Schmid rows written out against schmidVoigt.
TEST(SlipFast, GrainBoundaryModuliAndSchmidRowsAreTheDefinitions)
{
	std::mt19937 g(11);
	double       dC = 0, dP = 0;
	for (int t = 0; t < 500; ++t) {
		const Mat3 Qa = randomRotation(g), Qb = randomRotation(g);
		for (const CubicConstants& c : { kNi, CubicConstants{ 221e9, 145e9, 400e9 }, CubicConstants{ 300e9, 100e9, 50e9 } }) {
			const Mat6 ref = 0.5 * (rotatedCubicVoigt(c, Qa) + rotatedCubicVoigt(c, Qb));
			dC             = std::max(dC, (meanRotatedCubicVoigt(c, Qa, Qb) - ref).norm() / ref.norm());
		}
		SlipSet s;
		s.addFcc(Qa);
		for (int j = 0; j < s.n; ++j) dP = std::max(dP, (s.p[j] - schmidVoigt(s.s[j], s.m[j])).norm());
	}
	std::printf("mean moduli against the rotated tensors' %.1e (relative); Schmid rows %.1e\n", dC, dP);
	EXPECT_LT(dC, 2e-14); // measured 1.9e-15
	EXPECT_LT(dP, 1e-15); // measured 0 (the same products)
}
