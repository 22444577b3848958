// crystal_bond/creep.hpp -- time-dependent bond response: thermally activated slip with
// hardening and recovery, and a series (Maxwell) dashpot. Equations and their derivation:
// docs/theory.md "Creep".
//
// Thermally activated slip (power-law form of the rate equation, per slip system a):
//     gamma_dot_a = A(T) (|tau_a| / s)^m sign(tau_a),   A(T) = gamma0Dot exp(-Q/R (1/T - 1/Tref))
// with tau_a = P_a : sigma the resolved shear stress of the bond's local stress (the same
// Love-Weber stress and {111}<110> systems as rate-independent slip, bond_slip.hpp) and s
// the bond's slip resistance (one for all systems: isotropic, as in hardening.hpp). It
// evolves by hardening against static recovery (Bailey-Orowan):
//     s_dot = h Gamma_dot - r(T) (s/s0)^p,   Gamma_dot = sum_a |gamma_dot_a|,  s >= s0
// r(T) = r0 exp(-Q/R (1/T - 1/Tref)) (recovery by climb, the same diffusion as the glide's
// thermal activation, hence the same Q). s0 is the annealed resistance: recovery does not
// soften below it. Under a constant stress s rises from s0 to the steady value where
// hardening and recovery balance,
//     s_ss^(m+p) = h A S s0^p / r,   S = sum_a |tau_a|^m,
// so primary (decelerating) creep turns into secondary creep at the minimum rate
//     Gamma_dot_ss = (r/h) (s_ss/s0)^p,   proportional to sigma^n exp(-Q/RT),  n = m p/(m + p).
//
// Integration over a creep step dt at fixed stress (what the creep clock holds: the
// equilibrium stress of the step). With x = s/s0 and u = x^(m+1) the evolution is
//     u_dot = (m+1)/s0 (h A S' - r u^q),   S' = sum_a (|tau_a|/s0)^m,  q = (m+p)/(m+1) >= 1,
// linear in u without recovery (so one step of any size is exact) and monotone with it:
// backward Euler in u (a scalar Newton solve, unique root, unconditionally stable, no
// overshoot of the steady state, which it reproduces exactly). The accumulated slip follows
// from the bookkeeping h dGamma = ds + r x^p dt (exact without recovery and at steady state,
// and never negative, see theory.md). The step's slip is split over the systems in the
// fixed ratios |tau_a|^m / S (exact at fixed stress).
//
// Maxwell dashpot in series with the bond spring: the elastic part e of the bond's relative
// displacement relaxes through a viscous displacement d_v, eta d_v_dot = K e, with the
// viscosity diagonal in the bond's frame, eta_n = tauN k_n along the bond axis and
// eta_s = tauS k_s across it (k_n = n.K.n, k_s the mean shear stiffness): tauN and tauS are
// the relaxation times of the normal and the shear response (thermally activated like the
// slip). At a fixed total displacement e_dot = -Phi K e (Phi = eta^-1, zero for a missing
// dashpot), integrated exactly: e(dt) = exp(-Phi K dt) e0, through the symmetric
// K^1/2 Phi K^1/2 (exp(-Phi K t) = K^-1/2 exp(-K^1/2 Phi K^1/2 t) K^1/2). Unconditionally
// stable: the force decays, never changes sign.
#pragma once

#include "bond_slip.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace crystal_bond {

constexpr double kGasConstant = 8.314462618; // J/(mol K)

struct CreepLaw {
	double T         = 873.15; // temperature [K], > 0
	double Tref      = 873.15; // temperature at which the rate constants below are given [K], > 0
	double Q         = 276e3;  // activation energy [J/mol], >= 0
	double gamma0Dot = 0;      // slip rate constant A at Tref [1/s], >= 0 (0: no thermally activated slip)
	double m         = 10;     // stress exponent of the glide rate, >= 1
	double s0        = 0;      // initial (annealed) slip resistance [Pa], > 0 when gamma0Dot > 0
	double h         = 0;      // hardening modulus ds/dGamma [Pa], >= 0
	double r0        = 0;      // static recovery rate at s = s0 and Tref [Pa/s], >= 0 (> 0 needs h > 0)
	double p         = 10;     // recovery exponent, >= 1
	double tauN      = 0;      // relaxation time of the normal dashpot at Tref [s], >= 0 (0: none)
	double tauS      = 0;      // relaxation time of the shear dashpot at Tref [s], >= 0 (0: none)

	// exp(-Q/R (1/T - 1/Tref)): the factor every rate constant takes at temperature T
	double arrhenius() const { return std::exp(-Q / kGasConstant * (1.0 / T - 1.0 / Tref)); }
	bool   slips() const { return gamma0Dot > 0; }
	bool   viscous() const { return tauN > 0 || tauS > 0; }
	// Norton exponent of the steady state (m without recovery: s stays at s0)
	double nortonExponent() const { return r0 > 0 ? m * p / (m + p) : m; }
};

inline void validate(const CreepLaw& c, const std::string& who = "creep")
{
	std::ostringstream msg;
	auto bad = [](double v) { return !std::isfinite(v); };
	if (!(c.T > 0) || bad(c.T)) msg << who << ": temperature T must be finite and > 0 K (got " << c.T << " K)";
	else if (!(c.Tref > 0) || bad(c.Tref)) msg << who << ": reference temperature Tref must be finite and > 0 K (got " << c.Tref << " K)";
	else if (!(c.Q >= 0) || bad(c.Q)) msg << who << ": activation energy Q must be finite and >= 0 J/mol (got " << c.Q << ")";
	else if (!(c.gamma0Dot >= 0) || bad(c.gamma0Dot)) msg << who << ": rate constant gamma0Dot must be finite and >= 0 1/s (got " << c.gamma0Dot << ")";
	else if (!(c.m >= 1) || bad(c.m)) msg << who << ": stress exponent m must be finite and >= 1 (got " << c.m << ")";
	else if (c.slips() && (!(c.s0 > 0) || bad(c.s0))) msg << who << ": slip resistance s0 must be finite and > 0 Pa (got " << c.s0 << ")";
	else if (!(c.h >= 0) || bad(c.h)) msg << who << ": hardening modulus h must be finite and >= 0 Pa (got " << c.h << ")";
	else if (!(c.r0 >= 0) || bad(c.r0)) msg << who << ": recovery rate r0 must be finite and >= 0 Pa/s (got " << c.r0 << ")";
	else if (c.r0 > 0 && !(c.h > 0)) msg << who << ": recovery (r0 > 0) needs hardening h > 0 (nothing to recover otherwise)";
	else if (!(c.p >= 1) || bad(c.p)) msg << who << ": recovery exponent p must be finite and >= 1 (got " << c.p << ")";
	else if (!(c.tauN >= 0) || bad(c.tauN) || !(c.tauS >= 0) || bad(c.tauS))
		msg << who << ": dashpot relaxation times tauN, tauS must be finite and >= 0 s (got " << c.tauN << ", " << c.tauS << ")";
	else return;
	throw std::invalid_argument(msg.str());
}

// Result of one creep step of the slip law at fixed resolved shear stresses.
struct CreepSlipStep {
	std::array<double, SlipSet::kMax> dGamma{}; // signed slip increment per system
	double                            dGammaSum = 0; // sum |delta gamma|
	double                            s         = 0; // slip resistance at the end of the step [Pa]
};

// Accumulated-slip rate sum |gamma_dot_a| at resolved shear stresses tau[0..n) and resistance s.
inline double creepSlipRate(const CreepLaw& c, const double* tau, int n, double s)
{
	if (!c.slips()) return 0;
	double S = 0;
	for (int j = 0; j < n; ++j) S += std::pow(std::abs(tau[j]) / s, c.m);
	return c.gamma0Dot * c.arrhenius() * S;
}

// Steady-state slip resistance and accumulated-slip rate at fixed resolved shear stresses
// (the closed form of secondary creep; without recovery there is none: returns s = inf).
inline void creepSteadyState(const CreepLaw& c, const double* tau, int n, double& sSS, double& rateSS)
{
	double Sp = 0;
	for (int j = 0; j < n; ++j) Sp += std::pow(std::abs(tau[j]) / c.s0, c.m);
	const double A = c.gamma0Dot * c.arrhenius(), r = c.r0 * c.arrhenius();
	if (!(r > 0)) {
		sSS = INFINITY, rateSS = 0;
		return;
	}
	const double x = std::max(1.0, std::pow(c.h * A * Sp / r, 1.0 / (c.m + c.p)));
	sSS            = c.s0 * x;
	rateSS         = x > 1 ? (r / c.h) * std::pow(x, c.p) : A * Sp; // at the floor s0 the glide alone
}

// One step dt >= 0 of the slip law at fixed resolved shear stresses tau[0..n), from the
// resistance s (>= s0). See the header comment for the scheme.
inline CreepSlipStep creepSlipStep(const CreepLaw& c, const double* tau, int n, double s, double dt)
{
	CreepSlipStep out;
	out.s = s;
	if (!c.slips() || !(dt > 0)) return out;
	const double arr = c.arrhenius(), A = c.gamma0Dot * arr, r = c.r0 * arr;
	double       w[SlipSet::kMax], Sp = 0;
	for (int j = 0; j < n; ++j) Sp += (w[j] = std::pow(std::abs(tau[j]) / c.s0, c.m));
	const double x0 = s / c.s0;
	double       x1 = x0, dG = 0;
	if (c.h == 0) dG = dt * A * Sp; // no hardening, so no recovery either: s stays at s0
	else {
		const double m1 = c.m + 1, q = (c.m + c.p) / m1;
		const double u0 = std::pow(x0, m1), k = m1 * dt / c.s0, a = c.h * A * Sp;
		double       u1 = u0 + k * a; // exact without recovery
		if (r > 0) {
			// g(u) = u - u0 - k (a - r u^q), increasing and convex: Newton from a point with
			// g >= 0 (the smaller of u0 + k a and max(u0, u_ss)) converges monotonically
			const double uSS = std::pow(a / r, 1.0 / q);
			u1               = std::min(u1, std::max(u0, uSS));
			for (int it = 0; it < 200; ++it) {
				const double uq = std::pow(u1, q);
				const double g  = u1 - u0 - k * (a - r * uq);
				const double dg = 1 + k * r * q * uq / u1;
				const double du = g / dg;
				u1 -= du;
				if (!(u1 > 0)) u1 = 0.5 * (u1 + du); // keep u positive (halve the step)
				if (std::abs(du) <= 1e-15 * u1) break;
			}
		}
		x1 = std::pow(u1, 1.0 / m1);
		if (x1 < 1) { // recovery cannot soften below the annealed state: s stays at s0
			x1 = 1;
			dG = dt * A * Sp;
		} else dG = std::max(0.0, (x1 - x0) * c.s0 / c.h + dt * r * std::pow(x1, c.p) / c.h);
	}
	out.s         = c.s0 * x1;
	out.dGammaSum = 0;
	if (Sp > 0)
		for (int j = 0; j < n; ++j) {
			out.dGamma[j] = dG * w[j] / Sp * (tau[j] < 0 ? -1.0 : 1.0);
			out.dGammaSum += std::abs(out.dGamma[j]);
		}
	return out;
}

// the evolving creep state of a bond
struct CreepBondState {
	Vec3   creepDisp   = Vec3::Zero(); // plastic displacement from creep slip, reference frame [m]
	Vec3   viscousDisp = Vec3::Zero(); // displacement of the dashpot, reference frame [m]
	double s           = 0;            // slip resistance [Pa] (0: not initialised, taken as s0)
	double Gamma       = 0;            // accumulated creep slip
};

// Slip set and local moduli frame of a bond, as bondSlipStep (bond_slip.hpp) resolves it:
// a one-grain bond in its crystal frame (12 systems, the stress rotated in), a grain-boundary
// bond on both grains' systems in the reference frame (24).
struct CreepSlipFrame {
	const SlipSet* set;
	SlipSet        own;
	Mat3           Q; // frame of the systems -> reference frame
	explicit CreepSlipFrame(const Mat3& Qa, const Mat3& Qb)
	{
		static const SlipSet kCrystal = [] {
			SlipSet s;
			s.addFcc(Mat3::Identity());
			return s;
		}();
		if ((Qa - Qb).norm() <= 1e-12) {
			set = &kCrystal;
			Q   = Qa;
		} else {
			own.addFcc(Qa);
			own.addFcc(Qb);
			set = &own;
			Q   = Mat3::Identity();
		}
	}
};

// Resolved shear stresses of the bond's systems under the local stress sigmaRef (reference frame).
inline int resolvedShear(const CreepSlipFrame& f, const Mat3& sigmaRef, double* tau)
{
	const Vec6 sv = stressToVoigt(f.Q.transpose() * sigmaRef * f.Q);
	for (int j = 0; j < f.set->n; ++j) tau[j] = f.set->p[j].dot(sv);
	return f.set->n;
}

// Creep slip of a bond over dt at its fixed local stress sigmaRef (reference frame). l0:
// branch x_b - x_a in the reference frame; the creep clock passes the current branch (R^T l),
// since the plastic velocity gradient acts on the current lattice vector. Moves st.creepDisp by eps_p l0 (the
// symmetric plastic distortion, as rate-independent slip) and returns that increment.
inline Vec3 creepBondSlip(CreepBondState& st, const Mat3& sigmaRef, const Mat3& Qa, const Mat3& Qb, const CreepLaw& c, const Vec3& l0, double dt)
{
	if (!c.slips()) return Vec3::Zero();
	if (!(st.s > 0)) st.s = c.s0;
	const CreepSlipFrame f(Qa, Qb);
	double               tau[SlipSet::kMax];
	const int            n = resolvedShear(f, sigmaRef, tau);
	const CreepSlipStep  r = creepSlipStep(c, tau, n, st.s, dt);
	st.s                   = r.s;
	st.Gamma += r.dGammaSum;
	if (r.dGammaSum == 0) return Vec3::Zero();
	Mat3 B = Mat3::Zero();
	for (int j = 0; j < n; ++j)
		if (r.dGamma[j] != 0) B += r.dGamma[j] * f.set->s[j] * f.set->m[j].transpose();
	const Vec3 dd = f.Q * (0.5 * (B + B.transpose())) * (f.Q.transpose() * l0);
	st.creepDisp += dd;
	return dd;
}

// Accumulated creep-slip rate of a bond at its local stress (for the creep clock's step choice).
inline double creepBondRate(const CreepBondState& st, const Mat3& sigmaRef, const Mat3& Qa, const Mat3& Qb, const CreepLaw& c)
{
	if (!c.slips()) return 0;
	const CreepSlipFrame f(Qa, Qb);
	double               tau[SlipSet::kMax];
	const int            n = resolvedShear(f, sigmaRef, tau);
	return creepSlipRate(c, tau, n, st.s > 0 ? st.s : c.s0);
}

// Maxwell dashpot: the viscous displacement increment over dt at fixed total displacement,
// for a bond of stiffness K (reference frame), axis n0, elastic displacement e (R^T d - d_p,
// reference frame). After the step the elastic part is e - (returned increment) =
// exp(-Phi K dt) e.
inline Vec3 maxwellIncrement(const Mat3& K, const Vec3& n0, const Vec3& e, const CreepLaw& c, double dt)
{
	if (!c.viscous() || !(dt > 0)) return Vec3::Zero();
	const double arr = c.arrhenius();
	const double kn = n0.dot(K * n0), ks = 0.5 * (K.trace() - kn);
	// fluidity Phi = eta^-1 = n n^T / (tauN kn) + (I - n n^T) / (tauS ks); a zero time is no dashpot
	const double phiN = c.tauN > 0 ? 1.0 / (c.tauN / arr * kn) : 0.0, phiS = c.tauS > 0 ? 1.0 / (c.tauS / arr * ks) : 0.0;
	const Mat3   nn   = n0 * n0.transpose();
	const Mat3   Phi  = phiN * nn + phiS * (Mat3::Identity() - nn);
	Eigen::SelfAdjointEigenSolver<Mat3> eK(K);
	const Vec3 lk = eK.eigenvalues().cwiseMax(0.0);
	const Mat3 Kh = eK.eigenvectors() * lk.cwiseSqrt().asDiagonal() * eK.eigenvectors().transpose();
	const Mat3 Kih = eK.eigenvectors() * lk.cwiseSqrt().cwiseInverse().asDiagonal() * eK.eigenvectors().transpose();
	Eigen::SelfAdjointEigenSolver<Mat3> eM(Kh * Phi * Kh);
	const Vec3 decay = (-eM.eigenvalues().cwiseMax(0.0) * dt).array().exp().matrix();
	const Vec3 e1    = Kih * (eM.eigenvectors() * (decay.asDiagonal() * (eM.eigenvectors().transpose() * (Kh * e))));
	return e - e1;
}

// The shortest relaxation time of the bond's dashpots at temperature (for the clock's step
// bound; inf without dashpot).
inline double maxwellShortestTime(const CreepLaw& c)
{
	const double arr = c.arrhenius();
	double       t   = INFINITY;
	if (c.tauN > 0) t = std::min(t, c.tauN / arr);
	if (c.tauS > 0) t = std::min(t, c.tauS / arr);
	return t;
}

} // namespace crystal_bond
