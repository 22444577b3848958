// Unit tests of bond failure (tension, plastic bending and twisting, rotation limit) and of
// the contact law of unbonded spheres (issue 8), against closed-form values.
#include <crystal_bond/contact.hpp>
#include <crystal_bond/failure.hpp>
#include <crystal_bond/reform.hpp>

#include <gtest/gtest.h>

using namespace crystal_bond;

namespace {
struct RotBond : BondState {
	Vec3 plasticRot = Vec3::Zero(); // the moment law uses psi - psi_p (see bond.hpp)
};

RotBond makeBond()
{
	BondMaterial mat;
	mat.C = { 221e9, 145e9, 102e9 };
	RotBond b;
	static_cast<BondState&>(b) = formBond(mat, mat, Vec3::Zero(), Vec3(0, 0, 2e-3), 1e-3, 1e-3, Quat::Identity(), Quat::Identity());
	return b;
}
} // namespace

TEST(Failure, BreaksInTensionWhenTheNormalTractionPassesTheStrength)
{
	RotBond       b = makeBond();
	FailureParams p;
	p.tensileStrength = 500e6;
	FailureState st;
	const double kAxial = b.normal0.dot(b.stiffness * b.normal0);
	const double uBreak = p.tensileStrength * b.area / kAxial; // stretch at the strength
	double       last = 0;
	int          broke = -1;
	for (int k = 1; k <= 2000 && broke < 0; ++k) {
		const double u = 1e-3 * (k - 0.5) * uBreak; // never exactly at the strength
		BondResponse r;
		evaluate(b, Vec3::Zero(), Vec3(0, 0, 2e-3 + u), Quat::Identity(), Quat::Identity(), r);
		if (failureStep(b, st, p, r) == BondMode::Tension) broke = k;
		else last = -r.force.dot(r.axis) / b.area;
	}
	// first step past the strength (steps of 1e-3 of it): 1001
	EXPECT_EQ(broke, 1001);
	EXPECT_LE(last, p.tensileStrength);
	EXPECT_GT(last, 0.999 * p.tensileStrength);
	// compression never breaks it
	FailureState st2;
	BondResponse r;
	evaluate(b, Vec3::Zero(), Vec3(0, 0, 2e-3 - 2 * uBreak), Quat::Identity(), Quat::Identity(), r);
	EXPECT_EQ(failureStep(b, st2, p, r), BondMode::Intact);
}

TEST(Failure, BendingMomentStaysAtTheYieldMomentThenBreaksAtTheRotationLimit)
{
	for (int mode = 0; mode < 2; ++mode) { // 0 bending (about x), 1 twisting (about the axis z)
		RotBond       b = makeBond();
		FailureParams p;
		p.bendingStrength  = 300e6;
		p.twistingStrength = 200e6;
		p.rotationLimit    = 0.02;
		FailureState st;
		const double Rb = std::sqrt(b.area / M_PI);
		const double My = mode == 0 ? p.bendingStrength * M_PI * std::pow(Rb, 3) / 4 : p.twistingStrength * M_PI * std::pow(Rb, 3) / 2;
		const double k  = mode == 0 ? b.kBend : b.kTwist;
		const Vec3   ax = mode == 0 ? Vec3::UnitX() : Vec3::UnitZ();
		const double th0 = My / k; // elastic limit
		BondMode     m   = BondMode::Intact;
		double       thBreak = -1;
		for (int i = 1; i <= 4000 && m == BondMode::Intact; ++i) {
			const double th = 20 * th0 * i / 4000 + 0.05 * (i > 2000) * (i - 2000) / 1000.0; // slow, then fast
			const Quat   Db(Eigen::AngleAxisd(th, ax));
			b.plasticRot = st.plasticRot;
			BondResponse r;
			evaluate(b, Vec3::Zero(), Vec3(0, 0, 2e-3), Quat::Identity(), Db, r);
			m = failureStep(b, st, p, r);
			const double M = r.moment.norm();
			if (th < 0.999 * th0) {
				EXPECT_NEAR(M / (k * th), 1.0, 1e-6) << "elastic " << i; // small-rotation geometry
			} else if (m == BondMode::Intact) {
				EXPECT_NEAR(M / My, 1.0, 1e-9) << "plastic " << i; // on the yield moment exactly
				EXPECT_NEAR(st.plasticRotAcc, th - th0, 1e-6 * th);
			}
			if (m != BondMode::Intact) thBreak = th;
		}
		EXPECT_EQ(m, mode == 0 ? BondMode::Bending : BondMode::Twisting);
		// breaks in the step whose plastic rotation first passes the limit
		EXPECT_GT(thBreak - th0, p.rotationLimit * (1 - 1e-9));
		EXPECT_LT(thBreak - th0, p.rotationLimit + 0.051 / 1000 + 20 * th0 / 4000);
	}
}

TEST(Failure, BadParametersAreRefused)
{
	FailureParams p;
	EXPECT_NO_THROW(validate(p));
	p.tensileStrength = -1;
	EXPECT_THROW(validate(p), std::invalid_argument);
	p.tensileStrength = 0;
	p.rotationLimit   = std::nan("");
	EXPECT_THROW(validate(p), std::invalid_argument);
	ContactParams c{ 1e6, 1e6, -0.1 };
	EXPECT_THROW(validate(c), std::invalid_argument);
}

TEST(Contact, CompressionOnlyWithCoulombFriction)
{
	const ContactParams p{ 2e8, 1e8, 0.4 };
	const double        r = 1e-3;
	Vec3                shear = Vec3::Zero();
	// apart: nothing, and the spring is reset
	shear = Vec3(1, 2, 3);
	ContactResponse c = contactStep(shear, p, Vec3::Zero(), Vec3(0, 0, 2.001e-3), r, r, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1e-8);
	EXPECT_FALSE(c.touching);
	EXPECT_EQ(c.force.norm(), 0);
	EXPECT_EQ(shear.norm(), 0);
	// overlapping by delta: repulsive k_n delta along n on b
	const double delta = 1e-6;
	const Vec3   xb(0, 0, 2e-3 - delta);
	c = contactStep(shear, p, Vec3::Zero(), xb, r, r, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1e-8);
	EXPECT_TRUE(c.touching);
	EXPECT_NEAR(c.force.z() / (p.kn * delta), 1.0, 1e-12);
	// b slides along x at v: the tangential force grows by k_s v dt per step up to mu F_n,
	// then slides; the work lost is mu F_n times the slip distance
	const double v = 0.99, dt = 1e-8, Fn = p.kn * delta; // sticks for 80.8 steps
	double       diss = 0;
	int          firstSlide = -1;
	for (int i = 1; i <= 200; ++i) {
		c = contactStep(shear, p, Vec3::Zero(), xb, r, r, Vec3::Zero(), Vec3(v, 0, 0), Vec3::Zero(), Vec3::Zero(), dt);
		diss += c.dissipated;
		if (c.sliding && firstSlide < 0) firstSlide = i;
		EXPECT_LE(std::abs(c.force.x()), p.mu * Fn * (1 + 1e-12));
		EXPECT_LE(c.force.x(), 0); // opposes the sliding of b
	}
	const double stick = p.mu * Fn / (p.ks * v * dt); // steps until the spring reaches mu F_n
	EXPECT_EQ(firstSlide, static_cast<int>(std::ceil(stick)));
	EXPECT_NEAR(diss / (p.mu * Fn * (200 * v * dt - p.mu * Fn / p.ks)), 1.0, 1e-9);
	// momentum: torques balance the force couple about the centres
	EXPECT_LT((c.torqueA + c.torqueB + (xb - Vec3::Zero()).cross(c.force)).norm(), 1e-12 * c.force.norm() * 1e-3);
}

TEST(Reform, NewBondCarriesTheOldForceAndMoment)
{
	// an old bond, strained and bent; a new bond formed at the current positions (other
	// direction, other stiffness) with carryOver() gives the same force and moment on b
	RotBond b = makeBond();
	struct Full : RotBond {
		Vec3 plasticDisp = Vec3::Zero();
	};
	const Vec3   xb(1e-4, -2e-4, 2.01e-3);
	const Quat   Db(Eigen::AngleAxisd(2e-3, Vec3(1, 2, 0.5).normalized()));
	BondResponse r;
	evaluate(b, Vec3::Zero(), xb, Quat::Identity(), Db, r);
	BondMaterial mat;
	mat.C = { 221e9, 145e9, 102e9 };
	Full nb;
	static_cast<BondState&>(nb) = formBond(mat, mat, Vec3::Zero(), xb, 1e-3, 1e-3, Quat::Identity(), Db);
	carryOver(nb, r.force, r.moment, nb.plasticDisp, nb.plasticRot);
	BondResponse r2;
	evaluate(nb, Vec3::Zero(), xb, Quat::Identity(), Quat::Identity(), r2); // rotations since the new formation: none
	EXPECT_LT((r2.force - r.force).norm(), 1e-12 * r.force.norm());
	EXPECT_LT((r2.moment - r.moment).norm(), 1e-12 * r.moment.norm());
	EXPECT_THROW(validateReformDistance(-0.1, "m"), std::invalid_argument);
	EXPECT_NO_THROW(validateReformDistance(0.0, "m"));
}
