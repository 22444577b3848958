// crystal_bond/slip_pending.hpp: the slip step with the one-grain test decided once per bond
// (YADE's AnisoBondSlip keeps the flag in its slip table) must be bondSlipStep bit for bit, for
// one-grain and grain-boundary bonds, elastic and plastic steps, every hardening law, and over
// many steps (the state it carries).
#include <crystal_bond/slip_pending.hpp>
#include <gtest/gtest.h>
#include <random>

using namespace crystal_bond;

TEST(SlipPending, KnownGrainFlagGivesBondSlipStepBitForBit)
{
	std::mt19937                     g(5);
	std::normal_distribution<double> N;
	const CubicConstants             c{ 221e9, 145e9, 102e9 };
	int                              plastic = 0, boundary = 0;
	for (int t = 0; t < 300; ++t) {
		const Mat3 Qa = Quat(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix();
		const Mat3 Qb = (t % 3 == 0) ? Mat3(Quat(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix()) : Qa;
		const bool one = oneGrainBond(Qa, Qb);
		boundary += !one;
		Hardening h;
		h.law  = static_cast<HardeningLaw>(t % 3);
		h.tau0 = 80e6, h.h0 = 2e9, h.tauSat = 200e6;
		const Vec3    l0(1e-3 * N(g), 1e-3 * N(g), 1e-3 * N(g));
		SlipBondState a, b;
		Mat3          s;
		for (int i = 0; i < 3; ++i)
			for (int j = 0; j < 3; ++j) s(i, j) = 1.5e8 * N(g);
		s = 0.5 * (s + s.transpose()).eval();
		for (int k = 1; k <= 6; ++k) { // from below yield to far past it
			const Mat3           sk = s * (k / 3.0);
			const SlipProjection p  = bondSlipStep(a, sk, Qa, Qb, c, h, l0);
			const SlipProjection q  = bondSlipStep(b, sk, Qa, Qb, one, c, h, l0);
			ASSERT_EQ(p.elastic, q.elastic);
			plastic += !p.elastic;
			for (int i = 0; i < 3; ++i) ASSERT_EQ(a.plasticDisp[i], b.plasticDisp[i]) << t << " " << k;
			ASSERT_EQ(a.Gamma, b.Gamma) << t << " " << k;
		}
	}
	EXPECT_GT(plastic, 600); // most steps slip (the test is not on elastic steps only)
	EXPECT_EQ(boundary, 100);
}
