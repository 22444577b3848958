// The bond law (YADE adapter; the physics is crystal_bond::evaluate, failureStep, contactStep).
#include "BondRegistry.hpp"
#include "CubicCrystal.hpp"
#include "FusedSlip.hpp"

#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

namespace yade {

// The law's two halves (Law2::go below runs one or the other). The lean bond path
// (AnisoBondArray, BondArray.cpp, issue 11 item 2) runs the same code outside the InteractionLoop.
namespace aniso_bond {
	// One step of a formed bond by the law (its scene, energy indices): the response into r,
	// the phys' forces, failure and energy updated; false when the bond broke in this step
	// (then no bond force; the pair is a contact from now on). Applies no force: the caller
	// adds -r.force, r.force, r.torqueA, r.torqueB to bodies 1 and 2.
	bool lawBondStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, crystal_bond::BondResponse& r);
	// The contact law of an unbonded or broken pair with the overlap penetrationDepth
	// (r1 + r2 - distance, as ScGeom's); adds its forces; false when apart (to be erased).
	// justBroke: the pair was a bond at the start of this step (its energy hand-over to the
	// contact is booked by crystal_bond::contactTakeover, energy.hpp).
	bool lawContactStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, Real penetrationDepth, bool justBroke = false);
} // namespace aniso_bond

YADE_PLUGIN((Law2_ScGeom6D_AnisoBondPhys_AnisoBond));

// bondResponse (CubicCrystal.hpp) of a plastic bond with its branch, every call inside inlined
// (flatten: measured for this path by the eighth session's slip-table work; the elastic path
// calls bondResponse as it is)
__attribute__((flatten)) static inline void plasticBondResponse(Scene* scene, const Interaction& I, const AnisoPlasticBondPhys& phys, crystal_bond::BondResponse& r, Vector3r& branch)
{
	bondResponse(scene, I, phys, r, &branch);
}

// The slip engine's hook (CubicCrystal.hpp, aniso_bond::SlipTable): the Love-Weber dipole of a
// bond that can slip, from the force just computed and the branch of the bodies just read, the
// same numbers AnisoBondSlip would compute from them (addBondDipole with bondBranch: the same
// expressions, so the stresses are bit for bit those of the engine's own pass), written into the
// bond's entry of the engine's table (one cache line, in the engine's order). Only bonds with
// tauC > 0 and an entry: elastic bonds and plastic ones that cannot slip pay nothing.
static inline void lawSlipDipole(Scene* scene, aniso_bond::LawDipole& e, const crystal_bond::BondResponse& r, const Vector3r& branch)
{
	const Matrix3r D = crystal_bond::bondDipole(r.normalForce + r.shearForce, branch); // = phys' forces, set below
	e.d[0] = D(0, 0), e.d[1] = D(1, 1), e.d[2] = D(2, 2);
	e.d[3] = D(0, 1), e.d[4] = D(0, 2), e.d[5] = D(1, 2);
	e.iter = scene->iter;
}

bool Law2_ScGeom6D_AnisoBondPhys_AnisoBond::go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* I)
{
	auto* phys = static_cast<AnisoBondPhys*>(ip.get());
	const bool wasBonded = phys->bonded;
	if (phys->bonded) {
		crystal_bond::BondResponse r;
		if (aniso_bond::lawBondStep(*this, I, phys, r)) {
			const Body::id_t id1 = I->getId1(), id2 = I->getId2();
			scene->forces.addForce(id1, -r.force);
			scene->forces.addForce(id2, r.force);
			scene->forces.addTorque(id1, r.torqueA);
			scene->forces.addTorque(id2, r.torqueB);
			return true;
		}
		// broken in this step: kept for this step so that the break can be seen (mode,
		// plastic state); from the next step on a contact, or dropped when apart
		if (static_cast<ScGeom*>(ig.get())->penetrationDepth <= 0) return true;
	}
	return aniso_bond::lawContactStep(*this, I, phys, static_cast<ScGeom*>(ig.get())->penetrationDepth, wasBonded);
}

bool aniso_bond::lawBondStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, crystal_bond::BondResponse& r)
{
	Scene* const scene = law.scene;
	if (!phys->plastic) {
		bondResponse(scene, *I, *phys, r);
		if (scene->trackEnergy) scene->energy->add(r.energy, "bondElastic", law.bondElasticIx, /*reset*/ true);
	} else {
		auto* pp = static_cast<AnisoPlasticBondPhys*>(phys);
		// the bond's entry in AnisoBondSlip's table (bonds that can slip), or nullptr
		aniso_bond::LawDipole* slipEntry = law.slipTable ? law.slipTable->entry(pp->slipTableId, pp->slipIndex) : nullptr;
		// AnisoBondSlip.fused: this bond's slip step of the last step (its dipole's step) waits
		// for this pass; run it before the force, as the default order did after the last pass
		if (law.pendingSlip && slipEntry) {
			aniso_bond::PendingSlip& P = *law.pendingSlip;
			if (P.iter >= 0 && slipEntry->iter == P.iter)
				aniso_bond::runPendingSlip(scene, *I, *pp, P, law.reformIx);
		}
		Vector3r branch;
		plasticBondResponse(scene, *I, *pp, r, branch);
		const Vector3r         psiP0 = pp->plasticRot;
		crystal_bond::BondMode mode  = crystal_bond::BondMode::Intact;
		// new neighbours (issue 8 item 3): AnisoBondSlip released this bond after the last
		// step (its pair left the bonding distance); it leaves now as a break would, without
		// a crack, its mid-step energy booked as reformDissip
		const bool released = (pp->failureMode == -1);
		if (pp->strengths != Vector3r::Zero() && !released) {
			crystal_bond::FailureParams p;
			p.tensileStrength  = pp->strengths[0];
			p.bendingStrength  = pp->strengths[1];
			p.twistingStrength = pp->strengths[2];
			p.rotationLimit    = pp->rotationLimit;
			crystal_bond::FailureState st{ pp->plasticRot, pp->plasticRotAcc, crystal_bond::BondMode::Intact };
			mode              = crystal_bond::failureStep(*pp, st, p, r);
			pp->plasticRot    = st.plasticRot;
			pp->plasticRotAcc = st.plasticRotAcc;
		}
		const bool broke = released || (mode != crystal_bond::BondMode::Intact);
		if (scene->trackEnergy) { // energy.hpp: stored, and what slip, the moments and breakage dissipated
			const crystal_bond::BondEnergyStep e = crystal_bond::bondEnergyStep(
			        *pp, r, pp->slipSinceLaw, pp->plasticRot - psiP0, broke, scene->iter, pp->energyMemory);
			pp->slipSinceLaw = Vector3r::Zero();
			scene->energy->add(e.elastic, "bondElastic", law.bondElasticIx, true);
			if (e.slip != 0) scene->energy->add(e.slip, "slipDissip", law.slipIx, false);
			if (e.bending != 0) scene->energy->add(e.bending, "bendingDissip", law.bendingIx, false);
			if (e.twisting != 0) scene->energy->add(e.twisting, "twistingDissip", law.twistingIx, false);
			if (e.breakage != 0) {
				if (released) scene->energy->add(e.breakage, "reformDissip", law.reformIx, false);
				else scene->energy->add(e.breakage, "breakageRelease", law.breakageIx, false);
			}
		}
		if (broke) { // broken: from now on a contact
			phys->bonded      = false;
			phys->broken      = !released; // a released pair is no crack: it may bond again
			pp->failureMode   = released ? 0 : static_cast<int>(mode);
			phys->normalForce = phys->shearForce = phys->moment = Vector3r::Zero();
			aniso_bond::bumpBondGeneration();
			return false;
		}
		if (slipEntry && pp->tauC > 0) lawSlipDipole(scene, *slipEntry, r, branch);
	}
	phys->normalForce = r.normalForce;
	phys->shearForce  = r.shearForce;
	phys->moment      = r.moment;
	return true;
}

bool aniso_bond::lawContactStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, Real penetrationDepth, bool justBroke)
{
	Scene* const scene = law.scene;
	// unbonded or broken: contact while the spheres overlap, dropped once apart
	if (penetrationDepth <= 0) {
		// the tangential spring's energy (at most (mu F_n)^2 / 2 k_s of the last touch) goes with it
		if (scene->trackEnergy && phys->contactShear != Vector3r::Zero() && phys->ks > 0)
			scene->energy->add(0.5 * phys->contactShear.squaredNorm() / phys->ks, "frictionDissip", law.frictionIx, false);
		phys->contactShear = Vector3r::Zero();
		return false;
	}
	const Body::id_t id1 = I->getId1(), id2 = I->getId2();
	const State*     s1  = Body::byId(id1, scene)->state.get();
	const State*     s2  = Body::byId(id2, scene)->state.get();
	const auto*      sp1 = static_cast<const Sphere*>(Body::byId(id1, scene)->shape.get());
	const auto*      sp2 = static_cast<const Sphere*>(Body::byId(id2, scene)->shape.get());
	Vector3r         x2 = s2->pos, v2 = s2->vel;
	if (scene->isPeriodic) {
		x2 += scene->cell->intrShiftPos(I->cellDist);
		v2 += scene->cell->intrShiftVel(I->cellDist);
	}
	Vector3r shear = phys->contactShear;
	const auto c = crystal_bond::contactStep(shear, crystal_bond::ContactParams{ phys->kn, phys->ks, phys->friction }, s1->pos, x2, sp1->radius,
	                                         sp2->radius, s1->vel, v2, s1->angVel, s2->angVel, scene->dt);
	phys->contactShear = shear;
	if (scene->trackEnergy) {
		scene->energy->add(c.elastic, "contactElastic", law.contactElasticIx, true);
		if (c.friction != 0) scene->energy->add(c.friction, "frictionDissip", law.frictionIx, false);
		// a bond that broke (or was released) in this step with its faces overlapping: the
		// contact keeps part of the energy booked as released (energy.hpp, contactTakeover)
		if (justBroke && c.touching) {
			if (phys->broken) scene->energy->add(-crystal_bond::contactTakeover(c, scene->dt), "breakageRelease", law.breakageIx, false);
			else scene->energy->add(-crystal_bond::contactTakeover(c, scene->dt), "reformDissip", law.reformIx, false);
		}
	}
	phys->normalForce  = c.force.dot((x2 - s1->pos).normalized()) * (x2 - s1->pos).normalized();
	phys->shearForce   = c.force - phys->normalForce;
	scene->forces.addForce(id1, -c.force);
	scene->forces.addForce(id2, c.force);
	scene->forces.addTorque(id1, c.torqueA);
	scene->forces.addTorque(id2, c.torqueB);
	return true;
}

Real Law2_ScGeom6D_AnisoBondPhys_AnisoBond::elasticEnergy()
{
	Real E = 0;
	for (const auto& I : *scene->interactions) {
		if (const auto* phys = formedBond(I)) {
			crystal_bond::BondResponse r;
			if (phys->plastic) bondResponse(scene, *I, *static_cast<const AnisoPlasticBondPhys*>(phys), r);
			else bondResponse(scene, *I, *phys, r);
			E += r.energy;
		}
	}
	// --- lean bond path: the bonds an AnisoBondArray holds outside the container ---
	if (const auto* held = aniso_bond::arrayBonds(scene))
		for (const auto& I : *held)
			if (const auto* phys = formedBond(I)) {
				crystal_bond::BondResponse r;
				if (phys->plastic) bondResponse(scene, *I, *static_cast<const AnisoPlasticBondPhys*>(phys), r);
				else bondResponse(scene, *I, *phys, r);
				E += r.energy;
			}
	// --- end lean bond path ---
	return E;
}

} // namespace yade
