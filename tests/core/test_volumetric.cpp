// Unit tests of the many-body volumetric term.
#include <crystal_bond/volumetric.hpp>

#include <gtest/gtest.h>
#include <algorithm>
#include <random>

using namespace crystal_bond;

namespace {
struct Site {
	std::vector<Vec3> l0, g;
};
Site randomSite(std::mt19937& gen, int n = 8)
{
	std::normal_distribution<double> N;
	Site                             s;
	for (int j = 0; j < n; ++j) s.l0.push_back(2e-3 * Vec3(N(gen), N(gen), N(gen)).normalized());
	EXPECT_TRUE(prepareVolumetricSite(s.l0, s.g));
	return s;
}
double energy(const Site& s, const std::vector<Vec3>& l, double coeff)
{
	std::vector<Vec3> f;
	return evaluateVolumetricSite(l, s.g, coeff, f).energy;
}
} // namespace

TEST(Volumetric, AffineDeformationGivesExactJacobian)
{
	std::mt19937 gen(1);
	Site         s = randomSite(gen);
	Mat3         F;
	F << 1.001, 0.0003, -0.0002, 0.0001, 0.998, 0.0004, 0.0, -0.0003, 1.0005;
	std::vector<Vec3> l;
	for (auto& v : s.l0) l.push_back(F * v);
	std::vector<Vec3> f;
	VolumetricResult  r = evaluateVolumetricSite(l, s.g, 1.0, f);
	EXPECT_NEAR(r.J, F.determinant(), 1e-14);
	EXPECT_NEAR(r.energy, 0.5 * std::pow(std::log(F.determinant()), 2), 1e-18);
}

TEST(Volumetric, RigidRotationCarriesNoEnergyNorForce)
{
	std::mt19937      gen(2);
	Site              s = randomSite(gen);
	Mat3              Rm = Eigen::AngleAxisd(2.0, Vec3(1, 2, 3).normalized()).toRotationMatrix();
	std::vector<Vec3> l;
	for (auto& v : s.l0) l.push_back(Rm * v);
	std::vector<Vec3> f;
	VolumetricResult  r = evaluateVolumetricSite(l, s.g, 1e9, f);
	EXPECT_NEAR(r.J, 1.0, 1e-14);
	for (auto& fj : f) EXPECT_LT(fj.norm(), 1e-3); // coeff 1e9 * ln J ~ 1e-15 relative
}

TEST(Volumetric, ForcesAreEnergyGradientAndConserveMomentum)
{
	std::mt19937      gen(3);
	Site              s = randomSite(gen, 10);
	std::normal_distribution<double> N;
	std::vector<Vec3> l;
	for (auto& v : s.l0) l.push_back(v + 2e-6 * Vec3(N(gen), N(gen), N(gen)));
	const double      c = 3e9 * 1e-8;
	std::vector<Vec3> f;
	evaluateVolumetricSite(l, s.g, c, f);
	Vec3 sumF = Vec3::Zero(), sumT = Vec3::Zero();
	for (size_t j = 0; j < l.size(); ++j) {
		for (int k = 0; k < 3; ++k) {
			const double      h  = 1e-10;
			std::vector<Vec3> lp = l, lm = l;
			lp[j](k) += h;
			lm[j](k) -= h;
			EXPECT_NEAR(f[j](k), -(energy(s, lp, c) - energy(s, lm, c)) / (2 * h), 1e-6 * f[j].norm());
		}
		sumF += f[j];
		sumT += l[j].cross(f[j]);
	}
	// the centre particle takes -sumF at l = 0, so the total torque is sum l_j x f_j
	double scale = 0;
	for (size_t j = 0; j < l.size(); ++j) scale += l[j].norm() * f[j].norm();
	EXPECT_LT(sumT.norm(), 1e-12 * scale);
}

TEST(Volumetric, CoplanarNeighboursAreRejected)
{
	std::vector<Vec3> l0{ Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(-1, 0, 0) }, g;
	EXPECT_FALSE(prepareVolumetricSite(l0, g));
	std::vector<Vec3> inverted{ Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1) }, l0b{ Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1) };
	ASSERT_TRUE(prepareVolumetricSite(l0b, g));
	std::vector<Vec3> f;
	EXPECT_THROW(evaluateVolumetricSite(inverted, g, 1.0, f), std::runtime_error);
}

TEST(Volumetric, FrequencyBoundIsAboveTrueMaximum)
{
	std::mt19937 gen(5);
	Site         s = randomSite(gen, 7);
	const size_t n = s.l0.size();
	const double coeff = 1e11 * 1e-8, m = 3e-5;
	// positions: centre at 0, neighbours at l0; numerical Hessian of the site energy
	const int dim = 3 * (int)(n + 1);
	Eigen::MatrixXd H(dim, dim);
	auto forces = [&](const Eigen::VectorXd& u) {
		std::vector<Vec3> l(n), f;
		for (size_t j = 0; j < n; ++j) l[j] = s.l0[j] + u.segment<3>(3 * (j + 1)) - u.segment<3>(0);
		evaluateVolumetricSite(l, s.g, coeff, f);
		Eigen::VectorXd F = Eigen::VectorXd::Zero(dim);
		for (size_t j = 0; j < n; ++j) {
			F.segment<3>(3 * (j + 1)) += f[j];
			F.segment<3>(0) -= f[j];
		}
		return F;
	};
	const double h = 1e-10;
	for (int c = 0; c < dim; ++c) {
		Eigen::VectorXd up = Eigen::VectorXd::Zero(dim), um = up;
		up(c) = h;
		um(c) = -h;
		H.col(c) = -(forces(up) - forces(um)) / (2 * h);
	}
	H = 0.5 * (H + H.transpose()) / m;
	const double trueMax = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues().maxCoeff();
	std::vector<double>  ism(n, 1 / std::sqrt(m)), rows(n, 0.0);
	std::vector<double*> rp;
	for (auto& r : rows) rp.push_back(&r);
	double rowC = 0;
	accumulateVolumetricFrequencyBound(s.g, coeff, 1 / std::sqrt(m), ism, rowC, rp);
	const double bound = std::max(rowC, *std::max_element(rows.begin(), rows.end()));
	EXPECT_GE(bound, trueMax * (1 - 1e-6));
	EXPECT_LT(bound, 20 * trueMax);
}
