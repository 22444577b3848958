// The leaner one-grain slip step (issue 8 "Speed", docs/performance.md "Leaner one-grain slip
// arithmetic"): face operators in a direct table by the set's mask, the Kuhn-Tucker check as one
// column update, branch-free set-up, the FCC Schmid rows' shared products, the perfect-plasticity
// projection written in place. None of it changes a number: every sum is the one main had, in
// the same order (only exact zeros are skipped), so the one-grain step must be main's (86553cc,
// the frozen copy tests/bench/slip_head_ref.hpp) bit for bit, for every hardening law, cold and
// warm-started.
#include "../bench/slip_head_ref.hpp"

#include <crystal_bond/slip_pending.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <random>

using namespace crystal_bond;
namespace hr = crystal_bond::head_ref;

namespace {
const CubicConstants kNi{ 221e9, 145e9, 102e9 };

Mat3 randomRotation(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Quat(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix();
}

// a global-frame stress on a crystal of axes Q: uniaxial along [001], [011], [111], [123] or a
// random crystal axis, just or far past yield (1 + 10^U(-4, 0.5)), noise 3e-4 (what splits the
// tied systems); every fifth a random stress of 0.5-20x the strength
Mat3 trialStress(int t, const Mat3& Q, double tauC, std::mt19937& g)
{
	std::normal_distribution<double>       N;
	std::uniform_real_distribution<double> U(0, 1);
	Mat3                                   noise;
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j <= i; ++j) noise(i, j) = noise(j, i) = N(g);
	if (t % 5 == 4) return noise * tauC * std::pow(10.0, -0.3 + 1.6 * U(g));
	const Vec3   ax[4] = { Vec3(0, 0, 1), Vec3(0, 1, 1), Vec3(1, 1, 1), Vec3(1, 2, 3) };
	const Vec3   dc    = (t / 5) % 5 < 4 ? ax[(t / 5) % 5].normalized() : Vec3(N(g), N(g), N(g)).normalized();
	const double s     = (1 + std::pow(10.0, -4 + 4.5 * U(g))) * tauC / maxSchmidFactor(dc);
	const Vec3   d     = Q * dc;
	return s * (d * d.transpose() + 3e-4 * noise);
}

Hardening law(int k)
{
	Hardening h;
	h.tau0 = 86.4e6;
	if (k == 1) h.law = HardeningLaw::Linear, h.h0 = 1080e6;
	if (k == 2) h.law = HardeningLaw::Voce, h.h0 = 1080e6, h.tauSat = 358e6;
	return h;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
} // namespace

// The engines' one-grain step (bondSlipStep, both overloads; crystalFrameSlipStep cold and
// warm-started with the set of the same bond a step earlier) against 86553cc's, bit for bit.
TEST(SlipLean, OneGrainStepIsMainsBitForBit)
{
	for (int k = 0; k < 3; ++k) {
		const Hardening                  h = law(k);
		std::mt19937                     g(100 + k);
		std::normal_distribution<double> N;
		std::uniform_real_distribution<double> U(0, 1);
		int                              plastic = 0, warmSame = 0;
		for (int t = 0; t < 2000; ++t) {
			const Mat3   Q      = randomRotation(g);
			const Vec3   l0     = 2e-4 * Vec3(N(g), N(g), N(g)).normalized();
			const double Gamma0 = k ? 0.5 * U(g) : 0.0;
			const Mat3   s      = trialStress(t, Q, h.tauC(Gamma0), g);
			SlipBondState     sn{ Vec3(1e-9, -2e-9, 3e-9), Gamma0 }, sn2 = sn;
			hr::SlipBondState so{ sn.plasticDisp, Gamma0 };
			const SlipProjection     pn = bondSlipStep(sn, s, Q, Q, kNi, h, l0);
			const hr::SlipProjection po = hr::bondSlipStep(so, s, Q, Q, kNi, h, l0);
			bondSlipStep(sn2, s, Q, Q, true, kNi, h, l0); // slip_pending.hpp: the one-grain test made once
			ASSERT_EQ(pn.elastic, po.elastic) << "law " << k << " case " << t;
			plastic += !pn.elastic;
			for (int i = 0; i < 3; ++i) {
				ASSERT_TRUE(sameBits(sn.plasticDisp[i], so.plasticDisp[i])) << "law " << k << " case " << t;
				ASSERT_TRUE(sameBits(sn2.plasticDisp[i], so.plasticDisp[i])) << "law " << k << " case " << t;
			}
			ASSERT_TRUE(sameBits(sn.Gamma, so.Gamma) && sameBits(sn2.Gamma, so.Gamma)) << "law " << k << " case " << t;
			ASSERT_EQ(pn.set, po.set);
			ASSERT_EQ(pn.active, po.active);
			for (int j = 0; j < kFccSystems; ++j) ASSERT_TRUE(sameBits(pn.dGamma[j], po.dGamma[j]));
			ASSERT_TRUE(sameBits(pn.dGammaSum, po.dGammaSum) && sameBits(pn.tauC, po.tauC));
			// warm start: the set this bond's step ended on at 0.999 of the load (its previous step)
			const Vec6         sc = rotatedStressVoigt(s, Q), sPrev = 0.999 * sc;
			SlipBondState      a{ Vec3::Zero(), Gamma0 }, w = a;
			hr::SlipBondState  ao{ Vec3::Zero(), Gamma0 }, wo = ao;
			const uint64_t     key  = crystalFrameSlipStep(a, sPrev, Q, crystalSlipBasis(kNi), h, l0).set;
			const uint64_t     keyo = hr::crystalFrameSlipStep(ao, sPrev, Q, hr::crystalSlipBasis(kNi), h, l0).set;
			ASSERT_EQ(key, keyo);
			const SlipProjection     rw  = crystalFrameSlipStep(w, sc, Q, crystalSlipBasis(kNi), h, l0, key);
			const hr::SlipProjection rwo = hr::crystalFrameSlipStep(wo, sc, Q, hr::crystalSlipBasis(kNi), h, l0, key);
			ASSERT_EQ(rw.set, rwo.set);
			warmSame += key != 0 && rw.set == key;
			for (int i = 0; i < 3; ++i) ASSERT_TRUE(sameBits(w.plasticDisp[i], wo.plasticDisp[i])) << "warm, law " << k << " case " << t;
			ASSERT_TRUE(sameBits(w.Gamma, wo.Gamma));
		}
		std::printf("law %d: %d of 2000 plastic, identical bits; warm start accepted as it was on %d\n", k, plastic, warmSame);
		EXPECT_GT(plastic, 1600);
		EXPECT_GT(warmSame, 800); // the warm path is exercised
	}
}

// The FCC rows' shared products (SlipBasis::findSchmidPattern) against the plain dot product
// p_j . sigma, on stresses of every size and sign: the same bits; and the pattern is found for
// the crystal frame's list (else the plain product runs and nothing is gained).
TEST(SlipLean, PatternedResolutionIsThePlainProduct)
{
	SlipBasis& b = crystalSlipBasis(kNi);
	ASSERT_TRUE(b.patterned);
	std::mt19937                     g(5);
	std::normal_distribution<double> N;
	for (int t = 0; t < 20000; ++t) {
		Vec6 s;
		for (int i = 0; i < 6; ++i) s[i] = N(g) * std::pow(10.0, 6 + 4 * N(g) / 3);
		if (t % 7 == 0) s[t % 6] = 0;
		BasisTrial tr;
		resolveTrial(b, s, tr);
		double tmax = 0;
		for (int j = 0; j < b.set.n; ++j) {
			const double* p   = b.P[j];
			const double  ref = p[0] * s[0] + p[1] * s[1] + p[2] * s[2] + p[3] * s[3] + p[4] * s[4] + p[5] * s[5];
			ASSERT_TRUE(ref == tr.tau[j]) << t << " " << j; // equal (an exact zero may differ in sign only)
			tmax = std::max(tmax, std::abs(ref));
		}
		ASSERT_TRUE(sameBits(tmax, tr.tmax));
	}
	// a list without the pattern (a rotated grain's systems) keeps the plain product
	SlipSet s;
	s.addFcc(randomRotation(g));
	EXPECT_FALSE(SlipBasis(s, voigt(kNi)).patterned);
}

// bondSlipStepGlobal (slip_pending.hpp: the one-grain stress rotated into the crystal in one
// sandwich, W = R Qa) against bondSlipStep on R^T sigma R: the same step to round-off, for one-
// grain and grain-boundary bonds, small and large mid-rotations, every law. d_p in units of the
// step's elastic displacement |sigma|/C44 |l0|, Gamma in units of |sigma|/C44 (as test_slip_fast).
TEST(SlipLean, RotationInOneStepIsTheTwoStageOneToRoundOff)
{
	double worstDp = 0, worstG = 0;
	int    plastic = 0;
	for (int k = 0; k < 3; ++k) {
		const Hardening                        h = law(k);
		std::mt19937                           g(300 + k);
		std::normal_distribution<double>       N;
		std::uniform_real_distribution<double> U(0, 1);
		for (int t = 0; t < 1500; ++t) {
			const Mat3   Qa = randomRotation(g), Qb = t % 3 == 2 ? randomRotation(g) : Qa;
			const Mat3   R  = t % 2 ? randomRotation(g) : Mat3(Eigen::AngleAxisd(1e-3 * U(g), Vec3(N(g), N(g), N(g)).normalized()));
			const Vec3   l0 = 2e-4 * Vec3(N(g), N(g), N(g)).normalized();
			const double G0 = k ? 0.5 * U(g) : 0.0;
			const Mat3   s  = R * trialStress(t, Qa, h.tauC(G0), g) * R.transpose(); // global frame
			SlipBondState a{ Vec3::Zero(), G0 }, b = a;
			const bool    one = oneGrainBond(Qa, Qb);
			const SlipProjection ra = bondSlipStepGlobal(a, s, R, Qa, Qb, one, kNi, h, l0);
			const SlipProjection rb = bondSlipStep(b, R.transpose() * s * R, Qa, Qb, one, kNi, h, l0);
			plastic += !rb.elastic;
			const double eel = s.norm() / kNi.C44;
			worstDp          = std::max(worstDp, (a.plasticDisp - b.plasticDisp).norm() / (eel * l0.norm()));
			worstG           = std::max(worstG, std::abs(a.Gamma - b.Gamma) / eel);
			(void)ra;
		}
	}
	std::printf("one-sandwich rotation against the two-stage one, %d plastic of 4500: d_p %.1e, Gamma %.1e of the elastic strain\n", plastic, worstDp, worstG);
	EXPECT_GT(plastic, 3800);
	EXPECT_LT(worstDp, 1e-14); // measured 7.8e-16
	EXPECT_LT(worstG, 1e-13);  // measured 7.1e-15; the hardening fallback's own tolerance is 1e-13 of the strength
}
