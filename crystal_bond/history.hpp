// crystal_bond/history.hpp -- a bond's state as a flat array of doubles (for engines that keep
// per-contact state as plain numbers, e.g. LIGGGHTS contact history), and the rotation update
// D <- exp(omega dt) D.
//
// The layout is generated from the one state table in state.hpp (CRYSTAL_BOND_STATE_FIELDS):
// history::offset::<field>, history::kDoubles, history::pack/unpack(BondRecord), valueName().
// Packing is a plain copy: unpack(pack(s)) == s bit for bit, so copies of the history that an
// engine moves between processors stay identical (tests/core/test_state.cpp).
#pragma once

#include "state.hpp"

namespace crystal_bond {
namespace history {

constexpr int kRotA = offset::rotA, kRotB = offset::rotB;

inline void packQuat(const Quat& q, double* h) { detail::put(q, h); }
inline Quat unpackQuat(const double* h) { return Quat(h[0], h[1], h[2], h[3]); }

// D <- exp(omega dt) D: rotation by the angle |omega| dt about omega, applied in the global
// frame (omega is the angular velocity in the global frame), then renormalised. With a
// leapfrog/velocity-Verlet integrator, omega is the mid-step angular velocity that also
// moved the positions, so D and x stay consistent. The increment exp(omega dt) depends on
// the particle only: an engine may compute it once per particle and step (spinIncrement)
// and apply it to each of the particle's bonds (advanceRotation(D, inc)).
inline Quat spinIncrement(const Vec3& omega, double dt)
{
	const Vec3   phi = omega * dt;
	const double a   = phi.norm();
	if (a == 0) return Quat::Identity();
	const double s = std::sin(0.5 * a) / a;
	return Quat(std::cos(0.5 * a), s * phi.x(), s * phi.y(), s * phi.z());
}

CRYSTAL_BOND_FLATTEN inline Quat advanceRotation(const Quat& D, const Quat& inc) { return (inc * D).normalized(); }

inline Quat advanceRotation(const Quat& D, const Vec3& omega, double dt) { return advanceRotation(D, spinIncrement(omega, dt)); }

} // namespace history
} // namespace crystal_bond
