// crystal_bond/cubic.hpp -- cubic elastic constants and the Christoffel (acoustic) tensor.
//
// Engine-neutral, header-only. Units are whatever the caller uses (SI in both adapters).
//
// Why the Christoffel tensor: a bond along unit direction m (crystal frame) that is to
// "mimic the cubic continuum along its axis" must resist a relative displacement u of its
// ends with the traction the continuum would produce for a plane wave / uniaxial gradient
// along m:  t_i = C_ijkl m_j m_l u_k  =  Gamma_ik(m) u_k.  Gamma is symmetric, and positive
// definite for every m exactly when the constants are strongly elliptic; it couples normal
// and shear motion except along <100> and <111>, which is what lets one bond have a soft
// and a stiff shear direction.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace crystal_bond {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Quat = Eigen::Quaterniond;

// Contact-level (or assembly-level) cubic constants in Voigt notation.
struct CubicConstants {
	double C11 = 0, C12 = 0, C44 = 0;

	// Zener anisotropy ratio A = 2 C44 / (C11 - C12); 1 for an isotropic solid.
	double zener() const { return 2.0 * C44 / (C11 - C12); }
};

// Throws std::invalid_argument with a message a user can act on when the constants
// cannot describe a stable cubic solid. Stability of a cubic crystal (Born criteria):
// C44 > 0, C11 - C12 > 0 (tetragonal shear C'), C11 + 2 C12 > 0 (bulk modulus).
inline void validate(const CubicConstants& c, const std::string& who = "CubicConstants")
{
	std::ostringstream msg;
	if (!std::isfinite(c.C11) || !std::isfinite(c.C12) || !std::isfinite(c.C44)) {
		msg << who << ": elastic constants must be finite (C11=" << c.C11 << ", C12=" << c.C12 << ", C44=" << c.C44 << ")";
		throw std::invalid_argument(msg.str());
	}
	if (c.C44 <= 0 || c.C11 - c.C12 <= 0 || c.C11 + 2 * c.C12 <= 0) {
		msg << who << ": elastic constants are not positive definite (Born criteria C44>0, C11-C12>0, C11+2C12>0 violated; "
		    << "C11=" << c.C11 << ", C12=" << c.C12 << ", C44=" << c.C44 << ")";
		throw std::invalid_argument(msg.str());
	}
}

// Gamma_ik(m) = C_ijkl m_j m_l for a cubic tensor, m in the crystal frame (need not be unit;
// the result scales with |m|^2).
inline Mat3 christoffel(const CubicConstants& c, const Vec3& m)
{
	const double x2 = m.x() * m.x(), y2 = m.y() * m.y(), z2 = m.z() * m.z();
	const double off = c.C12 + c.C44;
	Mat3         G;
	G(0, 0) = c.C11 * x2 + c.C44 * (y2 + z2);
	G(1, 1) = c.C11 * y2 + c.C44 * (x2 + z2);
	G(2, 2) = c.C11 * z2 + c.C44 * (x2 + y2);
	G(0, 1) = G(1, 0) = off * m.x() * m.y();
	G(0, 2) = G(2, 0) = off * m.x() * m.z();
	G(1, 2) = G(2, 1) = off * m.y() * m.z();
	return G;
}

// The 6x6 Voigt matrix (engineering shear strains) of the cubic constants, crystal frame.
inline Mat6 voigt(const CubicConstants& c)
{
	Mat6 V = Mat6::Zero();
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			V(i, j) = (i == j) ? c.C11 : c.C12;
	for (int i = 3; i < 6; ++i)
		V(i, i) = c.C44;
	return V;
}

// Smallest eigenvalue of a symmetric 3x3 (used to reject non-positive-definite bonds).
inline double minEigenvalue(const Mat3& K)
{
	Eigen::SelfAdjointEigenSolver<Mat3> es;
	es.computeDirect(K, Eigen::EigenvaluesOnly);
	return es.eigenvalues()(0);
}

inline double maxEigenvalue(const Mat3& K)
{
	Eigen::SelfAdjointEigenSolver<Mat3> es;
	es.computeDirect(K, Eigen::EigenvaluesOnly);
	return es.eigenvalues()(2);
}

} // namespace crystal_bond
