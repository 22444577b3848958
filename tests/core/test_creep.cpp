// Unit tests of the time-dependent bond law (issue 10, crystal_bond/creep.hpp): thermally
// activated slip with hardening and recovery against the closed-form solutions of the rate
// law, the Maxwell dashpot against exp(-t/tau), and bad input.
#include <crystal_bond/creep.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <random>

using namespace crystal_bond;

namespace {
CreepLaw baseLaw()
{
	CreepLaw c;
	c.T         = 873.15;
	c.Tref      = 873.15;
	c.Q         = 276e3;
	c.gamma0Dot = 1e-6;
	c.m         = 10;
	c.s0        = 60e6;
	c.h         = 400e6;
	c.r0        = 0;
	c.p         = 10;
	return c;
}

Mat3 rotation(double ax, double ay, double az)
{
	return (Eigen::AngleAxisd(az, Vec3::UnitZ()) * Eigen::AngleAxisd(ay, Vec3::UnitY()) * Eigen::AngleAxisd(ax, Vec3::UnitX())).toRotationMatrix();
}

// uniaxial stress sig along the unit axis a
Mat3 uniaxial(double sig, const Vec3& a) { return sig * a * a.transpose(); }

// S' = sum (|tau_a|/s0)^m and the symmetric plastic-strain direction sum w_a sign sym(s m)
// (weights |tau_a|^m / S) of a one-grain bond with orientation Q under sigma (reference frame)
void directions(const CreepLaw& c, const Mat3& Q, const Mat3& sigma, double& Sp, Mat3& E)
{
	const CreepSlipFrame f(Q, Q);
	double               tau[SlipSet::kMax];
	const int            n = resolvedShear(f, sigma, tau);
	Sp                     = 0;
	for (int j = 0; j < n; ++j) Sp += std::pow(std::abs(tau[j]) / c.s0, c.m);
	Mat3 B = Mat3::Zero();
	for (int j = 0; j < n; ++j)
		B += std::pow(std::abs(tau[j]) / c.s0, c.m) / Sp * (tau[j] < 0 ? -1.0 : 1.0) * f.set->s[j] * f.set->m[j].transpose();
	E = Q * (0.5 * (B + B.transpose())) * Q.transpose();
}
} // namespace

// A single bond under a constant load, hardening without recovery: the rate law
// dGamma/dt = A S' (s0/s)^m, ds = h dGamma integrates to
//     Gamma(t) = (s0/h) [(1 + (m+1) h A S' t / s0)^(1/(m+1)) - 1]
// and the creep displacement of the bond is Gamma(t) E l0. Steps of random size (1e-3 s to
// 3e5 s): the scheme is exact for this case, so the error is round-off (measured 2e-15).
TEST(Creep, ConstantLoadCreepDisplacementMatchesAnalyticSolution)
{
	const CreepLaw c  = baseLaw();
	const Mat3     Q  = rotation(0.3, -0.7, 1.1);
	const Vec3     ax = Vec3(1, 2, 3).normalized();
	const Mat3     sg = uniaxial(160e6, ax);
	const Vec3     l0 = Vec3(0.7, -0.2, 0.68) * 2e-3;
	double         Sp;
	Mat3           E;
	directions(c, Q, sg, Sp, E);
	ASSERT_GT(Sp, 1.0); // the load is above the resistance on some system: real creep
	std::mt19937                           rng(7);
	std::uniform_real_distribution<double> lg(-3, 5.5);
	CreepBondState                         st;
	double                                 t = 0, worst = 0;
	const double                           A = c.gamma0Dot * c.arrhenius();
	for (int k = 0; k < 200; ++k) {
		const double dt = std::pow(10.0, lg(rng));
		creepBondSlip(st, sg, Q, Q, c, l0, dt);
		t += dt;
		const double G  = c.s0 / c.h * (std::pow(1 + (c.m + 1) * c.h * A * Sp * t / c.s0, 1 / (c.m + 1)) - 1);
		const Vec3   dp = G * E * l0;
		worst           = std::max({ worst, std::abs(st.Gamma / G - 1), (st.creepDisp - dp).norm() / dp.norm(),
                           std::abs(st.s / (c.s0 + c.h * G) - 1) });
	}
	std::printf("[measured] constant-load creep: worst relative error %.2e, Gamma %.3e\n", worst, st.Gamma);
	EXPECT_LT(worst, 1e-12) << worst; // issue bar 1e-6
	EXPECT_GT(st.Gamma, 1e-3);        // a real creep strain, not round-off
}

// Without hardening the law is Norton's at the system level: a constant rate A S', exact.
TEST(Creep, NoHardeningIsSteadyNortonFlow)
{
	CreepLaw c = baseLaw();
	c.h        = 0;
	double       tau[3] = { 70e6, -50e6, 10e6 };
	const double rate   = creepSlipRate(c, tau, 3, c.s0);
	const auto   r      = creepSlipStep(c, tau, 3, c.s0, 1234.5);
	EXPECT_NEAR(r.dGammaSum / (rate * 1234.5), 1, 1e-14);
	EXPECT_EQ(r.s, c.s0);
	EXPECT_NEAR(r.dGamma[1] / r.dGamma[0], -std::pow(50.0 / 70.0, 10), 1e-14);
}

// Hardening against recovery: primary creep (the rate decreases from A S' monotonically)
// turns into secondary creep at the closed-form minimum rate (r/h) (s_ss/s0)^p with
// s_ss^(m+p) = h A S s0^p / r. Backward Euler has this steady state exactly, so the end
// rate matches it to the convergence of the transient (measured 3e-14).
TEST(Creep, PrimaryThenSecondaryAtClosedFormSteadyRate)
{
	CreepLaw c = baseLaw();
	c.r0       = 2.0;                       // Pa/s at s0
	double tau[2] = { 75e6, 40e6 };
	double sSS, rateSS;
	creepSteadyState(c, tau, 2, sSS, rateSS);
	ASSERT_GT(sSS / c.s0, 1.2); // a real primary stage: s rises by > 20 %
	double s = c.s0, t = 0, prevRate = INFINITY, rate = 0;
	bool   monotone = true;
	for (int k = 0; k < 4000; ++k) {
		const double dt = 1.0 * std::pow(1.01, k); // 1 s growing to ~2e17 s
		const auto   r  = creepSlipStep(c, tau, 2, s, dt);
		rate            = r.dGammaSum / dt;
		monotone &= rate <= prevRate * (1 + 1e-12);
		prevRate = rate, s = r.s, t += dt;
		if (k == 0) EXPECT_GT(rate, 5 * rateSS); // primary: much faster at first
	}
	std::printf("[measured] steady state: s/s_ss - 1 = %.2e, rate/rate_ss - 1 = %.2e\n", s / sSS - 1, rate / rateSS - 1);
	EXPECT_TRUE(monotone);
	EXPECT_NEAR(s / sSS, 1, 1e-12);
	EXPECT_NEAR(rate / rateSS, 1, 1e-10);
	// the closed form is the balance of hardening and recovery: h rate = r (s/s0)^p and
	// rate = A sum (|tau|/s)^m
	EXPECT_NEAR(c.h * rateSS / (c.r0 * std::pow(sSS / c.s0, c.p)), 1, 1e-13);
	EXPECT_NEAR(creepSlipRate(c, tau, 2, sSS) / rateSS, 1, 1e-12);
	// one step of any size from the steady state stays on it (large creep steps are stable)
	const auto big = creepSlipStep(c, tau, 2, sSS, 1e12);
	EXPECT_NEAR(big.s / sSS, 1, 1e-13);
	EXPECT_NEAR(big.dGammaSum / (rateSS * 1e12), 1, 1e-12);
}

// The transient converges to first order in dt towards the exact solution, here a fine
// reference (4e5 steps): halving dt halves the error of Gamma at a fixed time.
TEST(Creep, TransientConvergesFirstOrder)
{
	CreepLaw c = baseLaw();
	c.r0       = 2.0;
	double tau[1] = { 80e6 };
	auto   run    = [&](int N, double T) {
        double s = c.s0, G = 0;
        for (int k = 0; k < N; ++k) {
            const auto r = creepSlipStep(c, tau, 1, s, T / N);
            s            = r.s;
            G += r.dGammaSum;
        }
        return G;
	};
	double sSS, rateSS;
	creepSteadyState(c, tau, 1, sSS, rateSS);
	const double T   = 0.3 * c.s0 * (sSS / c.s0 - 1) / c.h / rateSS; // inside the primary stage
	const double ref = run(400000, T);
	const double e1 = std::abs(run(100, T) / ref - 1), e2 = std::abs(run(200, T) / ref - 1), e3 = std::abs(run(400, T) / ref - 1);
	std::printf("[measured] transient errors %.3e %.3e %.3e\n", e1, e2, e3);
	EXPECT_GT(e1, 1e-5); // a real transient error to measure
	EXPECT_NEAR(e1 / e2, 2, 0.1);
	EXPECT_NEAR(e2 / e3, 2, 0.1);
}

// Recovery-dominated start (s above its steady value): s falls to s_ss, slip stays >= 0.
TEST(Creep, RecoveryFromAboveSteadyStateIsMonotoneAndSlipNonNegative)
{
	CreepLaw c = baseLaw();
	c.r0       = 2.0;
	double tau[1] = { 80e6 };
	double sSS, rateSS;
	creepSteadyState(c, tau, 1, sSS, rateSS);
	double s = 2 * sSS;
	for (double dt : { 1e2, 1e4, 1e6, 1e8, 1e10, 1e12 }) {
		const auto r = creepSlipStep(c, tau, 1, s, dt);
		EXPECT_GE(r.dGammaSum, 0);
		EXPECT_LE(r.s, s);
		EXPECT_GE(r.s, sSS * (1 - 1e-14));
		s = r.s;
	}
	EXPECT_NEAR(s / sSS, 1, 1e-6);
}

// Unloaded: no slip, the resistance stays at the annealed s0 (recovery does not soften
// below it), for 2e5 steps of 1e9 s each: no drift, no NaN.
TEST(Creep, UnloadedBondNeverDriftsOrTurnsNaN)
{
	CreepLaw c = baseLaw();
	c.r0       = 2.0;
	CreepBondState st;
	const Mat3     Q = rotation(0.1, 0.2, 0.3);
	for (int k = 0; k < 200000; ++k) creepBondSlip(st, Mat3::Zero(), Q, Q, c, Vec3(1e-3, 0, 0), 1e9);
	EXPECT_EQ(st.s, c.s0);
	EXPECT_EQ(st.Gamma, 0);
	EXPECT_EQ(st.creepDisp, Vec3::Zero());
}

// Norton exponent and activation energy of the steady state: n = m p/(m+p) and Q, from the
// rate-law steps themselves (not the closed form).
TEST(Creep, SteadyStateNortonExponentAndActivationEnergy)
{
	CreepLaw c = baseLaw();
	c.r0       = 2.0;
	auto steady = [&](double sig, double T) {
		CreepLaw cc = c;
		cc.T        = T;
		double tau[1] = { sig }, s = cc.s0, rate = 0;
		for (int k = 0; k < 3000; ++k) {
			const double dt = 1e-3 / cc.arrhenius() * std::pow(1.02, k);
			const auto   r  = creepSlipStep(cc, tau, 1, s, dt);
			s               = r.s;
			rate            = r.dGammaSum / dt;
		}
		return rate;
	};
	const double n = std::log(steady(120e6, 873.15) / steady(80e6, 873.15)) / std::log(1.5);
	std::printf("[measured] n %.12f, Q %.6f kJ/mol\n", n, -kGasConstant * std::log(steady(80e6, 900) / steady(80e6, 850)) / (1 / 900.0 - 1 / 850.0) / 1e3);
	EXPECT_NEAR(n / c.nortonExponent(), 1, 1e-9);
	EXPECT_DOUBLE_EQ(c.nortonExponent(), 5.0);
	const double Qapp = -kGasConstant * std::log(steady(80e6, 900) / steady(80e6, 850)) / (1 / 900.0 - 1 / 850.0);
	EXPECT_NEAR(Qapp / c.Q, 1, 1e-9);
}

// Maxwell dashpot at a fixed total displacement: a bond whose stiffness is diagonal in its
// own frame (normal kn, shear ks) relaxes its normal force as exp(-t/tauN) and its shear
// force as exp(-t/tauS), for steps of any size (exact to round-off).
TEST(Creep, MaxwellRelaxationIsExponential)
{
	CreepLaw c = baseLaw();
	c.tauN     = 100.0;
	c.tauS     = 30.0;
	const Mat3 Rb = rotation(0.4, 1.0, -0.3);
	const Vec3 n0 = Rb.col(0);
	const Mat3 K  = Rb * Vec3(3e8, 1e8, 1e8).asDiagonal() * Rb.transpose();
	const Vec3 e0 = Rb * Vec3(1e-7, 2e-8, -3e-8);
	Vec3       e  = e0;
	double     t = 0, worst = 0;
	for (double dt : { 0.5, 3.0, 10.0, 0.01, 50.0, 200.0 }) {
		e -= maxwellIncrement(K, n0, e, c, dt);
		t += dt;
		const Vec3 F = K * e, F0 = K * e0;
		const double fn = n0.dot(F), fn0 = n0.dot(F0);
		const Vec3   fs = F - fn * n0, fs0 = F0 - fn0 * n0;
		worst = std::max({ worst, std::abs(fn / (fn0 * std::exp(-t / c.tauN)) - 1), (fs - fs0 * std::exp(-t / c.tauS)).norm() / (fs0.norm() * std::exp(-t / c.tauS)) });
	}
	std::printf("[measured] Maxwell relaxation: worst relative error %.2e\n", worst);
	EXPECT_LT(worst, 1e-10) << worst; // issue bar 1e-6; measured 1.4e-12 (round-off of the eigen decomposition
	                                  // relative to a force decayed to exp(-8.8))
	// thermally activated: at a higher temperature the same bond relaxes faster by exp(-Q/R (1/T - 1/Tref))
	CreepLaw hot = c;
	hot.T        = 923.15;
	const Vec3 eh = e0 - maxwellIncrement(K, n0, e0, hot, 10.0);
	EXPECT_NEAR(n0.dot(K * eh) / n0.dot(K * e0), std::exp(-10.0 * hot.arrhenius() / c.tauN), 1e-12);
}

// A coupled (anisotropic) stiffness: the exact exponential against a fine RK4 integration of
// e_dot = -Phi K e, and the stored energy decreases (the dashpot dissipates).
TEST(Creep, MaxwellCoupledStiffnessMatchesIntegrationAndDissipates)
{
	CreepLaw c = baseLaw();
	c.tauN     = 10.0;
	c.tauS     = 4.0;
	const Mat3 Rb = rotation(-0.2, 0.5, 0.9);
	Mat3       K;
	K << 3e8, 4e7, -2e7, 4e7, 1.5e8, 3e7, -2e7, 3e7, 1.2e8;
	K           = Rb * K * Rb.transpose();
	const Vec3 n0 = Rb.col(1);
	const Vec3 e0(1e-7, -2e-7, 5e-8);
	const double kn = n0.dot(K * n0), ks = 0.5 * (K.trace() - kn);
	const Mat3   nn = n0 * n0.transpose();
	const Mat3   PK = (nn / (c.tauN * kn) + (Mat3::Identity() - nn) / (c.tauS * ks)) * K;
	Vec3         e = e0;
	const int    N = 20000;
	const double T = 7.0, h = T / N;
	for (int k = 0; k < N; ++k) {
		const Vec3 k1 = -PK * e, k2 = -PK * (e + 0.5 * h * k1), k3 = -PK * (e + 0.5 * h * k2), k4 = -PK * (e + h * k3);
		e += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
	}
	const Vec3 ex = e0 - maxwellIncrement(K, n0, e0, c, T);
	EXPECT_LT((ex - e).norm() / e.norm(), 1e-10);
	double Eprev = 0.5 * e0.dot(K * e0);
	Vec3   ee    = e0;
	for (int k = 0; k < 50; ++k) {
		ee -= maxwellIncrement(K, n0, ee, c, 0.3);
		const double En = 0.5 * ee.dot(K * ee);
		EXPECT_LT(En, Eprev);
		Eprev = En;
	}
	// no dashpot: nothing moves
	CreepLaw none = baseLaw();
	EXPECT_EQ(maxwellIncrement(K, n0, e0, none, 1e9), Vec3::Zero());
}

TEST(Creep, BadInputIsRefusedWithTheReason)
{
	auto msg = [](CreepLaw c) {
		try {
			validate(c, "creep law");
		} catch (const std::invalid_argument& e) {
			return std::string(e.what());
		}
		return std::string();
	};
	CreepLaw c = baseLaw();
	EXPECT_EQ(msg(c), "");
	c.T = 0;
	EXPECT_NE(msg(c).find("temperature T must be finite and > 0 K"), std::string::npos);
	c.T = -5;
	EXPECT_NE(msg(c).find("> 0 K"), std::string::npos);
	c = baseLaw(), c.Q = -1;
	EXPECT_NE(msg(c).find("activation energy Q"), std::string::npos);
	c = baseLaw(), c.gamma0Dot = -1e-6;
	EXPECT_NE(msg(c).find("rate constant gamma0Dot"), std::string::npos);
	c = baseLaw(), c.r0 = -1;
	EXPECT_NE(msg(c).find("recovery rate r0"), std::string::npos);
	c = baseLaw(), c.h = 0, c.r0 = 1;
	EXPECT_NE(msg(c).find("needs hardening"), std::string::npos);
	c = baseLaw(), c.s0 = 0;
	EXPECT_NE(msg(c).find("slip resistance s0"), std::string::npos);
	c = baseLaw(), c.tauN = -1;
	EXPECT_NE(msg(c).find("relaxation times"), std::string::npos);
	c = baseLaw(), c.m = std::nan("");
	EXPECT_NE(msg(c).find("stress exponent m"), std::string::npos);
}
