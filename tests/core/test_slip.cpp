// Unit tests of crystallographic slip (issue 8): slip systems against the reference data,
// Schmid factors, and the return mapping (closest-point projection onto the Schmid
// polyhedron) against its optimality conditions and closed-form cases.
#include <crystal_bond/slip.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <regex>
#include <sstream>

using namespace crystal_bond;

namespace {
std::string referenceText()
{
	std::ifstream f(std::string(CRYSTAL_DEM_SOURCE_DIR) + "/data/reference.toml");
	std::stringstream s;
	s << f.rdbuf();
	return s.str();
}

// the table of a [section] (up to the next section header)
std::string section(const std::string& text, const std::string& name)
{
	const size_t b = text.find("\n[" + name + "]");
	if (b == std::string::npos) return "";
	const size_t e = text.find("\n[", b + 1);
	return text.substr(b, e == std::string::npos ? std::string::npos : e - b);
}

Mat6 cubicVoigt(double C11, double C12, double C44, const Mat3& Q = Mat3::Identity())
{
	// rotate the 4th-order tensor: C'_ijkl = Q_ia Q_jb Q_kc Q_ld C_abcd
	const CubicConstants c{ C11, C12, C44 };
	auto                 Cabcd = [&](int a, int b, int cc, int d) {
                if (a == b && cc == d) return a == cc ? c.C11 : c.C12;
                if ((a == cc && b == d) || (a == d && b == cc)) return c.C44;
                return 0.0;
	};
	const int idx[6][2] = { { 0, 0 }, { 1, 1 }, { 2, 2 }, { 1, 2 }, { 0, 2 }, { 0, 1 } };
	Mat6      V;
	for (int I = 0; I < 6; ++I)
		for (int J = 0; J < 6; ++J) {
			double v = 0;
			for (int a = 0; a < 3; ++a)
				for (int b = 0; b < 3; ++b)
					for (int cc = 0; cc < 3; ++cc)
						for (int d = 0; d < 3; ++d)
							v += Q(idx[I][0], a) * Q(idx[I][1], b) * Q(idx[J][0], cc) * Q(idx[J][1], d) * Cabcd(a, b, cc, d);
			V(I, J) = v;
		}
	return V;
}

Mat3 randomRotation(std::mt19937& g)
{
	std::normal_distribution<double> N;
	return Quat(N(g), N(g), N(g), N(g)).normalized().toRotationMatrix();
}

Vec6 uniaxial(const Vec3& axis, double s)
{
	const Vec3 a = axis.normalized();
	return stressToVoigt(s * a * a.transpose());
}

double maxTau(const SlipSet& set, const Vec6& sig)
{
	double t = 0;
	for (int j = 0; j < set.n; ++j) t = std::max(t, std::abs(set.p[j].dot(sig)));
	return t;
}

const double kTau0 = 100e6; // Pa
} // namespace

TEST(SlipSystems, SameListAsTheReferenceData)
{
	const std::string sec = section(referenceText(), "slip.fcc");
	ASSERT_FALSE(sec.empty()) << "data/reference.toml has no [slip.fcc]";
	std::regex  triple(R"(\[\s*\[\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*\]\s*,\s*\[\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*\]\s*\])");
	auto        it = std::sregex_iterator(sec.begin(), sec.end(), triple);
	const auto& sys = fccSlipSystems();
	int         k   = 0;
	for (; it != std::sregex_iterator(); ++it, ++k) {
		ASSERT_LT(k, kFccSystems);
		Vec3 m(std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3])), s(std::stod((*it)[4]), std::stod((*it)[5]), std::stod((*it)[6]));
		EXPECT_LT((m.normalized() - sys[k].normal).norm(), 1e-15) << "system " << k;
		EXPECT_LT((s.normalized() - sys[k].direction).norm(), 1e-15) << "system " << k;
	}
	EXPECT_EQ(k, kFccSystems);
	for (const auto& s : sys) EXPECT_LT(std::abs(s.normal.dot(s.direction)), 1e-15);
}

TEST(SlipSystems, SchmidFactorsAsInTheReferenceData)
{
	const std::string sec = section(referenceText(), "slip.schmid_factors");
	ASSERT_FALSE(sec.empty());
	for (const char* ax : { "001", "011", "111", "123" }) {
		std::smatch mm;
		ASSERT_TRUE(std::regex_search(sec, mm, std::regex(std::string("axis_") + ax + R"(\s*=\s*([0-9.]+))")));
		const Vec3 axis(ax[0] - '0', ax[1] - '0', ax[2] - '0');
		EXPECT_NEAR(maxSchmidFactor(axis), std::stod(mm[1]), 5e-5) << ax; // stored to 4 digits
	}
	// the issue's ratios: sigma_y[111]/sigma_y[001] = 1.50, [011] = [001], [123] lowest
	EXPECT_NEAR(maxSchmidFactor(Vec3(0, 0, 1)) / maxSchmidFactor(Vec3(1, 1, 1)), 1.5, 1e-12);
}

TEST(SlipReturn, YieldOnsetUnderUniaxialStressFollowsSchmid)
{
	// bisect the uniaxial trial stress at which the projection first becomes plastic
	const Eigen::LLT<Mat6> C(cubicVoigt(221e9, 145e9, 102e9));
	SlipSet                set;
	set.addFcc(Mat3::Identity());
	for (const Vec3& ax : { Vec3(0, 0, 1), Vec3(0, 1, 1), Vec3(1, 1, 1), Vec3(1, 2, 3) }) {
		double lo = 0, hi = 10 * kTau0;
		for (int k = 0; k < 80; ++k) {
			const double mid = 0.5 * (lo + hi);
			(projectSchmid(uniaxial(ax, mid), C, set, kTau0).elastic ? lo : hi) = mid;
		}
		EXPECT_NEAR(hi * maxSchmidFactor(ax) / kTau0, 1.0, 1e-12) << ax.transpose();
	}
}

TEST(SlipReturn, ProjectionSatisfiesItsOptimalityConditions)
{
	std::mt19937 g(11);
	std::normal_distribution<double> N;
	for (int t = 0; t < 300; ++t) {
		const Mat3 Q = randomRotation(g);
		const Mat6 Cv = cubicVoigt(221e9, 145e9, t % 3 == 0 ? 400e9 : 102e9, Q); // also Zener 10.5
		const Eigen::LLT<Mat6> C(Cv);
		SlipSet set;
		set.addFcc(Q);
		if (t % 4 == 1) set.addFcc(randomRotation(g)); // grain-boundary bond: two grains' systems
		Vec6 tr;
		for (int i = 0; i < 6; ++i) tr[i] = N(g);
		tr *= kTau0 * std::pow(10.0, (t % 5) - 1.0); // from inside to 1000x outside
		const SlipProjection r = projectSchmid(tr, C, set, kTau0);
		// feasible
		EXPECT_LE(maxTau(set, r.stress), kTau0 * (1 + 1e-11));
		if (r.elastic) {
			EXPECT_LE(maxTau(set, tr), kTau0);
			continue;
		}
		// on the boundary, and the relaxation is C : plastic strain from the critical systems
		EXPECT_NEAR(maxTau(set, r.stress) / kTau0, 1.0, 1e-11);
		Vec6 epsP = Vec6::Zero();
		for (int j = 0; j < set.n; ++j) {
			if (r.dGamma[j] == 0) continue;
			const double tau = set.p[j].dot(r.stress);
			EXPECT_NEAR(std::abs(tau) / kTau0, 1.0, 1e-11) << "a slipping system is not critical";
			EXPECT_GT(r.dGamma[j] * tau, 0) << "slip against its resolved shear";
			epsP += r.dGamma[j] * set.p[j];
		}
		EXPECT_LT((tr - r.stress - Cv * epsP).norm(), 1e-11 * (tr - r.stress).norm());
		// closest point in the energy norm: (tr - s) . C^-1 (z - s) <= 0 for feasible z
		const Vec6 w = C.solve(tr - r.stress);
		for (int k = 0; k < 20; ++k) {
			Vec6 z;
			for (int i = 0; i < 6; ++i) z[i] = N(g);
			z *= kTau0;
			const double mz = maxTau(set, z);
			if (mz > kTau0) z *= kTau0 / mz; // scale into the polyhedron (it is star-shaped about 0)
			EXPECT_LE(w.dot(z - r.stress), 1e-10 * w.norm() * (z - r.stress).norm());
		}
		// idempotent
		const SlipProjection r2 = projectSchmid(r.stress, C, set, kTau0 * (1 + 1e-10));
		EXPECT_TRUE(r2.elastic);
	}
}

TEST(SlipReturn, SingleSlipWithLinearHardeningMatchesClosedForm)
{
	// [123] is single slip: a trial just above yield activates one system only, and then
	// delta gamma = (|tau_trial| - tau0) / (p.C.p + h0) exactly.
	const Mat6             Cv = cubicVoigt(221e9, 145e9, 102e9);
	const Eigen::LLT<Mat6> C(Cv);
	SlipSet                set;
	set.addFcc(Mat3::Identity());
	Hardening h;
	h.law  = HardeningLaw::Linear;
	h.tau0 = kTau0;
	h.h0   = 2e9;
	const Vec3   ax(1, 2, 3);
	const double sy = kTau0 / maxSchmidFactor(ax);
	for (double over : { 1.001, 1.01, 1.03 }) {
		const Vec6           tr = uniaxial(ax, over * sy);
		const SlipProjection r  = slipReturn(tr, C, set, h, 0.0);
		ASSERT_FALSE(r.elastic);
		ASSERT_EQ(r.active, 1);
		int j = 0;
		while (r.dGamma[j] == 0) ++j;
		const double tauTr = set.p[j].dot(tr);
		const double dg    = (std::abs(tauTr) - kTau0) / (set.p[j].dot(Cv * set.p[j]) + h.h0);
		EXPECT_NEAR(std::abs(r.dGamma[j]) / dg, 1.0, 1e-10);
		EXPECT_NEAR(r.tauC / (kTau0 + h.h0 * dg), 1.0, 1e-12);
		EXPECT_NEAR(maxTau(set, r.stress) / r.tauC, 1.0, 1e-11);
	}
}

TEST(SlipReturn, ImplicitHardeningEndsOnTheHardenedSurfaceForAnyStepSize)
{
	std::mt19937 g(12);
	std::normal_distribution<double> N;
	const Eigen::LLT<Mat6> C(cubicVoigt(221e9, 145e9, 102e9));
	SlipSet set;
	set.addFcc(Mat3::Identity());
	for (HardeningLaw law : { HardeningLaw::Linear, HardeningLaw::Voce }) {
		Hardening h;
		h.law = law, h.tau0 = kTau0, h.h0 = 5e9, h.tauSat = 3 * kTau0;
		for (int t = 0; t < 60; ++t) {
			Vec6 tr;
			for (int i = 0; i < 6; ++i) tr[i] = N(g);
			tr *= kTau0 * std::pow(10.0, t % 4); // up to ~1000x the yield stress in one step
			const double G0 = 0.01 * (t % 7);
			const SlipProjection r = slipReturn(tr, C, set, h, G0);
			ASSERT_TRUE(r.stress.allFinite());
			if (r.elastic) continue;
			EXPECT_NEAR(r.tauC / h.tauC(G0 + r.dGammaSum), 1.0, 1e-11);
			EXPECT_NEAR(maxTau(set, r.stress) / r.tauC, 1.0, 1e-10);
			if (law == HardeningLaw::Voce) EXPECT_LE(r.tauC, h.tauSat * (1 + 1e-12));
		}
	}
	// a huge step saturates Voce hardening
	Hardening v;
	v.law = HardeningLaw::Voce, v.tau0 = kTau0, v.h0 = 5e9, v.tauSat = 3 * kTau0;
	const SlipProjection r = slipReturn(uniaxial(Vec3(0, 0, 1), 1e5 * kTau0), C, set, v, 0.0);
	EXPECT_NEAR(r.tauC / v.tauSat, 1.0, 1e-6);
}

TEST(SlipReturn, NearZeroStrengthAndHardAnisotropyStayFinite)
{
	std::mt19937 g(13);
	std::normal_distribution<double> N;
	const Eigen::LLT<Mat6> C(cubicVoigt(221e9, 200e9, 84e9)); // Zener 8
	SlipSet set;
	set.addFcc(randomRotation(g));
	for (int t = 0; t < 50; ++t) {
		Vec6 tr;
		for (int i = 0; i < 6; ++i) tr[i] = N(g) * 1e9;
		const double         tc = 1e3; // 1 kPa against trial stresses of GPa: a factor 1e6
		const SlipProjection r  = projectSchmid(tr, C, set, tc);
		ASSERT_TRUE(r.stress.allFinite());
		// feasible up to round-off of the trial: measured excess <= 6e-14 of its size at this
		// strength ratio (1e-15 at tc = 1 MPa)
		EXPECT_LE(maxTau(set, r.stress), tc + 3e-13 * tr.norm());
		// the 12 systems span the deviatoric space: only the mean stress survives
		const Mat3 s = voigtToStress(r.stress), tr3 = voigtToStress(tr);
		EXPECT_NEAR(s.trace() / tr3.trace(), 1.0, 1e-9);
		EXPECT_LT((s - s.trace() / 3 * Mat3::Identity()).norm(), 1e-5 * tr3.norm()); // deviator <= ~tc
	}
}

TEST(SlipReturn, BadHardeningInputIsRefused)
{
	Hardening h;
	h.law = HardeningLaw::Linear, h.tau0 = kTau0, h.h0 = 1e9;
	EXPECT_NO_THROW(validate(h));
	for (double bad : { 0.0, -1.0, std::nan("") }) {
		Hardening b = h;
		b.tau0      = bad;
		EXPECT_THROW(validate(b), std::invalid_argument);
	}
	Hardening b = h;
	b.h0        = -1;
	EXPECT_THROW(validate(b), std::invalid_argument);
	b        = h;
	b.law    = HardeningLaw::Voce;
	b.tauSat = 0.5 * kTau0; // tauSat < tau0
	EXPECT_THROW(validate(b), std::invalid_argument);
	EXPECT_THROW(parseHardeningLaw("power"), std::invalid_argument);
	EXPECT_EQ(parseHardeningLaw("voce"), HardeningLaw::Voce);
}

// The fast path of the projection (guessed active set, slip.hpp projectGuessed) must give the
// full active-set solver's stress and plastic strain whenever it accepts, and accept the
// common cases: single slip and the symmetric multiple slip of uniaxial <001> and <111>
// loading (measured acceptance printed; the speed-up is in docs/performance.md).
TEST(SlipReturn, GuessedActiveSetAgreesWithTheFullSolver)
{
	std::mt19937                     g(5);
	std::normal_distribution<double> N;
	int                              accepted = 0, tried = 0, uniAccepted = 0, uniTried = 0;
	for (int t = 0; t < 600; ++t) {
		const Mat3             Q  = randomRotation(g);
		const Mat6             Cv = cubicVoigt(221e9, 145e9, t % 3 == 0 ? 400e9 : 102e9, Q);
		const Eigen::LLT<Mat6> C(Cv);
		SlipSet                set;
		set.addFcc(Q);
		if (t % 4 == 1) set.addFcc(randomRotation(g));
		Vec6       tr;
		const bool uni = t % 2 == 0;
		if (uni) { // uniaxial along <001>, <111>, <123> of the first grain, 1-3x past yield
			const Vec3 ax[3] = { Vec3(0, 0, 1), Vec3(1, 1, 1), Vec3(1, 2, 3) };
			tr = uniaxial(Q * ax[(t / 2) % 3], kTau0 / maxSchmidFactor(ax[(t / 2) % 3]) * (1.01 + 2.0 * (t % 7) / 6.0));
		} else {
			for (int i = 0; i < 6; ++i) tr[i] = N(g);
			tr *= kTau0 * std::pow(10.0, (t % 5) - 1.0);
		}
		const Mat6 L = C.matrixL();
		std::array<Vec6, SlipSet::kMax> a;
		for (int j = 0; j < set.n; ++j) a[j] = L.transpose() * set.p[j];
		const Vec6 yTr = L.triangularView<Eigen::Lower>().solve(tr);
		if (maxTau(set, tr) <= kTau0) continue;
		++tried, uniTried += uni;
		Vec6                              yF, yG;
		std::array<double, SlipSet::kMax> lF{}, lG{};
		int                               nF = 0, nG = 0, it = 0;
		detail::projectPolytope(yTr, a, set.n, kTau0, yF, lF, nF, it);
		if (!detail::projectGuessed(yTr, a, set.n, kTau0, yG, lG, nG)) {
			// measured: only <123> at 2.7x and 3x past yield, which ends on 3-4 systems
			if (uni) EXPECT_TRUE((t / 2) % 3 == 2 && t % 7 >= 5) << "rejected: axis " << (t / 2) % 3 << ", factor " << 1.01 + 2.0 * (t % 7) / 6.0;
			continue;
		}
		++accepted, uniAccepted += uni;
		EXPECT_LT((yG - yF).norm(), 1e-11 * yTr.norm()) << "trial " << t;
		Vec6 eF = Vec6::Zero(), eG = Vec6::Zero();
		for (int j = 0; j < set.n; ++j) eF += lF[j] * set.p[j], eG += lG[j] * set.p[j];
		EXPECT_LT((eG - eF).norm(), 1e-10 * eF.norm()) << "plastic strain differs, trial " << t;
	}
	std::printf("guessed active set accepted: uniaxial %d / %d, random %d / %d\n", uniAccepted, uniTried, accepted - uniAccepted, tried - uniTried);
	EXPECT_GE(uniAccepted, 270); // measured 272 of 300
	EXPECT_GT(accepted - uniAccepted, 30); // random trials: measured 39 of 232, 45 since the 24-system (grain-boundary) guesses get 12 corrections (2026-12-15)
}

// The frame-free screen never calls a stress elastic that some system of some grain would
// slip under, and it is sharp: over orientations, the largest resolved shear reaches it.
TEST(SlipReturn, DeviatorScreenIsARigorousBound)
{
	std::mt19937                     g(9);
	std::normal_distribution<double> N;
	double                           sharpest = 0;
	for (int t = 0; t < 2000; ++t) {
		Mat3 s;
		for (int i = 0; i < 3; ++i)
			for (int j = 0; j <= i; ++j) s(i, j) = s(j, i) = N(g) * kTau0;
		SlipSet set;
		set.addFcc(randomRotation(g));
		const double tmax = maxTau(set, stressToVoigt(s));
		if (belowAnySchmidLimit(s, kTau0)) EXPECT_LE(tmax, kTau0);
		const Mat3 d = s - s.trace() / 3 * Mat3::Identity();
		sharpest     = std::max(sharpest, tmax / (d.norm() / std::sqrt(2.0)));
		EXPECT_LE(tmax, d.norm() / std::sqrt(2.0) * (1 + 1e-14));
	}
	EXPECT_GT(sharpest, 0.9);
}

// The prepared basis of one-grain bonds (slip.hpp SlipBasis: crystal-frame systems, moduli
// factorised once, face operators of each active set cached) must give the projection of the
// uncached path and of the full Lawson-Hanson solver, also on the second visit of a set (from
// the cache). (How often a slipping crystal meets a new set, which is what makes the cache
// pay, is a benchmark figure: docs/performance.md.)
TEST(SlipReturn, CachedFaceOperatorsGiveTheFullSolversProjection)
{
	std::mt19937                     g(21);
	std::normal_distribution<double> N;
	for (double C44 : { 102e9, 400e9 }) {
		const Mat6             Cv = cubicVoigt(221e9, 145e9, C44);
		const Eigen::LLT<Mat6> C(Cv);
		SlipSet                set;
		set.addFcc(Mat3::Identity());
		SlipBasis basis(set, Cv);
		double    dFull = 0, dUncached = 0;
		int       plastic = 0;
		for (int t = 0; t < 400; ++t) {
			Vec6 tr;
			if (t % 2 == 0) { // uniaxial, near a high-symmetry axis or anywhere, 1-3x past yield
				const Vec3 ax[4] = { Vec3(0, 0, 1), Vec3(1, 1, 1), Vec3(1, 2, 3), Vec3(N(g), N(g), N(g)) };
				const Vec3 d     = ax[(t / 2) % 4].normalized();
				tr = uniaxial(d, kTau0 / maxSchmidFactor(d) * (1.01 + 2.0 * (t % 7) / 6.0));
			} else {
				for (int i = 0; i < 6; ++i) tr[i] = N(g);
				tr *= kTau0 * std::pow(10.0, (t % 5) - 1.0);
			}
			const SlipProjection r1 = projectSchmid(tr, basis, kTau0);
			const SlipProjection r2 = projectSchmid(tr, basis, kTau0); // from the cache
			const SlipProjection ru = projectSchmid(tr, C, set, kTau0);
			ASSERT_EQ(r1.elastic, ru.elastic);
			for (int i = 0; i < 6; ++i) ASSERT_EQ(r1.stress[i], r2.stress[i]) << "a cached operator gave other bits";
			if (r1.elastic) continue;
			++plastic;
			// the full solver's stress (KKT point of the whole problem)
			const Mat6                        L   = C.matrixL();
			const Vec6                        yTr = L.triangularView<Eigen::Lower>().solve(tr);
			Vec6                              yF;
			std::array<double, SlipSet::kMax> lF{};
			int                               nF = 0, it = 0;
			detail::projectPolytope(yTr, basis.a, set.n, kTau0, yF, lF, nF, it);
			const double scale = (tr - L * yF).norm();
			dFull     = std::max(dFull, (r1.stress - L * yF).norm() / scale);
			dUncached = std::max(dUncached, (r1.stress - ru.stress).norm() / scale);
			Vec6 e1 = Vec6::Zero(), eF = Vec6::Zero();
			for (int j = 0; j < set.n; ++j) e1 += r1.dGamma[j] * set.p[j], eF += lF[j] * set.p[j];
			EXPECT_LT((e1 - eF).norm(), 1e-10 * eF.norm()) << "plastic strain differs, trial " << t;
		}
		std::printf("C44 %.0f GPa: %d plastic trials, %zu cached face sets; stress vs full solver %.2e, vs uncached %.2e (of the relaxation)\n",
		            C44 / 1e9, plastic, basis.ops.size(), dFull, dUncached);
		// measured 2026-12-15: 4.5e-14 against the full solver, 4.4e-14 against the uncached
		// path (of the relaxation |trial - stress|), for C44 102 and 400 GPa; 241 and 398 sets
		// cached for these 400 trials (random stresses up to 1000x the strength visit many)
		EXPECT_GT(plastic, 300);
		EXPECT_LT(dFull, 1e-12);
		EXPECT_LT(dUncached, 1e-12);
		EXPECT_LE(basis.ops.size(), detail::FaceOperators::kMaxEntries);
	}
}

// The warm start of the guessed active set (slip.hpp detail::guessActiveSet, LIGGGHTS
// slip_warm_start): a bond whose stress moves a little from step to step starts its projection
// at the set its last step was accepted on. Accepted only by the full Kuhn-Tucker check, so the
// result must be the full solver's projection whatever the warm set (the bond's last one, or a
// wrong one), for the stress-space basis of one-grain bonds (12 systems, cached operators) and
// the y-space faces of grain-boundary bonds (24 systems, factorised per set); and a warm set
// equal to the set the cold start ends on gives the cold start's bits. Measured and printed:
// the face solves per projection with and without the warm start (what it saves).
namespace {
// counts BasisFaces' solves (each a set look-up, m x m and (n - m) x m multiply-adds)
struct CountingFaces : detail::BasisFaces {
	int solves = 0;
	void solve(const int* idx, int m, const double* sgn, double* v)
	{
		++solves;
		detail::BasisFaces::solve(idx, m, sgn, v);
	}
};
} // namespace

TEST(SlipReturn, WarmStartGivesTheFullSolversProjection)
{
	std::mt19937                     g(33);
	std::normal_distribution<double> N;
	std::uniform_int_distribution<int> bit(0, 11);
	const Mat6       Cv = cubicVoigt(221e9, 145e9, 102e9);
	SlipSet          set;
	set.addFcc(Mat3::Identity());
	SlipBasis        basis(set, Cv);
	const Mat6       L = basis.L;
	double           dWarm = 0, dWrong = 0, dCold = 0;
	long             coldSolves = 0, warmSolves = 0, same = 0, steps = 0;
	for (int bond = 0; bond < 300; ++bond) {
		// a bond's stress path: near <001>, <111>, <123> or a random axis, 1.001-1.3x past yield,
		// moving by 1e-4 of itself per step (a slipping crystal's stress on its plateau)
		const Vec3 ax[4] = { Vec3(0, 0, 1), Vec3(1, 1, 1), Vec3(1, 2, 3), Vec3(N(g), N(g), N(g)) };
		const Vec3 d     = (ax[bond % 4] + 0.02 * Vec3(N(g), N(g), N(g))).normalized();
		Vec6       s     = uniaxial(d, kTau0 / maxSchmidFactor(d) * (1.001 + 0.3 * (bond % 5) / 4.0));
		uint64_t   last  = 0;
		for (int step = 0; step < 20; ++step) {
			for (int i = 0; i < 6; ++i) s[i] += 1e-4 * kTau0 * N(g);
			BasisTrial tr;
			resolveTrial(basis, s, tr);
			if (tr.tmax <= kTau0) continue;
			++steps;
			CountingFaces  fc{ { basis, tr.tau, kTau0 } }, fw{ { basis, tr.tau, kTau0 } };
			detail::GuessedSet gc, gw;
			const bool okC = detail::guessActiveSet(fc, tr.tau, set.n, kTau0, 0, gc);
			const bool okW = detail::guessActiveSet(fw, tr.tau, set.n, kTau0, last, gw);
			coldSolves += fc.solves, warmSolves += fw.solves;
			const SlipProjection rc = detail::projectBasis(tr, basis, kTau0, true, 0);
			const SlipProjection rw = detail::projectBasis(tr, basis, kTau0, true, last);
			ASSERT_EQ(okC, rc.set != 0);
			ASSERT_EQ(okW, rw.set != 0);
			const Vec6                        yTr = L.triangularView<Eigen::Lower>().solve(s);
			Vec6                              yF;
			std::array<double, SlipSet::kMax> lF{};
			int                               nF = 0, it = 0;
			detail::projectPolytope(yTr, basis.a, set.n, kTau0, yF, lF, nF, it);
			// of the trial stress (the relaxation itself is only 1e-3 of it at 1.001x past yield)
			const double scale = s.norm();
			dWarm              = std::max(dWarm, (rw.stress - L * yF).norm() / scale);
			dCold              = std::max(dCold, (rc.stress - L * yF).norm() / scale);
			if (last && rw.set == last && rc.set == last) { // both ended on the bond's last set: the same bits
				++same;
				for (int i = 0; i < 6; ++i) ASSERT_EQ(rw.stress[i], rc.stress[i]);
			}
			// a wrong warm set (random systems and signs) changes nothing but the cost
			uint64_t wrong = 0;
			for (int k = 0; k < 3; ++k) wrong |= (uint64_t(1) << bit(g)) | (uint64_t(N(g) < 0) << (SlipSet::kMax + bit(g)));
			const SlipProjection rx = detail::projectBasis(tr, basis, kTau0, true, wrong);
			dWrong = std::max(dWrong, (rx.stress - L * yF).norm() / scale);
			last   = rw.set;
		}
	}
	std::printf("warm start: %ld plastic steps, face solves per projection %.2f cold, %.2f warm; %ld ended on the bond's last set both ways; "
	            "stress vs full solver %.2e (warm), %.2e (wrong warm set), %.2e (cold), of the trial stress\n",
	            steps, double(coldSolves) / steps, double(warmSolves) / steps, same, dWarm, dWrong, dCold);
	// measured 2026-12-15: 6000 steps, 1.19 / 1.01 solves, 5672 on the last set, 6.3e-16 for all three
	EXPECT_GT(steps, 4000);
	EXPECT_LT(dWarm, 1e-13);
	EXPECT_LT(dWrong, 1e-13);
	EXPECT_LT(warmSolves, coldSolves); // it saves solves (measured figure printed above)

	// grain-boundary bonds: the 24 systems of two grains in y-space (projectGuessed, the same
	// algorithm on YFaces), warm-started on the last set
	double dGb = 0;
	int    gbSteps = 0, gbWarm = 0;
	for (int bond = 0; bond < 60; ++bond) {
		const Mat3             Qa = randomRotation(g), Qb = randomRotation(g);
		SlipSet                gb;
		gb.addFcc(Qa);
		gb.addFcc(Qb);
		const Eigen::LLT<Mat6> C(0.5 * (cubicVoigt(221e9, 145e9, 102e9, Qa) + cubicVoigt(221e9, 145e9, 102e9, Qb)));
		const Mat6             Lg = C.matrixL();
		std::array<Vec6, SlipSet::kMax> a;
		for (int j = 0; j < gb.n; ++j) a[j] = Lg.transpose() * gb.p[j];
		const Vec3 d = Vec3(N(g), N(g), N(g)).normalized();
		Vec6       s = uniaxial(d, 1.2 * kTau0 / 0.4);
		uint64_t   last = 0;
		for (int step = 0; step < 10; ++step) {
			for (int i = 0; i < 6; ++i) s[i] += 1e-4 * kTau0 * N(g);
			if (maxTau(gb, s) <= kTau0) continue;
			const Vec6                        yTr = Lg.triangularView<Eigen::Lower>().solve(s);
			Vec6                              yF, yW;
			std::array<double, SlipSet::kMax> lF{}, lW{};
			int                               nF = 0, it = 0, nW = 0;
			uint64_t                          key = 0;
			detail::projectPolytope(yTr, a, gb.n, kTau0, yF, lF, nF, it);
			++gbSteps;
			if (detail::projectGuessed(yTr, a, gb.n, kTau0, yW, lW, nW, last, &key)) {
				gbWarm += last != 0;
				dGb = std::max(dGb, (yW - yF).norm() / (yTr - yF).norm());
				EXPECT_LT(key, uint64_t(1) << 48);
			}
			last = key;
		}
	}
	std::printf("grain-boundary bonds: %d plastic steps, %d warm-started; y vs full solver %.2e of the relaxation\n", gbSteps, gbWarm, dGb);
	EXPECT_GT(gbWarm, 100);
	EXPECT_LT(dGb, 1e-11);
}
