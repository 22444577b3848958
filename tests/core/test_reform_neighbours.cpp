// Unit tests of new-neighbour bonding (crystal_bond/reform.hpp, issue 8 item 3): the rule
// (bonding distance, inherited slip) and the start of a bond formed on a pair whose contact
// carries force: normal force continuous, shear released, and the leapfrog energy identity
// (work in = stored + dissipated) exact through the swap.
#include <crystal_bond/contact.hpp>
#include <crystal_bond/energy.hpp>
#include <crystal_bond/reform.hpp>

#include <gtest/gtest.h>

using namespace crystal_bond;

namespace {
struct NBond : BondState {
	Vec3 plasticDisp = Vec3::Zero();
	Vec3 plasticRot  = Vec3::Zero();
};
constexpr double kR = 1e-3;
} // namespace

TEST(NewNeighbours, BondingDistanceAndInheritedSlip)
{
	EXPECT_TRUE(withinBondingDistance(2.1e-3, 1e-3, 1e-3, 1.05));
	EXPECT_FALSE(withinBondingDistance(2.1e-3 * (1 + 1e-12), 1e-3, 1e-3, 1.05));
	// the mean of the particles' means, symmetric in the two particles
	EXPECT_DOUBLE_EQ(inheritedSlip(2, 0.4, 4, 0.4), 0.5 * (0.2 + 0.1));
	EXPECT_EQ(inheritedSlip(2, 0.4, 4, 0.4), inheritedSlip(4, 0.4, 2, 0.4));
	EXPECT_DOUBLE_EQ(inheritedSlip(0, 0, 3, 0.3), 0.1); // a particle without slipping bonds: the other's
	EXPECT_EQ(inheritedSlip(0, 0, 0, 0), 0.0);
	EXPECT_THROW(validateNeighbourDistance(NAN, "t"), std::invalid_argument);
}

// A pair in contact (pressed, sliding sideways under friction) along a wandering path of b
// (a fixed, no rotations); at step nSwap the contact becomes a bond formed at the current
// positions (neighbourBondStart), which then follows the path on. Work done on b (trapezoid of
// the force applied in each step, as the leapfrog integrates it) = stored + dissipated
// (friction, the swap, the released shear charged as a plastic increment) to round-off, and
// the bond's first force is the contact's normal force, with no shear.
TEST(NewNeighbours, SwapFromAContactKeepsTheNormalForceAndTheEnergyBalance)
{
	BondMaterial mat;
	mat.C = CubicConstants{ 221e9, 145e9, 102e9 };
	const Quat   Qa(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())), Qb(Eigen::AngleAxisd(-0.7, Vec3(0, 1, 1).normalized()));
	const ContactParams cp = pairContactParams(221e9, 102e9, 221e9, 102e9, kR, kR, 1.0, 0.3);
	const double        dt = 1e-8;
	const int           nSwap = 300, nEnd = 700;
	auto path = [&](int n) { // b: pressed in, then sliding along y and z with a wobble
		const double t = n / double(nEnd);
		return Vec3(2 * kR - 2e-6 * std::min(1.0, 3 * t) + 1e-7 * std::sin(9 * t), 4e-5 * t + 1e-6 * std::sin(13 * t), -3e-5 * t * t);
	};
	Vec3             shear = Vec3::Zero(), Fprev = Vec3::Zero(), xprev = path(0);
	double           W = 0, D = 0, E0 = 0, E = 0;
	NBond            b;
	BondEnergyMemory mem;
	Vec3             slipInc = Vec3::Zero();
	bool             bonded  = false;
	double           normalJump = 0, shearAfter = 0, fnBefore = 0, residSwap = 0, W1 = 0, E1 = 0, D1 = 0;
	for (int n = 1; n <= nEnd; ++n) {
		const Vec3 x = path(n);
		Vec3       F;
		if (!bonded) {
			const ContactResponse c = contactStep(shear, cp, Vec3::Zero(), x, kR, kR, Vec3::Zero(), (x - xprev) / dt, Vec3::Zero(), Vec3::Zero(), dt);
			F = c.force;
			D += c.friction;
			E = c.elastic;
			if (n == nSwap) { // after this step's force: the pair bonds at the current positions
				static_cast<BondState&>(b) = formBond(mat, mat, Vec3::Zero(), x, kR, kR, Qa, Qb);
				const NeighbourBondStart s = neighbourBondStart(b, c.force, c.elastic);
				b.plasticDisp              = s.plasticDisp;
				mem.force                  = s.memoryForce;
				mem.moment                 = Vec3::Zero();
				mem.step                   = n;
				slipInc                    = s.slipIncrement;
				D += s.swapEnergy;
				bonded   = true;
				fnBefore = c.normalForce;
				// the new bond at the same positions: the contact's normal force, no shear
				BondResponse r0;
				evaluate(b, Vec3::Zero(), x, Quat::Identity(), Quat::Identity(), r0);
				normalJump = (r0.force - c.normalForce * b.normal0).norm() / c.normalForce;
				shearAfter = r0.shearForce.norm() / c.normalForce;
				EXPECT_GT((c.force - c.normalForce * b.normal0).norm(), 0.29 * c.normalForce) << "the contact must carry shear (here sliding at mu F_n)";
			}
		} else {
			BondResponse r;
			evaluate(b, Vec3::Zero(), x, Quat::Identity(), Quat::Identity(), r);
			const BondEnergyStep e = bondEnergyStep(b, r, slipInc, Vec3::Zero(), false, n, mem);
			slipInc.setZero();
			F = r.force;
			D += e.slip;
			E = e.elastic;
		}
		if (n == 1) E0 = E;
		else W -= 0.5 * (Fprev + F).dot(x - xprev); // work done on b against the pair's force
		Fprev = F, xprev = x;
		if (n == nSwap - 1) residSwap = (W - (E - E0) - D) / std::abs(W), W1 = W, E1 = E, D1 = D;
	}
	// the contact phase alone closes to what the incremental tangential spring allows (its
	// force turns with the normal; measured -4.7e-6 of the work here, the contact law's own
	// O(dt) property, not the swap's); from the step before the swap to the end, through the
	// swap and the bond, the balance is exact
	const double resid = ((W - W1) - (E - E1) - (D - D1)) / std::abs(W - W1);
	std::printf("normal force change at the swap %.2e, shear after %.2e, balance from the swap on %.2e of its work %.3e J (contact phase %.2e)\n",
	            normalJump, shearAfter, resid, W - W1, residSwap);
	EXPECT_GT(fnBefore, 0);
	EXPECT_LT(normalJump, 1e-12);
	EXPECT_LT(shearAfter, 1e-12);
	// measured -2.1e-11: the round-off of the path's position differences (x ~ 2e-3 m, steps of
	// 1e-7 m, so 4e-12 per step); charging the released shear at the end-of-step geometry
	// instead of through slipIncrement would be off by 1/2 F_t . dx, about 1e-6 of this work
	EXPECT_LT(std::abs(resid), 1e-10);
}
