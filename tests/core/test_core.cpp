// Unit tests of the engine-neutral bond core (no engine needed).
// Each test compares against an analytical value, a symmetry or a conservation law.
#include <crystal_bond/bond.hpp>
#include <crystal_bond/volumetric.hpp>

#include <gtest/gtest.h>
#include <random>

using namespace crystal_bond;

namespace {
const CubicConstants kNi600{ 221e9, 145e9, 102e9 }; // Ni at 600 C (reference.toml), Pa

Vec3 randomUnit(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Vec3(N(g), N(g), N(g)).normalized();
}
Quat randomRotation(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Quat(N(g), N(g), N(g), N(g)).normalized();
}
BondMaterial material(Formulation f, double an = 1, double as = 1, CubicConstants C = kNi600)
{
	BondMaterial m;
	m.C           = C;
	m.formulation = f;
	m.aspectN     = an;
	m.aspectS     = as;
	return m;
}
double relErr(const Mat3& a, const Mat3& b) { return (a - b).norm() / b.norm(); }
double relErr(const Vec3& a, const Vec3& b, double scale) { return (a - b).norm() / scale; }

// The 24 proper rotations of the cube, generated from 90 deg about x and 120 deg about [111].
std::vector<Mat3> cubicGroup()
{
	Mat3 X = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()).toRotationMatrix();
	Mat3 T = Eigen::AngleAxisd(2 * M_PI / 3, Vec3(1, 1, 1).normalized()).toRotationMatrix();
	std::vector<Mat3> G{ Mat3::Identity() };
	for (size_t i = 0; i < G.size(); ++i)
		for (const Mat3& g : { X, T }) {
			Mat3 h = g * G[i];
			bool seen = false;
			for (const Mat3& k : G) seen = seen || (k - h).norm() < 1e-9;
			if (!seen) G.push_back(h);
		}
	return G;
}
} // namespace

TEST(Christoffel, AlongCubeAxisIsDiagonalC11C44)
{
	Mat3 G = christoffel(kNi600, Vec3::UnitX());
	EXPECT_DOUBLE_EQ(G(0, 0), kNi600.C11);
	EXPECT_DOUBLE_EQ(G(1, 1), kNi600.C44);
	EXPECT_DOUBLE_EQ(G(2, 2), kNi600.C44);
	EXPECT_DOUBLE_EQ(G(0, 1), 0.0);
}

TEST(Christoffel, Along111HasLongitudinalAndTransverseModuli)
{
	// Textbook: rho v_L^2 = (C11 + 2 C12 + 4 C44)/3, rho v_T^2 = (C11 - C12 + C44)/3 (twice).
	const auto& c = kNi600;
	Eigen::SelfAdjointEigenSolver<Mat3> es(christoffel(c, Vec3(1, 1, 1).normalized()));
	const double T = (c.C11 - c.C12 + c.C44) / 3, L = (c.C11 + 2 * c.C12 + 4 * c.C44) / 3;
	EXPECT_NEAR(es.eigenvalues()(0), T, 1e-6 * L);
	EXPECT_NEAR(es.eigenvalues()(1), T, 1e-6 * L);
	EXPECT_NEAR(es.eigenvalues()(2), L, 1e-6 * L);
	EXPECT_LT((es.eigenvectors().col(2).cwiseAbs() - Vec3::Constant(1 / std::sqrt(3.0))).norm(), 1e-9);
}

TEST(Christoffel, EqualsContractionOfFourthOrderTensor)
{
	// Build C_ijkl from Voigt and contract explicitly: independent of the closed form.
	Mat6 V = voigt(kNi600);
	auto vi = [](int i, int j) { return i == j ? i : 6 - i - j; };
	std::mt19937 g(1);
	for (int t = 0; t < 20; ++t) {
		Vec3 m = randomUnit(g);
		Mat3 G = Mat3::Zero();
		for (int i = 0; i < 3; ++i) for (int j = 0; j < 3; ++j) for (int k = 0; k < 3; ++k) for (int l = 0; l < 3; ++l)
			G(i, k) += V(vi(i, j), vi(k, l)) * m(j) * m(l);
		EXPECT_LT(relErr(christoffel(kNi600, m), G), 1e-14);
	}
}

TEST(Formulations, CubicSymmetryOfModulusTensor)
{
	std::mt19937 g(2);
	auto         G = cubicGroup();
	ASSERT_EQ(G.size(), 24u);
	for (auto f : { Formulation::Imposed, Formulation::Emergent }) {
		BondMaterial mat = material(f, 2.5, 0.4);
		for (int t = 0; t < 10; ++t) {
			Vec3 m = randomUnit(g);
			Mat3 T = crystalModulusTensor(mat, m);
			for (const Mat3& S : G) EXPECT_LT(relErr(crystalModulusTensor(mat, S * m), S * T * S.transpose()), 1e-12);
		}
	}
}

TEST(Emergent, UnitAspectIsIsotropicSpringPair)
{
	std::mt19937 g(3);
	BondMaterial mat = material(Formulation::Emergent);
	for (int t = 0; t < 10; ++t) {
		Vec3 m = randomUnit(g);
		Mat3 P = m * m.transpose();
		EXPECT_LT(relErr(crystalModulusTensor(mat, m), kNi600.C11 * P + kNi600.C44 * (Mat3::Identity() - P)), 1e-14);
	}
}

TEST(Emergent, SpheroidIsVolumePreservingWithAxisRadius)
{
	const double a = 3.0;
	const Vec3   d = Vec3::UnitZ();
	EXPECT_NEAR(spheroidRadius(d, d, a), std::pow(a, 2.0 / 3.0), 1e-14);
	EXPECT_NEAR(spheroidRadius(Vec3::UnitX(), d, a), std::pow(a, -1.0 / 3.0), 1e-14);
	// Volume = integral of r^3/3 over the sphere (Gauss-Legendre in cos(theta) by midpoint, fine grid).
	const int n = 4000;
	double    V = 0;
	for (int i = 0; i < n; ++i) {
		double c = -1 + (i + 0.5) * 2.0 / n;
		Vec3   m(std::sqrt(1 - c * c), 0, c);
		V += std::pow(spheroidRadius(m, d, a), 3) / 3 * 2 * M_PI * (2.0 / n);
	}
	EXPECT_NEAR(V, 4 * M_PI / 3, 1e-5);
}

TEST(Emergent, NormalStiffestAlong111WhenAspectAboveOne)
{
	BondMaterial mat = material(Formulation::Emergent, 2.0, 2.0);
	double       kn111, ks111, kn100, ks100;
	emergentModuli(mat, Vec3(1, 1, 1).normalized(), kn111, ks111);
	emergentModuli(mat, Vec3::UnitX(), kn100, ks100);
	EXPECT_NEAR(kn111, kNi600.C11 * std::pow(2.0, 2.0 / 3.0), 1e-3);
	EXPECT_GT(kn111, kn100);
	EXPECT_NEAR(ks100, kNi600.C44 * std::pow(2.0, 2.0 / 3.0), 1e-3);
	EXPECT_GT(ks100, ks111);
}

// Independent reference for a grain-boundary bond: two bars in series, bar a (length fa L,
// stiffness Ka = A Ta / (fa L)) from particle a to an internal node m, bar b from m to b.
// Pull b by u with a fixed: the node moves by um with Ka um = Kb (u - um) (equilibrium of the
// node), and the force is Ka um. The bond stiffness is the map u -> Ka um.
static Mat3 twoBarsInSeries(const Mat3& Ta, const Mat3& Tb, double fa, double A, double L)
{
	const Mat3 Ka = A / (fa * L) * Ta, Kb = A / ((1 - fa) * L) * Tb;
	Mat3       K;
	for (int k = 0; k < 3; ++k) {
		const Vec3 u  = Vec3::Unit(k);
		const Vec3 um = (Ka + Kb).ldlt().solve(Kb * u);
		K.col(k)      = Ka * um;
	}
	return K;
}

TEST(GrainBoundary, SeriesRuleEqualsTwoBarsWithLengthsInProportionToTheRadii)
{
	std::mt19937 g(4);
	BondMaterial mat = material(Formulation::Imposed);
	for (int t = 0; t < 20; ++t) {
		const Vec3   n  = randomUnit(g);
		const Quat   Qa = randomRotation(g), Qb = randomRotation(g);
		const double ra = 1e-3, rb = (t % 2 ? 0.4e-3 : 2.5e-3); // unequal radii
		const Vec3   xa(0.1, 0.2, -0.3), xb = xa + (ra + rb) * n;
		const BondState bs = formBond(mat, mat, xa, xb, ra, rb, Qa, Qb);
		const Mat3      Ta = globalModulusTensor(mat, Qa.toRotationMatrix(), n);
		const Mat3      Tb = globalModulusTensor(mat, Qb.toRotationMatrix(), n);
		const Mat3      Kref = twoBarsInSeries(Ta, Tb, ra / (ra + rb), bs.area, ra + rb);
		// both sides computed to round-off: measured < 1e-15
		EXPECT_LT(relErr(bs.stiffness, Kref), 1e-13) << "trial " << t;
		// exchanging the particles (and so the fractions) gives the same bond
		const BondState sw = formBond(mat, mat, xb, xa, rb, ra, Qb, Qa);
		EXPECT_LT(relErr(sw.stiffness, bs.stiffness), 1e-13);
		// the old rule (halves of L/2 whatever the radii) is a different tensor here
		const Mat3 halves = (bs.area / (ra + rb)) * 2.0 * (Ta.inverse() + Tb.inverse()).inverse();
		EXPECT_GT(relErr(halves, Kref), 1e-3) << "trial " << t;
	}
}

TEST(GrainBoundary, SeriesBondLiesBetweenTheCompliantAndStiffLimits)
{
	std::mt19937 g(41);
	BondMaterial mat = material(Formulation::Imposed);
	for (int t = 0; t < 20; ++t) {
		const Vec3   n  = randomUnit(g);
		const Mat3   Ta = globalModulusTensor(mat, randomRotation(g).toRotationMatrix(), n);
		const Mat3   Tb = globalModulusTensor(mat, randomRotation(g).toRotationMatrix(), n);
		const double fa = 0.2 + 0.6 * (t / 19.0);
		ASSERT_GT((Ta - Tb).norm(), 1e-3 * Ta.norm()); // really two different crystals
		const Mat3 T = seriesCombination(Ta, Tb, fa);
		EXPECT_LT(relErr(T, T.transpose()), 1e-15);
		EXPECT_LT(relErr(seriesCombination(Tb, Ta, 1 - fa), T), 1e-13);
		// Reuss (series) <= Voigt (parallel) in the Loewner order: fa Ta + fb Tb - T is
		// positive semi-definite, and T is positive definite.
		EXPECT_GT(minEigenvalue(T), 0);
		const Mat3 voigt = fa * Ta + (1 - fa) * Tb;
		EXPECT_GT(minEigenvalue(voigt - T), -1e-12 * voigt.norm());
		// along any direction, softer than the stiffer side
		for (int k = 0; k < 5; ++k) {
			const Vec3 v = randomUnit(g);
			EXPECT_LE(v.dot(T * v), std::max(v.dot(Ta * v), v.dot(Tb * v)) * (1 + 1e-12));
		}
	}
	// one crystal: the rule returns it whatever the fractions
	const Mat3 Ta = globalModulusTensor(mat, randomRotation(g).toRotationMatrix(), randomUnit(g));
	EXPECT_LT(relErr(seriesCombination(Ta, Ta, 0.3), Ta), 1e-15);
	EXPECT_THROW(seriesCombination(Ta, Ta, 0.0), std::invalid_argument);
}

TEST(Validation, RadiusFactorVolumetricParametersAndInertia)
{
	BondMaterial mat = material(Formulation::Imposed);
	BondGeometryOptions bad;
	for (double rf : { 0.0, -1.0, std::nan("") }) {
		bad.radiusFactor = rf;
		EXPECT_THROW(formBond(mat, mat, Vec3::Zero(), Vec3(2e-3, 0, 0), 1e-3, 1e-3, Quat::Identity(), Quat::Identity(), bad), std::invalid_argument);
	}
	EXPECT_THROW(validateVolumetric(-1.0, 1.0), std::invalid_argument);
	EXPECT_THROW(validateVolumetric(std::nan(""), 1.0), std::invalid_argument);
	EXPECT_THROW(validateVolumetric(1e9, 0.0), std::invalid_argument);
	EXPECT_NO_THROW(validateVolumetric(0.0, 1.3));
	double ism, isI;
	EXPECT_THROW(inverseRootInertia(true, 0.0, 1.0, ism, isI, "p"), std::invalid_argument);
	EXPECT_THROW(inverseRootInertia(true, 1.0, -1.0, ism, isI, "p"), std::invalid_argument);
	EXPECT_THROW(inverseRootInertia(true, std::nan(""), 1.0, ism, isI, "p"), std::invalid_argument);
	inverseRootInertia(false, 0.0, 0.0, ism, isI, "fixed");
	EXPECT_EQ(ism, 0.0);
	inverseRootInertia(true, 4.0, 0.25, ism, isI, "p");
	EXPECT_DOUBLE_EQ(ism, 0.5);
	EXPECT_DOUBLE_EQ(isI, 2.0);
}

struct Pair {
	BondMaterial mat;
	Vec3         xa, xb;
	double       ra = 1e-3, rb = 1e-3;
	Quat         Qa, Qb;
	BondState    bond;
};

static Pair makePair(std::mt19937& g, Formulation f = Formulation::Imposed, bool sameGrain = true)
{
	Pair p;
	p.mat  = material(f, 2.0, 0.5);
	Vec3 n = randomUnit(g);
	p.xa   = Vec3(0.1, -0.2, 0.3);
	p.xb   = p.xa + 2e-3 * n;
	p.Qa   = randomRotation(g);
	p.Qb   = sameGrain ? p.Qa : randomRotation(g);
	p.bond = formBond(p.mat, p.mat, p.xa, p.xb, p.ra, p.rb, p.Qa, p.Qb);
	return p;
}

TEST(Bond, StiffnessIsScaledRotatedChristoffel)
{
	std::mt19937 g(5);
	for (int t = 0; t < 10; ++t) {
		Pair         p = makePair(g);
		const Mat3   Q = p.Qa.toRotationMatrix();
		const Vec3   n = (p.xb - p.xa).normalized();
		const double A = M_PI * 1e-6, L = 2e-3;
		EXPECT_LT(relErr(p.bond.stiffness, (A / L) * Q * christoffel(kNi600, Q.transpose() * n) * Q.transpose()), 1e-13);
	}
}

TEST(Bond, SmallDisplacementGivesMinusKu)
{
	std::mt19937 g(6);
	for (auto f : { Formulation::Imposed, Formulation::Emergent }) {
		Pair p = makePair(g, f);
		for (int k = 0; k < 3; ++k) {
			Vec3         u = 1e-7 * Vec3::Unit(k); // law is exactly linear in translations
			BondResponse r;
			evaluate(p.bond, p.xa, p.xb + u, Quat::Identity(), Quat::Identity(), r);
			Vec3 expect = -(p.bond.stiffness * u);
			EXPECT_LT((r.force - expect).norm() / expect.norm(), 1e-8);
		}
	}
}

TEST(Bond, FormationStateIsForceFree)
{
	std::mt19937 g(7);
	Pair         p = makePair(g, Formulation::Imposed, false);
	BondResponse r;
	evaluate(p.bond, p.xa, p.xb, Quat::Identity(), Quat::Identity(), r);
	EXPECT_EQ(r.force.norm(), 0.0);
	EXPECT_EQ(r.energy, 0.0);
}

// A bond loaded by a translation and small rotations, then the whole pair rotated rigidly.
TEST(Bond, ObjectiveUnderLargeRigidRotations)
{
	std::mt19937 g(8);
	for (double angle : { M_PI / 2, M_PI, 2.5 }) {
		Pair p  = makePair(g, Formulation::Imposed, false);
		Vec3 xb = p.xb + Vec3(3e-7, -2e-7, 5e-7);
		Quat Da(Eigen::AngleAxisd(2e-4, randomUnit(g)));
		Quat Db(Eigen::AngleAxisd(3e-4, randomUnit(g)));
		BondResponse r0, r1;
		evaluate(p.bond, p.xa, xb, Da, Db, r0);
		Quat P(Eigen::AngleAxisd(angle, randomUnit(g)));
		Mat3 PM = P.toRotationMatrix();
		Vec3 o(0.1, -0.19, 0.3); // rotate about a point near the pair (positions carry eps*|x| round-off)
		evaluate(p.bond, o + PM * (p.xa - o), o + PM * (xb - o), P * Da, P * Db, r1);
		const double fs = r0.force.norm(), ts = r0.torqueB.norm();
		EXPECT_LT(relErr(r1.force, PM * r0.force, fs), 1e-9) << angle;
		EXPECT_LT(relErr(r1.torqueA, PM * r0.torqueA, ts), 1e-9) << angle;
		EXPECT_LT(relErr(r1.torqueB, PM * r0.torqueB, ts), 1e-9) << angle;
		EXPECT_NEAR(r1.energy, r0.energy, 1e-9 * r0.energy);
	}
}

TEST(Bond, ConservesLinearAndAngularMomentum)
{
	std::mt19937 g(9);
	Pair         p  = makePair(g, Formulation::Imposed, false);
	Vec3         xb = p.xb + Vec3(3e-7, -2e-7, 5e-7);
	BondResponse r;
	evaluate(p.bond, p.xa, xb, Quat(Eigen::AngleAxisd(1e-3, randomUnit(g))), Quat(Eigen::AngleAxisd(2e-3, randomUnit(g))), r);
	// net torque about the origin: x_a x f_a + x_b x f_b + tau_a + tau_b
	Vec3 net = p.xa.cross(-r.force) + xb.cross(r.force) + r.torqueA + r.torqueB;
	EXPECT_LT(net.norm(), 1e-12 * (r.force.norm() * p.xb.norm() + r.torqueA.norm()));
}

// Forces and torques are the gradient of the stored energy (so energy is conserved).
TEST(Bond, ForcesAndTorquesAreEnergyGradients)
{
	std::mt19937 g(10);
	for (auto f : { Formulation::Imposed, Formulation::Emergent }) {
		Pair p  = makePair(g, f, false);
		Vec3 xb = p.xb + Vec3(2e-8, -1e-8, 3e-8);
		Quat Da(Eigen::AngleAxisd(1e-6, randomUnit(g))), Db(Eigen::AngleAxisd(2e-6, randomUnit(g)));
		BondResponse r;
		evaluate(p.bond, p.xa, xb, Da, Db, r);
		auto E = [&](const Vec3& xa_, const Vec3& xb_, const Quat& Da_, const Quat& Db_) {
			BondResponse s;
			evaluate(p.bond, xa_, xb_, Da_, Db_, s);
			return s.energy;
		};
		const double h = 1e-11, hr = 1e-8;
		for (int k = 0; k < 3; ++k) {
			Vec3   e  = Vec3::Unit(k);
			double gb = (E(p.xa, xb + h * e, Da, Db) - E(p.xa, xb - h * e, Da, Db)) / (2 * h);
			EXPECT_NEAR(-gb, r.force(k), 1e-5 * r.force.norm());
			Quat   dp(Eigen::AngleAxisd(hr, e)), dm(Eigen::AngleAxisd(-hr, e));
			double tb = (E(p.xa, xb, Da, dp * Db) - E(p.xa, xb, Da, dm * Db)) / (2 * hr);
			double ta = (E(p.xa, xb, dp * Da, Db) - E(p.xa, xb, dm * Da, Db)) / (2 * hr);
			EXPECT_NEAR(-tb, r.torqueB(k), 1e-4 * r.torqueB.norm());
			EXPECT_NEAR(-ta, r.torqueA(k), 1e-4 * r.torqueA.norm());
		}
	}
}

TEST(Bond, BendingAndTwistingStiffnessFollowBeamTheory)
{
	std::mt19937 g(11);
	Pair         p  = makePair(g);
	const Vec3   n  = p.bond.normal0;
	const double kn = n.dot(p.bond.stiffness * n), R = 1e-3;
	EXPECT_NEAR(p.bond.kBend, kn * R * R / 4, 1e-12 * kn * R * R);
	// pure twist of b by a small angle: moment = -kTwist * angle along n, no force
	const double th = 1e-6;
	BondResponse r;
	// rotate b about the bond axis through its own centre: contact point moves on a circle
	// of radius |armB| x... along n the arm is parallel to n, so no displacement results.
	evaluate(p.bond, p.xa, p.xb, Quat::Identity(), Quat(Eigen::AngleAxisd(th, n)), r);
	EXPECT_NEAR(r.moment.dot(n), -p.bond.kTwist * th, 1e-6 * p.bond.kTwist * th);
	EXPECT_LT(r.force.norm(), 1e-6 * p.bond.kTwist * th / R);
}

TEST(TimeStep, BoundIsAboveTrueMaximumFrequency)
{
	std::mt19937 g(12);
	for (auto f : { Formulation::Imposed, Formulation::Emergent }) {
		Pair         p  = makePair(g, f, false);
		const double m  = 7800 * 4.0 / 3 * M_PI * 1e-9, I = 0.4 * m * 1e-6;
		// Numerical 12x12 Hessian of the energy by finite differences of forces/torques.
		Eigen::Matrix<double, 12, 12> H;
		const double                  h = 1e-12, hr = 1e-9;
		for (int j = 0; j < 12; ++j) {
			auto gen = [&](double s) {
				Vec3 xa = p.xa, xb = p.xb;
				Quat Da = Quat::Identity(), Db = Quat::Identity();
				int  blk = j / 3, k = j % 3;
				if (blk == 0) xa(k) += s * h;
				if (blk == 2) xb(k) += s * h;
				if (blk == 1) Da = Quat(Eigen::AngleAxisd(s * hr, Vec3::Unit(k)));
				if (blk == 3) Db = Quat(Eigen::AngleAxisd(s * hr, Vec3::Unit(k)));
				BondResponse r;
				evaluate(p.bond, xa, xb, Da, Db, r);
				Eigen::Matrix<double, 12, 1> F;
				F << -r.force, r.torqueA, r.force, r.torqueB;
				return F;
			};
			double step = (j / 3 == 1 || j / 3 == 3) ? hr : h;
			H.col(j)    = -(gen(1) - gen(-1)) / (2 * step);
		}
		Eigen::Matrix<double, 12, 1> w;
		w << Vec3::Constant(m), Vec3::Constant(I), Vec3::Constant(m), Vec3::Constant(I);
		Eigen::Matrix<double, 12, 12> Hn = w.cwiseSqrt().cwiseInverse().asDiagonal() * (0.5 * (H + H.transpose()))
		        * w.cwiseSqrt().cwiseInverse().asDiagonal();
		double trueMax = Eigen::SelfAdjointEigenSolver<decltype(Hn)>(Hn).eigenvalues().maxCoeff();
		double ra[2] = { 0, 0 }, rb[2] = { 0, 0 };
		accumulateFrequencyBound(p.bond, 1 / std::sqrt(m), 1 / std::sqrt(I), 1 / std::sqrt(m), 1 / std::sqrt(I), ra, rb);
		double bound = std::max({ ra[0], ra[1], rb[0], rb[1] });
		EXPECT_GE(bound, trueMax * (1 - 1e-6));
		EXPECT_LT(bound, 6 * trueMax) << "bound uselessly loose";
	}
}

TEST(Validation, RejectsUnstableConstantsAndBadOrientations)
{
	EXPECT_THROW(validate(CubicConstants{ 100e9, 120e9, 50e9 }), std::invalid_argument); // C11 < C12
	EXPECT_THROW(validate(CubicConstants{ 100e9, 50e9, -1e9 }), std::invalid_argument);  // C44 < 0
	EXPECT_THROW(validate(CubicConstants{ 100e9, -60e9, 50e9 }), std::invalid_argument); // C11 + 2 C12 < 0
	EXPECT_THROW(validate(CubicConstants{ NAN, 50e9, 50e9 }), std::invalid_argument);
	EXPECT_NO_THROW(validate(kNi600));
	BondMaterial m = material(Formulation::Imposed);
	Quat         bad(NAN, 0, 0, 0);
	EXPECT_THROW(formBond(m, m, Vec3::Zero(), Vec3::UnitX(), 0.5, 0.5, bad, Quat::Identity()), std::invalid_argument);
	EXPECT_THROW(formBond(m, m, Vec3::Zero(), Vec3::Zero(), 0.5, 0.5, Quat::Identity(), Quat::Identity()), std::invalid_argument);
	EXPECT_THROW(parseFormulation("isotropic"), std::invalid_argument);
	try {
		validate(CubicConstants{ 100e9, 120e9, 50e9 }, "CubicCrystalMat 'ni'");
	} catch (const std::invalid_argument& e) {
		EXPECT_NE(std::string(e.what()).find("not positive definite"), std::string::npos);
		EXPECT_NE(std::string(e.what()).find("ni"), std::string::npos);
	}
}

TEST(Bond, RotationVectorMatchesAngleAxisAtSmallAndLargeAngles)
{
	std::mt19937 g(13);
	for (double angle : { 1e-9, 1e-5, 1e-3, 0.019, 0.021, 0.5, 2.0, 3.1 }) {
		Vec3 axis = randomUnit(g);
		for (double sign : { 1.0, -1.0 }) { // q and -q are the same rotation
			Quat q(Eigen::AngleAxisd(angle, axis));
			q.coeffs() *= sign;
			Vec3 psi = rotationVector(q);
			EXPECT_LT((psi - angle * axis).norm(), 1e-15 + 1e-14 * angle) << angle;
		}
	}
}

TEST(Bond, LeanEvaluationGivesTheSameForcesAndTorques)
{
	std::mt19937 g(14);
	Pair         p  = makePair(g, Formulation::Imposed, false);
	Vec3         xb = p.xb + Vec3(3e-7, -2e-7, 5e-7);
	Quat         Da(Eigen::AngleAxisd(1e-3, randomUnit(g))), Db(Eigen::AngleAxisd(2e-3, randomUnit(g)));
	BondResponse full, lean;
	evaluate(p.bond, p.xa, xb, Da, Db, full);
	evaluateForces(p.bond, p.xa, xb, Da, Db, lean);
	EXPECT_EQ((full.force - lean.force).norm(), 0.0);
	EXPECT_EQ((full.torqueA - lean.torqueA).norm(), 0.0);
	EXPECT_EQ((full.torqueB - lean.torqueB).norm(), 0.0);
	EXPECT_EQ((full.moment - lean.moment).norm(), 0.0);
	// and the split is consistent: normal + shear = force, normal along the current axis
	EXPECT_LT((full.normalForce + full.shearForce - full.force).norm(), 1e-15 * full.force.norm());
	EXPECT_LT(full.normalForce.cross(full.axis).norm(), 1e-12 * full.force.norm());
}
