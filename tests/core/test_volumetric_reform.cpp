// The volumetric term's sites across bond changes (issue 8: re-forming with the term;
// crystal_bond/volumetric.hpp, updateVolumetricReference / volumetricSwapEnergy; docs/theory.md
// "Re-forming with the volumetric term").
#include <crystal_bond/volumetric.hpp>

#include <gtest/gtest.h>
#include <random>

using namespace crystal_bond;

namespace {
// A site of n neighbours around the origin (FCC-like distances, random directions) and a smooth
// non-affine path of its bond vectors: l_j(t) = F(t) l0_j + t^2 w_j (w_j random, 2 % of |l0|).
struct Path {
	std::vector<Vec3>          l0, w;
	std::vector<VolumetricKey> keys;
	Mat3                       Fdot;
	explicit Path(unsigned seed, int n = 12)
	{
		std::mt19937                     gen(seed);
		std::normal_distribution<double> N;
		for (int j = 0; j < n; ++j) {
			l0.push_back(2e-3 * Vec3(N(gen), N(gen), N(gen)).normalized());
			w.push_back(4e-5 * Vec3(N(gen), N(gen), N(gen)));
			VolumetricKey k;
			k.id = 10 + j;
			keys.push_back(k);
		}
		Fdot << 0.02, 0.015, -0.004, 0.003, -0.01, 0.006, -0.002, 0.005, 0.012;
	}
	std::vector<Vec3> at(double t) const
	{
		const Mat3        F = Mat3::Identity() + t * Fdot;
		std::vector<Vec3> l;
		for (size_t j = 0; j < l0.size(); ++j) l.push_back(F * l0[j] + t * t * w[j]);
		return l;
	}
};
std::vector<Vec3> gOf(const std::vector<Vec3>& l0)
{
	std::vector<Vec3> g;
	EXPECT_TRUE(prepareVolumetricSite(l0, g));
	return g;
}
Mat3 gradient(const std::vector<Vec3>& l, const std::vector<Vec3>& g)
{
	Mat3 F = Mat3::Zero();
	for (size_t j = 0; j < l.size(); ++j) F += l[j] * g[j].transpose();
	return F;
}
template <class T> std::vector<T> pick(const std::vector<T>& v, const std::vector<size_t>& idx)
{
	std::vector<T> out;
	for (size_t i : idx) out.push_back(v[i]);
	return out;
}
const double COEFF = 50e9 * 3.4e-8; // lambda_v V_i of a 1 mm sphere at 50 GPa [J]
} // namespace

// A re-forming keeps the pair: the site's neighbour set is the same, so the rule keeps its
// references and the term is the one never re-based, bit for bit. The former alternative, the
// site rebuilt from its bonds' new formation arms (the current vectors), is what the refusal
// guarded against: it jumps.
TEST(VolumetricReform, ReformingKeepsTheSiteAsNeverRebased)
{
	Path                    p(1);
	const std::vector<Vec3> gRef = gOf(p.l0);
	std::vector<Vec3>       l0   = p.l0, g = gRef, l0new, f, fRef, fNaive;
	double                  worstNaive = 0;
	for (int step = 1; step <= 400; ++step) {
		const double t = 0.5 * step / 400.0;
		const auto   l = p.at(t);
		const auto   r = evaluateVolumetricSite(l, g, COEFF, f);
		const auto   q = evaluateVolumetricSite(l, gRef, COEFF, fRef);
		EXPECT_EQ(r.energy, q.energy);
		for (size_t j = 0; j < f.size(); ++j) EXPECT_EQ((f[j] - fRef[j]).norm(), 0.0);
		if (step % 37 == 0) { // a re-forming of some of the site's bonds: the same keys
			EXPECT_EQ(updateVolumetricReference(p.keys, l0, l, p.keys, l, l0new), VolumetricSiteUpdate::Same);
			l0 = l0new;
			g  = gOf(l0);
			// rebuilt from the re-formed arms instead (l0 = current vectors): the energy drops to 0
			std::vector<Vec3> gNaive = gOf(l);
			evaluateVolumetricSite(l, gNaive, COEFF, fNaive);
			double fmax = 0, dmax = 0;
			for (size_t j = 0; j < f.size(); ++j) fmax = std::max(fmax, fRef[j].norm()), dmax = std::max(dmax, (fNaive[j] - fRef[j]).norm());
			worstNaive = std::max(worstNaive, dmax / fmax);
		}
	}
	EXPECT_GT(worstNaive, 0.5); // measured 1.0: the naive rebuild loses the whole force
}

// theory.md's derivation: a site re-based through its own gradient, l0' = F(t*) l0, is the same
// term for every later motion (F' = F F(t*)^-1, ln J' + ln J(t*) = ln J), to round-off; re-based
// at the current vectors it is not (its forces jump by the non-affine part of the motion).
TEST(VolumetricReform, RebasingThroughTheOwnGradientIsTheSameTerm)
{
	Path                    p(2);
	const std::vector<Vec3> g = gOf(p.l0);
	const auto              ls = p.at(0.3);
	const Mat3              Fs = gradient(ls, g);
	std::vector<Vec3>       l0F;
	for (const Vec3& v : p.l0) l0F.push_back(Fs * v);
	const std::vector<Vec3> gF = gOf(l0F), gC = gOf(ls);
	const double            c  = std::log(Fs.determinant());
	double                  worstE = 0, worstF = 0, jumpC = 0;
	std::vector<Vec3>       f, fF;
	for (double t : { 0.3, 0.35, 0.45, 0.6 }) {
		const auto l = p.at(t);
		const auto r = evaluateVolumetricSite(l, g, COEFF, f);
		// re-based site with its offset: E = 1/2 coeff (ln J' + c)^2, forces scaled by (ln J' + c)/ln J'
		const double lnJ = std::log(gradient(l, gF).determinant());
		const double E   = 0.5 * COEFF * (lnJ + c) * (lnJ + c);
		worstE           = std::max(worstE, std::abs(E - r.energy) / r.energy);
		const auto rF    = evaluateVolumetricSite(l, gF, COEFF, fF);
		(void)rF;
		double fmax = 0, d = 0;
		for (size_t j = 0; j < f.size(); ++j) {
			const Vec3 fj = std::abs(lnJ) > 0 ? Vec3(fF[j] * (lnJ + c) / lnJ) : Vec3(Vec3::Zero());
			if (t > 0.3) d = std::max(d, (fj - f[j]).norm());
			fmax = std::max(fmax, f[j].norm());
		}
		if (t > 0.3) worstF = std::max(worstF, d / fmax);
		if (t == 0.3) { // at the current vectors with the offset: forces -coeff c A'^-1 l_k
			double dC = 0;
			for (size_t j = 0; j < f.size(); ++j) dC = std::max(dC, (-COEFF * c * (gC[j]) - f[j]).norm());
			jumpC = dC / fmax;
		}
	}
	EXPECT_LT(worstE, 1e-12); // measured 1.4e-13 (relative round-off of ln J, squared: E ~ (ln J)^2 ~ 1e-4)
	EXPECT_LT(worstF, 1e-11); // measured 6.8e-14 (the offset divides by a small ln J')
	EXPECT_GT(jumpC, 1e-3);   // measured 4.7e-3 on this path (non-affine part 2 % of |l0|)
}

// A new neighbour gets l0 = F^-1 l: F (a zero residual) and E are continuous, the forces change
// (A grows), and the new site is a valid least-squares site afterwards.
TEST(VolumetricReform, NewNeighbourKeepsGradientAndEnergy)
{
	Path                    p(3, 13);
	std::vector<size_t>     oldIdx;
	for (size_t j = 0; j < 13; ++j)
		if (j != 6) oldIdx.push_back(j);
	const auto keysOld = pick(p.keys, oldIdx);
	const auto l0Old   = pick(p.l0, oldIdx);
	const auto gOld    = gOf(l0Old);
	const auto l       = p.at(0.4);
	const auto lOld    = pick(l, oldIdx);
	std::vector<Vec3> l0New, fO, fN;
	ASSERT_EQ(updateVolumetricReference(keysOld, l0Old, lOld, p.keys, l, l0New), VolumetricSiteUpdate::Changed);
	ASSERT_EQ(l0New.size(), 13u);
	for (size_t k = 0; k < oldIdx.size(); ++k) EXPECT_EQ((l0New[oldIdx[k]] - l0Old[k]).norm(), 0.0); // kept as they were
	const auto gNew = gOf(l0New);
	const Mat3 F0 = gradient(lOld, gOld), F1 = gradient(l, gNew);
	EXPECT_LT((F1 - F0).norm() / F0.norm(), 1e-14); // measured 2.1e-16
	const double E0 = evaluateVolumetricSite(lOld, gOld, COEFF, fO).energy, E1 = evaluateVolumetricSite(l, gNew, COEFF, fN).energy;
	EXPECT_LT(std::abs(E1 - E0) / E0, 1e-12); // measured 0
	EXPECT_GT(E0, 0);
	double fmax = 0, d = 0;
	for (size_t k = 0; k < oldIdx.size(); ++k) fmax = std::max(fmax, fO[k].norm()), d = std::max(d, (fN[oldIdx[k]] - fO[k]).norm());
	EXPECT_GT(d / fmax, 0.05); // the forces do change (measured 0.25: one more neighbour in A)
	EXPECT_GT(fN[6].norm() / fmax, 0.1); // the new neighbour carries its share (measured 0.67)
}

// A neighbour leaves: the kept ones are re-based through their own gradient (l0' = F^-1 F_K l0):
// F and E continuous at the change, and later F' = F_K(l) F_K(t*)^-1 F(t*) for any motion.
TEST(VolumetricReform, LeavingNeighbourKeepsGradientAndEnergy)
{
	Path                p(4);
	const auto          g = gOf(p.l0);
	std::vector<size_t> kept;
	for (size_t j = 0; j < 12; ++j)
		if (j != 2 && j != 9) kept.push_back(j);
	const auto        l = p.at(0.4);
	std::vector<Vec3> l0New, fO, fN;
	ASSERT_EQ(updateVolumetricReference(p.keys, p.l0, l, pick(p.keys, kept), pick(l, kept), l0New), VolumetricSiteUpdate::Changed);
	const auto gNew = gOf(l0New);
	const Mat3 F0 = gradient(l, g), F1 = gradient(pick(l, kept), gNew);
	EXPECT_LT((F1 - F0).norm() / F0.norm(), 1e-14); // measured 4.2e-16
	const double E0 = evaluateVolumetricSite(l, g, COEFF, fO).energy, E1 = evaluateVolumetricSite(pick(l, kept), gNew, COEFF, fN).energy;
	EXPECT_LT(std::abs(E1 - E0) / E0, 1e-12); // measured 1.7e-13
	// later: the kept neighbours' own gradient, composed with the constant correction
	const auto gK = gOf(pick(p.l0, kept));
	const Mat3 FKs = gradient(pick(l, kept), gK);
	const auto l2 = p.at(0.55);
	const Mat3 expect = gradient(pick(l2, kept), gK) * FKs.inverse() * F0;
	EXPECT_LT((gradient(pick(l2, kept), gNew) - expect).norm() / expect.norm(), 1e-13); // measured 5.7e-16
	// without the re-basing (old references of the kept neighbours) F would jump
	EXPECT_GT((FKs - F0).norm() / (F0 - Mat3::Identity()).norm(), 0.03); // measured 0.14 of the strain
}

// Several changes at once (one leaves, two arrive) and the degenerate cases: kept neighbours that
// do not span 3D re-base every reference at F^-1 l (F still continuous); a set that does not span
// 3D ends the site; a particle that gets a spanning set starts at its current vectors (E = 0).
TEST(VolumetricReform, MixedAndDegenerateChanges)
{
	Path                p(5, 14);
	std::vector<size_t> oldIdx, newIdx;
	for (size_t j = 0; j < 12; ++j) oldIdx.push_back(j);
	for (size_t j = 1; j < 14; ++j) newIdx.push_back(j);
	const auto        l = p.at(0.35);
	std::vector<Vec3> l0New;
	const auto        gO = gOf(pick(p.l0, oldIdx));
	ASSERT_EQ(updateVolumetricReference(pick(p.keys, oldIdx), pick(p.l0, oldIdx), pick(l, oldIdx), pick(p.keys, newIdx), pick(l, newIdx), l0New),
	          VolumetricSiteUpdate::Changed);
	const Mat3 F0 = gradient(pick(l, oldIdx), gO);
	EXPECT_LT((gradient(pick(l, newIdx), gOf(l0New)) - F0).norm() / F0.norm(), 1e-14);

	// kept: two coplanar neighbours only (0 and 1 of a site whose other members leave), arriving: 3 spanning
	Path                    q(6, 6);
	std::vector<Vec3>       l0 = { Vec3(2e-3, 0, 0), Vec3(0, 2e-3, 0), Vec3(0, 0, 2e-3), Vec3(-2e-3, 0, 0), Vec3(1e-3, 1e-3, 1e-3), Vec3(0, -1e-3, -1.5e-3) };
	const auto              gq = gOf({ l0[0], l0[1], l0[2], l0[3] });
	Mat3                    Fq = Mat3::Identity() + 0.3 * q.Fdot;
	std::vector<Vec3>       lq;
	for (size_t j = 0; j < 6; ++j) lq.push_back(Fq * l0[j] + Vec3(1e-5 * j, -2e-6, 3e-6 * j));
	std::vector<VolumetricKey> kq = pick(q.keys, { 0, 1, 2, 3 }), kq2 = pick(q.keys, { 0, 1, 4, 5 });
	ASSERT_EQ(updateVolumetricReference(kq, { l0[0], l0[1], l0[2], l0[3] }, pick(lq, { 0, 1, 2, 3 }), kq2, pick(lq, { 0, 1, 4, 5 }), l0New),
	          VolumetricSiteUpdate::Changed);
	const Mat3 Fq0 = gradient(pick(lq, { 0, 1, 2, 3 }), gq);
	EXPECT_LT((gradient(pick(lq, { 0, 1, 4, 5 }), gOf(l0New)) - Fq0).norm() / Fq0.norm(), 1e-14);
	// two neighbours left: no site any more
	EXPECT_EQ(updateVolumetricReference(kq, { l0[0], l0[1], l0[2], l0[3] }, pick(lq, { 0, 1, 2, 3 }), pick(q.keys, { 0, 1 }), pick(lq, { 0, 1 }), l0New),
	          VolumetricSiteUpdate::Ended);
	EXPECT_TRUE(l0New.empty());
	// a new site at its current vectors: no energy, no force
	ASSERT_EQ(updateVolumetricReference({}, {}, {}, kq, pick(lq, { 0, 1, 2, 3 }), l0New), VolumetricSiteUpdate::Started);
	std::vector<Vec3> f;
	EXPECT_LT(std::abs(evaluateVolumetricSite(pick(lq, { 0, 1, 2, 3 }), gOf(l0New), COEFF, f).energy), 1e-30 * COEFF + 1e-40);
	EXPECT_EQ(updateVolumetricReference({}, {}, {}, pick(q.keys, { 0, 1 }), pick(lq, { 0, 1 }), l0New), VolumetricSiteUpdate::None);
}

// Energy bookkeeping of a change along a driven path, as the leapfrog sees it: the work of the
// applied forces is the trapezoid 1/2 (f_{n-1} + f_n) . dl, and the site changes (a neighbour
// leaves, one arrives, one leaves) between two evaluations. work = dE + booked D then holds to
// the trapezoid's own order: the residual falls as h^2 (h the step); without the booking it is
// first order in h (1/2 df . dl per change).
TEST(VolumetricReform, SwapEnergyClosesTheBalanceToTheTrapezoidsOrder)
{
	Path p(7, 14);
	auto run = [&](int steps, bool book, double& work) {
		// neighbour sets along the path: 0..11 until t = 0.2, then without 3, then + 12 at 0.3, + 13 and without 7 at 0.4
		auto members = [](double t) {
			std::vector<size_t> idx;
			for (size_t j = 0; j < 14; ++j) {
				if (j == 3 && t >= 0.2) continue;
				if (j == 12 && t < 0.3) continue;
				if (j == 13 && t < 0.4) continue;
				if (j == 7 && t >= 0.4) continue;
				idx.push_back(j);
			}
			return idx;
		};
		std::vector<size_t> idx = members(0);
		std::vector<Vec3>   l0 = pick(p.l0, idx), g = gOf(l0), f, fPrev, lPrevAll = p.at(0);
		std::vector<VolumetricKey> keys = pick(p.keys, idx);
		double                     E0 = evaluateVolumetricSite(pick(lPrevAll, idx), g, COEFF, fPrev).energy, D = 0;
		work = 0;
		double E = E0;
		for (int n = 1; n <= steps; ++n) {
			const double t = 0.5 * n / steps;
			const auto   lAll = p.at(t);
			const auto   nidx = members(t);
			if (nidx != idx) { // the change, before this evaluation (as the engines rebuild)
				std::vector<Vec3> l0n, dlO, dlN;
				for (size_t j : idx) dlO.push_back(lAll[j] - lPrevAll[j]);
				for (size_t j : nidx) dlN.push_back(lAll[j] - lPrevAll[j]);
				EXPECT_EQ(updateVolumetricReference(keys, l0, pick(lAll, idx), pick(p.keys, nidx), pick(lAll, nidx), l0n), VolumetricSiteUpdate::Changed);
				const auto gn = gOf(l0n);
				if (book) D += volumetricSwapEnergy(COEFF, g, pick(lAll, idx), dlO, gn, pick(lAll, nidx), dlN);
				// the previous forces as applied, on the members they were applied to, now in the new indexing
				std::vector<Vec3> fp(nidx.size(), Vec3::Zero());
				double            wOld = 0;
				for (size_t a = 0; a < idx.size(); ++a) {
					wOld += 0.5 * fPrev[a].dot(lAll[idx[a]] - lPrevAll[idx[a]]);
				}
				E = evaluateVolumetricSite(pick(lAll, nidx), gn, COEFF, f).energy;
				for (size_t b = 0; b < nidx.size(); ++b) wOld += 0.5 * f[b].dot(lAll[nidx[b]] - lPrevAll[nidx[b]]);
				work -= wOld; // the work done on the site is minus that of its forces on the particles
				idx = nidx, keys = pick(p.keys, idx), l0 = l0n, g = gn, fPrev = f, lPrevAll = lAll;
				continue;
			}
			E = evaluateVolumetricSite(pick(lAll, idx), g, COEFF, f).energy;
			double w = 0;
			for (size_t a = 0; a < idx.size(); ++a) w += 0.5 * (fPrev[a] + f[a]).dot(lAll[idx[a]] - lPrevAll[idx[a]]);
			work -= w;
			fPrev = f, lPrevAll = lAll;
		}
		return (work - (E - E0) - D);
	};
	double w1, w2, w4, wu;
	const double r1 = run(200, true, w1), r2 = run(400, true, w2), r4 = run(800, true, w4);
	const double u1 = run(200, false, wu), u2 = run(400, false, wu);
	EXPECT_GT(std::abs(w1), 0);
	EXPECT_LT(std::abs(r1 / w1), 1e-6); // measured -2.1e-7 (-5.3e-8, -1.3e-8 at h/2, h/4)
	EXPECT_GT(std::abs(r1 / r2), 3.5); // second order: measured ~4
	EXPECT_GT(std::abs(r2 / r4), 3.5);
	EXPECT_LT(std::abs(u1 / u2), 2.5); // unbooked: first order, measured 2.0 (-1.4e-3 of the work at h)
	EXPECT_GT(std::abs(u1), 10 * std::abs(r1));
	std::printf("swap balance: booked %.3e %.3e %.3e of the work (h, h/2, h/4), unbooked %.3e %.3e\n", r1 / w1, r2 / w2, r4 / w4, u1 / w1, u2 / w1);
}
