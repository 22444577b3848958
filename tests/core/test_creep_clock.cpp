// Unit tests of the creep clock's arithmetic (crystal_bond/creep_clock.hpp), which both engine
// adapters call: the adaptive step keeps every bond's inelastic strain growth within its bound
// (slip and dashpot), the growth and dtMax limits, the least-squares mean inelastic strain is
// exact for an affine creep field and blind to rotations, one bond's step is the sum of its
// slip and its dashpot, the clock's record, bad input.
#include <crystal_bond/creep_clock.hpp>
#include <crystal_bond/creep_record.hpp>

#include <gtest/gtest.h>

#include <random>

using namespace crystal_bond;

namespace {
CreepLaw law()
{
	CreepLaw c; // the default law of python/crystal_dem/creep.py (its gamma0Dot calibrated there)
	c.gamma0Dot = 1.3e-10;
	c.m         = 10;
	c.s0        = 40e6;
	c.h         = 1.67e9;
	c.r0        = 0.0708;
	c.p         = 10;
	return c;
}

Mat3 randomRotation(std::mt19937& g)
{
	std::normal_distribution<double> n;
	Eigen::Quaterniond                q(n(g), n(g), n(g), n(g));
	return q.normalized().toRotationMatrix();
}

Mat3 uniaxial(double sig, const Vec3& a) { return sig * a * a.transpose(); }
} // namespace

// The bound on creep slip: a one-grain bond at 160 MPa along random axes, from the annealed
// state (the fastest, primary creep) and after hardening: the step the clock chooses gives an
// accumulated-slip increment of at most maxStrainIncrement (hardening within the step only
// slows the glide), and at least half of it (the bound is not wastefully tight).
TEST(CreepClock, SlipStepStaysWithinTheStrainBound)
{
	const CreepLaw   c = law();
	const CreepClock k;
	std::mt19937     g(7);
	for (int trial = 0; trial < 20; ++trial) {
		const Mat3 Q   = randomRotation(g);
		const Vec3 ax  = randomRotation(g).col(0);
		const Mat3 sig = uniaxial(160e6, ax);
		CreepBondState st;
		st.s = c.s0 * (1 + 0.1 * (trial % 4)); // annealed and hardened states
		const double rate = creepBondRate(st, sig, Q, Q, c);
		ASSERT_GT(rate, 0);
		const double   dt = creepStepSize(k, c, rate, 0, 0);
		const double   G0 = st.Gamma;
		const Vec3     dd = creepBondStep(st, c, sig, Q, Q, Vec3(2e-3, 0, 0), Mat3::Identity(), Vec3::UnitX(), Vec3::Zero(), dt);
		const double   dG = st.Gamma - G0;
		EXPECT_LE(dG, k.maxStrainIncrement * (1 + 1e-12)) << trial;
		EXPECT_GE(dG, 0.5 * k.maxStrainIncrement) << trial;
		EXPECT_GT(dd.norm(), 0);
	}
}

// The bound on the dashpot: a bond at the largest elastic strain of the assembly relaxes by at
// most maxStrainIncrement x its length in the chosen step (1 - exp(-x) <= x). A bond whose
// stiffness is diagonal in its frame relaxes its normal part with tauN and its shear part with
// tauS: the step's dashpot displacement is |e| (1 - exp(-dt/tau)) to round-off.
TEST(CreepClock, DashpotStepStaysWithinTheStrainBound)
{
	CreepLaw c  = law();
	c.gamma0Dot = 0;
	c.tauN      = 100;
	c.tauS      = 50;
	const CreepClock k;
	const Mat3       K  = Vec3(3e6, 1e6, 1e6).asDiagonal();
	const Vec3       n0 = Vec3::UnitX();
	const double     L  = 2e-3;
	const struct {
		Vec3   e;
		double tau; // its relaxation time (0: mixed)
	} cases[] = { { Vec3(1e-6, 0, 0), 100 }, { Vec3(0, 2e-7, 0), 50 }, { Vec3(0, 0, 5e-6), 50 }, { Vec3(3e-7, -4e-7, 1e-7), 0 } };
	for (const auto& cs : cases) {
		const double   viscMax = dashpotStrain(cs.e, L);
		const double   dt      = creepStepSize(k, c, 0, viscMax, 0);
		CreepBondState st;
		const Vec3     dd = creepBondStep(st, c, Mat3::Zero(), Mat3::Identity(), Mat3::Identity(), Vec3(L, 0, 0), K, n0, cs.e, dt);
		EXPECT_LE(dd.norm() / L, k.maxStrainIncrement * (1 + 1e-12));
		if (cs.tau > 0) EXPECT_NEAR(dd.norm() / (cs.e.norm() * -std::expm1(-dt / cs.tau)), 1.0, 1e-12);
		EXPECT_EQ(st.viscousDisp, dd); // the dashpot is all of the step without slip
	}
}

// growth and dtMax cap the step; without any rate the step is dtMax; bad input is refused.
TEST(CreepClock, StepLimitsAndBadInput)
{
	const CreepLaw c = law();
	CreepClock     k;
	EXPECT_EQ(creepStepSize(k, c, 0, 0, 0), k.dtMax);
	EXPECT_EQ(creepStepSize(k, c, 1e-12, 0, 10.0), 20.0);             // growth 2 x the last step
	EXPECT_EQ(creepStepSize(k, c, 1e-3, 0, 10.0), k.maxStrainIncrement / 1e-3); // the rate's bound below it
	k.dtMax = 5;
	EXPECT_EQ(creepStepSize(k, c, 1e-12, 0, 10.0), 5.0);
	CreepClock bad;
	bad.maxStrainIncrement = 0;
	EXPECT_THROW(validate(bad), std::invalid_argument);
	bad = CreepClock();
	bad.growth = 0.5;
	EXPECT_THROW(validate(bad), std::invalid_argument);
	bad = CreepClock();
	bad.dtMax = -1;
	EXPECT_THROW(validate(bad), std::invalid_argument);
	EXPECT_NO_THROW(validate(CreepClock()));
	EXPECT_THROW(creepStepSize(k, c, INFINITY, 0, 0), std::runtime_error); // a zero step: refused, not a frozen clock
}

// The mean strain of an affine creep field dd_b = (E + W) l_b (E symmetric, W a rotation rate)
// over the 12 nearest-neighbour branches of an FCC site, randomly turned and stretched: the
// symmetric E comes back to round-off (measured 2e-16 relative) and W is dropped.
TEST(CreepClock, MeanStrainIsExactForAnAffineField)
{
	std::mt19937                     g(11);
	std::normal_distribution<double> n;
	for (int trial = 0; trial < 10; ++trial) {
		Mat3 A, B;
		for (int i = 0; i < 3; ++i)
			for (int j = 0; j < 3; ++j) A(i, j) = n(g), B(i, j) = n(g);
		const Mat3      E = 1e-5 * (A + A.transpose()), W = 1e-5 * (B - B.transpose());
		const Mat3      Q = randomRotation(g);
		CreepMeanStrain ms;
		for (int a = 0; a < 3; ++a)
			for (int s1 : { -1, 1 })
				for (int s2 : { -1, 1 }) {
					Vec3 v = Vec3::Zero();
					v[a] = s1, v[(a + 1) % 3] = s2;
					const Vec3 l = 1e-3 * (Q * v + 0.01 * Vec3(n(g), n(g), n(g)));
					ms.add(CreepMeanStrain::dyad((E + W) * l, l), l);
				}
		EXPECT_EQ(ms.n, 12);
		EXPECT_LT((ms.strain() - E).norm(), 1e-14 * E.norm()) << trial;
	}
	CreepMeanStrain none;
	EXPECT_EQ(none.strain(), Mat3::Zero()); // no bonds: no strain, no NaN
}

// The clock's record: creep time is the sum of the steps, lastDt the last, cycles the count.
TEST(CreepClock, RecordAdvancesTimeAndCount)
{
	CreepClockState s;
	double          sum = 0;
	for (double dt : { 1.0, 2.5, 1e3, 7.0 }) {
		s.record(dt);
		sum += dt;
	}
	EXPECT_EQ(s.creepTime, sum);
	EXPECT_EQ(s.lastDt, 7.0);
	EXPECT_EQ(s.cycles, 4);
}

// Creep with re-forming (creep_record.hpp, creepOnReform; docs/theory.md "Creep with
// re-forming"): a bond under a fixed local stress creeps (slip and dashpot) until d_p - d_p0
// passes its re-forming distance, re-forms at the current geometry, and goes on creeping.
// Checked: the invariant d_p - d_p0 = creepDisp + viscousDisp (no Schmid slip here) before and
// after every re-forming; the force is continuous across it (carryOver); the hardening state
// (s, Gamma) is inherited, so the creep-slip rate at the same stress is continuous; and the
// accumulated creep slip of the chain of bonds equals that of one bond that never re-forms
// (the law's state does not see the re-forming).
TEST(CreepClock, ReformingKeepsTheHardeningAndRestartsTheCreepParts)
{
	std::mt19937 g(5);
	BondMaterial m;
	m.C = { 221e9, 145e9, 102e9 };
	const Quat Q(randomRotation(g));
	const Vec3 xa = Vec3::Zero(), xb(1e-3, 0, 0);
	BondRecord r  = formBond<BondRecord>(m, m, xa, xb, 0.5e-3, 0.5e-3, Q, Q);
	Hardening  h;
	h.tau0 = 1e12; // slips only by creep (rate-independent slip out of reach), but re-forms
	setSlipParameters(r, h, h, m.C, m.C, Q, Q);
	setFailureParameters(r, FailureParams{}, FailureParams{}, 2e-3, 2e-3);
	CreepLaw c = law();
	c.T = 900, c.tauN = 2e7, c.tauS = 1e7;
	BondRecord never = r; // the same bond, never re-formed
	never.reformDistance = 0;
	const Mat3 sigma = 160e6 * Vec3(1, 1, 0).normalized() * Vec3(1, 1, 0).normalized().transpose();
	const Mat3 R     = Mat3::Identity(); // particles do not rotate: the local stress is sigma for both
	int        reforms = 0;
	for (int step = 0; step < 400; ++step) {
		BondResponse o;
		evaluate(r, xa, xb, r.rotA, r.rotB, o);
		creepBondStep(r, sigma, R, xb - xa, o.relDisp, c, 2e3);
		BondResponse on;
		evaluate(never, xa, xb, never.rotA, never.rotB, on);
		creepBondStep(never, sigma, R, xb - xa, on.relDisp, c, 2e3);
		ASSERT_LT((r.plasticDisp - r.plasticDisp0 - r.creepDisp - r.viscousDisp).norm(), 1e-12 * r.plasticDisp.norm()) << step;
		if (!needsReform(r)) continue;
		BondResponse before;
		evaluate(r, xa, xb, r.rotA, r.rotB, before);
		const double rateBefore = creepBondRates(r, sigma, before.relDisp, c).slipRate;
		const double s = r.creepS, G = r.creepGamma;
		const BondState nb = formBond<BondState>(m, m, xa, xb, 0.5e-3, 0.5e-3, Q, Q);
		reform(r, nb, Q, Q, before.force, before.moment);
		creepOnReform(r);
		++reforms;
		BondResponse after;
		evaluate(r, xa, xb, r.rotA, r.rotB, after);
		EXPECT_LT((after.force - before.force).norm(), 1e-12 * before.force.norm());
		EXPECT_EQ(r.creepS, s);
		EXPECT_EQ(r.creepGamma, G);
		EXPECT_EQ(r.creepDisp, Vec3::Zero());
		EXPECT_EQ(r.viscousDisp, Vec3::Zero());
		EXPECT_EQ(creepBondRates(r, sigma, after.relDisp, c).slipRate, rateBefore);
	}
	EXPECT_GE(reforms, 3);
	// the law's state runs on through the re-formings: the same s and Gamma as the bond that
	// never re-formed (the slip depends on the stress and s only; the dashpot's force relaxes
	// through the carried d_p, so the forces agree too)
	EXPECT_NEAR(r.creepGamma / never.creepGamma, 1.0, 1e-12);
	EXPECT_NEAR(r.creepS / never.creepS, 1.0, 1e-12);
	BondResponse a, b;
	evaluate(r, xa, xb, r.rotA, r.rotB, a);
	evaluate(never, xa, xb, never.rotA, never.rotB, b);
	EXPECT_LT((a.force - b.force).norm(), 1e-9 * b.force.norm());
}
