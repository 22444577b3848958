// crystal_bond/history.hpp -- a BondState plus the two particle rotations since formation,
// packed into a flat array of doubles (for engines that keep per-contact state as plain
// numbers, e.g. LIGGGHTS contact history), and the rotation update D <- exp(omega dt) D.
//
// Layout (kDoubles = 30 values, all in the global frame of the formation instant):
//   [0..8]   stiffness K, row-major        [9..11]  armA     [12..14] armB
//   [15..17] normal0                       [18] kBend  [19] kTwist  [20] length0  [21] area
//   [22..25] D_a (w, x, y, z)              [26..29] D_b (w, x, y, z)
// Packing is a plain copy: unpack(pack(s)) == s bit for bit, so copies of the history that
// an engine moves between processors stay identical.
#pragma once

#include "bond.hpp"

namespace crystal_bond {
namespace history {

constexpr int kStiffness = 0, kArmA = 9, kArmB = 12, kNormal0 = 15, kBend = 18, kTwist = 19, kLength0 = 20,
              kArea = 21, kRotA = 22, kRotB = 26;
constexpr int kDoubles = 30;

inline void packQuat(const Quat& q, double* h)
{
	h[0] = q.w(); h[1] = q.x(); h[2] = q.y(); h[3] = q.z();
}
inline Quat unpackQuat(const double* h) { return Quat(h[0], h[1], h[2], h[3]); }

template <class Bond = BondState>
void pack(const Bond& b, const Quat& Da, const Quat& Db, double* h)
{
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c)
			h[kStiffness + 3 * r + c] = b.stiffness(r, c);
	for (int k = 0; k < 3; ++k) {
		h[kArmA + k]    = b.armA[k];
		h[kArmB + k]    = b.armB[k];
		h[kNormal0 + k] = b.normal0[k];
	}
	h[kBend]    = b.kBend;
	h[kTwist]   = b.kTwist;
	h[kLength0] = b.length0;
	h[kArea]    = b.area;
	packQuat(Da, h + kRotA);
	packQuat(Db, h + kRotB);
}

template <class Bond = BondState>
void unpack(const double* h, Bond& b, Quat& Da, Quat& Db)
{
	for (int r = 0; r < 3; ++r)
		for (int c = 0; c < 3; ++c)
			b.stiffness(r, c) = h[kStiffness + 3 * r + c];
	for (int k = 0; k < 3; ++k) {
		b.armA[k]    = h[kArmA + k];
		b.armB[k]    = h[kArmB + k];
		b.normal0[k] = h[kNormal0 + k];
	}
	b.kBend   = h[kBend];
	b.kTwist  = h[kTwist];
	b.length0 = h[kLength0];
	b.area    = h[kArea];
	Da        = unpackQuat(h + kRotA);
	Db        = unpackQuat(h + kRotB);
}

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
