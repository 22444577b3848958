// crystal_bond/slip.hpp -- rate-independent crystallographic slip: the return mapping.
//
// The material around a bond is a small piece of crystal with a local stress sigma (from
// the particles' bond forces, Love-Weber average; see docs/theory.md "Slip"). It may slip
// on its grain's {111}<110> systems. Schmid's law with isotropic hardening bounds the
// stress to the Schmid polyhedron
//     |tau_a| = |P_a : sigma| <= tau_c(Gamma)   for every system a.
// Given an elastic trial stress (what the stress would be without new slip), the return
// mapping finds the stress on or inside the polyhedron and the slips delta gamma_a >= 0
// (with signs) that satisfy
//     sigma = sigma_trial - C : sum_a delta gamma_a P_a,       (elastic relaxation by slip)
//     delta gamma_a != 0  only where  |tau_a| = tau_c,         (only critical systems slip)
//     tau_c = tau_c(Gamma_0 + sum_a |delta gamma_a|)            (implicit hardening)
// with C the local elastic moduli (Voigt, same frame). These are the optimality conditions
// of the closest-point projection of sigma_trial onto the polyhedron in the complementary
// energy norm |x|^2 = x . C^-1 x (the maximum-dissipation principle), so the stress is
// unique even where the FCC systems are linearly dependent (8 critical systems under <001>
// tension, of which only 5 are independent). Writing C = L L^T and y = L^-1 sigma turns it
// into a Euclidean projection onto {y : |a_a . y| <= tau_c}, a_a = L^T p_a, solved by a
// primal active-set method that starts from the feasible y = 0: exact (to round-off) in a
// finite number of steps, for any size of the trial step. A projection onto a convex set
// never increases distances, which is why the scheme is unconditionally stable.
// Multipliers of the final active set are the slips delta gamma of a linearly independent
// set of critical systems (one valid choice when the set is degenerate; the stress, the
// plastic strain and sum |delta gamma| are the same for every choice under isotropic
// hardening).
#pragma once

#include "hardening.hpp"
#include "slip_systems.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>

#include <algorithm>
#include <cstdint>
#include <deque>
#include <limits>
#include <unordered_map>
#include <vector>

namespace crystal_bond {

// The slip systems a bond resolves on, in the frame of its stress: one grain (12) or the
// two grains of a grain-boundary bond (24).
struct SlipSet {
	static constexpr int kMax = 2 * kFccSystems;
	int                  n    = 0;
	std::array<Vec3, kMax> s, m; // unit slip direction, plane normal
	std::array<Vec6, kMax> p;    // Schmid tensor, engineering Voigt (tau = p . sigma_voigt)

	// add the 12 FCC systems of a grain with orientation Q (crystal -> this frame)
	void addFcc(const Mat3& Q)
	{
		if (n + kFccSystems > kMax) throw std::logic_error("SlipSet: at most two grains");
		for (const auto& sys : fccSlipSystems()) {
			s[n]          = Q * sys.direction;
			m[n]          = Q * sys.normal;
			const Vec3& a = s[n];
			const Vec3& b = m[n];
			// schmidVoigt(s, m) written out (the same numbers: sym(s (x) m) in engineering Voigt)
			p[n] << a[0] * b[0], a[1] * b[1], a[2] * b[2], a[1] * b[2] + b[1] * a[2], a[0] * b[2] + b[0] * a[2], a[0] * b[1] + b[0] * a[1];
			++n;
		}
	}
};

struct SlipProjection {
	Vec6                              stress = Vec6::Zero(); // returned stress (Voigt)
	std::array<double, SlipSet::kMax> dGamma{};              // signed slip increment per system
	double                            dGammaSum  = 0;        // sum |delta gamma|
	double                            tauC       = 0;        // strength the stress was returned to
	int                               active     = 0;        // systems in the final active set
	int                               iterations = 0;        // active-set steps (all projections)
	bool                              elastic    = true;     // trial inside the polyhedron
	uint64_t                          set        = 0;        // accepted guessed set (detail::setKey), 0: none (elastic or full solver)
};

// Kept out of line where a caller is flattened (the LIGGGHTS slip step, state.hpp slipStep):
// the rare, large paths (the full active-set solver, a new set's factorisation, a new
// crystal's basis, grain-boundary bonds), so that the common path inlines without them.
#if defined(__GNUC__)
#define CRYSTAL_BOND_COLD __attribute__((noinline, cold))
#else
#define CRYSTAL_BOND_COLD
#endif

namespace detail {
	// Euclidean projection of yTr onto {y : |a_j . y| <= t, j < n}, t > 0, as a least
	// distance problem (Lawson and Hanson, Solving Least Squares Problems, ch. 23): with
	// z = y - yTr and the 2n one-sided constraints g_i . z >= h_i (g_i = -sign a_j,
	// h_i = sign a_j . yTr - t), min |z| is solved through the non-negative least squares
	// problem min |E u - f|, u >= 0, E = [g_1 .. g_2n ; h_1 .. h_2n] (7 x 2n), f = e_7, by
	// the Lawson-Hanson active-set algorithm, which terminates in a finite number of steps
	// also when the constraints are linearly dependent (the degenerate vertices of the FCC
	// Schmid polyhedron). Then r = E u - f, z = -r_1..6 / r_7, and the multipliers of the
	// constraints, lambda = u / (-r_7), are the slip increments (r = sum lambda_i a_i).
	CRYSTAL_BOND_COLD inline void projectPolytope(const Vec6& yTr, const std::array<Vec6, SlipSet::kMax>& a, int n, double t, Vec6& y,
	                            std::array<double, SlipSet::kMax>& lambdaSigned, int& nActive, int& iterations)
	{
		constexpr int kM = 2 * SlipSet::kMax;
		const int     m  = 2 * n;
		// work in units of the strength, rows normalised: a_j . y <= t  <=>  â_j . (y/t) <= 1/|a_j|
		Eigen::Matrix<double, 7, kM> E = Eigen::Matrix<double, 7, kM>::Zero(); // columns past 2n stay 0
		double                       an[SlipSet::kMax];
		const Vec6                   yt = yTr / t;
		for (int j = 0; j < n; ++j) {
			an[j]         = a[j].norm();
			const Vec6 ah = a[j] / an[j];
			for (int sg = 0; sg < 2; ++sg) {
				const double sign = sg ? -1.0 : 1.0; // column 2j: +a_j, 2j+1: -a_j
				E.block<6, 1>(0, 2 * j + sg) = -sign * ah;
				E(6, 2 * j + sg)            = sign * ah.dot(yt) - 1.0 / an[j];
			}
		}
		Eigen::Matrix<double, 7, 1> f = Eigen::Matrix<double, 7, 1>::Zero();
		f[6]                          = 1;
		Eigen::Matrix<double, kM, 1> u = Eigen::Matrix<double, kM, 1>::Zero();
		bool                         P[kM] = { false }, skip[kM] = { false };
		double colMax = 1;
		for (int i = 0; i < m; ++i) colMax = std::max(colMax, E.col(i).norm());
		const double tol = 1e-13 * colMax; // w = E^T (f - E u) scales with the column norms
		auto solvePassive = [&](Eigen::Matrix<double, kM, 1>& z) {
			int idx[kM], k = 0;
			for (int i = 0; i < m; ++i)
				if (P[i]) idx[k++] = i;
			Eigen::Matrix<double, 7, Eigen::Dynamic, 0, 7, kM> EP(7, k);
			for (int c = 0; c < k; ++c) EP.col(c) = E.col(idx[c]);
			const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kM, 1> zp = EP.colPivHouseholderQr().solve(f);
			z.setZero();
			for (int c = 0; c < k; ++c) z[idx[c]] = zp[c];
		};
		iterations = 0;
		for (; iterations < 300; ++iterations) {
			const Eigen::Matrix<double, kM, 1> w = E.transpose() * (f - E * u);
			int                                tIdx = -1;
			double                             wmax = tol;
			for (int i = 0; i < m; ++i)
				if (!P[i] && !skip[i] && w[i] > wmax) wmax = w[i], tIdx = i;
			if (tIdx < 0) break; // Kuhn-Tucker conditions hold
			P[tIdx] = true;
			for (int inner = 0; inner < 3 * kM; ++inner) {
				Eigen::Matrix<double, kM, 1> z;
				solvePassive(z);
				if (inner == 0 && !(z[tIdx] > 0)) { // round-off at a degenerate point: not a real ascent
					P[tIdx] = false, skip[tIdx] = true;
					break;
				}
				for (int i = 0; i < m; ++i) skip[i] = false;
				bool allPos = true;
				for (int i = 0; i < m; ++i)
					if (P[i] && z[i] <= 0) allPos = false;
				if (allPos) {
					u = z;
					break;
				}
				double alpha = 1;
				for (int i = 0; i < m; ++i)
					if (P[i] && z[i] <= 0 && u[i] - z[i] > 0) alpha = std::min(alpha, u[i] / (u[i] - z[i]));
				u += alpha * (z - u);
				for (int i = 0; i < m; ++i)
					if (P[i] && u[i] <= 1e-15 * u.cwiseAbs().maxCoeff()) P[i] = false, u[i] = 0;
			}
		}
		if (iterations >= 300) throw std::runtime_error("slip return mapping (NNLS) did not converge in 300 steps");
		const Eigen::Matrix<double, 7, 1> r = E * u - f;
		if (!(r[6] < 0)) throw std::runtime_error("slip return mapping: Schmid polyhedron is empty (strength <= 0?)");
		const Vec6 z = -r.head<6>() / r[6];
		y            = t * (yt + z);
		lambdaSigned.fill(0);
		nActive = 0;
		for (int j = 0; j < n; ++j) {
			// lambda_i = u_i / (-r_7) in normalised units: slip along a_j is t lambda / |a_j|
			const double lp = u[2 * j] / (-r[6]), lm = u[2 * j + 1] / (-r[6]);
			if (lp > 0 || lm > 0) ++nActive;
			lambdaSigned[j] = t * (lp - lm) / an[j];
		}
	}

	// Operators of the equality-constrained projection onto one set of faces, for a fixed list
	// of systems (the crystal-frame systems of a one-grain bond, the same for every bond of a
	// crystal), in stress space. With H_ij = p_i . C p_j = a_i . a_j (a_j = L^T p_j), the point
	// of the faces sgn_i tau_i = t (i in the set) closest to the trial in the energy norm has the
	// slips
	//     dgamma_set = H_set^+ (tau_set - t sgn_set)      (tau_i = p_i . sigma_trial)
	// and the resolved shears tau'_j = tau_j - sum_i H_ji dgamma_i, the stress
	// sigma = sigma_trial - sum_i dgamma_i C p_i. This is the projection of the y-space form
	// (mu = G^+ (N^T yt - 1), y = yt - N mu, G = N^T N, N = [sgn_i a_i]) written back in stress:
	// G = D H_set D with D = diag(sgn), so G^+ = D H_set^+ D and dgamma_i = sgn_i t mu_i.
	// H_set^+ is the minimum-norm (pseudo-)inverse of the complete orthogonal decomposition, so
	// degenerate sets (8 systems of rank 5 under <001> tension) get the minimum-norm slips, as the
	// y-space form. Whether the minimum-norm point lies on every face of the set does not depend
	// on the trial: the face residual is -(I - H_set H_set^+) t sgn (tau_set is in the range of
	// H_set), so it is decided once per (set, signs) ('reachable'). H_set^+ depends only on the
	// set, so it is factorised once and kept (per thread, in the caller's cache): a slipping
	// crystal visits a few tens of sets, step after step, and the k x k factorisation that was a
	// quarter of a slipping YADE step (perf, docs/performance.md) becomes k x k multiply-adds.
	// A list of up to 12 systems (one grain) finds a set's operator in a direct table by its
	// mask (4096 slots, no hashing); longer lists in a hash table.
	class FaceOperators {
	public:
		// A set of systems (by its mask; the operator does not depend on the signs): H_set^+ and,
		// for the Kuhn-Tucker check, the rows of H of the systems outside the set restricted to
		// the set's columns, both column-major so that the slips and the outside shears are
		// column updates (the same sums in the same order as row-by-row dot products: the same
		// bits). Whether a set's faces are all reached depends on the signs too: decided when a
		// (set, signs) pair is met first and remembered with the set (a few sign patterns per set).
		struct Op {
			int                 m    = 0; // systems in the set
			int                 nOut = 0; // systems outside it
			uint32_t            mask = 0;
			int                 idx[SlipSet::kMax]; // the set's systems, increasing
			int                 out[SlipSet::kMax]; // the others, increasing
			std::vector<double> S;                  // H_set^+, m x m, column-major (symmetric)
			std::vector<double> Hc;                 // H(out, set), nOut x m, column-major
			// reachability by sign pattern (bit j: system j of the set negative)
			static constexpr int kSigns = 8;
			mutable int          nSigns = 0;
			mutable uint32_t     signs[kSigns];
			mutable bool         reach[kSigns];
		};
		static constexpr size_t kMaxEntries = 4096; // sets kept per basis; cleared beyond (24-system bases)
		static constexpr int    kDirectBits = kFccSystems; // one grain: every mask has its slot

		// idx[0..m): systems in the set (increasing); H: p_i . C p_j of all the list's systems
		// (row-major, leading dimension ld = the list's n)
		const Op& get(const int* idx, int m, const double* H, int ld)
		{
			uint32_t mask = 0;
			for (int i = 0; i < m; ++i) mask |= uint32_t(1) << idx[i];
			return get(mask, idx, m, H, ld);
		}
		const Op& get(uint32_t mask, const int* idx, int m, const double* H, int ld)
		{
			if (ld <= kDirectBits) {
				if (direct_.empty()) direct_.assign(size_t(1) << kDirectBits, nullptr);
				const Op* op = direct_[mask];
				return op ? *op : make(mask, idx, m, H, ld);
			}
			auto it = hashed_.find(mask);
			return it != hashed_.end() ? *it->second : make(mask, idx, m, H, ld);
		}
		// whether the minimum-norm point of the set with these signs lies on all its faces:
		// (I - H_set H_set^+) sgn = 0 (to round-off), remembered per sign pattern
		bool reachable(const Op& op, const double* sgn, const double* H, int ld) const
		{
			uint32_t s = 0;
			for (int i = 0; i < op.m; ++i) s |= uint32_t(sgn[op.idx[i]] < 0) << op.idx[i];
			for (int k = 0; k < op.nSigns; ++k)
				if (op.signs[k] == s) return op.reach[k];
			return newSigns(op, s, sgn, H, ld);
		}
		size_t size() const { return pool_.size(); }

	private:
		std::deque<Op>                          pool_;   // elements keep their address
		std::vector<const Op*>                  direct_; // by mask (lists of up to 12 systems)
		std::unordered_map<uint32_t, const Op*> hashed_; // longer lists (two grains' 24 systems)
		// a set met for the first time: factorise and keep it
		CRYSTAL_BOND_COLD const Op& make(uint32_t mask, const int* idx, int m, const double* H, int ld)
		{
			if (pool_.size() >= kMaxEntries) {
				pool_.clear(), hashed_.clear();
				std::fill(direct_.begin(), direct_.end(), nullptr);
			}
			pool_.emplace_back();
			Op& op  = pool_.back();
			op.m    = m;
			op.mask = mask;
			for (int i = 0; i < m; ++i) op.idx[i] = idx[i];
			for (int j = 0; j < ld; ++j)
				if (!((mask >> j) & 1)) op.out[op.nOut++] = j;
			using MatK = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, SlipSet::kMax, SlipSet::kMax>;
			MatK Hs(m, m);
			for (int i = 0; i < m; ++i)
				for (int k = 0; k < m; ++k) Hs(i, k) = H[idx[i] * ld + idx[k]];
			MatK Sp(m, m);
			if (m == 1) Sp(0, 0) = 1 / Hs(0, 0);
			else Sp = Hs.completeOrthogonalDecomposition().pseudoInverse();
			op.S.resize(static_cast<size_t>(m) * m);
			for (int i = 0; i < m; ++i)
				for (int k = 0; k < m; ++k) op.S[k * m + i] = Sp(i, k);
			op.Hc.resize(static_cast<size_t>(op.nOut) * m);
			for (int r = 0; r < op.nOut; ++r)
				for (int i = 0; i < m; ++i) op.Hc[i * op.nOut + r] = H[op.out[r] * ld + idx[i]];
			if (ld <= kDirectBits) direct_[mask] = &op;
			else hashed_[mask] = &op;
			return op;
		}
		CRYSTAL_BOND_COLD bool newSigns(const Op& op, uint32_t s, const double* sgn, const double* H, int ld) const
		{
			using MatK = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, SlipSet::kMax, SlipSet::kMax>;
			using VecK = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, SlipSet::kMax, 1>;
			const int m = op.m;
			MatK      Hs(m, m), Sp(m, m);
			VecK      sg(m);
			for (int i = 0; i < m; ++i) {
				sg[i] = sgn[op.idx[i]];
				for (int k = 0; k < m; ++k) Hs(i, k) = H[op.idx[i] * ld + op.idx[k]], Sp(i, k) = op.S[k * m + i];
			}
			const VecK Ss = Sp * sg;
			// faces reached by the minimum-norm point: (I - H H^+) sgn = 0 (to round-off)
			const bool r = (sg - Hs * Ss).cwiseAbs().maxCoeff() <= 1e-11;
			if (op.nSigns < Op::kSigns) op.signs[op.nSigns] = s, op.reach[op.nSigns] = r, ++op.nSigns;
			return r;
		}
	};

	// Key of a set of systems with their signs (the warm start of a bond's next step keeps it):
	// bit j for system j in the set, bit kMax + j when its sign is negative. Below 2^48, so a
	// double holds it exactly (LIGGGHTS keeps it in the contact history).
	inline uint64_t setKey(const int* idx, int m, const double* sgn)
	{
		uint64_t key = 0;
		for (int i = 0; i < m; ++i) key |= (uint64_t(1) << idx[i]) | (uint64_t(sgn[idx[i]] < 0) << (SlipSet::kMax + idx[i]));
		return key;
	}

	// A set accepted by guessActiveSet: its systems, their signs and signed slips (the faces'
	// units), and its key.
	struct GuessedSet {
		int      m = 0;
		int      idx[SlipSet::kMax];
		double   sgn[SlipSet::kMax]; // by system
		double   v[SlipSet::kMax];   // by position in idx
		uint64_t key = 0;
	};

	// Fast path of the projection, one algorithm for both kinds of faces below (a prepared list
	// of systems in stress space with cached operators, BasisFaces; the systems of one bond in
	// y-space, factorised per set, YFaces): guess the active set, solve the equality-constrained
	// projection onto those faces, and accept the point only if it satisfies every optimality
	// (Kuhn-Tucker) condition of the full problem: non-negative multipliers, all n systems within
	// the strength, the chosen ones on it. Such a point is the projection (it is unique), so an
	// accepted result equals the active-set solver's to round-off. The first guess is the
	// systems the trial violates; a few primal-dual corrections follow (drop systems whose
	// multiplier is negative, add the most violated one). This is right at once for single slip
	// and for the symmetric multiple slip of high-symmetry axes (8 systems under <001>, 6 under
	// <111>), i.e. for most steps of a slipping crystal; when no guess passes, the caller runs
	// the full Lawson-Hanson solver. Degenerate sets (8 systems of rank 5) are solved for the
	// minimum-norm multipliers, a valid choice of slips.
	// warm (a setKey, 0: none): a first guess of its own before the violated systems, e.g. the
	// set the bond's last step ended on (LIGGGHTS slip_warm_start); it is accepted only by the
	// same Kuhn-Tucker check, so the result is still the projection. It gets one attempt, no
	// corrections: when it is not accepted as it is, the cold start follows as without it. (A
	// first version corrected a rejected warm set as the cold start does, up to 4 attempts: the
	// slip_box scene ran 1.6x slower than the cold start, docs/performance.md "Fused slip step":
	// the corrections from a stale set visit sets no cold start meets, each a new factorisation.)
	// Faces: solve(idx, m, sgn, v) the signed slips v of the set; prepareCheck(idx, m, v) then
	// worstOutside(in, n, over, worst, tw) the system outside the set whose resolved shear at that
	// point is the largest in size above over (systems in increasing order, the first of equals);
	// reachable(idx, m, sgn) whether the point lies on every face of the set. tau: the trial's resolved shears, T the strength (the
	// faces' units).
	template <class Faces>
	inline bool guessActiveSet(Faces& f, const double* tau, int n, double T, uint64_t warm, GuessedSet& out)
	{
		double* const sgn = out.sgn;
		bool          in[SlipSet::kMax];
		for (int pass = warm ? 0 : 1; pass < 2; ++pass) {
			// written without data-dependent branches (the signs and the violated systems differ
			// from bond to bond: branches here were mispredicted, perf: the largest part of a
			// single-slip projection); sgn = +1 for tau > 0, else -1, as a comparison
			static constexpr double kSign[2] = { -1.0, 1.0 };
			int                     k        = 0;
			if (pass == 0)
				for (int j = 0; j < n; ++j) {
					const bool w = (warm >> j) & 1, neg = (warm >> (SlipSet::kMax + j)) & 1;
					sgn[j]       = w ? kSign[!neg] : kSign[tau[j] > 0];
					in[j]        = w;
					k += w;
				}
			else
				for (int j = 0; j < n; ++j) {
					const double tj = tau[j];
					const bool   vi = std::abs(tj) > T;
					sgn[j]          = kSign[tj > 0];
					in[j]           = vi;
					k += vi;
				}
			for (int attempt = 0; attempt < (pass == 0 ? 1 : Faces::kAttempts) && k > 0; ++attempt) {
				int* const    idx = out.idx;
				double* const v   = out.v;
				int           m   = 0;
				for (int j = 0; j < n; ++j) idx[m] = j, m += in[j];
				f.solve(idx, m, sgn, v);
				double vMax = 0;
				for (int i = 0; i < m; ++i) vMax = std::max(vMax, std::abs(v[i]));
				if (!(vMax > 0)) break;
				bool dropped = false;
				for (int i = 0; i < m; ++i)
					if (sgn[idx[i]] * v[i] < -1e-12 * vMax) in[idx[i]] = false, --k, dropped = true; // would un-slip: drop
				if (dropped) continue;
				f.prepareCheck(idx, m, v);
				int    worst = -1;
				double over = T * (1 + 1e-11), tw = 0;
				f.worstOutside(in, n, over, worst, tw);
				if (worst >= 0) { // a system outside the set is now beyond the strength: add it
					sgn[worst] = tw > 0 ? 1.0 : -1.0;
					in[worst] = true, ++k;
					continue;
				}
				if (!f.reachable(idx, m, sgn)) break; // faces not all reachable
				out.m   = m;
				out.key = setKey(idx, m, sgn);
				return true;
			}
		}
		return false;
	}

	// The faces of one bond's systems in y-space (y = L^-1 sigma, a_j = L^T p_j), in units of
	// the strength (faces at sgn a . y = 1), each set factorised when it is met (grain-boundary
	// bonds): the signed slips v_i = sgn_i mu_i, mu = G^+ (N^T yt - 1), G = N^T N, N = [sgn_i a_i]
	// (complete orthogonal decomposition: minimum-norm multipliers on degenerate sets).
	// The Gram matrix G of a set's faces solved for the minimum-norm multipliers: by Cholesky
	// when the set is clearly independent (every pivot L_ii^2 >= 1e-10 G_ii: each face normal at
	// least 1e-5 rad out of the span of the others; then the solution is unique and the same as
	// the complete orthogonal decomposition's, to round-off), else by the complete orthogonal
	// decomposition (degenerate sets: the minimum-norm solution). Cholesky is a few times
	// cheaper for the small sets of grain-boundary bonds (1-4 systems).
	template <class Rhs, class Sol>
	inline void solveGram(const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, SlipSet::kMax, SlipSet::kMax>& G, const Rhs& rhs, Sol& mu)
	{
		const int m = static_cast<int>(G.rows());
		Eigen::LLT<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, SlipSet::kMax, SlipSet::kMax>> llt(G);
		bool ok = llt.info() == Eigen::Success;
		for (int i = 0; ok && i < m; ++i) {
			const double l = llt.matrixLLT()(i, i);
			ok             = l * l >= 1e-10 * G(i, i);
		}
		if (ok) mu = llt.solve(rhs);
		else
			mu = G.completeOrthogonalDecomposition().solve(rhs);
	}

	struct YFaces {
		const std::array<Vec6, SlipSet::kMax>& a;
		Vec6                                   yt, yh;
		double                                 tau[SlipSet::kMax];
		// guessActiveSet's corrections (drop / add) of a cold start: 24 systems of two grains need
		// more than one grain's 12 (measured, random grain-boundary bonds just past yield: 2.0 %
		// of them ran the full solver after 4, 0.1 % after 12)
		static constexpr int kAttempts = 12;
		void solve(const int* idx, int m, const double* sgn, double* v)
		{
			using VecK = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, SlipSet::kMax, 1>;
			Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, SlipSet::kMax> N(6, m);
			for (int i = 0; i < m; ++i) N.col(i) = sgn[idx[i]] * a[idx[i]];
			VecK rhs(m), mu(m);
			for (int i = 0; i < m; ++i) rhs[i] = sgn[idx[i]] * tau[idx[i]] - 1;
			if (m == 1)
				mu[0] = rhs[0] / N.col(0).squaredNorm();
			else {
				const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, SlipSet::kMax, SlipSet::kMax> G = N.transpose() * N;
				solveGram(G, rhs, mu);
			}
			for (int i = 0; i < m; ++i) v[i] = sgn[idx[i]] * mu[i];
		}
		void prepareCheck(const int* idx, int m, const double* v)
		{
			yh = yt;
			for (int i = 0; i < m; ++i) yh -= v[i] * a[idx[i]];
		}
		double shear(int j) const { return a[j].dot(yh); }
		// the system outside the set (in) with the largest |shear| above over (worst, its shear tw)
		void worstOutside(const bool* in, int n, double& over, int& worst, double& tw) const
		{
			for (int j = 0; j < n; ++j) {
				if (in[j]) continue;
				const double tj = shear(j);
				if (std::abs(tj) > over) over = std::abs(tj), worst = j, tw = tj;
			}
		}
		bool   reachable(const int* idx, int m, const double* sgn) const
		{
			for (int i = 0; i < m; ++i)
				if (std::abs(sgn[idx[i]] * a[idx[i]].dot(yh) - 1) > 1e-11) return false;
			return true;
		}
		// hardening on a set (detail::hardenOnSet): yTrAbs, nSys: the trial (absolute units) and the
		// number of systems, set by the caller; the faces at another strength t; the strength in the
		// faces' units (1) and the factor from solve's slips to absolute ones (t)
		Vec6   yTrAbs = Vec6::Zero();
		int    nSys   = 0;
		void   setStrength(double t)
		{
			yt = yTrAbs / t;
			for (int j = 0; j < nSys; ++j) tau[j] = a[j].dot(yt);
		}
		const double* shears() const { return tau; }
		static double faceUnits(double) { return 1.0; }
		static double slipScale(double t) { return t; }
		// a set's slips at any strength t, absolute: lambda = t v = v0 - t w with
		// v0 = D G^+ D (a . yTr), w = D G^+ D 1 (D = diag(sgn); the same minimum-norm
		// multipliers as solve), both from one factorisation
		void slopes(const int* idx, int m, const double* sgn, double* v0, double* w) const
		{
			using MatK = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, SlipSet::kMax, SlipSet::kMax>;
			Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, SlipSet::kMax> N(6, m);
			for (int i = 0; i < m; ++i) N.col(i) = sgn[idx[i]] * a[idx[i]];
			Eigen::Matrix<double, Eigen::Dynamic, 2, 0, SlipSet::kMax, 2> rhs(m, 2), mu(m, 2);
			for (int i = 0; i < m; ++i) rhs(i, 0) = sgn[idx[i]] * a[idx[i]].dot(yTrAbs), rhs(i, 1) = 1;
			if (m == 1) mu = rhs / N.col(0).squaredNorm();
			else {
				const MatK G = N.transpose() * N;
				solveGram(G, rhs, mu);
			}
			for (int i = 0; i < m; ++i) v0[i] = sgn[idx[i]] * mu(i, 0), w[i] = sgn[idx[i]] * mu(i, 1);
		}
	};

	// guessActiveSet on one bond's systems in y-space (see YFaces): y the returned point,
	// lambdaSigned the slips (y = yTr - sum lambda_j a_j); warm/key: guessActiveSet's warm start
	// and the accepted set's key
	inline bool projectGuessed(const Vec6& yTr, const std::array<Vec6, SlipSet::kMax>& a, int n, double t, Vec6& y,
	                           std::array<double, SlipSet::kMax>& lambdaSigned, int& nActive, uint64_t warm = 0, uint64_t* key = nullptr)
	{
		YFaces f{ a, yTr / t, Vec6::Zero(), {} };
		for (int j = 0; j < n; ++j) f.tau[j] = a[j].dot(f.yt);
		GuessedSet g;
		if (!guessActiveSet(f, f.tau, n, 1.0, warm, g)) return false;
		y = t * f.yh;
		lambdaSigned.fill(0);
		nActive = 0;
		for (int i = 0; i < g.m; ++i) {
			lambdaSigned[g.idx[i]] = t * g.v[i];
			if (g.sgn[g.idx[i]] * g.v[i] > 0) ++nActive;
		}
		if (key) *key = g.key;
		return true;
	}
} // namespace detail

// A rigorous, frame-free elastic screen: for any slip system (unit s, m, s . m = 0)
//     |tau| = |s . sigma . m| = |sym(s (x) m) : dev sigma| <= |sym(s (x) m)| |dev sigma| = |dev sigma| / sqrt 2
// (Cauchy-Schwarz; the trace drops out because s . m = 0), so a stress whose deviator is
// below sqrt 2 tauC cannot slip on any system of any grain, in any frame. Bonds far below
// their strength are decided with 15 flops instead of rotating the stress into the crystal
// and resolving it on 12 or 24 systems. The margin (1 - 1e-12) keeps round-off of the two
// computations from ever deciding differently: when the screen says elastic, the full
// check would say so too, so results are unchanged.
inline bool belowAnySchmidLimit(const Mat3& sigma, double tauC)
{
	const double p   = sigma.trace() / 3.0;
	const double dxx = sigma(0, 0) - p, dyy = sigma(1, 1) - p, dzz = sigma(2, 2) - p;
	const double sxy = 0.5 * (sigma(0, 1) + sigma(1, 0)), sxz = 0.5 * (sigma(0, 2) + sigma(2, 0)), syz = 0.5 * (sigma(1, 2) + sigma(2, 1));
	const double dev2 = dxx * dxx + dyy * dyy + dzz * dzz + 2 * (sxy * sxy + sxz * sxz + syz * syz);
	return 0.5 * dev2 <= tauC * tauC * (1 - 1e-12);
}

namespace detail {
	// the projection at a fixed strength, given the Cholesky factor L of the moduli (C = L L^T)
	// and the transformed systems a_j = L^T p_j (each guessed set factorised here)
	inline SlipProjection projectSchmidPrepared(const Vec6& sigmaTrial, const SlipSet& set, const Mat6& L, const std::array<Vec6, SlipSet::kMax>& a,
	                                            double tauC, uint64_t warm = 0)
	{
		SlipProjection out;
		out.tauC   = tauC;
		out.stress = sigmaTrial;
		double tmax = 0;
		for (int j = 0; j < set.n; ++j) tmax = std::max(tmax, std::abs(set.p[j].dot(sigmaTrial)));
		if (tmax <= tauC) return out; // elastic
		const Vec6 yTr = L.triangularView<Eigen::Lower>().solve(sigmaTrial);
		Vec6       y;
		int        iters = 0;
		if (!projectGuessed(yTr, a, set.n, tauC, y, out.dGamma, out.active, warm, &out.set))
			projectPolytope(yTr, a, set.n, tauC, y, out.dGamma, out.active, iters);
		out.iterations = iters;
		out.stress     = L * y;
		out.elastic    = false;
		out.dGammaSum  = 0;
		for (int j = 0; j < set.n; ++j) out.dGammaSum += std::abs(out.dGamma[j]);
		return out;
	}
} // namespace detail

// Return mapping at a fixed strength tauC > 0. C: local elastic moduli (Voigt, engineering
// shear strains, same frame as the systems), symmetric positive definite.
inline SlipProjection projectSchmid(const Vec6& sigmaTrial, const Eigen::LLT<Mat6>& C, const SlipSet& set, double tauC)
{
	const Mat6                      L = C.matrixL();
	std::array<Vec6, SlipSet::kMax> a;
	for (int j = 0; j < set.n; ++j) a[j] = L.transpose() * set.p[j];
	return detail::projectSchmidPrepared(sigmaTrial, set, L, a, tauC);
}

// A list of slip systems with its local moduli, prepared once for all the bonds that share them
// (every one-grain bond of a crystal, solved in the crystal frame: bond_slip.hpp): the Cholesky
// factor and the transformed systems (for the full solver), the Schmid rows p_j, the moduli's
// images C p_j and the coupling H_ij = p_i . C p_j of the stress-space projection
// (detail::FaceOperators), and the cache of face operators of the active sets met so far. The
// projection is the same as projectSchmid's with the same systems and moduli (to round-off: the
// cached operators give the same minimum-norm solution). Not thread-safe: one per thread.
struct SlipBasis {
	SlipSet                         set;
	Eigen::LLT<Mat6>                C;
	Mat6                            L;
	std::array<Vec6, SlipSet::kMax> a;
	detail::FaceOperators           ops;
	double                          P[SlipSet::kMax][6]; // p_j, plain doubles
	double                          Cp[SlipSet::kMax][6]; // C p_j
	std::vector<double>             H;                    // n x n row-major, p_i . C p_j
	SlipBasis(const SlipSet& s, const Mat6& moduli) : set(s), C(moduli), L(C.matrixL())
	{
		if (C.info() != Eigen::Success) throw std::invalid_argument("SlipBasis: local moduli not positive definite");
		const int n = set.n;
		for (int j = 0; j < n; ++j) {
			a[j]         = L.transpose() * set.p[j];
			const Vec6 c = moduli * set.p[j];
			for (int i = 0; i < 6; ++i) P[j][i] = set.p[j][i], Cp[j][i] = c[i];
		}
		H.resize(static_cast<size_t>(n) * n);
		for (int i = 0; i < n; ++i)
			for (int j = 0; j < n; ++j) H[i * n + j] = a[i].dot(a[j]); // = p_i . C p_j, symmetric
		findSchmidPattern();
	}

	// The FCC Schmid rows in the crystal frame have four non-zero entries each, all of one size
	// a = (1/sqrt 2)(1/sqrt 3) rounded, with signs: p_j . sigma is then the sum, in the order of
	// the row, of four of the twelve numbers +-(a sigma_i), which are six products shared by all
	// twelve systems. The same products and the same sums as the full dot product (the skipped
	// terms are exact zeros), so the same bits, with 6 multiplications and 36 additions instead
	// of 72 multiply-adds. resolveTrial writes those sums out for the list of slip_systems.hpp in
	// the crystal frame; used when the list's rows have exactly that pattern (checked here),
	// else the plain product. (A table-driven form of the same sums, indices looked up per term,
	// measured slower than the plain product: 35 against 29 ns.)
	bool patterned = false;
	int  pat[SlipSet::kMax][4]; // index into (+a sigma_0..5, -a sigma_0..5)
	double patA = 0;
	void findSchmidPattern()
	{
		patterned = set.n > 0;
		patA      = 0;
		for (int j = 0; patterned && j < set.n; ++j) {
			int k = 0;
			for (int i = 0; i < 6 && patterned; ++i) {
				const double v = P[j][i];
				if (v == 0) continue;
				if (patA == 0) patA = std::abs(v);
				if (std::abs(v) != patA || k == 4) patterned = false;
				else pat[j][k++] = i + (v < 0 ? 6 : 0);
			}
			if (k != 4) patterned = false;
		}
		// resolveTrial writes the sums out for the FCC list in its order (slip_systems.hpp)
		static constexpr int kFcc[kFccSystems][4] = { { 1, 8, 10, 5 }, { 6, 2, 3, 11 }, { 0, 7, 9, 4 }, { 1, 8, 4, 11 }, { 6, 2, 3, 5 }, { 6, 1, 3, 4 },
			                                          { 7, 2, 4, 5 }, { 0, 8, 3, 11 }, { 0, 7, 3, 4 }, { 1, 8, 4, 5 },  { 0, 8, 3, 5 }, { 0, 7, 3, 10 } };
		patterned = patterned && set.n == kFccSystems;
		for (int j = 0; patterned && j < kFccSystems; ++j)
			for (int k = 0; k < 4; ++k) patterned = patterned && pat[j][k] == kFcc[j][k];
	}
};

// A trial stress (Voigt, the basis' frame) resolved on a basis' systems once, for the
// projections at any strength (the hardening iterations project the same trial several times)
struct BasisTrial {
	Vec6   stress;
	double tau[SlipSet::kMax]; // p_j . stress
	double tmax = 0;           // max |tau_j|
};

inline void resolveTrial(const SlipBasis& b, const Vec6& s, BasisTrial& tr)
{
	tr.stress = s;
	const double s0 = s[0], s1 = s[1], s2 = s[2], s3 = s[3], s4 = s[4], s5 = s[5];
	double       tmax = 0;
	if (b.patterned) { // the FCC rows in the crystal frame (SlipBasis::findSchmidPattern): the same bits
		const double a = b.patA;
		const double q0 = a * s0, q1 = a * s1, q2 = a * s2, q3 = a * s3, q4 = a * s4, q5 = a * s5;
		double* const t = tr.tau;
		t[0] = q1 + (-q2) + (-q4) + q5;
		t[1] = (-q0) + q2 + q3 + (-q5);
		t[2] = q0 + (-q1) + (-q3) + q4;
		t[3] = q1 + (-q2) + q4 + (-q5);
		t[4] = (-q0) + q2 + q3 + q5;
		t[5] = (-q0) + q1 + q3 + q4;
		t[6] = (-q1) + q2 + q4 + q5;
		t[7] = q0 + (-q2) + q3 + (-q5);
		t[8] = q0 + (-q1) + q3 + q4;
		t[9] = q1 + (-q2) + q4 + q5;
		t[10] = q0 + (-q2) + q3 + q5;
		t[11] = q0 + (-q1) + q3 + (-q4);
		for (int j = 0; j < kFccSystems; ++j) tmax = std::max(tmax, std::abs(t[j]));
		tr.tmax = tmax;
		return;
	}
	for (int j = 0; j < b.set.n; ++j) {
		const double* p = b.P[j];
		const double  t = p[0] * s0 + p[1] * s1 + p[2] * s2 + p[3] * s3 + p[4] * s4 + p[5] * s5;
		tr.tau[j]       = t;
		tmax            = std::max(tmax, std::abs(t));
	}
	tr.tmax = tmax;
}

namespace detail {
	// The faces of a prepared basis in stress space (FaceOperators): the signed slips of a set,
	// dgamma_set = H_set^+ (tau_set - t sgn_set), from the set's cached operator, and the other
	// systems' shears tau'_j = tau_j - sum_i H_ji dgamma_i; whether the set's faces are all
	// reached was decided when its operator was made. A few multiply-adds per attempt: slips
	// m x m, the other systems' shears (n - m) x m.
	struct BasisFaces {
		static constexpr int       kAttempts = 4; // guessActiveSet's corrections of a cold start (YFaces)
		SlipBasis&                 b;
		const double*              tau;
		double                     t;
		const FaceOperators::Op*   op = nullptr;
		const double*              dg  = nullptr;
		void solve(const int* idx_, int m_, const double* sgn, double* v)
		{
			op = &b.ops.get(idx_, m_, b.H.data(), b.set.n);
			double r[SlipSet::kMax];
			for (int i = 0; i < m_; ++i) r[i] = tau[idx_[i]] - t * sgn[idx_[i]], v[i] = 0;
			// v = H_set^+ r by columns: each v_i the same sum in the same order as a row's dot product
			const double* S = op->S.data();
			for (int c = 0; c < m_; ++c) {
				const double  rc  = r[c];
				const double* col = S + c * m_;
				for (int i = 0; i < m_; ++i) v[i] += col[i] * rc;
			}
		}
		void prepareCheck(const int*, int, const double* v) { dg = v; }
		// the Kuhn-Tucker check of the systems outside the set: tau'_j = tau_j - H(j, set) dgamma,
		// one (n - m) x m column update (in is the set op was made for)
		void worstOutside(const bool*, int, double& over, int& worst, double& tw) const
		{
			const int     m = op->m, no = op->nOut;
			const int*    out = op->out;
			const double* Hc  = op->Hc.data();
			double        x[SlipSet::kMax];
			for (int q = 0; q < no; ++q) x[q] = tau[out[q]];
			for (int i = 0; i < m; ++i) {
				const double  d   = dg[i];
				const double* col = Hc + i * no;
				for (int q = 0; q < no; ++q) x[q] -= col[q] * d;
			}
			for (int q = 0; q < no; ++q)
				if (std::abs(x[q]) > over) over = std::abs(x[q]), worst = out[q], tw = x[q];
		}
		bool reachable(const int*, int, const double* sgn) const { return b.ops.reachable(*op, sgn, b.H.data(), b.set.n); }
		// hardening on a set (detail::hardenOnSet): the faces at another strength t, the shears
		// (which do not depend on it), the strength in the faces' units (t), the factor from
		// solve's slips to absolute ones (1); a set's slips at any strength t, v0 - t w with
		// v0 = H_set^+ tau_set, w = H_set^+ sgn_set (its cached operator)
		void          setStrength(double t_) { t = t_; }
		const double* shears() const { return tau; }
		static double faceUnits(double t_) { return t_; }
		static double slipScale(double) { return 1.0; }
		void          slopes(const int* idx_, int m_, const double* sgn, double* v0, double* w)
		{
			const FaceOperators::Op& o = b.ops.get(idx_, m_, b.H.data(), b.set.n);
			const double*            S = o.S.data();
			for (int i = 0; i < m_; ++i) {
				double x = 0, y = 0;
				for (int c = 0; c < m_; ++c) x += S[c * m_ + i] * tau[idx_[c]], y += S[c * m_ + i] * sgn[idx_[c]];
				v0[i] = x, w[i] = y;
			}
		}
	};

	// Implicit hardening on one set of faces (slipReturn): on a set accepted by guessActiveSet
	// the slips are linear in the strength, v(t) = v0 - t w (slopes), and sgn_i v_i >= 0, so
	// the accumulated slip of the step is sum |dgamma| = A - B t with A = sgn . v0,
	// B = sgn . w >= 0 (w = H_set^+ sgn, H^+ positive semi-definite), and the strength at the
	// end of the step solves t = tauC(Gamma0 + A - B t). Linear hardening: in closed form.
	// Voce: g(t) = tauC(Gamma0 + A - B t) - t decreases and is concave in t, g(tLo) > 0 at the
	// strength the step started from, so Newton's first step lands at or right of the root and
	// the next ones descend onto it (bracketed, to round-off). Returns NaN when g(tLo) <= 0 on
	// this set (the caller then falls back to the general iteration).
	inline double strengthOnSet(const Hardening& h, double GA, double B, double tLo)
	{
		if (h.law == HardeningLaw::Linear) {
			const double t = (h.tau0 + h.h0 * GA) / (1 + h.h0 * B);
			return t > tLo ? t : std::numeric_limits<double>::quiet_NaN();
		}
		const double span = h.tauSat - h.tau0; // > 0: tauSat = tau0 never gets here (no hardening)
		const double hb   = h.h0 * B;
		double       t = tLo, lo = tLo, hi = std::numeric_limits<double>::infinity();
		for (int k = 0; k < 100; ++k) {
			const double e = std::exp(-h.h0 * (GA - B * t) / span);
			const double g = h.tauSat - span * e - t;
			if (g == 0) return t;
			if (g > 0) lo = t;
			else {
				if (k == 0) return std::numeric_limits<double>::quiet_NaN();
				hi = t;
			}
			const double gp = 1 + hb * e; // -g'
			double       tn = t + g / gp;
			// Newton's error after the step: |g''| / (2 |g'|) (tn - t)^2, g'' = -hb^2 e / span; |g''|
			// grows with t, so from the right of the root (every step but the first) this bounds it
			if (k > 0 && 0.5 * hb * hb * e / span / gp * (tn - t) * (tn - t) <= 1e-17 * t) return tn;
			if (!(tn > lo && tn < hi)) {
				if (!(hi - lo > 4e-16 * t)) return tn > lo && tn < hi ? tn : 0.5 * (lo + hi);
				tn = 0.5 * (lo + hi);
			}
			t = tn;
		}
		return t;
	}

	// The hardening step on guessed sets: the set accepted at the starting strength t0, then the
	// strength on it (strengthOnSet), then the same Kuhn-Tucker acceptance at that strength
	// (guessActiveSet warm-started on the set: one attempt; when the set has changed, the cold
	// guess at that strength and the strength on the new set, a few times). An accepted point
	// is the projection at a strength that satisfies the hardening law on it, i.e. the solution
	// of the implicit return mapping (unique), to round-off: what slipReturnWith's iteration
	// over whole projections converges to, in one or two projections instead of four to eight.
	// false: no set found (the caller runs slipReturnWith). g: the set, its slips in the faces'
	// units at the strength t.
	template <class Faces>
	bool hardenedGuess(Faces& f, int n, const Hardening& h, double Gamma0, double t0, uint64_t warm, GuessedSet& g, double& t)
	{
		if (!guessActiveSet(f, f.shears(), n, f.faceUnits(t0), warm, g)) return false;
		double G = 0;
		for (int i = 0; i < g.m; ++i) G += std::abs(g.v[i]);
		G *= f.slipScale(t0);
		t = t0;
		if (h.tauC(Gamma0 + G) - t0 <= 1e-14 * t0) return true; // slipReturnWith's exit: no hardening to speak of
		for (int pass = 0; pass < 4; ++pass) {
			double v0[SlipSet::kMax], w[SlipSet::kMax], A = 0, B = 0;
			f.slopes(g.idx, g.m, g.sgn, v0, w);
			for (int i = 0; i < g.m; ++i) A += g.sgn[g.idx[i]] * v0[i], B += g.sgn[g.idx[i]] * w[i];
			const double tn = strengthOnSet(h, Gamma0 + A, B, t0);
			if (!(tn > t0) || !std::isfinite(tn)) return false;
			f.setStrength(tn);
			const uint64_t key = g.key;
			if (!guessActiveSet(f, f.shears(), n, f.faceUnits(tn), key, g)) return false;
			if (g.key == key) {
				t = tn;
				return true;
			}
		}
		return false;
	}

	// guessActiveSet on a prepared basis, in stress space (BasisFaces): the slips into out
	inline bool projectBasisGuessed(const BasisTrial& tr, SlipBasis& b, double t, SlipProjection& out, uint64_t warm = 0)
	{
		BasisFaces f{ b, tr.tau, t };
		GuessedSet g;
		if (!guessActiveSet(f, tr.tau, b.set.n, t, warm, g)) return false;
		out.active = 0;
		for (int i = 0; i < g.m; ++i) {
			out.dGamma[g.idx[i]] = g.v[i];
			if (g.sgn[g.idx[i]] * g.v[i] > 0) ++out.active;
		}
		out.set = g.key;
		return true;
	}

	// the full (Lawson-Hanson) solver on a basis, in its y-space (rare: when no guess passes)
	CRYSTAL_BOND_COLD inline void projectBasisFull(const BasisTrial& tr, const SlipBasis& b, double t, SlipProjection& out)
	{
		const Vec6 yTr = b.L.triangularView<Eigen::Lower>().solve(tr.stress);
		Vec6       y;
		out.dGamma.fill(0);
		projectPolytope(yTr, b.a, b.set.n, t, y, out.dGamma, out.active, out.iterations);
		out.stress = b.L * y;
	}

	// projection at a fixed strength t of a resolved trial; wantStress: also the returned
	// stress (else out.stress is left at the trial: the slip step of a bond needs only the slips)
	inline void projectBasisInto(const BasisTrial& tr, SlipBasis& b, double t, bool wantStress, uint64_t warm, SlipProjection& out);
	inline SlipProjection projectBasis(const BasisTrial& tr, SlipBasis& b, double t, bool wantStress, uint64_t warm = 0)
	{
		SlipProjection out;
		projectBasisInto(tr, b, t, wantStress, warm, out);
		return out;
	}
	// the same into out (a default SlipProjection)
	inline void projectBasisInto(const BasisTrial& tr, SlipBasis& b, double t, bool wantStress, uint64_t warm, SlipProjection& out)
	{
		out.tauC   = t;
		out.stress = tr.stress;
		if (tr.tmax <= t) return; // elastic
		out.elastic = false;
		if (projectBasisGuessed(tr, b, t, out, warm)) {
			if (wantStress)
				for (int j = 0; j < b.set.n; ++j)
					if (out.dGamma[j] != 0)
						for (int i = 0; i < 6; ++i) out.stress[i] -= out.dGamma[j] * b.Cp[j][i];
		} else
			projectBasisFull(tr, b, t, out);
		out.dGammaSum = 0;
		for (int j = 0; j < b.set.n; ++j) out.dGammaSum += std::abs(out.dGamma[j]);
	}
} // namespace detail

inline SlipProjection projectSchmid(const Vec6& sigmaTrial, SlipBasis& b, double tauC)
{
	BasisTrial tr;
	resolveTrial(b, sigmaTrial, tr);
	return detail::projectBasis(tr, b, tauC, true);
}

namespace detail {
	// Return mapping with implicit isotropic hardening over a projection at fixed strength,
	// project(t) (see slipReturn below)
	template <class Project>
	SlipProjection slipReturnWith(Project&& project, const Hardening& h, double Gamma0)
	{
		const double   t0 = h.tauC(Gamma0);
		SlipProjection lo = project(t0);
		if (lo.elastic || h.law == HardeningLaw::Perfect || h.h0 == 0) return lo;
		double         tLo = t0, gLo = h.tauC(Gamma0 + lo.dGammaSum) - t0;
		if (gLo <= 1e-14 * t0) return lo;
		double         tHi = t0 + gLo;
		SlipProjection hi  = project(tHi);
		double         gHi = h.tauC(Gamma0 + hi.dGammaSum) - tHi;
		int            iters = lo.iterations + hi.iterations, side = 0;
		for (int k = 0; k < 100; ++k) {
			if (std::abs(gHi) <= 1e-13 * tHi || hi.elastic) break;
			const double   t   = (tLo * gHi - tHi * gLo) / (gHi - gLo);
			SlipProjection mid = project(t);
			iters += mid.iterations;
			const double g = h.tauC(Gamma0 + mid.dGammaSum) - t;
			if (g > 0) { // root above t
				tLo = t, gLo = g;
				if (side == -1) gHi *= 0.5; // Illinois: keep the stale end from stalling
				side = -1;
			} else {
				tHi = t, gHi = g, hi = mid;
				if (side == 1) gLo *= 0.5;
				side = 1;
			}
			if (std::abs(tHi - tLo) <= 1e-14 * tHi) break;
		}
		hi.iterations = iters;
		return hi;
	}
} // namespace detail

// Return mapping with implicit isotropic hardening: tau_c at the end of the step is
// tau_c(Gamma0 + sum |delta gamma|). The strength t solves g(t) = tauC(Gamma0 + slip(t)) - t
// = 0; g decreases with t (a larger strength needs less slip) and is bracketed by
// [tauC(Gamma0), tauC(Gamma0 + slip at tauC(Gamma0))]: Illinois regula falsi on it.
// warm: the guessed-set warm start of every projection tried (detail::guessActiveSet); the
// result's .set is the set it was accepted on.
// With hardening (linear, Voce) the strength is found on the guessed set itself
// (detail::hardenedGuess: one or two projections); slipReturnWith's iteration over whole
// projections remains the fallback when no guessed set is accepted. Perfect plasticity: one
// projection, as before.
inline SlipProjection slipReturn(const Vec6& sigmaTrial, const Eigen::LLT<Mat6>& C, const SlipSet& set, const Hardening& h, double Gamma0,
                                 uint64_t warm = 0)
{
	const Mat6                      L = C.matrixL();
	std::array<Vec6, SlipSet::kMax> a;
	for (int j = 0; j < set.n; ++j) a[j] = L.transpose() * set.p[j];
	const auto general = [&] {
		return detail::slipReturnWith([&](double t) { return detail::projectSchmidPrepared(sigmaTrial, set, L, a, t, warm); }, h, Gamma0);
	};
	if (h.law == HardeningLaw::Perfect || h.h0 == 0) return general();
	const double t0   = h.tauC(Gamma0);
	double       tmax = 0;
	for (int j = 0; j < set.n; ++j) tmax = std::max(tmax, std::abs(set.p[j].dot(sigmaTrial)));
	if (tmax <= t0) return general(); // elastic
	const Vec6     yTr = L.triangularView<Eigen::Lower>().solve(sigmaTrial);
	detail::YFaces f{ a, yTr / t0, Vec6::Zero(), {} };
	f.yTrAbs = yTr, f.nSys = set.n;
	for (int j = 0; j < set.n; ++j) f.tau[j] = a[j].dot(f.yt);
	detail::GuessedSet g;
	double             t = t0;
	if (!detail::hardenedGuess(f, set.n, h, Gamma0, t0, warm, g, t)) return general();
	SlipProjection out;
	out.tauC    = t;
	out.elastic = false;
	out.set     = g.key;
	for (int i = 0; i < g.m; ++i) {
		out.dGamma[g.idx[i]] = t * g.v[i];
		if (g.sgn[g.idx[i]] * g.v[i] > 0) ++out.active;
	}
	out.stress = L * (t * f.yh);
	for (int j = 0; j < set.n; ++j) out.dGammaSum += std::abs(out.dGamma[j]);
	return out;
}

// the same with a prepared basis (cached face operators): the trial is resolved once for all
// the strengths tried; wantStress false: out.stress is left at the trial (slips only)
inline SlipProjection slipReturn(const BasisTrial& tr, SlipBasis& b, const Hardening& h, double Gamma0, bool wantStress = true, uint64_t warm = 0)
{
	const auto general = [&] { return detail::slipReturnWith([&](double t) { return detail::projectBasis(tr, b, t, wantStress, warm); }, h, Gamma0); };
	if (h.law == HardeningLaw::Perfect || h.h0 == 0) return general();
	const double t0 = h.tauC(Gamma0);
	if (tr.tmax <= t0) return general(); // elastic
	detail::BasisFaces f{ b, tr.tau, t0 };
	detail::GuessedSet g;
	double             t = t0;
	if (!detail::hardenedGuess(f, b.set.n, h, Gamma0, t0, warm, g, t)) return general();
	SlipProjection out;
	out.tauC    = t;
	out.stress  = tr.stress;
	out.elastic = false;
	out.set     = g.key;
	for (int i = 0; i < g.m; ++i) {
		out.dGamma[g.idx[i]] = g.v[i];
		if (g.sgn[g.idx[i]] * g.v[i] > 0) ++out.active;
	}
	if (wantStress)
		for (int j = 0; j < b.set.n; ++j)
			if (out.dGamma[j] != 0)
				for (int i = 0; i < 6; ++i) out.stress[i] -= out.dGamma[j] * b.Cp[j][i];
	for (int j = 0; j < b.set.n; ++j) out.dGammaSum += std::abs(out.dGamma[j]);
	return out;
}
inline SlipProjection slipReturn(const Vec6& sigmaTrial, SlipBasis& b, const Hardening& h, double Gamma0)
{
	BasisTrial tr;
	resolveTrial(b, sigmaTrial, tr);
	return slipReturn(tr, b, h, Gamma0, true);
}

// The plastic distortion increment sum_a delta gamma_a s_a (x) m_a of a projection: applied
// to a bond vector l it gives the relative displacement of the bond's ends that the slip
// produces (crystal-plasticity kinematics, beta_p = gamma s (x) m).
inline Mat3 plasticDistortion(const SlipProjection& r, const SlipSet& set)
{
	Mat3 B = Mat3::Zero();
	for (int j = 0; j < set.n; ++j)
		if (r.dGamma[j] != 0) B += r.dGamma[j] * set.s[j] * set.m[j].transpose();
	return B;
}

} // namespace crystal_bond
