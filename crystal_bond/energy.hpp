// crystal_bond/energy.hpp -- energy bookkeeping of bonds per step: what each inelastic mode
// dissipates, second order in the step, so that an engine's energy balance closes.
//
// Why second order, and which instant: in a leapfrog (velocity Verlet) integrator the force
// F_n computed at positions x_n acts over the half-steps around t_n, and the work it does is
// the trapezoid (F_{n-1} + F_n)/2 . (x_n - x_{n-1}); with the time-centred kinetic energy
// K_n = 1/2 m v_{n-1/2} . v_{n+1/2} this is exact: K_n - K_{n-1} = that work (docs/theory.md,
// "Energy"). A change of a bond's plastic state between the force of step n-1 and the force
// of step n therefore happens at t_{n-1/2}, halfway along the motion x_{n-1} -> x_n, and the
// energy it dissipates is the drop of the bond's stored energy at the mid-step geometry. For
// a bond energy E = 1/2 (g - p) . K (g - p) (g the geometric relative displacement or
// rotation, p its plastic part, K constant) that drop is exactly
//     D = dp . (f_{n-1} + f_n) / 2,        f_{n-1} = K (g_{n-1} - p_{n-1}),  f_n = K (g_n - p_n),
// the plastic increment times the mean of the bond's forces before and after it: no
// return-mapping detail enters, only the two forces the engine applied. Evaluating the drop
// at g_n instead (first order) is off by dp . K (g_n - g_{n-1}) / 2, half a step's elastic
// work: on a yield plateau reached after N steps that is a relative error of about 1/(2N) of
// the plastic work, which would spoil a 1e-3 balance.
// A bond that breaks in step n was applied in step n-1 and is not applied in step n; the
// energy it releases is, by the same argument, the bilinear form 1/2 g_n . K g_{n-1} =
// 1/2 f_{n-1} . (g_n - p_{n-1}) (the mid-step energy to second order).
// Reference frames: forces and moments here are the reference-frame fr = K dr and mr = K_rot psiE
// of bond.hpp (the bond's rotating frame), in which the plastic displacement and rotation live.
#pragma once

#include "bond.hpp"
#include "contact.hpp"

namespace crystal_bond {

// What a bond keeps between steps for the second-order formulas: the reference-frame force
// and moment it applied in its last law step, and that step's number (a stale memory, e.g.
// energy tracking switched on mid-run, falls back to first order for one step).
struct BondEnergyMemory {
	Vec3 force  = Vec3::Zero(); // fr = K dr of the last law step
	Vec3 moment = Vec3::Zero(); // mr = K_rot psiE of the last law step (after the moment cap)
	long step   = -2;           // engine step of that law evaluation
};

// What one law step of a bond stores and dissipates [J].
struct BondEnergyStep {
	double elastic  = 0; // energy stored in the bond as applied this step (0 once broken)
	double slip     = 0; // work of crystallographic slip (plastic displacement)
	double bending  = 0; // work of plastic bending (plastic rotation normal to the axis)
	double twisting = 0; // work of plastic twisting (plastic rotation about the axis)
	double breakage = 0; // elastic energy released when the bond broke this step
};

// reference-frame force and moment of a full response (force and moment on b in the global frame)
inline Vec3 referenceForce(const BondResponse& r) { return -(r.rotation.transpose() * r.force); }
inline Vec3 referenceMoment(const BondResponse& r) { return -(r.rotation.transpose() * r.moment); }

// Work of a plastic increment dp done against the mean of the force before and after it.
inline double plasticWork(const Vec3& dp, const Vec3& before, const Vec3& after) { return 0.5 * dp.dot(before + after); }

// Rotational elastic energy of a moment mr (reference frame) of a bond: 1/2 (mt^2/k_twist + |mb|^2/k_bend).
template <class Bond>
double momentEnergy(const Bond& b, const Vec3& mr)
{
	const double mt = mr.dot(b.normal0);
	const Vec3   mb = mr - mt * b.normal0;
	return 0.5 * ((b.kTwist > 0 ? mt * mt / b.kTwist : 0.0) + (b.kBend > 0 ? mb.squaredNorm() / b.kBend : 0.0));
}

// One law step of a bond, after failureStep: r its response (evaluate(), Full, moment capped),
// dDp the change of its plastic displacement since its last law step (the slip step runs
// after the law, so this is the slip of the previous engine step; zero without slip), dPsiP
// the plastic rotation increment failureStep made in this step, broke: it broke in this step
// (its forces are not applied). step: the engine's step number (for the memory's freshness).
// Updates the memory and returns what was stored and dissipated.
template <class Bond>
BondEnergyStep bondEnergyStep(const Bond& b, const BondResponse& r, const Vec3& dDp, const Vec3& dPsiP, bool broke, long step, BondEnergyMemory& mem)
{
	BondEnergyStep e;
	const Vec3 fr = referenceForce(r), mr = referenceMoment(r);
	const bool fresh = (mem.step == step - 1);
	if (broke) {
		// g_n - p_{n-1}: the displacement and rotation measured from the plastic state that was
		// applied in step n-1 (before this step's slip and plastic rotation)
		const Vec3 g = r.relDisp + dDp;
		const Vec3 th = (b.kTwist > 0 || b.kBend > 0) ? Vec3(r.relRot - (plasticRotation(b, 0) - dPsiP)) : Vec3::Zero();
		if (fresh) e.breakage = 0.5 * mem.force.dot(g) + 0.5 * mem.moment.dot(th);
		else { // first order: the energy at g_n
			e.breakage = 0.5 * (b.stiffness * g).dot(g);
			const double t = th.dot(b.normal0);
			e.breakage += 0.5 * (b.kTwist * t * t + b.kBend * (th - t * b.normal0).squaredNorm());
		}
		mem = BondEnergyMemory();
		return e;
	}
	const Vec3 f0 = fresh ? mem.force : fr, m0 = fresh ? mem.moment : mr;
	e.elastic          = 0.5 * r.relDisp.dot(fr) + momentEnergy(b, mr);
	e.slip             = plasticWork(dDp, f0, fr);
	const double dTw   = dPsiP.dot(b.normal0);
	e.twisting         = 0.5 * dTw * (m0 + mr).dot(b.normal0);
	e.bending          = plasticWork(dPsiP - dTw * b.normal0, m0, mr);
	mem.force          = fr;
	mem.moment         = mr;
	mem.step           = step;
	return e;
}

// A bond that breaks in step n while its faces overlap: the contact of the broken pair takes
// over in the same step (both engines), so the force the leapfrog applies goes from the bond's
// f_{n-1} to the contact's F_n, and the swap is at the mid-step like any change of the law.
// bondEnergyStep books the bond's mid-step energy as released; the contact that takes over
// already holds, at that instant, its own mid-step energy, which by the same argument is its
// energy at step n plus what it dissipated in this step minus the work its force F_n does over
// the second half-step (the trapezoid's half): E_c(n) + D_f(n) + 1/2 dt F_n . v_rel. The part
// of the normal spring is 1/2 k_n delta_n (delta_n + dt n . v_rel) = 1/2 k_n delta_n delta_{n-1}
// (the bilinear form, as for the bond); the tangential spring starts at zero and contributes 0
// (sliding or not). Subtract this from the breakage: the energy released is what the bond held
// minus what the contact keeps (docs/theory.md, "Breakage with overlapping faces"). Without it
// a break in compression releases the contact's share twice (once as breakage, once as
// contactElastic): measured in tests/core/test_energy.cpp.
// c: the contact's response of this step (contactStep with the step's velocities), dt that step.
inline double contactTakeover(const ContactResponse& c, double dt)
{
	return c.touching ? c.elastic + c.friction + 0.5 * dt * c.power : 0.0;
}

// A bond re-formed in the step of its slip dDp (reform.hpp): the new bond nb takes over from
// the next law step on, so for the leapfrog the swap, like any plastic change, happens at the
// mid-step. Seen from nb (reference frame: the global frame of now), the force applied in this
// step, Rold f_trial (f_trial = mem.force, before the slip), differs from the force nb carries,
// Rold (f_trial - Kold dDp), by Rold Kold dDp: the equivalent plastic increment of nb is
// Knew^-1 Rold Kold dDp, charged by the next law step against the mean of the two forces as any
// slip (second order). Rotates the memory into nb's frame and returns that increment. The
// moment is carried unchanged (no plastic rotation in the swap). Rold: the old bond's
// mid-rotation R now. swapCorrection: what charging the increment to the new bond's stiffness
// instead of the old one's adds, (dDp' - Rold dDp) . Rold (f_trial - Kold dDp / 2); subtract it
// from the swap's energy change and the balance stays exact for the leapfrog (the derivation
// is in docs/theory.md, "Re-forming").
template <class Bond, class NewBond>
Vec3 carryEnergyMemory(const Bond& old, const NewBond& nb, const Mat3& Rold, const Vec3& dDp, BondEnergyMemory& mem, double& swapCorrection)
{
	const Vec3 KdDp = old.stiffness * dDp;
	const Vec3 inc  = nb.stiffness.ldlt().solve(Vec3(Rold * KdDp));
	swapCorrection  = (inc - Rold * dDp).dot(Rold * (mem.force - 0.5 * KdDp));
	mem.force       = Rold * mem.force;
	mem.moment      = Rold * mem.moment;
	return inc;
}

// Elastic energy of a freshly formed bond nb that carries forceOnB and momentOnB through its
// plastic displacement dp (carryOver): at formation d = 0, so E = 1/2 f . K^-1 f = 1/2 f . dp,
// plus the moment's.
template <class Bond>
double carriedEnergy(const Bond& nb, const Vec3& forceOnB, const Vec3& momentOnB, const Vec3& dp)
{
	return 0.5 * forceOnB.dot(dp) + momentEnergy(nb, momentOnB);
}

} // namespace crystal_bond
