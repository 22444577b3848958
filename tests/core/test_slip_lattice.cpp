// The whole slip chain on a crystal, without an engine: a periodic FCC lattice of imposed
// bonds (every atom has the same 12 <110> bonds, so the lattice deforms affinely) pulled in
// uniaxial tension along a crystal axis, lateral stresses held at zero. Each increment:
// bond forces K (d - d_p) -> Love-Weber stress of an atom -> return mapping per bond ->
// plastic displacements. Measured against Schmid's law and the hardening law.
#include <crystal_bond/bond.hpp>
#include <crystal_bond/bond_slip.hpp>
#include <crystal_bond/state.hpp>

#include <gtest/gtest.h>

#include <random>

using namespace crystal_bond;

namespace {
struct Lattice {
	std::vector<BondState>     bonds;
	std::vector<SlipBondState> slip;
	std::vector<Vec3>          l0;
	double                     Vatom = 0;
	SlipSet                    set;
	Hardening                  hard;
	Eigen::LLT<Mat6>           C; // local moduli for the return mapping

	Lattice(const Quat& Q, const Hardening& h) : hard(h)
	{
		const double R = 1e-3, a0 = 2 * std::sqrt(2.0) * R;
		Vatom          = a0 * a0 * a0 / 4;
		BondMaterial mat;
		mat.C = { 221e9, 145e9, 102e9 };
		for (int i = 0; i < 3; ++i)
			for (int j = i + 1; j < 3; ++j)
				for (int si = -1; si <= 1; si += 2)
					for (int sj = -1; sj <= 1; sj += 2) {
						Vec3 v = Vec3::Zero();
						v[i] = si * a0 / 2, v[j] = sj * a0 / 2;
						const Vec3 l = Q * v;
						bonds.push_back(formBond(mat, mat, Vec3::Zero(), l, R, R, Q, Q));
						l0.push_back(l);
					}
		slip.assign(bonds.size(), SlipBondState());
		set.addFcc(Q.toRotationMatrix());
		// the lattice's own moduli: the stress of unit strains with no slip (exact here)
		Mat6 Cl;
		for (int k = 0; k < 6; ++k) {
			Vec6 e = Vec6::Zero();
			e[k]   = 1e-6;
			Cl.col(k) = stress(voigtToStrain(e)) / 1e-6;
		}
		C.compute(0.5 * (Cl + Cl.transpose()));
	}

	// Love-Weber stress of an atom (Voigt) at affine strain eps (no rotation: d = eps l0)
	Vec6 stress(const Mat3& eps) const
	{
		Mat3 s = Mat3::Zero();
		for (size_t b = 0; b < bonds.size(); ++b) {
			const Vec3 fB = -(bonds[b].stiffness * (eps * l0[b] - slip[b].plasticDisp));
			s += 0.5 * bondDipole(fB, l0[b]) / Vatom;
		}
		return stressToVoigt(s);
	}
};

// uniaxial stress along global z: returns (engineering strain, axial stress) points
std::vector<std::pair<double, double>> pull(Lattice& L, double strainMax, int n)
{
	std::vector<std::pair<double, double>> curve;
	Vec6         e = Vec6::Zero(); // engineering strain (Voigt)
	const int    o[5] = { 0, 1, 3, 4, 5 };
	Eigen::Matrix<double, 5, 5> Coo;
	const Mat6& Cl = L.C.reconstructedMatrix();
	for (int i = 0; i < 5; ++i)
		for (int j = 0; j < 5; ++j) Coo(i, j) = Cl(o[i], o[j]);
	const auto solver = Coo.ldlt();
	for (int k = 1; k <= n; ++k) {
		e[2] = strainMax * k / n;
		// equilibrium of the increment, as the dynamic steps of a DEM run would find it:
		// lateral strains for zero lateral stress (linear with d_p fixed), then slip, again
		Vec6 s;
		for (int it = 0; it < 20; ++it) {
			s = L.stress(voigtToStrain(e));
			Eigen::Matrix<double, 5, 1> r;
			for (int i = 0; i < 5; ++i) r[i] = s[o[i]];
			const Eigen::Matrix<double, 5, 1> de = solver.solve(r);
			for (int i = 0; i < 5; ++i) e[o[i]] -= de[i];
			s = L.stress(voigtToStrain(e));
			bool slipped = false;
			for (size_t b = 0; b < L.bonds.size(); ++b) slipped |= !slipStep(L.slip[b], s, L.C, L.set, L.hard, L.l0[b]).elastic;
			if (!slipped) break;
		}
		s = L.stress(voigtToStrain(e));
		curve.push_back({ e[2], s[2] });
	}
	return curve;
}

Quat axisToZ(const Vec3& crystalAxis) { return Quat::FromTwoVectors(crystalAxis.normalized(), Vec3::UnitZ()); }
} // namespace

TEST(SlipLattice, RotatedCubicVoigtEqualsTheTensorRotation)
{
	const Quat Q(0.3, -0.5, 0.2, 0.7);
	const Mat3 R = Q.normalized().toRotationMatrix();
	const CubicConstants c{ 221e9, 145e9, 102e9 };
	const Mat6 V = rotatedCubicVoigt(c, R);
	// sigma' = R sigma R^T for eps' = R eps R^T: check on random strains
	for (int k = 0; k < 6; ++k) {
		Vec6 e = Vec6::Zero();
		e[k]   = 1;
		const Mat3 eps = voigtToStrain(e);
		const Mat3 sig = voigtToStress(voigt(c) * strainToVoigt(eps));
		const Vec6 lhs = V * strainToVoigt(R * eps * R.transpose());
		EXPECT_LT((lhs - stressToVoigt(R * sig * R.transpose())).norm(), 1e-12 * sig.norm());
	}
}

TEST(SlipLattice, PlateauStressesFollowSchmidFactors)
{
	Hardening h;
	h.law  = HardeningLaw::Perfect;
	h.tau0 = 100e6;
	std::map<std::string, double> plateau;
	for (const char* ax : { "001", "011", "111", "123" }) {
		const Vec3 a(ax[0] - '0', ax[1] - '0', ax[2] - '0');
		Lattice    L(axisToZ(a), h);
		const auto c = pull(L, 0.01, 400); // yield near 0.2 %: 80 increments to yield
		plateau[ax]  = c.back().second;
		// the plateau is tau0 / Schmid factor (measured within 4e-8: the lateral stress left
		// by the 20 equilibrium iterations of an increment)
		EXPECT_NEAR(plateau[ax] * maxSchmidFactor(a) / h.tau0, 1.0, 3e-7) << ax;
		// and flat over the last quarter of the curve
		EXPECT_NEAR(c[3 * c.size() / 4].second / c.back().second, 1.0, 3e-7) << ax;
	}
	EXPECT_NEAR(plateau["111"] / plateau["001"], 1.50, 5e-7);
	EXPECT_NEAR(plateau["011"] / plateau["001"], 1.00, 5e-7);
	EXPECT_NEAR(plateau["123"] / plateau["001"], 0.875, 5e-7);
	// an isotropic (Coulomb-type) criterion would give about 1 for 111/001: this does not
	EXPECT_GT(plateau["111"] / plateau["001"], 1.4);
}

TEST(SlipLattice, LinearHardeningSlopeIsH0OverSchmidFactorSquared)
{
	// sigma = tau_c / m and eps_p = m Gamma along the axis, so d sigma / d eps_p = h0 / m^2,
	// whether one system slips ([123]) or eight ([001])
	Hardening h;
	h.law  = HardeningLaw::Linear;
	h.tau0 = 100e6;
	h.h0   = 1e9;
	for (const char* ax : { "001", "123" }) {
		const Vec3   a(ax[0] - '0', ax[1] - '0', ax[2] - '0');
		const double m = maxSchmidFactor(a);
		Lattice      L(axisToZ(a), h);
		const auto   c = pull(L, 0.02, 800);
		// plastic strain = total - elastic; elastic modulus from the first point
		const double E  = c.front().second / c.front().first;
		auto         ep = [&](size_t i) { return c[i].first - c[i].second / E; };
		const size_t i1 = c.size() / 2, i2 = c.size() - 1;
		const double slope = (c[i2].second - c[i1].second) / (ep(i2) - ep(i1));
		EXPECT_NEAR(slope / (h.h0 / (m * m)), 1.0, 1e-6) << ax;
		// and the stress is tau_c(Gamma)/m with Gamma from the bonds' own accounting
		// (measured within 3e-8)
		EXPECT_NEAR(c[i2].second * m / h.tauC(L.slip[0].Gamma), 1.0, 3e-7) << ax;
	}
}

TEST(SlipLattice, PlasticDisplacementShiftsTheElasticForceOnlyForBondsThatHaveIt)
{
	// a bond type with a member plasticDisp: force -R K (R^T d - d_p); BondState has none
	struct PlasticBond : BondState {
		Vec3 plasticDisp = Vec3::Zero();
	};
	BondMaterial mat;
	mat.C = { 221e9, 145e9, 102e9 };
	const Quat Q(0.9, 0.1, -0.3, 0.2);
	const Vec3 xa(0, 0, 0), xb(1.2e-3, 1.5e-3, -0.4e-3);
	PlasticBond pb;
	static_cast<BondState&>(pb) = formBond(mat, mat, xa, xb, 1e-3, 1e-3, Q.normalized(), Q.normalized());
	const Vec3   u(2e-6, -1e-6, 3e-6); // strain ~1e-3: round-off of d is ~1e-13 of u
	BondResponse r0, r1;
	evaluate(static_cast<const BondState&>(pb), xa, xb + u, Quat::Identity(), Quat::Identity(), r0);
	pb.plasticDisp = u; // the whole displacement is plastic: no force, no energy
	evaluate(pb, xa, xb + u, Quat::Identity(), Quat::Identity(), r1);
	EXPECT_GT(r0.force.norm(), 0);
	EXPECT_LT(r1.force.norm(), 1e-12 * r0.force.norm());
	EXPECT_LT(r1.energy, 1e-20 * r0.energy);
	pb.plasticDisp = 0.25 * u; // three quarters elastic: linear in the elastic part
	evaluate(pb, xa, xb + u, Quat::Identity(), Quat::Identity(), r1);
	EXPECT_LT((r1.force - 0.75 * r0.force).norm(), 1e-12 * r0.force.norm());
}

TEST(SlipLattice, SwappingTheTwoParticlesOfABondGivesTheSameSlip)
{
	// l0 -> -l0 (a and b exchanged), same local stress: the plastic displacement of b
	// relative to a is the negative, bit for bit, and the accumulated slip is the same
	const Eigen::LLT<Mat6> C(rotatedCubicVoigt({ 221e9, 145e9, 102e9 }, Mat3::Identity()));
	SlipSet                set;
	set.addFcc(Quat(0.8, 0.1, 0.5, -0.3).normalized().toRotationMatrix());
	Hardening h;
	h.law = HardeningLaw::Voce, h.tau0 = 100e6, h.h0 = 3e9, h.tauSat = 200e6;
	const Vec3 l0(1.1e-3, -0.4e-3, 1.7e-3);
	SlipBondState ab, ba;
	for (int k = 1; k <= 50; ++k) {
		Vec6 s;
		s << 3e8, -1e8, 2e8, 1.5e8, -0.5e8, 0.7e8;
		s *= k / 25.0;
		slipStep(ab, s, C, set, h, l0);
		slipStep(ba, s, C, set, h, -l0);
	}
	EXPECT_GT(ab.Gamma, 0);
	EXPECT_EQ(ab.Gamma, ba.Gamma);
	EXPECT_EQ((ab.plasticDisp + ba.plasticDisp).norm(), 0.0);
}

TEST(SlipLattice, CrystalFrameShortcutEqualsTheRotatedProblem)
{
	// bondSlipStep solves one-grain bonds in the crystal frame; the same step in the
	// reference frame (rotated systems and moduli) must give the same slip
	const CubicConstants c{ 221e9, 145e9, 102e9 };
	const Mat3           Q = Quat(0.3, -0.6, 0.2, 0.7).normalized().toRotationMatrix();
	SlipSet              set;
	set.addFcc(Q);
	const Eigen::LLT<Mat6> C(rotatedCubicVoigt(c, Q));
	Hardening              h;
	h.law = HardeningLaw::Linear, h.tau0 = 80e6, h.h0 = 1e9;
	const Vec3    l0(0.9e-3, 1.2e-3, -0.8e-3);
	SlipBondState fast, ref;
	for (int k = 1; k <= 40; ++k) {
		Mat3 s;
		s << 2e8, 0.5e8, -0.3e8, 0.5e8, -1e8, 0.8e8, -0.3e8, 0.8e8, 1.5e8;
		s *= k / 20.0;
		bondSlipStep(fast, s, Q, Q, c, h, l0);
		slipStep(ref, stressToVoigt(s), C, set, h, l0);
	}
	EXPECT_GT(ref.Gamma, 1e-4);
	EXPECT_NEAR(fast.Gamma / ref.Gamma, 1.0, 1e-10);
	EXPECT_LT((fast.plasticDisp - ref.plasticDisp).norm(), 1e-10 * ref.plasticDisp.norm());
}

// The slip step as LIGGGHTS runs it (state.hpp slipStep on a bond record: the global stress
// rotated straight into the crystal, (R Qa)^T sigma (R Qa), the stress-space projection on the
// crystal's prepared basis with its cached face operators, the plastic displacement on plain
// doubles) against the plain reference: the local stress R^T sigma R in the bond's reference
// frame, projected with the rotated systems and moduli by the y-space solver that factorises
// every set (bond_slip.hpp slipStep, no cache). Bonds of random grains and branches, random
// mid-rotations, trial stresses just past and far past yield along <001>, <111>, <123> and
// random, perfect and linear hardening; every bond is stepped twice (the second visit of a set
// comes from the cache and must give the same bits).
TEST(SlipLattice, PreparedCrystalFrameStepEqualsTheReferenceFrameProjection)
{
	std::mt19937                     g(11);
	std::normal_distribution<double> N;
	const CubicConstants             c{ 221e9, 145e9, 102e9 };
	double                           dDp = 0, dGamma = 0;
	int                              plastic = 0;
	for (int t = 0; t < 400; ++t) {
		const Quat q = Quat(N(g), N(g), N(g), N(g)).normalized();
		const Mat3 Q = q.toRotationMatrix();
		const Mat3 R = Quat(1, 0.05 * N(g), 0.05 * N(g), 0.05 * N(g)).normalized().toRotationMatrix();
		BondRecord r;
		r.grainA = r.grainB = q;
		r.crystalConstants  = Vec3(c.C11, c.C12, c.C44);
		r.tau0              = 100e6;
		r.hardeningLaw      = t % 3 == 0 ? 1 : 0;
		r.h0                = t % 3 == 0 ? 2e9 : 0;
		r.slipGamma         = 1e-3;
		r.plasticDisp       = Vec3(1e-9, -2e-9, 5e-10);
		const Vec3 l0(N(g), N(g), N(g));
		r.armA = 0.5e-3 * l0.normalized(), r.armB = -r.armA;
		const Vec3   ax[4] = { Vec3(0, 0, 1), Vec3(1, 1, 1), Vec3(1, 2, 3), Vec3(N(g), N(g), N(g)) };
		const Vec3   d     = (Q * ax[t % 4]).normalized();
		const double tc    = r.hardening().tauC(r.slipGamma);
		Mat3         sigma = tc / maxSchmidFactor(Q.transpose() * d) * (1 + 0.01 * (t % 5) + (t % 7 == 0 ? 2.0 : 0.0)) * d * d.transpose();
		Mat3         p;
		for (int a = 0; a < 3; ++a)
			for (int b = 0; b < 3; ++b) p(a, b) = N(g);
		sigma += 1e-3 * tc * (p + p.transpose());
		sigma = R * sigma * R.transpose(); // so that R^T sigma R is the loaded stress in the bond's frame
		// the reference, in the reference frame
		SlipSet set;
		set.addFcc(Q);
		const Eigen::LLT<Mat6> C(rotatedCubicVoigt(c, Q));
		SlipBondState          ref{ r.plasticDisp, r.slipGamma };
		const SlipProjection   pr = slipStep(ref, stressToVoigt(R.transpose() * sigma * R), C, set, r.hardening(), r.armA - r.armB);
		BondRecord             r1 = r, r2 = r;
		const SlipProjection   p1 = slipStep(r1, sigma, R);
		slipStep(r2, sigma, R);
		ASSERT_EQ(p1.elastic, pr.elastic) << "trial " << t;
		for (int i = 0; i < 3; ++i) ASSERT_EQ(r1.plasticDisp[i], r2.plasticDisp[i]) << "a cached set gave other bits, trial " << t;
		ASSERT_EQ(r1.slipGamma, r2.slipGamma);
		if (pr.elastic) continue;
		++plastic;
		// in units of the elastic strain of the trial, |sigma| / C44 (times |l0| for d_p): the
		// scale of what the round-off of the trial stress moves (a relaxation of 1e-5 of the
		// trial leaves the two computations 1e-11 apart relative to the increment itself)
		const double e = sigma.norm() / c.C44;
		dDp            = std::max(dDp, (r1.plasticDisp - ref.plasticDisp).norm() / (e * (r.armA - r.armB).norm()));
		dGamma         = std::max(dGamma, std::abs(r1.slipGamma - ref.Gamma) / e);
	}
	std::printf("%d plastic steps: plastic displacement within %.2e, accumulated slip within %.2e of the reference (units of the trial's elastic strain)\n",
	            plastic, dDp, dGamma);
	// measured 2026-12-15: 385 plastic, d_p 9.3e-16, Gamma 3.8e-15
	EXPECT_GT(plastic, 350);
	EXPECT_LT(dDp, 1e-13);
	EXPECT_LT(dGamma, 1e-13);
}
