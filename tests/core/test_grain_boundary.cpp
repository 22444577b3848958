// Grain-boundary bonds (issue 9): the Voigt rule, the cubic misorientation, the strength factor.
#include <crystal_bond/bond.hpp>

#include <gtest/gtest.h>
#include <random>
#include <vector>

using namespace crystal_bond;

namespace {
const CubicConstants kNi{ 221e9, 145e9, 102e9 };

Quat randomRot(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Quat(N(g), N(g), N(g), N(g)).normalized();
}

// The 24 rotations of the cube, generated independently of the closed form in
// cubicMisorientation: closure of the 90 deg rotations about x and y.
std::vector<Quat> cubeGroup()
{
	const Quat        gx(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX())), gy(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
	std::vector<Quat> G{ Quat::Identity() };
	for (size_t k = 0; k < G.size(); ++k)
		for (const Quat& s : { gx, gy }) {
			const Quat c = (G[k] * s).normalized();
			bool       known = false;
			for (const Quat& h : G) known = known || std::abs(std::abs(h.coeffs().dot(c.coeffs())) - 1) < 1e-12;
			if (!known) G.push_back(c);
		}
	return G;
}

double bruteMisorientation(const Quat& a, const Quat& b, const std::vector<Quat>& G)
{
	double best = 10;
	for (const Quat& s : G) best = std::min(best, Eigen::AngleAxisd(a.conjugate() * b * s).angle());
	return best;
}
} // namespace

TEST(GrainBoundary, MisorientationEqualsBruteForceOverThe24CubeRotations)
{
	const std::vector<Quat> G = cubeGroup();
	ASSERT_EQ(G.size(), 24u);
	std::mt19937 g(9);
	double       worst = 0, largest = 0;
	for (int t = 0; t < 2000; ++t) {
		const Quat   a = randomRot(g), b = randomRot(g);
		const double m = cubicMisorientation(a, b);
		worst          = std::max(worst, std::abs(m - bruteMisorientation(a, b, G)));
		largest        = std::max(largest, m);
		EXPECT_NEAR(cubicMisorientation(b, a), m, 1e-12);                  // symmetric
		EXPECT_LT(cubicMisorientation(a, a * G[t % 24]), 1e-7);            // equivalent orientations
		EXPECT_NEAR(cubicMisorientation(G[t % 24] * a, G[t % 24] * b), m, 1e-12); // invariant under a lab rotation
	}
	EXPECT_LT(worst, 1e-12);
	// Mackenzie's largest cubic misorientation 62.80 deg (about <1 1 sqrt2-1>)
	EXPECT_LT(largest * 180 / M_PI, 62.81);
	const Vec3 ax = Vec3(1, 1, std::sqrt(2.0) - 1).normalized();
	EXPECT_NEAR(cubicMisorientation(Quat::Identity(), Quat(Eigen::AngleAxisd(62.7994 * M_PI / 180, ax))) * 180 / M_PI, 62.7994, 1e-3);
	// 60 deg about <111> (the twin) and 30 deg about <100>
	EXPECT_NEAR(cubicMisorientation(Quat::Identity(), Quat(Eigen::AngleAxisd(M_PI / 3, Vec3(1, 1, 1).normalized()))), M_PI / 3, 1e-12);
	EXPECT_NEAR(cubicMisorientation(Quat::Identity(), Quat(Eigen::AngleAxisd(M_PI / 6, Vec3::UnitZ()))), M_PI / 6, 1e-12);
}

TEST(GrainBoundary, VoigtRuleIsTheLengthWeightedMeanAndKeepsTheAffineBulkResponse)
{
	std::mt19937 g(5);
	BondMaterial mat;
	mat.C             = kNi;
	mat.grainBoundary = GrainBoundaryRule::Voigt;
	for (int t = 0; t < 20; ++t) {
		const Vec3   n  = Vec3(randomRot(g).vec()).normalized();
		const Quat   Qa = randomRot(g), Qb = randomRot(g);
		const double ra = 1e-3, rb = (t % 2 ? 0.4e-3 : 2.5e-3);
		const Vec3   xa(0.1, -0.2, 0.3), xb = xa + (ra + rb) * n;
		const BondState bs = formBond(mat, mat, xa, xb, ra, rb, Qa, Qb);
		const Mat3 Ta = globalModulusTensor(mat, Qa.toRotationMatrix(), n), Tb = globalModulusTensor(mat, Qb.toRotationMatrix(), n);
		const double fa = ra / (ra + rb);
		const Mat3   ref = (bs.area / (ra + rb)) * (fa * Ta + (1 - fa) * Tb);
		EXPECT_LT((bs.stiffness - ref).norm() / ref.norm(), 1e-13); // measured 1.4e-14
		// exchanging the particles gives the same bond; Voigt >= series (Loewner order)
		EXPECT_LT((formBond(mat, mat, xb, xa, rb, ra, Qb, Qa).stiffness - bs.stiffness).norm() / ref.norm(), 1e-13);
		EXPECT_GT(minEigenvalue(voigtCombination(Ta, Tb, fa) - seriesCombination(Ta, Tb, fa)), -1e-12 * Ta.norm());
	}
	// one orientation: the single-crystal tensor whatever the fractions
	const Mat3 T = globalModulusTensor(mat, randomRot(g).toRotationMatrix(), Vec3(0.6, 0, 0.8));
	EXPECT_LT((voigtCombination(T, T, 0.3) - T).norm() / T.norm(), 1e-15);
	EXPECT_THROW(voigtCombination(T, T, 1.0), std::invalid_argument);
	// the bond's response to a hydrostatic strain e (u = e L n, energy 1/2 e^2 L^2 n.K n),
	// averaged over random orientations of the two grains, is the single crystal's average
	// over the same bond directions (n.T n is linear in T); the series rule is below it.
	double single = 0, voigt = 0, series = 0;
	const int M = 20000;
	for (int t = 0; t < M; ++t) {
		const Vec3 n  = Vec3(randomRot(g).vec()).normalized();
		const Mat3 Ta = globalModulusTensor(mat, randomRot(g).toRotationMatrix(), n);
		const Mat3 Tb = globalModulusTensor(mat, randomRot(g).toRotationMatrix(), n);
		single += n.dot(Ta * n) / M;
		voigt += n.dot(voigtCombination(Ta, Tb, 0.5) * n) / M;
		series += n.dot(seriesCombination(Ta, Tb, 0.5) * n) / M;
	}
	// exact mean of m.Gamma(m) m over directions: (3 C11 + 2 C12 + 4 C44)/5
	const double exact = (3 * kNi.C11 + 2 * kNi.C12 + 4 * kNi.C44) / 5;
	EXPECT_NEAR(single / exact, 1, 5e-3); // sampling: std of n.T n / mean ~ 0.1, / sqrt(M)
	EXPECT_NEAR(voigt / exact, 1, 5e-3);
	EXPECT_LT(series / exact, 0.99); // harmonic mean: measurably softer
	// the rule is the material's; two materials must agree
	BondMaterial other = mat;
	other.grainBoundary = GrainBoundaryRule::Series;
	EXPECT_THROW(formBond(mat, other, Vec3::Zero(), Vec3::UnitX(), 0.5, 0.5, Quat::Identity(), Quat::Identity()), std::invalid_argument);
	EXPECT_THROW(parseGrainBoundaryRule("reuss"), std::invalid_argument);
}

TEST(GrainBoundary, StrengthFactorAppliesBetweenGrainsOnly)
{
	EXPECT_EQ(grainBoundaryStrengthFactor(0.0, 0.5, 0.7), 1.0);
	EXPECT_EQ(grainBoundaryStrengthFactor(1e-7, 0.5, 0.7), 1.0);
	EXPECT_DOUBLE_EQ(grainBoundaryStrengthFactor(0.3, 0.5, 0.7), 0.6);
}

TEST(GrainBoundary, HillAndDominantRules)
{
	std::mt19937 g(12);
	BondMaterial mat;
	mat.C = kNi;
	for (int t = 0; t < 20; ++t) {
		const Vec3   n  = Vec3(randomRot(g).vec()).normalized();
		const Mat3   Ta = globalModulusTensor(mat, randomRot(g).toRotationMatrix(), n);
		const Mat3   Tb = globalModulusTensor(mat, randomRot(g).toRotationMatrix(), n);
		const double fa = 0.3 + 0.4 * (t / 19.0);
		const Mat3   S = seriesCombination(Ta, Tb, fa), V = fa * Ta + (1 - fa) * Tb;
		const Mat3   H = grainBoundaryCombination(GrainBoundaryRule::Hill, Ta, Tb, fa);
		EXPECT_LT((H - 0.5 * (S + V)).norm() / V.norm(), 1e-15);
		// between the series and Voigt tensors in the Loewner order
		EXPECT_GT(minEigenvalue(V - H), -1e-12 * V.norm());
		EXPECT_GT(minEigenvalue(H - S), -1e-12 * V.norm());
		// swapping the particles (Ta <-> Tb, fa <-> 1 - fa) gives the same tensor
		EXPECT_LT((grainBoundaryCombination(GrainBoundaryRule::Hill, Tb, Ta, 1 - fa) - H).norm() / V.norm(), 1e-13);
		const Mat3 D = grainBoundaryCombination(GrainBoundaryRule::Dominant, Ta, Tb, fa);
		EXPECT_EQ(D, fa > 0.5 ? Ta : (fa < 0.5 ? Tb : V));
		EXPECT_EQ(grainBoundaryCombination(GrainBoundaryRule::Dominant, Tb, Ta, 1 - fa), D);
	}
	// a tie (equal radii) takes the Voigt mean, symmetric in the two particles
	const Vec3 n  = Vec3(0.36, 0.48, 0.8);
	const Mat3 Ta = globalModulusTensor(mat, randomRot(g).toRotationMatrix(), n), Tb = globalModulusTensor(mat, randomRot(g).toRotationMatrix(), n);
	EXPECT_LT((grainBoundaryCombination(GrainBoundaryRule::Dominant, Ta, Tb, 0.5) - 0.5 * (Ta + Tb)).norm() / Ta.norm(), 1e-15);
	EXPECT_EQ(parseGrainBoundaryRule("hill"), GrainBoundaryRule::Hill);
	EXPECT_EQ(parseGrainBoundaryRule("dominant"), GrainBoundaryRule::Dominant);
}
