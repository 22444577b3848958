// Unit tests of the Lanczos estimate of the largest eigenfrequency (crystal_bond/timestep.hpp):
// the Hessian-vector products against independent Hessians (the analytic linearisation of a
// bond at formation, finite differences of the volumetric forces), and the estimate against
// a dense eigen-solve of assembled FCC clusters (Zener 0.5 and 8, a volumetric term, a
// two-grain cluster), its safety over start vectors, and its cost.
#include <crystal_bond/timestep.hpp>

#include <gtest/gtest.h>
#include <cstdio>
#include <random>

using namespace crystal_bond;
using MatX = Eigen::MatrixXd;

namespace {
const double R = 1e-3, RHO = 8400;

Mat3 skew(const Vec3& a)
{
	Mat3 m;
	m << 0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0;
	return m;
}

BondMaterial cubic(double zener, double C11 = 221e9)
{
	BondMaterial m;
	m.C.C11 = C11;
	m.C.C44 = zener > 1 ? 120e9 : 40e9;
	m.C.C12 = C11 - 2 * m.C.C44 / zener;
	return m;
}

Quat randomQuat(std::mt19937& gen)
{
	std::normal_distribution<double> N;
	return Quat(N(gen), N(gen), N(gen), N(gen)).normalized();
}

// FCC block of cells^3 unit cells (nearest neighbours 2R apart, lattice turned by Q), every
// nearest-neighbour pair bonded at formation (the state the time step is computed in).
// grainOf(x) picks the orientation of each sphere: a two-grain cluster has grain-boundary bonds.
struct Cluster {
	std::vector<Vec3> x;
	std::vector<Quat> q;
	FrequencySystem   sys;
};

template <class GrainOf>
Cluster fccCluster(int cells, const BondMaterial& mat, const Quat& Q, GrainOf grainOf)
{
	Cluster      c;
	const double a0 = 2 * std::sqrt(2.0) * R;
	const Vec3   base[4] = { Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5) };
	for (int i = 0; i <= cells; ++i)
		for (int j = 0; j <= cells; ++j)
			for (int k = 0; k <= cells; ++k)
				for (const Vec3& b : base) {
					const Vec3 p = Vec3(i, j, k) + b;
					if ((p.array() <= cells + 1e-9).all()) c.x.push_back(Q * (a0 * p));
				}
	for (const Vec3& p : c.x) c.q.push_back(grainOf(p));
	const double m = RHO * 4.0 / 3.0 * M_PI * R * R * R, I = 0.4 * m * R * R;
	for (size_t i = 0; i < c.x.size(); ++i)
		for (int k = 0; k < 6; ++k) c.sys.invSqrtMass.push_back(1.0 / std::sqrt(k < 3 ? m : I));
	for (size_t a = 0; a < c.x.size(); ++a)
		for (size_t b = a + 1; b < c.x.size(); ++b)
			if ((c.x[b] - c.x[a]).norm() < 2.01 * R) {
				FrequencyBond fb;
				static_cast<BondState&>(fb) = formBond(mat, mat, c.x[a], c.x[b], R, R, c.q[a], c.q[b]);
				fb.a = a, fb.b = b, fb.branch = c.x[b] - c.x[a];
				c.sys.bonds.push_back(fb);
			}
	return c;
}
Cluster fccCluster(int cells, const BondMaterial& mat, const Quat& Q)
{
	return fccCluster(cells, mat, Q, [&](const Vec3&) { return Q; });
}

// The volumetric sites of a cluster (reference state: l = l0).
void addVolumetric(Cluster& c, double lambdaV)
{
	std::vector<std::vector<size_t>> nb(c.x.size());
	for (const FrequencyBond& b : c.sys.bonds) nb[b.a].push_back(b.b), nb[b.b].push_back(b.a);
	const double V = 4.0 / 3.0 * M_PI * R * R * R / 0.74;
	for (size_t i = 0; i < c.x.size(); ++i) {
		FrequencySite s;
		s.centre = i;
		s.nb     = nb[i];
		for (size_t j : nb[i]) s.l.push_back(c.x[j] - c.x[i]);
		if (!prepareVolumetricSite(s.l, s.g)) continue;
		s.coeff = lambdaV * V;
		c.sys.sites.push_back(s);
	}
}

// Independent Hessian at formation (zero force, so no geometric terms): the relative
// displacement of the material points d = -dx_a + [arm_a]x dth_a + dx_b - [arm_b]x dth_b and
// the relative rotation psi = dth_b - dth_a, H = B^T K B + C^T K_rot C per bond; the
// volumetric site's coeff g_j g_k^T with the centre as a neighbour of g = -sum g_j.
MatX analyticHessian(const FrequencySystem& sys)
{
	const size_t n = sys.invSqrtMass.size();
	MatX         H = MatX::Zero(n, n);
	for (const FrequencyBond& b : sys.bonds) {
		Eigen::Matrix<double, 3, 12> B, C;
		B << -Mat3::Identity(), skew(b.armA), Mat3::Identity(), -skew(b.armB);
		C << Mat3::Zero(), -Mat3::Identity(), Mat3::Zero(), Mat3::Identity();
		const Mat3 nn = b.normal0 * b.normal0.transpose();
		const Mat3 Kr = b.kTwist * nn + b.kBend * (Mat3::Identity() - nn);
		const Eigen::Matrix<double, 12, 12> h = B.transpose() * b.stiffness * B + C.transpose() * Kr * C;
		const size_t                          o[2] = { 6 * b.a, 6 * b.b };
		for (int i = 0; i < 2; ++i)
			for (int j = 0; j < 2; ++j) H.block<6, 6>(o[i], o[j]) += h.block<6, 6>(6 * i, 6 * j);
	}
	for (const FrequencySite& s : sys.sites) {
		std::vector<size_t> ids = s.nb;
		std::vector<Vec3>   g   = s.g;
		Vec3                G   = Vec3::Zero();
		for (const Vec3& v : g) G -= v;
		ids.push_back(s.centre);
		g.push_back(G);
		for (size_t j = 0; j < ids.size(); ++j)
			for (size_t k = 0; k < ids.size(); ++k) H.block<3, 3>(6 * ids[j], 6 * ids[k]) += s.coeff * g[j] * g[k].transpose();
	}
	return H;
}

MatX assembledByProducts(FrequencySystem sys)
{
	prepareBondBlocks(sys);
	const size_t        n = sys.invSqrtMass.size();
	MatX                H(n, n);
	std::vector<double> e(n, 0.0), col;
	for (size_t i = 0; i < n; ++i) {
		e[i] = 1;
		stiffnessProduct(sys, e, col);
		for (size_t j = 0; j < n; ++j) H(j, i) = col[j];
		e[i] = 0;
	}
	return H;
}

double denseOmega2(const FrequencySystem& sys, const MatX& H)
{
	const Eigen::VectorXd s  = Eigen::Map<const Eigen::VectorXd>(sys.invSqrtMass.data(), sys.invSqrtMass.size());
	const MatX            Hm = s.asDiagonal() * (0.5 * (H + H.transpose())) * s.asDiagonal();
	return Eigen::SelfAdjointEigenSolver<MatX>(Hm, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
}

double gershgorinOmega2(const FrequencySystem& sys)
{
	std::vector<double> rows(2 * sys.bodies(), 0.0);
	for (const FrequencyBond& b : sys.bonds)
		accumulateFrequencyBound(b, sys.invSqrtMass[6 * b.a], sys.invSqrtMass[6 * b.a + 3], sys.invSqrtMass[6 * b.b], sys.invSqrtMass[6 * b.b + 3],
		                         &rows[2 * b.a], &rows[2 * b.b]);
	for (const FrequencySite& s : sys.sites) {
		std::vector<double>  ism;
		std::vector<double*> rowNb;
		for (size_t j : s.nb) ism.push_back(sys.invSqrtMass[6 * j]), rowNb.push_back(&rows[2 * j]);
		accumulateVolumetricFrequencyBound(s.g, s.coeff, sys.invSqrtMass[6 * s.centre], ism, rows[2 * s.centre], rowNb);
	}
	return *std::max_element(rows.begin(), rows.end());
}
} // namespace

TEST(TimeStep, BondProductIsTheAnalyticHessianAtFormation)
{
	// one bond, then a 14-sphere cluster: the central-difference products of the law's forces
	// and torques equal the independent linearisation (translations and rotations)
	std::mt19937 gen(11);
	for (double A : { 0.5, 8.0 }) {
		Cluster    c   = fccCluster(1, cubic(A), randomQuat(gen));
		const MatX H   = assembledByProducts(c.sys);
		const MatX Hx  = analyticHessian(c.sys);
		const double e = (H - Hx).cwiseAbs().maxCoeff() / Hx.cwiseAbs().maxCoeff();
		std::printf("[ figures  ] Zener %.1f: |H_products - H_analytic|/|H| = %.2e\n", A, e);
		EXPECT_LT(e, 1e-8); // measured 2e-10 (round-off of the central difference)
	}
}

TEST(TimeStep, VolumetricProductIsTheDerivativeOfItsForces)
{
	// a deformed site (J != 1, so the geometric ln J term matters): K v against central
	// differences of evaluateVolumetricSite's forces, an independent path
	std::mt19937                     gen(5);
	std::normal_distribution<double> N;
	std::vector<Vec3>                l0, g, l, dl, kv, fp, fm;
	for (int j = 0; j < 9; ++j) l0.push_back(2e-3 * Vec3(N(gen), N(gen), N(gen)).normalized());
	ASSERT_TRUE(prepareVolumetricSite(l0, g));
	Mat3 F;
	F << 1.03, 0.01, -0.02, 0.0, 0.96, 0.01, 0.02, 0.0, 1.05;
	for (const Vec3& v : l0) l.push_back(F * v), dl.push_back(1e-3 * Vec3(N(gen), N(gen), N(gen)));
	const double coeff = 1e9;
	volumetricSiteHessianProduct(l, g, coeff, dl, kv);
	const double      h = 1e-4;
	std::vector<Vec3> lp, lm;
	for (size_t j = 0; j < l.size(); ++j) lp.push_back(l[j] + h * dl[j]), lm.push_back(l[j] - h * dl[j]);
	evaluateVolumetricSite(lp, g, coeff, fp);
	evaluateVolumetricSite(lm, g, coeff, fm);
	double err = 0, mag = 0;
	for (size_t j = 0; j < l.size(); ++j) {
		const Vec3 fd = -(fp[j] - fm[j]) / (2 * h);
		err           = std::max(err, (fd - kv[j]).norm());
		mag           = std::max(mag, kv[j].norm());
	}
	std::printf("[ figures  ] volumetric product vs force differences: %.2e relative\n", err / mag);
	EXPECT_LT(err / mag, 1e-7); // measured ~1e-9 (O(h^2) truncation)
	// and the geometric (ln J) term is really in it: without it the product is off by more
	// than the test's tolerance by orders of magnitude
	Mat3 Fc = Mat3::Zero(), dF = Mat3::Zero();
	for (size_t j = 0; j < l.size(); ++j) Fc += l[j] * g[j].transpose(), dF += dl[j] * g[j].transpose();
	const Mat3 FiT = Fc.inverse().transpose();
	const Mat3 dP0 = coeff * (Fc.inverse() * dF).trace() * FiT;
	double     off = 0;
	for (size_t j = 0; j < l.size(); ++j) off = std::max(off, (dP0 * g[j] - kv[j]).norm());
	EXPECT_GT(off / mag, 1e-3);
}

namespace {
struct Case {
	const char* name;
	double      omega2Dense, omega2Gershgorin;
	TimeStepEstimate est;
};
Case check(const char* name, Cluster c, bool analytic = true)
{
	const MatX H     = analytic ? analyticHessian(c.sys) : assembledByProducts(c.sys);
	Case       r{ name, denseOmega2(c.sys, H), gershgorinOmega2(c.sys), estimateCriticalTimeStep(c.sys) };
	std::printf("[ figures  ] %-22s dofs %4zu: theta/lambda_max - 1 = %+.2e, residual %.1e, %d products (k_min %d); "
	            "Gershgorin omega / omega_max = %.3f\n",
	            name, r.est.freeDofs, r.est.omega2 / r.omega2Dense - 1, r.est.residual, r.est.iterations, r.est.required,
	            std::sqrt(r.omega2Gershgorin / r.omega2Dense));
	return r;
}
} // namespace

TEST(TimeStep, LanczosMatchesDenseEigenSolve)
{
	std::mt19937 gen(21);
	const Quat   Q1 = randomQuat(gen), Q2 = randomQuat(gen);
	Cluster      vol = fccCluster(1, cubic(0.5), Q1);
	addVolumetric(vol, 100e9);
	ASSERT_GT(vol.sys.sites.size(), 10u);
	Cluster poly = fccCluster(2, cubic(8.0), Q1, [&](const Vec3& x) { return x.dot(Q1 * Vec3(1, 1, 0)) < 2.1 * R * std::sqrt(2.0) ? Q1 : Q2; });
	const Case cases[] = {
		check("Zener 0.5", fccCluster(1, cubic(0.5), Q1)),
		check("Zener 8", fccCluster(1, cubic(8.0), Q2)),
		check("Zener 0.5 + volumetric", vol),
		check("two grains, Zener 8", poly),
	};
	for (const Case& c : cases) {
		// theta is a Rayleigh quotient: below lambda_max up to round-off, and converged onto it
		EXPECT_LT(c.est.omega2, c.omega2Dense * (1 + 1e-9)) << c.name;
		EXPECT_NEAR(c.est.omega2 / c.omega2Dense, 1.0, 1e-8) << c.name; // measured < 1e-10
		EXPECT_LE(c.est.residual, LanczosOptions().tolerance) << c.name;
		EXPECT_NEAR(c.est.dt, 0.96 * 2 / std::sqrt(c.omega2Dense), 1e-8 * c.est.dt) << c.name;
		// Gershgorin is a rigorous bound above it (2.6-3.0x on these clusters)
		EXPECT_GT(c.omega2Gershgorin, c.omega2Dense) << c.name;
	}
	// the volumetric term raises omega_max (and the estimate sees it)
	EXPECT_GT(cases[2].omega2Dense, 1.01 * cases[0].omega2Dense);
	// the two-grain cluster has grain-boundary bonds
	int gb = 0;
	for (const auto& b : poly.sys.bonds) gb += (poly.q[b.a].coeffs() - poly.q[b.b].coeffs()).norm() > 1e-12;
	EXPECT_GT(gb, 10);
}

TEST(TimeStep, LoadedAndPartlyFixedSystems)
{
	// away from formation (a strained cluster, rotated bodies) the products are those of
	// the forces the law computes; the estimate is the top eigenvalue of that Hessian (dense,
	// assembled from the same products). Fixed bodies drop out of the space.
	std::mt19937                     gen(31);
	std::normal_distribution<double> N;
	Cluster                          c = fccCluster(1, cubic(8.0), randomQuat(gen));
	addVolumetric(c, 50e9);
	// a strain of 1e-3 (a metal at its yield point), the whole cluster turned by 0.7 rad and
	// each body by a further 1e-3 rad
	const Mat3 F = Mat3::Identity() + 1e-3 * Mat3::Random();
	const Quat P = rotationFromVector(Vec3(0.7, -0.2, 0.3));
	for (FrequencyBond& b : c.sys.bonds) {
		b.branch = P * (F * b.branch);
		b.Da     = rotationFromVector(1e-3 * Vec3(N(gen), N(gen), N(gen))) * P;
		b.Db     = rotationFromVector(1e-3 * Vec3(N(gen), N(gen), N(gen))) * P;
	}
	for (FrequencySite& s : c.sys.sites)
		for (Vec3& l : s.l) l = P * (F * l);
	for (int k = 0; k < 6; ++k) c.sys.invSqrtMass[k] = c.sys.invSqrtMass[6 * 5 + k] = 0; // bodies 0 and 5 fixed
	// the loaded blocks differ from the formation ones (geometric stiffness and the turn)
	FrequencySystem s0 = c.sys;
	prepareBondBlocks(s0);
	const MatX   H    = assembledByProducts(c.sys);
	const double dev  = (H - analyticHessian(c.sys)).cwiseAbs().maxCoeff() / H.cwiseAbs().maxCoeff();
	std::printf("[ figures  ] strained, turned cluster: |H - H_formation|/|H| = %.1e\n", dev);
	EXPECT_GT(dev, 1e-2);
	const Case r = check("strained, 2 fixed", c, false);
	EXPECT_EQ(r.est.freeDofs, 6u * (c.x.size() - 2));
	EXPECT_NEAR(r.est.omega2 / r.omega2Dense, 1.0, 1e-6);
}

TEST(TimeStep, SafeOverStartVectorsAndDeterministic)
{
	// The probability bound: stopped at exactly k_min products, theta >= (1 - eps) lambda_max
	// (eps = 1 - 0.96^2) for every one of 200 seeds on the hardest cluster here (Zener 8,
	// two grains). And the same seed gives the same bits.
	std::mt19937 gen(41);
	const Quat   Q1 = randomQuat(gen), Q2 = randomQuat(gen);
	Cluster poly = fccCluster(2, cubic(8.0), Q1, [&](const Vec3& x) { return x.dot(Q1 * Vec3(1, 1, 0)) < 2.1 * R * std::sqrt(2.0) ? Q1 : Q2; });
	const double   lam = denseOmega2(poly.sys, analyticHessian(poly.sys));
	LanczosOptions o;
	o.tolerance     = 1e-300; // run to the cap
	o.maxIterations = lanczosIterationsFor(static_cast<double>(poly.sys.freeDofs()), 1 - o.safetyFactor * o.safetyFactor, o.failureProbability);
	double worst = 1;
	for (std::uint64_t seed = 1; seed <= 200; ++seed) {
		o.seed = seed;
		worst  = std::min(worst, estimateCriticalTimeStep(poly.sys, o).omega2 / lam);
	}
	std::printf("[ figures  ] %d products (k_min), 200 seeds: worst theta/lambda_max = %.6f (bound: >= %.4f)\n", o.maxIterations, worst,
	            o.safetyFactor * o.safetyFactor);
	EXPECT_GT(worst, o.safetyFactor * o.safetyFactor);
	const TimeStepEstimate a = estimateCriticalTimeStep(poly.sys), b = estimateCriticalTimeStep(poly.sys);
	EXPECT_EQ(a.omega2, b.omega2);
	EXPECT_EQ(a.iterations, b.iterations);
	// the start vector is a function of (seed, global DOF index) only
	EXPECT_EQ(seededNormal(7, 123), seededNormal(7, 123));
	EXPECT_NE(seededNormal(7, 123), seededNormal(8, 123));
}

TEST(TimeStep, CostHardlyGrowsWithSize)
{
	// products to converge on clusters of 1 to 5 cells per side (84 to 3,996 DOFs), at the
	// default residual tolerance 1e-4 and at 1e-6: k_min grows as log sqrt(n), the products
	// stay tens (31-81 measured), and theta is accurate long before its residual is small
	std::mt19937 gen(51);
	const Quat   Q = randomQuat(gen);
	for (int cells = 1; cells <= 5; ++cells) {
		Cluster        c = fccCluster(cells, cubic(8.0), Q);
		LanczosOptions tight;
		tight.tolerance     = 1e-10;
		tight.maxIterations = 600;
		const double ref    = cells <= 2 ? denseOmega2(c.sys, analyticHessian(c.sys)) : estimateCriticalTimeStep(c.sys, tight).omega2;
		LanczosOptions strict;
		strict.tolerance          = 1e-6;
		const TimeStepEstimate e  = estimateCriticalTimeStep(c.sys);
		const TimeStepEstimate e6 = estimateCriticalTimeStep(c.sys, strict);
		std::printf("[ figures  ] %d cells, %4zu DOFs, %4zu bonds: k_min %d; default tolerance: %3d products, residual %.1e, theta/lambda - 1 = "
		            "%+.1e; tolerance 1e-6: %3d products, %+.1e\n",
		            cells, e.freeDofs, c.sys.bonds.size(), e.required, e.iterations, e.residual, e.omega2 / ref - 1, e6.iterations,
		            e6.omega2 / ref - 1);
		EXPECT_LE(e.residual, LanczosOptions().tolerance);
		EXPECT_NEAR(e.omega2 / ref, 1, 1e-4); // measured up to 2.5e-5 (4 cells): 1.3e-5 in dt
		EXPECT_LT(e.iterations, 100);          // measured 31-81
	}
	EXPECT_EQ(lanczosIterationsFor(84, 1 - 0.96 * 0.96, 1e-6), 31);
	EXPECT_EQ(lanczosIterationsFor(6e6, 1 - 0.96 * 0.96, 1e-6), 40);
}

TEST(TimeStep, BadOptionsAreErrors)
{
	LanczosOptions o;
	o.safetyFactor = 1.0;
	EXPECT_THROW(validate(o), std::invalid_argument);
	o.safetyFactor = 0.9;
	o.failureProbability = 0;
	EXPECT_THROW(validate(o), std::invalid_argument);
	o.failureProbability = 1e-6;
	o.maxIterations = 0;
	EXPECT_THROW(validate(o), std::invalid_argument);
	// an empty or fully fixed system has no frequency: an infinite step, not a NaN
	FrequencySystem sys;
	sys.invSqrtMass.assign(12, 0.0);
	const TimeStepEstimate e = estimateCriticalTimeStep(sys);
	EXPECT_TRUE(std::isinf(e.dt));
}

// The damping factor of the guard (docs/theory.md, 'Critical time step', Damping): the
// undamped limit times 1/sqrt(1 + damping); damping outside [0, 1) is refused with the reason.
TEST(TimeStep, DampedStepFactor)
{
	EXPECT_EQ(dampedStepFactor(0.0), 1.0);
	for (double d : { 0.2, 0.4, 0.8 }) EXPECT_NEAR(dampedStepFactor(d) * std::sqrt(1.0 + d), 1.0, 1e-15) << d;
	for (double d : { -0.1, 1.0, 2.0, std::nan("") }) {
		try {
			dampedStepFactor(d);
			ADD_FAILURE() << "no error for damping " << d;
		} catch (const std::invalid_argument& e) {
			EXPECT_NE(std::string(e.what()).find("[0, 1)"), std::string::npos) << e.what();
		}
	}
}
