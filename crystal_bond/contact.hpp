// crystal_bond/contact.hpp -- contact between spheres that are not bonded (never bonded, or
// a broken bond): compression only, Coulomb friction.
//
// Why: after a bond breaks, the two pieces must not pass through each other, and faces of a
// crack that close again must carry compression and friction. The law is the linear
// spring-slider of DEM (Cundall and Strack 1979):
//   overlap  delta = r_a + r_b - |x_b - x_a|; no force when delta <= 0 (and the tangential
//            spring is reset: a contact that opens forgets its history);
//   normal   F_n = k_n delta, repulsive, on b along n = (x_b - x_a)/|x_b - x_a|;
//   tangent  an incremental spring: the tangential force F_t (on b, global frame) is turned
//            into the current tangent plane, then F_t -= k_s v_t dt with v_t the sliding
//            velocity of b relative to a at the contact point; Coulomb: |F_t| <= mu F_n,
//            the excess is slip, which dissipates mu F_n times the slip distance.
// Stiffnesses from the material: k_n = (A/L) C11*, k_s = (A/L) C44* with the bond section
// A and length L of the pair (the axial and shear scale of a bond between them), so a crack
// that closes is about as stiff in compression as the bond was.
#pragma once

#include "cubic.hpp"

namespace crystal_bond {

struct ContactParams {
	double kn = 0, ks = 0; // N/m
	double mu = 0;         // Coulomb friction coefficient
};

inline void validate(const ContactParams& p, const std::string& who = "contact")
{
	if (!(p.kn >= 0) || !(p.ks >= 0) || !std::isfinite(p.kn) || !std::isfinite(p.ks) || !(p.mu >= 0) || !std::isfinite(p.mu))
		throw std::invalid_argument(who + ": contact stiffnesses and friction coefficient must be finite and >= 0");
}

// --- Contact parameters of a pair (added for the LIGGGHTS adapter, issue 8; the rule YADE's
// Ip2 functor and storeBond apply, so both engines use the same numbers) ---
// An unbonded pair: k_n = (A/L) C11*, k_s = (A/L) C44* (means of the two materials), A the
// section pi R_c^2 of a bond between them (R_c = radiusFactor * harmonic mean of the radii),
// L = r_a + r_b; mu the smaller friction coefficient.
inline ContactParams pairContactParams(double C11a, double C44a, double C11b, double C44b, double ra, double rb, double radiusFactor, double mu)
{
	const double Rc = radiusFactor * 2 * ra * rb / (ra + rb), A = M_PI * Rc * Rc, L = ra + rb;
	return ContactParams{ A / L * 0.5 * (C11a + C11b), A / L * 0.5 * (C44a + C44b), mu };
}
// A broken bond, while its faces stay in contact: the axial stiffness n0.K.n0 of the bond and
// its mean shear stiffness (tr K - k_n)/2, so a crack that closes is as stiff as the bond was.
template <class Bond>
inline ContactParams brokenBondContactParams(const Bond& b, double mu)
{
	const double kn = b.normal0.dot(b.stiffness * b.normal0);
	return ContactParams{ kn, 0.5 * (b.stiffness.trace() - kn), mu };
}

struct ContactResponse {
	Vec3   force   = Vec3::Zero(); // on b (a gets -force)
	Vec3   torqueA = Vec3::Zero(), torqueB = Vec3::Zero();
	double normalForce = 0;        // F_n >= 0
	double dissipated  = 0;        // frictional work of this step [J], at the end-of-step force (first order)
	// energy bookkeeping (energy.hpp): frictional work against the mean of the tangential
	// force before and after the slide (second order), and the energy in the springs after the step
	double friction    = 0;        // [J]
	double elastic     = 0;        // 1/2 F_n^2/k_n + 1/2 |F_t|^2/k_s [J]
	double power       = 0;        // F . v_rel: rate of work of the contact force on the pair, with the step's velocities [W]
	bool   touching    = false;
	bool   sliding     = false;
};

// Energy stored in the springs of a contact with normal force Fn and tangential spring force
// shear (energy bookkeeping, energy.hpp).
inline double contactSpringEnergy(const ContactParams& p, double Fn, const Vec3& shear)
{
	return 0.5 * ((p.kn > 0 ? Fn * Fn / p.kn : 0.0) + (p.ks > 0 ? shear.squaredNorm() / p.ks : 0.0));
}

// One step of the contact law. shear: the tangential force on b (global frame), the only
// state; v, w: translational and angular velocities (b's already shifted for a periodic
// image); dt: the time step that the velocities act over.
inline ContactResponse contactStep(Vec3& shear, const ContactParams& p, const Vec3& xa, const Vec3& xb, double ra, double rb, const Vec3& va,
                                   const Vec3& vb, const Vec3& wa, const Vec3& wb, double dt)
{
	ContactResponse out;
	const Vec3   l = xb - xa;
	const double L = l.norm();
	const double delta = ra + rb - L;
	if (!(delta > 0) || !(L > 0)) {
		shear.setZero();
		return out;
	}
	out.touching    = true;
	const Vec3 n    = l / L;
	const Vec3 armA = (ra - 0.5 * delta) * n, armB = -(rb - 0.5 * delta) * n; // contact point from each centre
	out.normalForce = p.kn * delta;
	// keep the spring in the current tangent plane, with its magnitude
	const double s0 = shear.norm();
	shear -= shear.dot(n) * n;
	const double s1 = shear.norm();
	if (s1 > 0) shear *= s0 / s1;
	const Vec3 vrel = (vb + wb.cross(armB)) - (va + wa.cross(armA));
	const Vec3 vt   = vrel - vrel.dot(n) * n;
	const Vec3 before = shear; // the spring before this step's increment, in the current plane
	shear -= p.ks * dt * vt;
	const double cap = p.mu * out.normalForce, st = shear.norm();
	if (st > cap) {
		if (p.ks > 0) out.dissipated = cap * (st - cap) / p.ks;
		// slide (st - cap)/k_s along the trial direction e; the force along e went from
		// before . e to cap during it (docs/theory.md, "Energy")
		if (p.ks > 0 && st > 0) out.friction = 0.5 * (before.dot(shear) / st + cap) * (st - cap) / p.ks;
		shear *= (st > 0 ? cap / st : 0.0);
		out.sliding = true;
	}
	out.force   = out.normalForce * n + shear;
	out.elastic = contactSpringEnergy(p, out.normalForce, shear);
	out.power   = out.force.dot(vrel); // = F.v_b - F.v_a + torqueA.w_a + torqueB.w_b (energy.hpp, contactTakeover)
	out.torqueA = armA.cross(-out.force);
	out.torqueB = armB.cross(out.force);
	return out;
}

} // namespace crystal_bond
