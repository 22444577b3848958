// crystal_bond/bond.hpp -- formation and elastic response of one anisotropic bond.
//
// Kinematics (total Lagrangian, no time integration in the bond):
//   At formation each particle gets a material point at the contact point c0, stored as an
//   arm (c0 - x) in the global frame of that instant. Later, with D_a, D_b the rotations of
//   the particles since formation, the material points are
//       c_a = x_a + D_a arm_a,   c_b = x_b + D_b arm_b,   d = c_b - c_a   (zero at formation).
//   The bond (and the crystal lattice around it) rotates with R = geodesic midpoint of D_a
//   and D_b. The elastic energy is
//       E = 1/2 (R^T d) . K (R^T d)  +  1/2 psi_r . K_rot psi_r,
//   with K the 3x3 bond stiffness at formation (global frame of that instant), psi the
//   rotation vector of D_b D_a^-1 and psi_r = R^T psi split into twist (along the formation
//   normal) and bending.
// Why this form:
//   * a rigid rotation P of the pair maps d -> P d and R -> P R exactly, so forces rotate
//     with the body (objectivity to round-off, at any rotation angle, no drift);
//   * forces are the exact gradient of E, and torques taken about the midpoint of c_a and
//     c_b are the exact gradient too up to O(|psi|) -- the midpoint falls out of the
//     derivative of the mid-rotation R -- so energy is conserved and the pair conserves
//     linear and angular momentum;
//   * the full tensor acts on the full relative displacement, keeping the normal/shear
//     coupling of the imposed formulation.
// Everything an engine must keep per bond is in BondState (a plain aggregate, so the
// LIGGGHTS adapter can pack it into contact history). An engine may use its own storage
// with the same member names: evaluate() is a template over the bond type.
#pragma once

#include "stiffness.hpp"

namespace crystal_bond {

struct BondState {
	Mat3   stiffness = Mat3::Zero(); // K (N/m), global frame at formation
	Vec3   armA      = Vec3::Zero(); // c0 - x_a at formation
	Vec3   armB      = Vec3::Zero(); // c0 - x_b at formation
	Vec3   normal0   = Vec3::UnitX(); // branch unit vector at formation
	double kBend     = 0;            // bending stiffness (N m / rad)
	double kTwist    = 0;            // twisting stiffness (N m / rad)
	double length0   = 0;            // L_b
	double area      = 0;            // A_b
};

struct BondGeometryOptions {
	double radiusFactor = 1.0; // bond radius = radiusFactor * harmonic mean of the radii
};

// A non-positive radius factor would be squared away (negative) or give a bond without
// stiffness (zero): refuse it.
inline void validate(const BondGeometryOptions& o, const std::string& who = "bond geometry")
{
	if (!(o.radiusFactor > 0) || !std::isfinite(o.radiusFactor)) {
		std::ostringstream msg;
		msg << who << ": radiusFactor must be finite and > 0 (got " << o.radiusFactor << ")";
		throw std::invalid_argument(msg.str());
	}
}

// Throws when an orientation cannot be used (NaN, zero quaternion).
inline Quat checkedOrientation(const Quat& q, const char* who)
{
	const double n = q.norm();
	if (!std::isfinite(n) || n < 1e-12)
		throw std::invalid_argument(std::string(who) + ": crystal orientation is not a valid quaternion (NaN or zero)");
	return Quat(q.coeffs() / n);
}

// Form a bond between particles a and b (xb already includes any periodic shift).
// Qa, Qb: crystal orientations (crystal -> global) of the two grains at formation.
template <class Bond = BondState>
Bond formBond(
        const BondMaterial& matA,
        const BondMaterial& matB,
        const Vec3&         xa,
        const Vec3&         xb,
        double              ra,
        double              rb,
        const Quat&         Qa_,
        const Quat&         Qb_,
        const BondGeometryOptions& opt = BondGeometryOptions())
{
	const Quat Qa = checkedOrientation(Qa_, "formBond(particle a)");
	const Quat Qb = checkedOrientation(Qb_, "formBond(particle b)");
	if (!(ra > 0) || !(rb > 0) || !std::isfinite(ra) || !std::isfinite(rb)) throw std::invalid_argument("formBond: radii must be finite and > 0");
	validate(opt, "formBond");
	const Vec3   l = xb - xa;
	const double L = l.norm();
	if (!(L > 0) || !std::isfinite(L)) throw std::invalid_argument("formBond: coincident or non-finite particle positions");
	const Vec3   n  = l / L;
	const double Rc = opt.radiusFactor * 2.0 * ra * rb / (ra + rb);
	const double A  = M_PI * Rc * Rc;

	const Mat3 Ta = globalModulusTensor(matA, Qa.toRotationMatrix(), n);
	const Mat3 Tb = globalModulusTensor(matB, Qb.toRotationMatrix(), n);
	if (matA.grainBoundary != matB.grainBoundary) throw std::invalid_argument("formBond: the two materials have different grain-boundary rules");
	const Mat3 T  = grainBoundaryCombination(matA.grainBoundary, Ta, Tb, ra / (ra + rb)); // each grain owns its part of the bond
	const double lmin = minEigenvalue(T);
	if (!(lmin > 0)) {
		std::ostringstream msg;
		msg << "bond stiffness is not positive definite (smallest eigenvalue " << lmin
		    << " Pa of the bond modulus tensor along n=(" << n.transpose() << ")); check C11, C12, C44 of the materials";
		throw std::invalid_argument(msg.str());
	}
	Bond b;
	b.stiffness        = (A / L) * T;
	const Vec3 c0      = xa + (ra / (ra + rb)) * l;
	b.armA             = c0 - xa;
	b.armB             = c0 - xb;
	b.normal0          = n;
	b.length0          = L;
	b.area             = A;
	const double kAxis = n.dot(b.stiffness * n);
	const double kShr  = 0.5 * (b.stiffness.trace() - kAxis);
	// Euler-Bernoulli bar of circular section: k_bend = E I / L = k_axial R^2 / 4,
	// circular shaft: k_twist = G J / L = k_shear R^2 / 2.
	const double fb = 0.5 * (matA.bendingFactor + matB.bendingFactor);
	const double ft = 0.5 * (matA.twistingFactor + matB.twistingFactor);
	b.kBend         = fb * kAxis * Rc * Rc / 4.0;
	b.kTwist        = ft * kShr * Rc * Rc / 2.0;
	return b;
}

struct BondResponse {
	Vec3   force;        // force on particle b (particle a gets -force)
	Vec3   torqueA;      // total torque on a (force couple about the midpoint + moments)
	Vec3   torqueB;
	Vec3   normalForce;  // component of force along the current bond axis
	Vec3   shearForce;   // the rest
	Vec3   moment;       // bending+twisting moment acting on b (a gets -moment)
	Vec3   contactPoint; // midpoint of the two material points
	Vec3   axis;         // current bond axis R n0
	Vec3   relDisp;      // elastic relative displacement in the bond's reference frame (R^T d - d_p)
	Vec3   relRot;       // psi (total) in the bond's reference frame
	Mat3   rotation;     // R, the bond's mid-rotation (reference frame -> current)
	double energy;       // elastic energy stored in the bond
};

// Geodesic midpoint of two unit quaternions: the normalised sum (after aligning signs).
// Left-equivariant: mid(P a, P b) = P mid(a, b), which is what makes the law objective.
inline Quat midRotation(const Quat& a, const Quat& b)
{
	const double s = (a.coeffs().dot(b.coeffs()) >= 0) ? 1.0 : -1.0;
	return Quat((a.coeffs() + s * b.coeffs()).normalized());
}

// The rotation matrix of midRotation(a, b), from the unnormalised sum q = a +- b: R(q) =
// R(q/|q|) with the factor 2/|q|^2 in place of 2 (Eigen's toRotationMatrix of the normalised
// sum: no square root and one division instead of four; the same to round-off).
inline Mat3 midRotationMatrix(const Quat& a, const Quat& b)
{
	const double s = (a.coeffs().dot(b.coeffs()) >= 0) ? 1.0 : -1.0;
	const double w = a.w() + s * b.w(), x = a.x() + s * b.x(), y = a.y() + s * b.y(), z = a.z() + s * b.z();
	const double k = 2.0 / (w * w + x * x + y * y + z * z);
	const double tx = k * x, ty = k * y, tz = k * z;
	const double twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x, tyy = ty * y, tyz = tz * y, tzz = tz * z;
	Mat3 R;
	R << 1 - (tyy + tzz), txy - twz, txz + twy, txy + twz, 1 - (txx + tzz), tyz - twx, txz - twy, tyz + twx, 1 - (txx + tyy);
	return R;
}

// Rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion.
inline Vec3 rotationVector(const Quat& q_)
{
	const double s  = (q_.w() < 0) ? -1.0 : 1.0;
	const double w  = s * q_.w();
	const Vec3   v  = s * q_.vec();
	const double s2 = v.squaredNorm();
	// angle/|v| = 2 atan(t)/(t w) with t = |v|/w; bonds rotate little, so use the series
	// 2/w (1 - t^2/3 + t^4/5 - t^6/7) when t < 1e-2 (truncation < 1e-17) and skip atan2.
	const double t2 = s2 / (w * w);
	if (t2 < 1e-4) return (2.0 / w * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 / 7.0)))) * v;
	const double sn = std::sqrt(s2);
	return (2.0 * std::atan2(sn, w) / sn) * v;
}

// (D - I) v for a unit quaternion D = (w, u), without cancellation for small rotations:
// D v D* - v = 2 w (u x v) + 2 u x (u x v).
inline Vec3 rotationIncrement(const Quat& D, const Vec3& v)
{
	const Vec3 uv = D.vec().cross(v);
	return 2.0 * (D.w() * uv + D.vec().cross(uv));
}

// Elastic response. Da, Db: rotations of the particles since the bond formed.
// With Full = false only force, torques, moment and contact point are filled (what an
// engine's force loop needs); Full = true adds the normal/shear split, the current axis,
// the relative displacement/rotation and the energy.
// Flattened: engines compile at -O2 (LIGGGHTS' default), where GCC otherwise leaves the
// small Eigen products and helpers as calls (measured: 30 % of the pair time in LIGGGHTS).
#if defined(__GNUC__) && !defined(CRYSTAL_BOND_NO_FLATTEN)
#define CRYSTAL_BOND_FLATTEN __attribute__((flatten))
#else
#define CRYSTAL_BOND_FLATTEN
#endif

// The plastic displacement d_p of a bond type that has one (a member plasticDisp, reference
// frame; see bond_slip.hpp), else a compile-time zero: elastic-only bonds pay nothing.
template <class Bond>
inline auto plasticDisplacement(const Bond& b, int) -> decltype(b.plasticDisp, Vec3())
{
	return b.plasticDisp;
}
template <class Bond>
inline Vec3 plasticDisplacement(const Bond&, long)
{
	return Vec3::Zero();
}
// likewise the plastic relative rotation psi_p (member plasticRot, reference frame; see
// failure.hpp)
template <class Bond>
inline auto plasticRotation(const Bond& b, int) -> decltype(b.plasticRot, Vec3())
{
	return b.plasticRot;
}
template <class Bond>
inline Vec3 plasticRotation(const Bond&, long)
{
	return Vec3::Zero();
}

template <bool Full, class Bond>
CRYSTAL_BOND_FLATTEN void evaluateImpl(const Bond& b, const Vec3& xa, const Vec3& xb, const Quat& Da, const Quat& Db, BondResponse& out)
{
	const Mat3 R  = midRotationMatrix(Da, Db);
	// d = c_b - c_a written as (l - l0) + (D_b - I) arm_b - (D_a - I) arm_a, so that the
	// small relative displacement is not the difference of two absolute positions: its
	// round-off is eps*L instead of eps*|x| (matters far from the origin).
	const Vec3 ua = rotationIncrement(Da, b.armA), ub = rotationIncrement(Db, b.armB);
	const Vec3 d  = ((xb - xa) - (b.armA - b.armB)) + (ub - ua);
	const Vec3 dr = R.transpose() * d - plasticDisplacement(b, 0); // elastic part
	const Vec3 fr = b.stiffness * dr; // force on a, reference frame
	out.force     = -(R * fr);
	// arms of the midpoint c = (c_a + c_b)/2 from each centre, without absolute positions
	const Vec3 armMidA = b.armA + ua + 0.5 * d, armMidB = b.armB + ub - 0.5 * d;
	out.contactPoint   = xa + armMidA;

	const Vec3   psi   = R.transpose() * rotationVector(Db * Da.conjugate());
	const Vec3   psiE  = psi - plasticRotation(b, 0); // elastic part
	const double twist = psiE.dot(b.normal0);
	const Vec3   mr    = b.kTwist * twist * b.normal0 + b.kBend * (psiE - twist * b.normal0); // restoring moment on a
	out.moment         = -(R * mr);
	out.torqueA        = armMidA.cross(-out.force) - out.moment;
	out.torqueB        = armMidB.cross(out.force) + out.moment;
	if constexpr (Full) {
		out.relDisp     = dr;
		out.relRot      = psi;
		out.rotation    = R;
		out.axis        = R * b.normal0;
		out.normalForce = out.force.dot(out.axis) * out.axis;
		out.shearForce  = out.force - out.normalForce;
		out.energy      = 0.5 * dr.dot(fr) + 0.5 * psiE.dot(mr);
	}
}

template <class Bond>
void evaluate(const Bond& b, const Vec3& xa, const Vec3& xb, const Quat& Da, const Quat& Db, BondResponse& out)
{
	evaluateImpl<true>(b, xa, xb, Da, Db, out);
}

template <class Bond>
void evaluateForces(const Bond& b, const Vec3& xa, const Vec3& xb, const Quat& Da, const Quat& Db, BondResponse& out)
{
	evaluateImpl<false>(b, xa, xb, Da, Db, out);
}

// 1/sqrt(m) and 1/sqrt(I) of one particle for the frequency bound below. A particle that
// does not move (fixed by the engine) contributes 0. A moving particle needs m > 0 and
// I > 0: treating a zero or negative mass as "fixed" would make the bound silently wrong.
inline void inverseRootInertia(bool moves, double m, double I, double& ism, double& isI, const std::string& who)
{
	ism = isI = 0;
	if (!moves) return;
	if (!(m > 0) || !std::isfinite(m) || !(I > 0) || !std::isfinite(I)) {
		std::ostringstream msg;
		msg << who << ": a moving bonded particle needs a finite mass > 0 and moment of inertia > 0 (mass " << m << " kg, inertia " << I
		    << " kg m^2); check the material density and the particle radius, or fix the particle";
		throw std::invalid_argument(msg.str());
	}
	ism = 1.0 / std::sqrt(m);
	isI = 1.0 / std::sqrt(I);
}

// Upper bound on the largest squared eigenfrequency contributed by one bond, accumulated
// per particle row (Gershgorin's theorem on the mass-normalised 12x12 bond Hessian, with
// block spectral norms: |K| <= lambda_max(K), |[arm x]| = |arm|). Masses enter as inverse
// square roots (ima = 1/sqrt(m_a), iIa = 1/sqrt(I_a)), so a fixed particle is simply 0.
// rowsA/rowsB[0] collect translational rows, [1] rotational rows. After summing over all
// bonds, omega_max^2 <= the largest row; the explicit (leapfrog) integrator is stable for
// dt < 2 / omega_max. The bound is rigorous for the linearised bond, so that dt is safe.
template <class Bond>
void accumulateFrequencyBound(const Bond& b, double ima, double iIa, double imb, double iIb, double rowsA[2], double rowsB[2])
{
	const double lam = maxEigenvalue(b.stiffness);
	const double kr  = std::max(b.kBend, b.kTwist);
	const double aa = b.armA.norm(), ab = b.armB.norm();
	rowsA[0] += lam * ima * (ima + aa * iIa + imb + ab * iIb);
	rowsA[1] += iIa * (lam * aa * ima + (lam * aa * aa + kr) * iIa + lam * aa * imb + (lam * aa * ab + kr) * iIb);
	rowsB[0] += lam * imb * (imb + ab * iIb + ima + aa * iIa);
	rowsB[1] += iIb * (lam * ab * imb + (lam * ab * ab + kr) * iIb + lam * ab * ima + (lam * aa * ab + kr) * iIa);
}

inline double criticalTimeStepFromBound(double omega2max) { return omega2max > 0 ? 2.0 / std::sqrt(omega2max) : INFINITY; }

} // namespace crystal_bond
