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

// The evaluation below is written on plain doubles (scalar::S3, three named scalars that GCC
// keeps in registers) instead of Eigen 3-vectors. Why: Eigen (3.3+, EIGEN_UNALIGNED_VECTORIZE)
// evaluates a 3-vector as one 2-double packet plus one scalar, and in this chain of small
// expressions each intermediate was stored to the stack as two 8-byte scalars and re-read as a
// 16-byte packet: a failed store forwarding (perf annotate, LIGGGHTS -O2: 43 % of the
// evaluation's samples). Every coefficient is computed with the same operations in the same
// order as Eigen computed the expressions of the previous version, so the results are the same
// bit for bit (tests/core/test_bond_eval.cpp keeps that version as its reference). Eigen's
// order depends on whether it vectorises: with packets (LIGGGHTS, the core tests) a 3-term sum
// is (a0 b0 + a1 b1) + a2 b2, except the last row of a column-major matrix times a vector,
// a0 + (a1 + a2); without (YADE builds with EIGEN_DONT_VECTORIZE) every 3-term sum is
// a0 + (a1 + a2) (its reduction splits in halves), and the quaternion product has another
// association (Eigen's generic one against its SSE one).
namespace scalar {
struct S3 {
	double x, y, z;
};
inline S3 operator+(S3 a, S3 b) { return { a.x + b.x, a.y + b.y, a.z + b.z }; }
inline S3 operator-(S3 a, S3 b) { return { a.x - b.x, a.y - b.y, a.z - b.z }; }
inline S3 operator-(S3 a) { return { -a.x, -a.y, -a.z }; }
inline S3 operator*(double s, S3 a) { return { s * a.x, s * a.y, s * a.z }; }
#ifdef EIGEN_VECTORIZE
constexpr bool kPackets = true;
#else
constexpr bool kPackets = false;
#endif
// a0 + a1 + a2 in Eigen's order (see above)
inline double sum3(double a0, double a1, double a2) { return kPackets ? (a0 + a1) + a2 : a0 + (a1 + a2); }
inline double dot(S3 a, S3 b) { return sum3(a.x * b.x, a.y * b.y, a.z * b.z); }
inline S3 cross(S3 a, S3 b) { return { a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x }; }
template <class V>
inline S3 s3(const V& v) { return { v(0), v(1), v(2) }; }
inline Vec3 vec3(S3 a) { return Vec3(a.x, a.y, a.z); }
// a 3x3 matrix by rows; M v and M^T v
struct M3 {
	S3   r0, r1, r2;
	bool colMajor; // Eigen storage order of the matrix it was read from
};
template <class M>
inline M3 m3(const M& m)
{
	return { { m(0, 0), m(0, 1), m(0, 2) }, { m(1, 0), m(1, 1), m(1, 2) }, { m(2, 0), m(2, 1), m(2, 2) }, !(M::Flags & Eigen::RowMajorBit) };
}
inline S3 mul(const M3& m, S3 v)
{
	const double z = (kPackets && m.colMajor) ? m.r2.x * v.x + (m.r2.y * v.y + m.r2.z * v.z) : dot(m.r2, v);
	return { dot(m.r0, v), dot(m.r1, v), z };
}
inline S3 mulT(const M3& m, S3 v)
{
	return { sum3(m.r0.x * v.x, m.r1.x * v.y, m.r2.x * v.z), sum3(m.r0.y * v.x, m.r1.y * v.y, m.r2.y * v.z),
	         sum3(m.r0.z * v.x, m.r1.z * v.y, m.r2.z * v.z) };
}
struct Q4 {
	double w, x, y, z;
};
inline Q4 q4(const Quat& q) { return { q.w(), q.x(), q.y(), q.z() }; }
// a b* (Eigen's a * b.conjugate())
inline Q4 mulConj(Q4 a, Q4 b)
{
	const double bx = -b.x, by = -b.y, bz = -b.z, bw = b.w;
	if (kPackets) // Eigen's SSE quat_product
		return { (a.w * bw - a.y * by) - (a.z * bz + a.x * bx), (a.w * bx + a.y * bz) - (a.z * by - a.x * bw),
		         (a.w * by + a.y * bw) + (a.z * bx - a.x * bz), (a.w * bz - a.y * bx) + (a.z * bw + a.x * by) };
	return { a.w * bw - a.x * bx - a.y * by - a.z * bz, a.w * bx + a.x * bw + a.y * bz - a.z * by, a.w * by + a.y * bw + a.z * bx - a.x * bz,
	         a.w * bz + a.z * bw + a.x * by - a.y * bx };
}
// midRotationMatrix
inline M3 midRotationM3(Q4 a, Q4 b)
{
	// the sign of a.coeffs().dot(b.coeffs()) (coefficients x y z w) in Eigen's order
	const double dq = kPackets ? (a.x * b.x + a.z * b.z) + (a.y * b.y + a.w * b.w) : (a.x * b.x + a.y * b.y) + (a.z * b.z + a.w * b.w);
	const double s  = (dq >= 0) ? 1.0 : -1.0;
	const double w = a.w + s * b.w, x = a.x + s * b.x, y = a.y + s * b.y, z = a.z + s * b.z;
	const double k = 2.0 / (w * w + x * x + y * y + z * z);
	const double tx = k * x, ty = k * y, tz = k * z;
	const double twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x, txz = tz * x, tyy = ty * y, tyz = tz * y, tzz = tz * z;
	return { { 1 - (tyy + tzz), txy - twz, txz + twy }, { txy + twz, 1 - (txx + tzz), tyz - twx }, { txz - twy, tyz + twx, 1 - (txx + tyy) }, true };
}
// rotationVector
inline S3 rotationVectorS3(Q4 q)
{
	const double s  = (q.w < 0) ? -1.0 : 1.0;
	const double w  = s * q.w;
	const S3     v  = { s * q.x, s * q.y, s * q.z };
	const double s2 = dot(v, v);
	const double t2 = s2 / (w * w);
	if (t2 < 1e-4) return (2.0 / w * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 / 7.0)))) * v;
	const double sn = std::sqrt(s2);
	return (2.0 * std::atan2(sn, w) / sn) * v;
}
// rotationIncrement
inline S3 rotationIncrementS3(Q4 D, S3 v)
{
	const S3 u = { D.x, D.y, D.z }, uv = cross(u, v);
	return 2.0 * (D.w * uv + cross(u, uv));
}
} // namespace scalar

template <bool Full, class Bond>
CRYSTAL_BOND_FLATTEN void evaluateImpl(const Bond& b, const Vec3& xa_, const Vec3& xb_, const Quat& Da_, const Quat& Db_, BondResponse& out)
{
	using namespace scalar;
	const Q4 Da = q4(Da_), Db = q4(Db_);
	const M3 R  = midRotationM3(Da, Db);
	const S3 xa = s3(xa_), xb = s3(xb_), armA = s3(b.armA), armB = s3(b.armB), n0 = s3(b.normal0);
	// d = c_b - c_a written as (l - l0) + (D_b - I) arm_b - (D_a - I) arm_a, so that the
	// small relative displacement is not the difference of two absolute positions: its
	// round-off is eps*L instead of eps*|x| (matters far from the origin).
	const S3 ua = rotationIncrementS3(Da, armA), ub = rotationIncrementS3(Db, armB);
	const S3 d  = ((xb - xa) - (armA - armB)) + (ub - ua);
	const S3 dr = mulT(R, d) - s3(plasticDisplacement(b, 0)); // elastic part
	const S3 fr = mul(m3(b.stiffness), dr);                    // force on a, reference frame
	const S3 force = -mul(R, fr);
	// arms of the midpoint c = (c_a + c_b)/2 from each centre, without absolute positions
	const S3 armMidA = (armA + ua) + 0.5 * d, armMidB = (armB + ub) - 0.5 * d;

	const S3     psi   = mulT(R, rotationVectorS3(mulConj(Db, Da)));
	const S3     psiE  = psi - s3(plasticRotation(b, 0)); // elastic part
	const double twist = dot(psiE, n0);
	const S3     mr    = (b.kTwist * twist) * n0 + b.kBend * (psiE - twist * n0); // restoring moment on a
	const S3     moment = -mul(R, mr);
	out.force        = vec3(force);
	out.contactPoint = vec3(xa + armMidA);
	out.moment       = vec3(moment);
	out.torqueA      = vec3(cross(armMidA, -force) - moment);
	out.torqueB      = vec3(cross(armMidB, force) + moment);
	if constexpr (Full) {
		const S3 axis   = mul(R, n0);
		const S3 fn     = dot(force, axis) * axis;
		out.relDisp     = vec3(dr);
		out.relRot      = vec3(psi);
		out.rotation << R.r0.x, R.r0.y, R.r0.z, R.r1.x, R.r1.y, R.r1.z, R.r2.x, R.r2.y, R.r2.z;
		out.axis        = vec3(axis);
		out.normalForce = vec3(fn);
		out.shearForce  = vec3(force - fn);
		out.energy      = 0.5 * dot(dr, fr) + 0.5 * dot(psiE, mr);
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
