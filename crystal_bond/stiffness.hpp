// crystal_bond/stiffness.hpp -- the 3x3 stiffness of one bond, in both formulations.
//
// A bond of cross-section A_b and length L_b is a short bar of the crystal: its stiffness
// tensor is  K = (A_b / L_b) * T(m)  with T a "modulus tensor" (Pa) depending on the bond
// direction m in the crystal frame. The two formulations differ only in T:
//
//   imposed : T(m) = Gamma(m; C*), the Christoffel tensor of the contact-level constants C*.
//             Normal and shear are coupled off <100>/<111>; one bond has distinct soft and
//             stiff shear directions.
//   emergent: T(m) = kn(m) m m^T + ks(m) (I - m m^T), scalar normal and shear moduli shaped
//             by spheroids: kn from four spheroids along <111> (aspect a_n), ks from three
//             along <100> (aspect a_s), each of unit volume:
//                 r(m; d, a) = a^(2/3) / sqrt((m.d)^2 + (1 - (m.d)^2) a^2)
//                 kn = C11* max_j r(m; d_j, a_n),   ks = C44* max_i r(m; e_i, a_s)
//             With a_n = a_s = 1 this is an isotropic normal/shear spring pair (C11*, C44*);
//             C12* plays no role in this formulation (its anisotropy only comes from the
//             collection of bonds). Derivation: docs/theory.md, "One bond is a short bar of the crystal".
#pragma once

#include "cubic.hpp"

#include <algorithm>
#include <array>

namespace crystal_bond {

enum class Formulation { Imposed, Emergent };

// How a bond between two grains combines the two grains' modulus tensors (docs/theory.md,
// "Grain boundaries"): Series = two bars in series (compliances add), Voigt = one bar of
// mixed material under one strain (moduli add, weighted by length), Hill = the mean of the
// two, Dominant = the bond is a bar of the one grain that owns the longer part of it (the
// larger sphere's; equal radii: Voigt).
enum class GrainBoundaryRule { Series, Voigt, Hill, Dominant };

inline GrainBoundaryRule parseGrainBoundaryRule(const std::string& s)
{
	if (s == "series") return GrainBoundaryRule::Series;
	if (s == "voigt") return GrainBoundaryRule::Voigt;
	if (s == "hill") return GrainBoundaryRule::Hill;
	if (s == "dominant") return GrainBoundaryRule::Dominant;
	throw std::invalid_argument("grainBoundaryRule must be 'series', 'voigt', 'hill' or 'dominant', got '" + s + "'");
}

inline Formulation parseFormulation(const std::string& s)
{
	if (s == "imposed") return Formulation::Imposed;
	if (s == "emergent") return Formulation::Emergent;
	throw std::invalid_argument("formulation must be 'imposed' or 'emergent', got '" + s + "'");
}

struct BondMaterial {
	CubicConstants C;                         // contact-level constants C* (Pa)
	Formulation    formulation = Formulation::Imposed;
	double         aspectN     = 1.0;         // emergent: aspect of the <111> normal spheroids
	double         aspectS     = 1.0;         // emergent: aspect of the <100> shear spheroids
	double         bendingFactor  = 1.0;      // bending stiffness / Euler-Bernoulli value
	double         twistingFactor = 1.0;      // twisting stiffness / circular-shaft value
	GrainBoundaryRule grainBoundary = GrainBoundaryRule::Series; // rule for bonds between two grains
};

inline void validate(const BondMaterial& m, const std::string& who = "CubicCrystalMat")
{
	validate(m.C, who);
	if (!(m.aspectN > 0) || !(m.aspectS > 0) || !std::isfinite(m.aspectN) || !std::isfinite(m.aspectS))
		throw std::invalid_argument(who + ": spheroid aspects aspectN, aspectS must be finite and > 0");
	if (!(m.bendingFactor >= 0) || !(m.twistingFactor >= 0))
		throw std::invalid_argument(who + ": bendingFactor and twistingFactor must be >= 0");
}

// Radius, in direction m (unit), of a unit-volume spheroid with axis d (unit) and aspect a.
inline double spheroidRadius(const Vec3& m, const Vec3& d, double a)
{
	const double c2 = std::min(1.0, std::pow(m.dot(d), 2));
	return std::pow(a, 2.0 / 3.0) / std::sqrt(c2 + (1.0 - c2) * a * a);
}

inline const std::array<Vec3, 4>& dirs111()
{
	static const double               s = 1.0 / std::sqrt(3.0);
	static const std::array<Vec3, 4> d{ Vec3(s, s, s), Vec3(-s, s, s), Vec3(s, -s, s), Vec3(s, s, -s) };
	return d;
}

// Emergent scalar moduli (Pa) for unit bond direction m (crystal frame).
inline void emergentModuli(const BondMaterial& mat, const Vec3& m, double& kn, double& ks)
{
	double rn = 0, rs = 0;
	for (const Vec3& d : dirs111())
		rn = std::max(rn, spheroidRadius(m, d, mat.aspectN));
	for (int i = 0; i < 3; ++i)
		rs = std::max(rs, spheroidRadius(m, Vec3::Unit(i), mat.aspectS));
	kn = mat.C.C11 * rn;
	ks = mat.C.C44 * rs;
}

// Modulus tensor T(m) (Pa) in the crystal frame for unit direction m.
inline Mat3 crystalModulusTensor(const BondMaterial& mat, const Vec3& m)
{
	if (mat.formulation == Formulation::Imposed) return christoffel(mat.C, m);
	double kn, ks;
	emergentModuli(mat, m, kn, ks);
	const Mat3 P = m * m.transpose();
	return kn * P + ks * (Mat3::Identity() - P);
}

// Modulus tensor in the global frame for a crystal of orientation Q (crystal -> global)
// and a bond along global unit direction n:  Q T(Q^T n) Q^T.
inline Mat3 globalModulusTensor(const BondMaterial& mat, const Mat3& Q, const Vec3& n)
{
	return Q * crystalModulusTensor(mat, Q.transpose() * n) * Q.transpose();
}

// Grain-boundary combination. The contact point sits at ra/(ra+rb) of the branch, so
// particle a owns the length fa L of the bond (fa = ra/(ra+rb)) and particle b the rest:
// the bond is two bars of the same section in series, bar a of stiffness (A/(fa L)) Ta and
// bar b of stiffness (A/(fb L)) Tb. Compliances add:
//     K = (A/L) [ fa Ta^-1 + fb Tb^-1 ]^-1,   fb = 1 - fa,
// i.e. the modulus tensor of the bond is T = [ fa Ta^-1 + fb Tb^-1 ]^-1 (returned here).
// Equal radii (fa = 1/2) give T = 2 (Ta^-1 + Tb^-1)^-1. T is symmetric, positive definite
// when both sides are, and T = Ta when Ta = Tb whatever fa (one crystal, one bar).
inline Mat3 seriesCombination(const Mat3& Ta, const Mat3& Tb, double fa = 0.5)
{
	if (!(fa > 0 && fa < 1)) throw std::invalid_argument("seriesCombination: length fraction fa must be in (0, 1)");
	if ((Ta - Tb).norm() <= 1e-14 * Ta.norm()) return Ta;
	const Mat3 T = (fa * Ta.inverse() + (1.0 - fa) * Tb.inverse()).inverse();
	return 0.5 * (T + T.transpose()); // remove round-off asymmetry
}

// Grain-boundary combination, Voigt rule: the bond is one bar whose two parts (lengths fa L
// and fb L, the grains of a and b) carry the same strain, so the moduli add, weighted by
// length:  T = fa Ta + fb Tb.  This is what a constant-strain element straddling two
// materials does (the bond has no node at the contact point). Why it is needed: a cubic
// polycrystal has exactly the crystal's bulk modulus, and under affine strain this rule
// keeps it (the orientation average of fa Ta + fb Tb is the single crystal's average),
// while the series rule (a harmonic mean) lowers it; docs/validation.md, "Polycrystal
// elasticity", measures both.
inline Mat3 voigtCombination(const Mat3& Ta, const Mat3& Tb, double fa = 0.5)
{
	if (!(fa > 0 && fa < 1)) throw std::invalid_argument("voigtCombination: length fraction fa must be in (0, 1)");
	return fa * Ta + (1.0 - fa) * Tb;
}

// Hill rule: the mean of the series (compliant) and Voigt (stiff) tensors, by analogy with
// Hill's average of the Reuss and Voigt bounds. Dominant rule: every bond is a bar of one
// crystal, the grain owning the longer part (fa > 1/2: a), so the polycrystal is made of
// exactly the single-crystal bonds the calibration saw and a boundary runs between bonds,
// not through them; a tie (equal radii) takes the Voigt mean so that the bond stays
// symmetric in its two particles. docs/validation.md, "Polycrystal elasticity", measures
// all four rules.
inline Mat3 grainBoundaryCombination(GrainBoundaryRule rule, const Mat3& Ta, const Mat3& Tb, double fa)
{
	switch (rule) {
		case GrainBoundaryRule::Voigt: return voigtCombination(Ta, Tb, fa);
		case GrainBoundaryRule::Hill: return 0.5 * (voigtCombination(Ta, Tb, fa) + seriesCombination(Ta, Tb, fa));
		case GrainBoundaryRule::Dominant: return fa > 0.5 ? Ta : (fa < 0.5 ? Tb : voigtCombination(Ta, Tb, fa));
		default: return seriesCombination(Ta, Tb, fa);
	}
}

// Misorientation angle (radians, 0 .. 62.8 deg) between two cubic crystal orientations
// (crystal -> global): the smallest rotation angle of Qa^-1 Qb S over the 24 rotations S of
// the cube. For q = Qa^-1 Qb with |w|,|x|,|y|,|z| sorted a >= b >= c >= d, the largest
// |scalar part| of q S over the group is max(a, (a+b)/sqrt2, (a+b+c+d)/2) (the group's
// quaternions are the 8 units +-1, +-i.., the 24 (+-1 +-i..)/sqrt2 pairs and the 16
// (+-1 +-i +-j +-k)/2), and the angle is 2 acos of it.
inline double cubicMisorientation(const Quat& Qa, const Quat& Qb)
{
	const Quat q = Qa.normalized().conjugate() * Qb.normalized();
	double     v[4] = { std::abs(q.w()), std::abs(q.x()), std::abs(q.y()), std::abs(q.z()) };
	std::sort(v, v + 4, [](double p, double r) { return p > r; });
	const double w = std::min(1.0, std::max({ v[0], (v[0] + v[1]) / std::sqrt(2.0), 0.5 * (v[0] + v[1] + v[2] + v[3]) }));
	return 2.0 * std::acos(w);
}

// A bond joins two grains when its particles' orientations differ by more than this
// (radians): grains of a builder share one orientation exactly, so this only absorbs the
// round-off of quaternions written and read back.
constexpr double grainBoundaryAngle = 1e-6;

// Strength factor of a bond: the mean of the two materials' grain-boundary factors for a
// bond between two grains, 1 inside a grain.
inline double grainBoundaryStrengthFactor(double misorientation, double factorA, double factorB)
{
	return misorientation > grainBoundaryAngle ? 0.5 * (factorA + factorB) : 1.0;
}

} // namespace crystal_bond
