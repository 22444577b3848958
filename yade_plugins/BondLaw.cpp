// The elastic bond law (YADE adapter; the physics is crystal_bond::evaluate).
#include "CubicCrystal.hpp"

#include <core/Scene.hpp>

namespace yade {

YADE_PLUGIN((Law2_ScGeom6D_AnisoBondPhys_AnisoBond));

namespace {
	// The core's response of one formed bond, from the current state of its two bodies
	// (body 2 shifted by the periodic cell when the bond crosses it).
	void respond(Scene* scene, const Interaction& I, const AnisoBondPhys& phys, crystal_bond::BondResponse& r)
	{
		const State* s1 = Body::byId(I.getId1(), scene)->state.get();
		const State* s2 = Body::byId(I.getId2(), scene)->state.get();
		Vector3r     x2 = s2->pos;
		if (scene->isPeriodic) x2 += scene->cell->intrShiftPos(I.cellDist);
		crystal_bond::evaluate(phys, s1->pos, x2, s1->ori * phys.invOriA0, s2->ori * phys.invOriB0, r);
	}
} // namespace

bool Law2_ScGeom6D_AnisoBondPhys_AnisoBond::go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* I)
{
	auto* phys = static_cast<AnisoBondPhys*>(ip.get());
	if (!phys->bonded) return static_cast<ScGeom*>(ig.get())->penetrationDepth > 0; // no force; drop when apart
	const Body::id_t           id1 = I->getId1(), id2 = I->getId2();
	crystal_bond::BondResponse r;
	respond(scene, *I, *phys, r);
	phys->normalForce = r.normalForce;
	phys->shearForce  = r.shearForce;
	phys->moment      = r.moment;
	scene->forces.addForce(id1, -r.force);
	scene->forces.addForce(id2, r.force);
	scene->forces.addTorque(id1, r.torqueA);
	scene->forces.addTorque(id2, r.torqueB);
	return true;
}

Real Law2_ScGeom6D_AnisoBondPhys_AnisoBond::elasticEnergy()
{
	Real E = 0;
	for (const auto& I : *scene->interactions) {
		if (const auto* phys = formedBond(I)) {
			crystal_bond::BondResponse r;
			respond(scene, *I, *phys, r);
			E += r.energy;
		}
	}
	return E;
}

} // namespace yade
