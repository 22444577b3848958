// crystal_bond/slip_systems.hpp -- the 12 {111}<110> slip systems of an FCC crystal and
// the Schmid tensors they define.
//
// A slip system alpha is a plane of normal m_alpha and a direction s_alpha in it (unit
// vectors, crystal frame). Slip by gamma on it is the plastic distortion
//     beta_p = gamma s (x) m,
// and the shear stress that drives it is the resolved shear stress
//     tau_alpha = s . sigma . m = P_alpha : sigma,   P_alpha = sym(s (x) m)  (Schmid tensor).
// The list (and its order) is the one of data/reference.toml [slip.fcc]; the unit test
// checks the two against each other. Source: standard FCC crystallography ({111} planes
// are the close-packed planes, <110> the close-packed directions).
#pragma once

#include "cubic.hpp"

#include <array>

namespace crystal_bond {

using Vec6 = Eigen::Matrix<double, 6, 1>;

struct SlipSystem {
	Vec3 normal;    // m, unit, crystal frame
	Vec3 direction; // s, unit, crystal frame, s . m = 0
};

constexpr int kFccSystems = 12;

inline const std::array<SlipSystem, kFccSystems>& fccSlipSystems()
{
	static const std::array<SlipSystem, kFccSystems> systems = [] {
		// plane normal, slip direction (unnormalised integers), as in data/reference.toml
		const int raw[kFccSystems][2][3] = {
			{ { 1, 1, 1 }, { 0, 1, -1 } },  { { 1, 1, 1 }, { -1, 0, 1 } },  { { 1, 1, 1 }, { 1, -1, 0 } },
			{ { -1, 1, 1 }, { 0, 1, -1 } }, { { -1, 1, 1 }, { 1, 0, 1 } },  { { -1, 1, 1 }, { 1, 1, 0 } },
			{ { 1, -1, 1 }, { 0, 1, 1 } },  { { 1, -1, 1 }, { 1, 0, -1 } }, { { 1, -1, 1 }, { 1, 1, 0 } },
			{ { 1, 1, -1 }, { 0, 1, 1 } },  { { 1, 1, -1 }, { 1, 0, 1 } },  { { 1, 1, -1 }, { 1, -1, 0 } },
		};
		std::array<SlipSystem, kFccSystems> s;
		for (int a = 0; a < kFccSystems; ++a) {
			s[a].normal    = Vec3(raw[a][0][0], raw[a][0][1], raw[a][0][2]).normalized();
			s[a].direction = Vec3(raw[a][1][0], raw[a][1][1], raw[a][1][2]).normalized();
		}
		return s;
	}();
	return systems;
}

// Voigt vectors. Stress: (s11, s22, s33, s23, s13, s12). Strain: engineering shears
// (e11, e22, e33, 2 e23, 2 e13, 2 e12), so that sigma : eps = sv . ev and sv = C ev with
// C the Voigt matrix of crystal_bond::voigt().
inline Vec6 stressToVoigt(const Mat3& s)
{
	Vec6 v;
	v << s(0, 0), s(1, 1), s(2, 2), s(1, 2), s(0, 2), s(0, 1);
	return v;
}
inline Mat3 voigtToStress(const Vec6& v)
{
	Mat3 s;
	s << v[0], v[5], v[4], v[5], v[1], v[3], v[4], v[3], v[2];
	return s;
}
inline Vec6 strainToVoigt(const Mat3& e)
{
	Vec6 v;
	v << e(0, 0), e(1, 1), e(2, 2), 2 * e(1, 2), 2 * e(0, 2), 2 * e(0, 1);
	return v;
}
inline Mat3 voigtToStrain(const Vec6& v)
{
	Mat3 e;
	e << v[0], 0.5 * v[5], 0.5 * v[4], 0.5 * v[5], v[1], 0.5 * v[3], 0.5 * v[4], 0.5 * v[3], v[2];
	return e;
}

// The Schmid tensor P = sym(s (x) m) as an engineering-strain Voigt vector p, so that
// tau = p . sigma_voigt (P : sigma counts each off-diagonal pair twice).
inline Vec6 schmidVoigt(const Vec3& s, const Vec3& m)
{
	return strainToVoigt(0.5 * (s * m.transpose() + m * s.transpose()));
}

// Schmid tensors of the 12 FCC systems rotated into a frame where the crystal has
// orientation Q (crystal -> that frame).
inline std::array<Vec6, kFccSystems> fccSchmidVoigt(const Mat3& Q)
{
	std::array<Vec6, kFccSystems> p;
	const auto&                   sys = fccSlipSystems();
	for (int a = 0; a < kFccSystems; ++a) p[a] = schmidVoigt(Q * sys[a].direction, Q * sys[a].normal);
	return p;
}

// Largest Schmid factor |cos(axis, m) cos(axis, s)| over the 12 systems, uniaxial load
// along a crystal axis (0.408 for <001> and <011>, 0.272 for <111>, 0.467 for <123>).
inline double maxSchmidFactor(const Vec3& axis)
{
	const Vec3 a = axis.normalized();
	double     best = 0;
	for (const auto& s : fccSlipSystems()) best = std::max(best, std::abs(a.dot(s.normal) * a.dot(s.direction)));
	return best;
}

} // namespace crystal_bond
