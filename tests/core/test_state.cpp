// The bond state schema (crystal_bond/state.hpp, issue 8 "Structure"): offsets generated from
// the table are contiguous and complete, pack/unpack round-trips bit for bit for random
// states, and a packed record evaluates exactly like the record itself.
#include <crystal_bond/creep_record.hpp>
#include <crystal_bond/history.hpp>

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <set>

using namespace crystal_bond;

namespace {
Quat randomRotation(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Quat(N(g), N(g), N(g), N(g)).normalized();
}

// every double of the record from a wide random distribution (signs, exponents, subnormal-free)
BondRecord randomRecord(std::mt19937& g)
{
	std::uniform_real_distribution<double> U(-1, 1);
	std::uniform_int_distribution<int>     E(-300, 300);
	auto       d = [&] { return std::ldexp(U(g), E(g)); };
	BondRecord r;
	for (int i = 0; i < 9; ++i) r.stiffness.data()[i] = d();
	for (Vec3* v : { &r.armA, &r.armB, &r.normal0, &r.crystalConstants, &r.plasticDisp, &r.strengths, &r.plasticRot, &r.contactShear, &r.plasticDisp0,
	                 &r.creepDisp, &r.viscousDisp })
		for (int k = 0; k < 3; ++k) (*v)[k] = d();
	for (double* v : { &r.layout, &r.kBend, &r.kTwist, &r.length0, &r.area, &r.hardeningLaw, &r.tau0, &r.h0, &r.tauSat, &r.slipGamma, &r.rotationLimit,
	                   &r.plasticRotAcc, &r.failureMode, &r.reformDistance, &r.reformCount, &r.creepS, &r.creepGamma }) *v = d();
	for (Quat* q : { &r.grainA, &r.grainB, &r.rotA, &r.rotB }) *q = Quat(d(), d(), d(), d()); // not unit: a copy must not normalise
	return r;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }
} // namespace

TEST(State, OffsetsAreContiguousAndCoverTheArray)
{
	int next = 0;
	std::set<std::string> names;
	for (const auto& f : history::fields()) {
		EXPECT_EQ(f.offset, next) << f.name;
		EXPECT_GE(f.n, 1) << f.name;
		EXPECT_TRUE(names.insert(f.name).second) << "duplicate field " << f.name;
		next += f.n;
	}
	EXPECT_EQ(next, history::kDoubles);
	EXPECT_EQ(history::offset::layout, 0); // the version slot stays at a fixed place in every layout
	EXPECT_EQ(history::kDoubles, 75);      // this layout (kLayoutVersion 4): a change must bump the version
	EXPECT_EQ(kLayoutVersion, 4);
	EXPECT_EQ(history::kCreepDoubles, 8); // the Creep block of issue 10, after the blocks of layout 3 (their offsets unchanged)
	EXPECT_EQ(history::groupBegin(history::Creep), 67);
	EXPECT_EQ(history::kSlipDoubles, 19);    // the slip block of layout 2, unchanged
	EXPECT_EQ(history::kFailureDoubles, 17);
	EXPECT_EQ(history::groupBegin(history::Failure), 50);
	EXPECT_EQ(history::kForceDoubles, 31); // the layout of a bond without slip: the 30 values before issue 8 + the slot
	// value names are unique and non-empty
	std::set<std::string> vn;
	for (int k = 0; k < history::kDoubles; ++k) EXPECT_TRUE(vn.insert(history::valueName(k)).second) << k;
	EXPECT_EQ(history::valueName(history::offset::stiffness + 4), "stiffness4");
	EXPECT_EQ(history::valueName(history::offset::slipGamma), "slipGamma");
	EXPECT_EQ(history::valueName(history::kDoubles), "");
}

TEST(State, PackUnpackRoundTripIsBitForBit)
{
	std::mt19937 g(8);
	for (int trial = 0; trial < 200; ++trial) {
		const BondRecord r = randomRecord(g);
		double           h[history::kDoubles];
		std::memset(h, 0xAB, sizeof(h));
		history::pack(r, h);
		BondRecord u;
		history::unpack(h, u);
		double h2[history::kDoubles];
		history::pack(u, h2);
		for (int k = 0; k < history::kDoubles; ++k) ASSERT_TRUE(sameBits(h[k], h2[k])) << history::valueName(k);
		// member by member against the original
		for (int i = 0; i < 9; ++i) ASSERT_TRUE(sameBits(u.stiffness.data()[i], r.stiffness.data()[i]));
		for (int k = 0; k < 3; ++k) {
			ASSERT_TRUE(sameBits(u.armA[k], r.armA[k]) && sameBits(u.armB[k], r.armB[k]) && sameBits(u.normal0[k], r.normal0[k]));
			ASSERT_TRUE(sameBits(u.plasticDisp[k], r.plasticDisp[k]) && sameBits(u.crystalConstants[k], r.crystalConstants[k]));
		}
		for (auto [a, b] : { std::pair{ u.layout, r.layout }, { u.kBend, r.kBend }, { u.kTwist, r.kTwist }, { u.length0, r.length0 },
		                     { u.area, r.area }, { u.hardeningLaw, r.hardeningLaw }, { u.tau0, r.tau0 }, { u.h0, r.h0 },
		                     { u.tauSat, r.tauSat }, { u.slipGamma, r.slipGamma } })
			ASSERT_TRUE(sameBits(a, b));
		for (auto [a, b] : { std::pair{ u.grainA, r.grainA }, { u.grainB, r.grainB }, { u.rotA, r.rotA }, { u.rotB, r.rotB } })
			for (int k = 0; k < 4; ++k) ASSERT_TRUE(sameBits(a.coeffs()[k], b.coeffs()[k]));
		// each field lands at its offset (w x y z for quaternions, row-major for K)
		ASSERT_TRUE(sameBits(h[history::offset::stiffness + 1], r.stiffness(0, 1)));
		ASSERT_TRUE(sameBits(h[history::offset::rotB], r.rotB.w()) && sameBits(h[history::offset::rotB + 3], r.rotB.z()));
		ASSERT_TRUE(sameBits(h[history::offset::slipGamma], r.slipGamma));
		// the force group alone reads exactly the force fields
		BondRecord f;
		history::unpackGroup<history::Force>(h, f);
		ASSERT_TRUE(sameBits(f.rotA.x(), r.rotA.x()) && sameBits(f.area, r.area));
		ASSERT_EQ(f.tau0, 0); // Slip fields: untouched
		ASSERT_EQ(f.plasticDisp, Vec3::Zero());
		history::unpackGroup<history::Slip>(h, f);
		ASSERT_TRUE(sameBits(f.plasticDisp[2], r.plasticDisp[2]) && sameBits(f.tau0, r.tau0));
		// the groups pack what pack() packs, the Force group in the leading block only
		double g[history::kDoubles];
		std::memset(g, 0xCD, sizeof(g));
		history::packGroup<history::Force>(r, g);
		for (int k = history::kForceDoubles; k < history::kDoubles; ++k) ASSERT_EQ(std::memcmp(&g[k], "\xCD\xCD\xCD\xCD\xCD\xCD\xCD\xCD", 8), 0) << k;
		history::packGroup<history::Slip>(r, g);
		for (int k = history::groupBegin(history::Failure); k < history::kDoubles; ++k)
			ASSERT_EQ(std::memcmp(&g[k], "\xCD\xCD\xCD\xCD\xCD\xCD\xCD\xCD", 8), 0) << k;
		history::packGroup<history::Failure>(r, g);
		for (int k = history::groupBegin(history::Creep); k < history::kDoubles; ++k)
			ASSERT_EQ(std::memcmp(&g[k], "\xCD\xCD\xCD\xCD\xCD\xCD\xCD\xCD", 8), 0) << k;
		history::packGroup<history::Creep>(r, g);
		for (int k = 0; k < history::kDoubles; ++k) ASSERT_TRUE(sameBits(g[k], h[k])) << history::valueName(k);
		// a block stored elsewhere (LIGGGHTS: Failure right after Force when nothing slips)
		double fb[history::kFailureDoubles];
		history::packGroupAt<history::Failure>(r, fb);
		for (int k = 0; k < history::kFailureDoubles; ++k) ASSERT_TRUE(sameBits(fb[k], h[history::groupBegin(history::Failure) + k]));
		BondRecord fu;
		history::unpackGroupAt<history::Failure>(fb, fu);
		for (int k = 0; k < 3; ++k)
			ASSERT_TRUE(sameBits(fu.plasticRot[k], r.plasticRot[k]) && sameBits(fu.contactShear[k], r.contactShear[k]) &&
			            sameBits(fu.plasticDisp0[k], r.plasticDisp0[k]) && sameBits(fu.strengths[k], r.strengths[k]));
		ASSERT_TRUE(sameBits(fu.failureMode, r.failureMode) && sameBits(fu.reformCount, r.reformCount) && sameBits(fu.plasticRotAcc, r.plasticRotAcc));
		ASSERT_EQ(fu.tau0, 0); // other groups untouched
		ASSERT_EQ(fu.area, 0);
		// the Creep block stored elsewhere (LIGGGHTS: after Force, Slip and, if any, Failure)
		double cb[history::kCreepDoubles];
		history::packGroupAt<history::Creep>(r, cb);
		for (int k = 0; k < history::kCreepDoubles; ++k) ASSERT_TRUE(sameBits(cb[k], h[history::groupBegin(history::Creep) + k]));
		BondRecord cu;
		history::unpackGroupAt<history::Creep>(cb, cu);
		for (int k = 0; k < 3; ++k) ASSERT_TRUE(sameBits(cu.creepDisp[k], r.creepDisp[k]) && sameBits(cu.viscousDisp[k], r.viscousDisp[k]));
		ASSERT_TRUE(sameBits(cu.creepS, r.creepS) && sameBits(cu.creepGamma, r.creepGamma));
		ASSERT_EQ(cu.plasticDisp, Vec3::Zero()); // other groups untouched
	}
}

TEST(State, PackedBondEvaluatesLikeTheRecord)
{
	std::mt19937 g(3);
	BondMaterial m;
	m.C = { 221e9, 145e9, 102e9 };
	const Quat Qa = randomRotation(g), Qb = randomRotation(g);
	BondRecord r  = formBond<BondRecord>(m, m, Vec3(0, 0, 0), Vec3(1e-3, 2e-4, -1e-4), 0.5e-3, 0.52e-3, Qa, Qb);
	Hardening  h;
	h.tau0 = 100e6;
	setSlipParameters(r, h, h, m.C, m.C, Qa, Qb);
	r.plasticDisp = Vec3(1e-8, -2e-8, 3e-9);
	r.slipGamma   = 0.01;
	double buf[history::kDoubles];
	history::pack(r, buf);
	BondRecord u;
	history::unpackGroup<history::Force>(buf, u);
	history::unpackGroup<history::Slip>(buf, u);
	const Vec3   xa(1e-6, 0, 0), xb(1.0e-3, 2.1e-4, -1e-4);
	const Quat   Da = randomRotation(g).slerp(0.999, Quat::Identity()), Db = Quat::Identity();
	BondResponse o1, o2;
	evaluate(r, xa, xb, Da, Db, o1);
	evaluate(u, xa, xb, Da, Db, o2);
	for (int k = 0; k < 3; ++k) {
		EXPECT_TRUE(sameBits(o1.force[k], o2.force[k]));
		EXPECT_TRUE(sameBits(o1.torqueA[k], o2.torqueA[k]));
	}
	// the plastic displacement is subtracted (BondRecord has the member)
	BondRecord e = r;
	e.plasticDisp.setZero();
	BondResponse o3;
	evaluate(e, xa, xb, Da, Db, o3);
	EXPECT_GT((o3.force - o1.force).norm(), 1e-6 * o1.force.norm());
	EXPECT_LT((o1.relDisp - o3.relDisp + r.plasticDisp).norm(), 1e-12 * o3.relDisp.norm()); // round-off (measured 1.9e-22 m)
	EXPECT_EQ(r.tau0, 100e6);
	EXPECT_EQ(r.crystalConstants, Vec3(221e9, 145e9, 102e9));
}

TEST(State, SlipParametersOnlyWhenBothMaterialsSlip)
{
	BondRecord r;
	Hardening  a, b;
	a.tau0 = 100e6;
	setSlipParameters(r, a, b, { 1, 1, 1 }, { 1, 1, 1 }, Quat::Identity(), Quat::Identity());
	EXPECT_FALSE(r.slips());
	b.tau0 = 200e6;
	b.h0   = 1e9;
	setSlipParameters(r, a, b, { 2, 1, 1 }, { 4, 1, 1 }, Quat::Identity(), Quat::Identity());
	EXPECT_EQ(r.tau0, 150e6);
	EXPECT_EQ(r.h0, 0.5e9);
	EXPECT_EQ(r.crystalConstants[0], 3);
	b.law = HardeningLaw::Linear;
	EXPECT_THROW(setSlipParameters(r, a, b, { 2, 1, 1 }, { 4, 1, 1 }, Quat::Identity(), Quat::Identity()), std::invalid_argument);
}

TEST(State, FailureParametersAreTheMaterialsMeans)
{
	BondRecord    r;
	FailureParams a, b;
	a.tensileStrength = 100e6;
	b.tensileStrength = 300e6;
	b.bendingStrength = 50e6;
	a.rotationLimit   = 0.02;
	r.plasticRot      = Vec3(1, 2, 3);
	r.failureMode     = 1;
	setFailureParameters(r, a, b, 0.1, 0.3);
	EXPECT_EQ(r.strengths, Vec3(200e6, 25e6, 0));
	EXPECT_EQ(r.rotationLimit, 0.01);
	EXPECT_EQ(r.reformDistance, 0.2);
	EXPECT_EQ(r.plasticRot, Vec3::Zero()); // a new bond starts intact
	EXPECT_EQ(r.failureMode, 0);
	EXPECT_EQ(r.failureParams().tensileStrength, 200e6);
}

// the record's failure step is failure.hpp's on the record's fields: a bent bond past its
// yield moment keeps the moment at M_y and stores psi_p; a stretched one breaks in tension
TEST(State, RecordFailureStepCapsTheMomentAndBreaks)
{
	BondMaterial m;
	m.C = { 221e9, 145e9, 102e9 };
	BondRecord r = formBond<BondRecord>(m, m, Vec3(0, 0, 0), Vec3(0, 0, 1e-3), 0.5e-3, 0.5e-3, Quat::Identity(), Quat::Identity());
	FailureParams p;
	p.bendingStrength = 50e6;
	p.tensileStrength = 400e6;
	setFailureParameters(r, p, p, 0, 0);
	const double Rb = std::sqrt(r.area / M_PI), My = 50e6 * M_PI * Rb * Rb * Rb / 4;
	const double theta = 3 * My / r.kBend; // three times the elastic limit, about x
	const Quat   Db(Eigen::AngleAxisd(theta, Vec3::UnitX()));
	BondResponse o;
	evaluate(r, Vec3::Zero(), Vec3(0, 0, 1e-3), Quat::Identity(), Db, o);
	EXPECT_EQ(failureStep(r, o), BondMode::Intact);
	EXPECT_NEAR(o.moment.norm() / My, 1.0, 1e-12);
	EXPECT_GT(r.plasticRot.norm(), 0);
	EXPECT_NEAR(r.plasticRotAcc, theta - My / r.kBend, 1e-12 * theta); // bend theta about x, elastic part M_y / k_bend
	// evaluated again with the stored psi_p: the moment is at the yield moment, no further flow
	BondResponse o2;
	evaluate(r, Vec3::Zero(), Vec3(0, 0, 1e-3), Quat::Identity(), Db, o2);
	EXPECT_NEAR(o2.moment.norm() / My, 1.0, 1e-12);
	// tension: the bond breaks at the first evaluation above the strength
	const double u = 1.01 * 400e6 * r.area / r.normal0.dot(r.stiffness * r.normal0);
	BondResponse o3;
	evaluate(r, Vec3::Zero(), Vec3(0, 0, 1e-3 + u), Quat::Identity(), Db, o3);
	EXPECT_EQ(failureStep(r, o3), BondMode::Tension);
	EXPECT_EQ(r.failureMode, 1);
}

// re-forming through the record: the new bond, formed at the current geometry, carries the
// old force and moment (continuity) and inherits the slip and failure history
TEST(State, ReformCarriesForceAndMoment)
{
	std::mt19937 g(11);
	BondMaterial m;
	m.C = { 221e9, 145e9, 102e9 };
	const Quat Qa = randomRotation(g), Qb = randomRotation(g);
	BondRecord r  = formBond<BondRecord>(m, m, Vec3(0, 0, 0), Vec3(1e-3, 0, 0), 0.5e-3, 0.5e-3, Qa, Qb);
	Hardening  h;
	h.tau0 = 100e6;
	setSlipParameters(r, h, h, m.C, m.C, Qa, Qb);
	FailureParams p;
	setFailureParameters(r, p, p, 0.01, 0.01);
	r.plasticDisp = Vec3(2e-6, 1e-5, -3e-6);
	r.plasticRot  = Vec3(1e-4, -2e-4, 3e-4);
	r.slipGamma   = 0.3;
	EXPECT_TRUE(needsReform(r)); // |d_p| 1.06e-5 > 0.01 R_b = 5e-6 (R_b = 0.5e-3)
	r.reformDistance = 0.05;
	EXPECT_FALSE(needsReform(r)); // 0.05 R_b = 2.5e-5
	r.reformDistance = 0.01;
	const Vec3 xa(1e-6, -2e-6, 0), xb(1.0e-3 + 3e-6, 1e-5, 2e-6);
	const Quat Da = Quat(Eigen::AngleAxisd(0.01, Vec3(1, 2, 3).normalized())), Db = Quat(Eigen::AngleAxisd(0.02, Vec3(-1, 0, 2).normalized()));
	BondResponse before;
	evaluate(r, xa, xb, Da, Db, before);
	const BondState nb = formBond<BondState>(m, m, xa, xb, 0.5e-3, 0.5e-3, Da * Qa, Db * Qb);
	reform(r, nb, Da * Qa, Db * Qb, before.force, before.moment);
	BondResponse after;
	evaluate(r, xa, xb, Quat::Identity(), Quat::Identity(), after);
	EXPECT_LT((after.force - before.force).norm(), 1e-12 * before.force.norm());
	EXPECT_LT((after.moment - before.moment).norm(), 1e-12 * before.moment.norm());
	EXPECT_EQ(r.slipGamma, 0.3); // hardening inherited
	EXPECT_EQ(r.reformCount, 1);
	EXPECT_EQ(r.plasticDisp0, r.plasticDisp);
	EXPECT_FALSE(needsReform(r));
	EXPECT_EQ(r.tau0, 100e6);
}

// The creep law on a record (creep_record.hpp, what LIGGGHTS' fix aniso_bond/creep calls) is
// creep.hpp's creepBondSlip + maxwellIncrement on a CreepBondState (what YADE's AnisoBondCreep
// calls), bit for bit; the state round-trips through the Creep block.
TEST(State, CreepStepOnARecordIsTheCoreLaw)
{
	std::mt19937 g(11);
	BondMaterial m;
	m.C = { 221e9, 145e9, 102e9 };
	const Quat Qa = randomRotation(g), Qb = randomRotation(g);
	BondRecord r  = formBond<BondRecord>(m, m, Vec3(0, 0, 0), Vec3(1e-3, 2e-4, -1e-4), 0.5e-3, 0.52e-3, Qa, Qb);
	setSlipParameters(r, Hardening{}, Hardening{}, m.C, m.C, Qa, Qb);
	CreepLaw c;
	c.T = 900, c.gamma0Dot = 1.3e-10, c.s0 = 40e6, c.h = 1.67e9, c.r0 = 0.0708, c.tauN = 2e7, c.tauS = 1e7;
	Mat3 sigma;
	sigma << 150e6, 20e6, -10e6, 20e6, -30e6, 5e6, -10e6, 5e6, 60e6;
	const Mat3 R = randomRotation(g).slerp(0.999, Quat::Identity()).toRotationMatrix();
	const Vec3 l(1.0e-3, 2.1e-4, -1e-4), e(2e-7, -1e-7, 5e-8);
	CreepBondState st;
	st.s          = c.s0;
	Vec3 dp       = Vec3::Zero();
	for (int k = 0; k < 5; ++k) {
		const double dt  = 1e3 * (k + 1);
		const Mat3   sl  = localCreepStress(sigma, R);
		const Vec3   ddR = creepBondStep(r, sl, R, l, e, c, dt);
		Vec3         dd  = creepBondSlip(st, R.transpose() * sigma * R, Qa.toRotationMatrix(), Qb.toRotationMatrix(), c, R.transpose() * l, dt);
		const Vec3   dv  = maxwellIncrement(r.stiffness, r.normal0, e, c, dt);
		st.viscousDisp += dv;
		dd += dv;
		dp += dd;
		for (int i = 0; i < 3; ++i) {
			ASSERT_TRUE(sameBits(ddR[i], dd[i]));
			ASSERT_TRUE(sameBits(r.plasticDisp[i], dp[i]) && sameBits(r.creepDisp[i], st.creepDisp[i]) && sameBits(r.viscousDisp[i], st.viscousDisp[i]));
		}
		ASSERT_TRUE(sameBits(r.creepS, st.s) && sameBits(r.creepGamma, st.Gamma));
		const CreepBondRates q = creepBondRates(r, sl, e, c);
		ASSERT_TRUE(sameBits(q.slipRate, creepBondRate(st, sl, Qa.toRotationMatrix(), Qb.toRotationMatrix(), c)));
	}
	EXPECT_GT(r.creepGamma, 0);
	EXPECT_GT(r.creepS, c.s0);
	double cb[history::kCreepDoubles];
	history::packGroupAt<history::Creep>(r, cb);
	BondRecord u;
	history::unpackGroupAt<history::Creep>(cb, u);
	EXPECT_TRUE(sameBits(u.creepS, r.creepS) && sameBits(u.creepGamma, r.creepGamma) && sameBits(u.viscousDisp[2], r.viscousDisp[2]));
	// the record's dashpot strain is the clock's input (creep_clock.hpp)
	EXPECT_TRUE(sameBits(creepBondRates(r, localCreepStress(sigma, R), e, c).viscous, dashpotStrain(e, r.length0)));
}
