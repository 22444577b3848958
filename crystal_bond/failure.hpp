// crystal_bond/failure.hpp -- bond failure: breakage in tension, plastic bending and
// twisting with breakage at a rotation limit.
//
// Modes and their meaning for the crystal (seed slides): normal stretch -> a crack or a
// void; bending (tilt) -> a tilt boundary; twisting -> a twist boundary.
//   tension : the normal traction sigma_n = -(f_b . axis) / A_b (tension positive) above the
//             tensile strength sigma_t breaks the bond for good (brittle: a crack).
//   bending : the bending moment is capped at M_y = sigma_bend pi R^3 / 4 (outer-fibre
//             stress sigma_bend of a circular section, I = pi R^4 / 4); beyond it the bend
//             turns plastic: a return mapping moves the plastic rotation psi_p so that the
//             moment stays exactly at M_y (no jump, any rotation increment).
//   twisting: likewise with T_y = tau_twist pi R^3 / 2 (J = pi R^4 / 2).
//   A bond whose accumulated plastic rotation (bending plus twisting, rad) passes
//   rotationLimit breaks, in the mode that took it there.
// R is the bond radius, sqrt(A_b / pi). A strength of 0 switches its mode off (a bond that
// never breaks in tension, or an elastic moment). What becomes of a broken bond: a contact
// (contact.hpp); it is never re-formed across the crack (BondFormation skips broken pairs).
#pragma once

#include "bond.hpp"

namespace crystal_bond {

enum class BondMode : int { Intact = 0, Tension = 1, Bending = 2, Twisting = 3 };

inline const char* modeName(BondMode m)
{
	switch (m) {
		case BondMode::Tension: return "tension";
		case BondMode::Bending: return "bending";
		case BondMode::Twisting: return "twisting";
		default: return "intact";
	}
}

struct FailureParams {
	double tensileStrength  = 0; // sigma_t [Pa]; 0 = does not break in tension
	double bendingStrength  = 0; // sigma_bend [Pa]; 0 = elastic bending
	double twistingStrength = 0; // tau_twist [Pa]; 0 = elastic twisting
	double rotationLimit    = 0; // accumulated plastic rotation at breakage [rad]; 0 = never

	bool any() const { return tensileStrength > 0 || bendingStrength > 0 || twistingStrength > 0; }
};

inline void validate(const FailureParams& p, const std::string& who = "failure")
{
	const double v[4]     = { p.tensileStrength, p.bendingStrength, p.twistingStrength, p.rotationLimit };
	const char*  names[4] = { "tensileStrength", "bendingStrength", "twistingStrength", "rotationLimit" };
	for (int k = 0; k < 4; ++k)
		if (!(v[k] >= 0) || !std::isfinite(v[k]))
			throw std::invalid_argument(who + ": " + names[k] + " must be finite and >= 0 (0 = mode off), got " + std::to_string(v[k]));
}

// the evolving failure state of a bond
struct FailureState {
	Vec3     plasticRot    = Vec3::Zero(); // psi_p, reference frame [rad]
	double   plasticRotAcc = 0;            // accumulated |delta psi_p| [rad]
	BondMode mode          = BondMode::Intact;
};

// Return mapping of the moments and the breakage checks of one bond, after its elastic
// response r (evaluate(), Full, with the current psi_p). Changes the failure state, and the moment and
// torques of r when a moment was capped. Returns the mode of breakage (Intact if none).
template <class Bond>
BondMode failureStep(const Bond& b, FailureState& st, const FailureParams& p, BondResponse& r)
{
	if (st.mode != BondMode::Intact) return st.mode;
	const double Rb = std::sqrt(b.area / M_PI);
	if (p.bendingStrength > 0 || p.twistingStrength > 0) {
		// elastic relative rotation in the reference frame, split into twist and bend
		const Vec3   psiE  = r.relRot - st.plasticRot;
		const double twist = psiE.dot(b.normal0);
		const Vec3   bend  = psiE - twist * b.normal0;
		Vec3         dpsi  = Vec3::Zero();
		double       dTwist = 0, dBend = 0;
		if (p.twistingStrength > 0 && b.kTwist > 0) {
			const double Ty = p.twistingStrength * M_PI * Rb * Rb * Rb / 2, T = b.kTwist * std::abs(twist);
			if (T > Ty) {
				dTwist = (T - Ty) / b.kTwist;
				dpsi += (twist > 0 ? dTwist : -dTwist) * b.normal0;
			}
		}
		if (p.bendingStrength > 0 && b.kBend > 0) {
			const double My = p.bendingStrength * M_PI * Rb * Rb * Rb / 4, M = b.kBend * bend.norm();
			if (M > My) {
				dBend = (M - My) / b.kBend;
				dpsi += (dBend / bend.norm()) * bend;
			}
		}
		if (dTwist > 0 || dBend > 0) {
			st.plasticRot += dpsi;
			st.plasticRotAcc += dTwist + dBend;
			// the moment drops by K_rot dpsi (reference frame); r.moment acts on b
			const Vec3 dm   = b.kTwist * dpsi.dot(b.normal0) * b.normal0 + b.kBend * (dpsi - dpsi.dot(b.normal0) * b.normal0);
			const Vec3 dMon = r.rotation * dm; // the restoring moment on a drops by dm: on b it grows
			r.moment += dMon;
			r.torqueA -= dMon;
			r.torqueB += dMon;
			if (p.rotationLimit > 0 && st.plasticRotAcc > p.rotationLimit) st.mode = dBend >= dTwist ? BondMode::Bending : BondMode::Twisting;
		}
	}
	if (st.mode == BondMode::Intact && p.tensileStrength > 0) {
		const double sigmaN = -r.force.dot(r.axis) / b.area; // tension positive
		if (sigmaN > p.tensileStrength) st.mode = BondMode::Tension;
	}
	return st.mode;
}

} // namespace crystal_bond
