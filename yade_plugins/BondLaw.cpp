// The elastic bond law (YADE adapter; the physics is crystal_bond::evaluate).
#include "CubicCrystal.hpp"

#include <core/Scene.hpp>

namespace yade {

YADE_PLUGIN((Law2_ScGeom6D_AnisoBondPhys_AnisoBond));

bool Law2_ScGeom6D_AnisoBondPhys_AnisoBond::go(shared_ptr<IGeom>& ig, shared_ptr<IPhys>& ip, Interaction* I)
{
	auto* phys = static_cast<AnisoBondPhys*>(ip.get());
	if (!phys->bonded) return static_cast<ScGeom*>(ig.get())->penetrationDepth > 0; // no force; drop when apart
	const Body::id_t id1 = I->getId1(), id2 = I->getId2();
	const State*     s1  = Body::byId(id1, scene)->state.get();
	const State*     s2  = Body::byId(id2, scene)->state.get();
	Vector3r         x2  = s2->pos;
	if (scene->isPeriodic) x2 += scene->cell->intrShiftPos(I->cellDist);
	crystal_bond::BondResponse r;
	crystal_bond::evaluate(*phys, s1->pos, x2, s1->ori * phys->invOriA0, s2->ori * phys->invOriB0, r);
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
		if (!I->isReal()) continue;
		const auto* phys = dynamic_cast<const AnisoBondPhys*>(I->phys.get());
		if (!phys || !phys->bonded) continue;
		const State* s1 = Body::byId(I->getId1(), scene)->state.get();
		const State* s2 = Body::byId(I->getId2(), scene)->state.get();
		Vector3r     x2 = s2->pos;
		if (scene->isPeriodic) x2 += scene->cell->intrShiftPos(I->cellDist);
		crystal_bond::BondResponse r;
		crystal_bond::evaluate(*phys, s1->pos, x2, s1->ori * phys->invOriA0, s2->ori * phys->invOriB0, r);
		E += r.energy;
	}
	return E;
}

} // namespace yade
