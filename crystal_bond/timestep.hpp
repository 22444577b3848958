// crystal_bond/timestep.hpp -- the largest eigenfrequency of a bonded system by Lanczos.
//
// Why: the leapfrog integration of the undamped bonded system is stable for
// dt < 2/omega_max, omega_max^2 the largest eigenvalue of the mass-normalised stiffness
// M^-1/2 H M^-1/2 (6 DOF per body). The Gershgorin bound of bond.hpp is rigorous but measured
// 2.6-3.0x below the true limit (tests/yade/case_timestep.py), so runs took ~2.8x more steps
// than needed. Here omega_max^2 is estimated from Hessian-vector products alone (no matrix is
// assembled): every bond's 12x12 block, translations and rotations, by central differences of
// the very forces and torques the engines integrate (evaluateForces), and the volumetric
// term's exact Hessian at the current state (volumetric.hpp). Lanczos converges to the top
// eigenvalue in a few tens of products, almost independently of the system size.
//
// Safety (docs/theory.md, 'Critical time step'): the top Ritz value theta_k is a Rayleigh
// quotient, a LOWER bound of omega_max^2, so 2/sqrt(theta_k) is an upper bound of the stable
// step. The reported step is
//     dt = safetyFactor * 2/sqrt(theta_k),
// run for at least k_min iterations from a random start, where k_min makes the theorem of
// Kuczynski and Wozniakowski (SIAM J. Matrix Anal. Appl. 13 (1992) 1094) hold:
//     P{ theta_k < (1 - eps) lambda_max } <= 1.648 sqrt(n) exp(-sqrt(eps) (2k - 1))
// with eps = 1 - safetyFactor^2 and P <= failureProbability. That is: dt exceeds the linear
// stability limit for at most a fraction failureProbability of start vectors. The start is
// fixed and seeded (a hash of the seed and each DOF's global index), so the estimate does not
// depend on the machine, the thread count or, under MPI, the domain decomposition.
//
// Engine-neutral: an engine fills a FrequencySystem (bodies' inverse square-root masses,
// bonds with their current state, volumetric sites) and calls estimateCriticalTimeStep; an
// MPI engine would call lanczosLargest with its own distributed product and reduced dot.
#pragma once

#include "bond.hpp"
#include "volumetric.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace crystal_bond {

// One bond as the product needs it: the bond (same members as BondState), its plastic state
// (zero for elastic bonds), the two bodies' indices and the current state of the pair.
struct FrequencyBond : BondState {
	Vec3   plasticDisp = Vec3::Zero(); // d_p (reference frame), as bond_slip.hpp
	Vec3   plasticRot  = Vec3::Zero(); // psi_p (reference frame), as failure.hpp
	size_t a = 0, b = 0;               // body indices
	Vec3   branch = Vec3::Zero();      // x_b - x_a now (b shifted by the periodic cell)
	Quat   Da = Quat::Identity(), Db = Quat::Identity(); // rotations since formation
};

// One volumetric site (volumetric.hpp): its body, the neighbours, their current bond vectors
// l_j = x_j - x_i (periodic shift included), g_j = A^-1 l0_j and coeff = lambda_v V_i.
struct FrequencySite {
	size_t              centre = 0;
	std::vector<size_t> nb;
	std::vector<Vec3>   l, g;
	double              coeff = 0;
};

struct FrequencySystem {
	// 6 per body: 1/sqrt(m) for the 3 translations, 1/sqrt(I) for the 3 rotations; 0 for a
	// DOF that does not move (fixed body): the estimate is then that of the free DOFs only.
	std::vector<double>        invSqrtMass;
	std::vector<FrequencyBond> bonds;
	std::vector<FrequencySite> sites;
	// each bond's 12x12 stiffness block (bondHessian), filled by prepareBondBlocks
	std::vector<Eigen::Matrix<double, 12, 12>, Eigen::aligned_allocator<Eigen::Matrix<double, 12, 12>>> blocks;
	size_t                     bodies() const { return invSqrtMass.size() / 6; }
	size_t                     freeDofs() const
	{
		size_t n = 0;
		for (double s : invSqrtMass) n += (s != 0);
		return n;
	}
};

// Rotation by the rotation vector w (exp map), as the integrators apply an angular increment.
inline Quat rotationFromVector(const Vec3& w)
{
	const double phi = w.norm();
	if (phi == 0) return Quat::Identity();
	const double s = std::sin(0.5 * phi) / phi;
	return Quat(std::cos(0.5 * phi), s * w[0], s * w[1], s * w[2]);
}

using Mat12 = Eigen::Matrix<double, 12, 12>;

// The 12x12 stiffness block of one bond at its current state, DOFs (translation a,
// rotation a, translation b, rotation b), rotations as the integrators apply them (a
// rotation vector w turns D into exp(w) D). Central differences of the generalised forces
// (-force, torqueA, force, torqueB) that evaluateForces returns, one column per DOF, at steps
// of 1e-6 of the bond's length and 1e-6 rad: truncation ~1e-12, round-off ~1e-11 relative
// (measured against the analytic linearisation at formation; the pair enters through its
// branch, not through absolute positions). Symmetrised: under load the torques about the
// midpoint are the energy's gradient only up to O(|psi|) (bond.hpp), and the skew part left
// out moves the eigenvalues only at second order, while Lanczos needs a symmetric operator.
template <class Bond>
Mat12 bondHessian(const Bond& b, const Vec3& branch, const Quat& Da, const Quat& Db)
{
	const double L = b.length0 > 0 ? b.length0 : branch.norm();
	Mat12        H;
	for (int c = 0; c < 12; ++c) {
		const int    part = c / 3, axis = c % 3; // 0 x_a, 1 theta_a, 2 x_b, 3 theta_b
		const double h    = (part % 2 == 0) ? 1e-6 * L : 1e-6;
		Eigen::Matrix<double, 12, 1> G[2];
		for (int s = 0; s < 2; ++s) {
			const double e = s == 0 ? h : -h;
			Vec3         dl = Vec3::Zero(), wa = Vec3::Zero(), wb = Vec3::Zero();
			if (part == 0) dl[axis] = -e;
			if (part == 2) dl[axis] = e;
			if (part == 1) wa[axis] = e;
			if (part == 3) wb[axis] = e;
			BondResponse r;
			evaluateForces(b, Vec3::Zero(), branch + dl, rotationFromVector(wa) * Da, rotationFromVector(wb) * Db, r);
			G[s] << -r.force, r.torqueA, r.force, r.torqueB;
		}
		H.col(c) = -(G[0] - G[1]) / (2 * h);
	}
	return 0.5 * (H + H.transpose());
}

// The bonds' blocks, computed once per estimate (24 force evaluations per bond, the cost of
// ~12 steps of the law); every product then costs a 12x12 product per bond.
inline void prepareBondBlocks(FrequencySystem& sys)
{
	sys.blocks.resize(sys.bonds.size());
	for (size_t k = 0; k < sys.bonds.size(); ++k) {
		const FrequencyBond& fb = sys.bonds[k];
		sys.blocks[k]           = bondHessian(fb, fb.branch, fb.Da, fb.Db);
	}
}

// Ku = H u, H the (not mass-normalised) stiffness of the whole system, u 6 per body.
// Needs prepareBondBlocks.
inline void stiffnessProduct(const FrequencySystem& sys, const std::vector<double>& u, std::vector<double>& Ku)
{
	if (sys.blocks.size() != sys.bonds.size()) throw std::logic_error("stiffnessProduct: call prepareBondBlocks first");
	Ku.assign(u.size(), 0.0);
	auto at = [&](size_t body, int k) { return Vec3(u[6 * body + 3 * k], u[6 * body + 3 * k + 1], u[6 * body + 3 * k + 2]); };
	auto add = [&](size_t body, int k, const Vec3& v) {
		for (int c = 0; c < 3; ++c) Ku[6 * body + 3 * k + c] += v[c];
	};
	Eigen::Matrix<double, 12, 1> v;
	for (size_t k = 0; k < sys.bonds.size(); ++k) {
		const FrequencyBond& fb = sys.bonds[k];
		v.segment<6>(0)         = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(&u[6 * fb.a]);
		v.segment<6>(6)         = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(&u[6 * fb.b]);
		const Eigen::Matrix<double, 12, 1> kv = sys.blocks[k] * v;
		Eigen::Map<Eigen::Matrix<double, 6, 1>>(&Ku[6 * fb.a]) += kv.segment<6>(0);
		Eigen::Map<Eigen::Matrix<double, 6, 1>>(&Ku[6 * fb.b]) += kv.segment<6>(6);
	}
	std::vector<Vec3> dl, kv;
	for (const FrequencySite& s : sys.sites) {
		const Vec3 vi = at(s.centre, 0);
		dl.resize(s.nb.size());
		for (size_t j = 0; j < s.nb.size(); ++j) dl[j] = at(s.nb[j], 0) - vi;
		volumetricSiteHessianProduct(s.l, s.g, s.coeff, dl, kv);
		Vec3 sum = Vec3::Zero();
		for (size_t j = 0; j < s.nb.size(); ++j) {
			add(s.nb[j], 0, kv[j]);
			sum += kv[j];
		}
		add(s.centre, 0, -sum);
	}
}

// y -> M^-1/2 H M^-1/2 y
inline void massNormalisedProduct(const FrequencySystem& sys, const std::vector<double>& y, std::vector<double>& out, std::vector<double>& scratch)
{
	scratch.resize(y.size());
	for (size_t i = 0; i < y.size(); ++i) scratch[i] = sys.invSqrtMass[i] * y[i];
	stiffnessProduct(sys, scratch, out);
	for (size_t i = 0; i < y.size(); ++i) out[i] *= sys.invSqrtMass[i];
}

// A standard normal deviate that depends only on (seed, index): splitmix64 and Box-Muller,
// so the start vector is the same on every machine and for any ordering or partition of the
// DOFs (index = a DOF's global number, e.g. 6 * body id + k).
inline double seededNormal(std::uint64_t seed, std::uint64_t index)
{
	auto mix = [](std::uint64_t z) {
		z += 0x9e3779b97f4a7c15ULL;
		z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
		z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
		return z ^ (z >> 31);
	};
	const std::uint64_t a  = mix(seed ^ mix(2 * index)), b = mix(seed ^ mix(2 * index + 1));
	const double        u1 = (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53; // (0, 1)
	const double        u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
	return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

struct LanczosOptions {
	// reported step = safetyFactor * 2/sqrt(theta); eps = 1 - safetyFactor^2 in the bound
	double safetyFactor = 0.96;
	// probability (over start vectors) that the reported step exceeds the linear limit
	double failureProbability = 1e-6;
	// stop once also the top Ritz pair's residual is below this fraction of theta
	double tolerance = 1e-4;
	int    maxIterations = 200;
	std::uint64_t seed   = 20261215;
};

inline void validate(const LanczosOptions& o, const std::string& who = "Lanczos time step")
{
	std::ostringstream msg;
	if (!(o.safetyFactor > 0 && o.safetyFactor < 1)) msg << who << ": safetyFactor must be in (0, 1) (got " << o.safetyFactor << ")";
	else if (!(o.failureProbability > 0 && o.failureProbability < 1))
		msg << who << ": failureProbability must be in (0, 1) (got " << o.failureProbability << ")";
	else if (!(o.tolerance > 0) || !std::isfinite(o.tolerance)) msg << who << ": tolerance must be finite and > 0 (got " << o.tolerance << ")";
	else if (o.maxIterations < 1) msg << who << ": maxIterations must be >= 1 (got " << o.maxIterations << ")";
	else return;
	throw std::invalid_argument(msg.str());
}

// Iterations after which theta_k >= (1 - eps) lambda_max with probability >= 1 - delta for a
// start uniform on the sphere of an n-dimensional space (Kuczynski-Wozniakowski, Lanczos):
// 1.648 sqrt(n) exp(-sqrt(eps)(2k - 1)) <= delta.
inline int lanczosIterationsFor(double n, double eps, double delta)
{
	if (!(n >= 1)) return 0;
	const double k = 0.5 * (std::log(1.648 * std::sqrt(n) / delta) / std::sqrt(eps) + 1.0);
	return std::max(1, static_cast<int>(std::ceil(k)));
}

struct LanczosResult {
	double theta      = 0;  // largest Ritz value (<= lambda_max)
	double residual   = 0;  // |A s - theta s| of its Ritz vector: an eigenvalue lies within it
	int    iterations = 0;  // products A q computed
	int    required   = 0;  // k_min of the probability bound
	bool   invariant  = false; // the Krylov space became invariant (theta exact for it)
	bool   converged  = false; // residual <= tolerance * theta
};

// Lanczos on a symmetric positive semi-definite operator. q: start vector (local part, need
// not be normalised; zero on DOFs that do not exist for the operator); n: dimension of the
// space it lives in (global, for the probability bound); apply(x, Ax); dot(x, y) the global
// inner product (an MPI engine reduces it over processors). No reorthogonalisation: in
// floating point the top Ritz value still converges and stays below lambda_max up to
// round-off (Paige 1980); only duplicates of converged values appear, which do no harm here.
template <class Apply, class Dot>
LanczosResult lanczosLargest(std::vector<double> q, double n, Apply&& apply, Dot&& dot, const LanczosOptions& o)
{
	validate(o);
	LanczosResult res;
	res.required           = std::min(lanczosIterationsFor(n, 1.0 - o.safetyFactor * o.safetyFactor, o.failureProbability), o.maxIterations);
	const double q0        = std::sqrt(dot(q, q));
	if (!(q0 > 0)) return res; // nothing moves
	for (double& v : q) v /= q0;
	std::vector<double> qPrev(q.size(), 0.0), w(q.size());
	std::vector<double> alpha, beta;
	double              betaPrev = 0, anorm = 0;
	for (int k = 1; k <= o.maxIterations; ++k) {
		apply(q, w);
		const double a = dot(q, w);
		for (size_t i = 0; i < w.size(); ++i) w[i] -= a * q[i] + betaPrev * qPrev[i];
		const double c = dot(q, w); // one local re-orthogonalisation against q (cheap, keeps alpha clean)
		for (size_t i = 0; i < w.size(); ++i) w[i] -= c * q[i];
		const double b = std::sqrt(dot(w, w));
		alpha.push_back(a + c);
		beta.push_back(b);
		res.iterations = k;
		anorm          = std::max(anorm, std::abs(a + c) + b + betaPrev);
		const bool invariant = !(b > 1e-12 * anorm);
		if (k >= res.required || invariant || k == o.maxIterations) {
			Eigen::VectorXd d = Eigen::Map<Eigen::VectorXd>(alpha.data(), k);
			Eigen::VectorXd e = Eigen::Map<Eigen::VectorXd>(beta.data(), k).head(std::max(0, k - 1));
			Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es;
			es.computeFromTridiagonal(d, e, Eigen::ComputeEigenvectors);
			res.theta     = es.eigenvalues()(k - 1);
			res.residual  = b * std::abs(es.eigenvectors()(k - 1, k - 1));
			res.invariant = invariant;
			res.converged = invariant || res.residual <= o.tolerance * std::abs(res.theta);
			if (res.converged && k >= res.required) break;
			if (invariant) break; // exact for the Krylov space; nothing more to gain
		}
		qPrev.swap(q);
		for (size_t i = 0; i < w.size(); ++i) q[i] = w[i] / b;
		betaPrev = b;
	}
	return res;
}

// The factor on the undamped limit 2/omega_max for an integrator with YADE-style
// non-viscous local damping (a_i *= 1 - damping sign(a_i (v_i + a_i dt/2)), per component).
// In the fastest mode near the limit the positions alternate sign every step and a_i always
// opposes v_i + a_i dt/2, so every acceleration is scaled by 1 + damping: the mode sees
// omega^2 (1 + damping) and the leapfrog limit becomes 2/(omega_max sqrt(1 + damping))
// (docs/theory.md, 'Critical time step', Damping; measured by bisection in
// tests/yade/case_timestep_lanczos.py). Slower modes are scaled by at most as much.
inline double dampedStepFactor(double damping)
{
	if (!(damping >= 0 && damping < 1)) {
		std::ostringstream msg;
		msg << "damping must be in [0, 1) (got " << damping << ")";
		throw std::invalid_argument(msg.str());
	}
	return 1.0 / std::sqrt(1.0 + damping);
}

struct TimeStepEstimate {
	double omega2     = 0;        // theta, the Lanczos estimate of omega_max^2 (a lower bound)
	double limitDt    = INFINITY; // 2/sqrt(theta): the stable step is below it (strictly)
	double dt         = INFINITY; // safetyFactor * limitDt: the reported safe step
	double residual   = 0;        // relative residual of the top Ritz pair
	int    iterations = 0;        // Hessian-vector products computed
	int    required   = 0;        // k_min of the probability bound
	size_t freeDofs   = 0;
};

// The estimate for a whole system (serial engines); prepares the bond blocks if needed. The
// start vector component of DOF i is seededNormal(seed, i), zero on DOFs that do not move.
inline TimeStepEstimate estimateCriticalTimeStep(FrequencySystem& sys, const LanczosOptions& o = LanczosOptions())
{
	validate(o);
	if (sys.blocks.size() != sys.bonds.size()) prepareBondBlocks(sys);
	TimeStepEstimate out;
	out.freeDofs = sys.freeDofs();
	std::vector<double> q(sys.invSqrtMass.size()), scratch;
	for (size_t i = 0; i < q.size(); ++i) q[i] = sys.invSqrtMass[i] != 0 ? seededNormal(o.seed, i) : 0.0;
	auto dot = [](const std::vector<double>& x, const std::vector<double>& y) {
		double s = 0;
		for (size_t i = 0; i < x.size(); ++i) s += x[i] * y[i];
		return s;
	};
	auto apply = [&](const std::vector<double>& x, std::vector<double>& Ax) { massNormalisedProduct(sys, x, Ax, scratch); };
	const LanczosResult r = lanczosLargest(q, static_cast<double>(out.freeDofs), apply, dot, o);
	out.omega2     = r.theta;
	out.iterations = r.iterations;
	out.required   = r.required;
	out.residual   = r.theta > 0 ? r.residual / r.theta : 0.0;
	out.limitDt    = criticalTimeStepFromBound(r.theta);
	out.dt         = o.safetyFactor * out.limitDt;
	return out;
}

} // namespace crystal_bond
