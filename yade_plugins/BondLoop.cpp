// The lean bond path (issue 11 item 2): AnisoBondLoop visits the formed bonds directly and
// runs the law's own bond step on them (aniso_bond::lawBondStep, BondLaw.cpp, the code the
// Law2 runs; physics in crystal_bond/), so that a bond-step pays for what the
// total-Lagrangian law needs (positions, orientations, the cell shift, the formation state)
// and not for ScGeom6D's incremental geometry nor the InteractionLoop's dispatch.
//
// How the InteractionLoop is kept away from these pairs: YADE's loop skips an interaction
// whose functorCache.geomExists is false (its short-cut for pairs no geometry functor can
// handle), right after looking up the two bodies. This engine sets that flag on the bonds
// it owns and resets it when a bond breaks or when it hands the bonds back (release(), its
// destructor). Interaction::reset() (an erase request) and O.load reset the flag too.
#include "BondLoop.hpp"
#include "BondRegistry.hpp"

#include <core/InteractionLoop.hpp>
#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

#include <algorithm>

namespace yade {

YADE_PLUGIN((AnisoBondLoop));
CREATE_LOGGER(AnisoBondLoop);

// The InteractionLoop right after this engine and its Law2 of anisotropic bonds. Any other
// place is refused: before the loop is where a bond formed inside the loop (bondNow,
// bondOnNewContacts) is computed by the loop in its first step and by this engine from the
// next one on, and each bond by exactly one of them.
void AnisoBondLoop::findLaw()
{
	law.reset();
	bool seenSelf = false;
	for (const auto& e : scene->engines) {
		if (e.get() == this) {
			seenSelf = true;
			continue;
		}
		auto* loop = dynamic_cast<InteractionLoop*>(e.get());
		if (!loop) continue;
		if (!seenSelf)
			throw std::runtime_error("AnisoBondLoop must come before the InteractionLoop in O.engines (it computes the bonds formed "
			                         "before this step; the loop computes those it forms)");
		for (const auto& f : loop->lawDispatcher->functors)
			if (auto l = YADE_PTR_DYN_CAST<Law2_ScGeom6D_AnisoBondPhys_AnisoBond>(f)) law = l;
		break;
	}
	if (!law)
		throw std::runtime_error("AnisoBondLoop needs an InteractionLoop after it with Law2_ScGeom6D_AnisoBondPhys_AnisoBond (which "
		                         "forms the bonds and runs the contacts of unbonded pairs)");
}

void AnisoBondLoop::release()
{
	for (const BondRef& b : bonds) b.I->functorCache.geomExists = true;
	bonds.clear();
	builtGeneration = -1;
}

void AnisoBondLoop::gather()
{
	release();
	for (const auto& I : *scene->interactions) {
		const AnisoBondPhys* phys = formedBond(I);
		if (!phys) continue;
		bonds.push_back({ I, const_cast<AnisoBondPhys*>(phys) });
	}
	// canonical order (as AnisoBondSlip, Engines.cpp): the static schedule then gives the
	// same force sums whatever the interaction container's history (O.save / O.load)
	std::sort(bonds.begin(), bonds.end(), [](const BondRef& x, const BondRef& y) {
		return std::make_pair(x.I->getId1(), x.I->getId2()) < std::make_pair(y.I->getId1(), y.I->getId2());
	});
	for (const BondRef& b : bonds) b.I->functorCache.geomExists = false;
	builtGeneration = aniso_bond::bondGeneration();
}

void AnisoBondLoop::action()
{
	findLaw(); // O(engines): the engine list may change between steps
	law->scene = scene; // the InteractionLoop sets it only when it runs, after this engine
	if (builtGeneration != aniso_bond::bondGeneration()) gather();
	const long      n     = bonds.size();
	const bool      peri  = scene->isPeriodic;
	const Matrix3r  hSize = peri ? scene->cell->hSize : Matrix3r::Identity();
	bool            stale = false;
	Law2_ScGeom6D_AnisoBondPhys_AnisoBond* const lw = law.get();
	// Each bond writes only its own phys and interaction; forces go to the per-thread force
	// buffers, summed in thread order: with a static schedule over the sorted list the sums
	// are the same for a given thread count.
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static) reduction(|| : stale)
#endif
	for (long k = 0; k < n; ++k) {
		Interaction* const   I    = bonds[k].I.get();
		AnisoBondPhys* const phys = bonds[k].phys;
		const Body::id_t     id1 = I->getId1(), id2 = I->getId2();
		// reset (erased), re-created or broken since the list was built, or a body deleted:
		// not ours any more (the InteractionLoop erases pairs of deleted bodies itself)
		if (I->phys.get() != phys || !phys->bonded || !Body::byId(id1, scene) || !Body::byId(id2, scene)) {
			stale = true;
			continue;
		}
		crystal_bond::BondResponse r;
		if (aniso_bond::lawBondStep(*lw, I, phys, r)) {
			scene->forces.addForce(id1, -r.force);
			scene->forces.addForce(id2, r.force);
			scene->forces.addTorque(id1, r.torqueA);
			scene->forces.addTorque(id2, r.torqueB);
			continue;
		}
		// broke in this step: a contact from the next step on, run by the InteractionLoop (the
		// break bumped the bond generation, so the next step's gather() hands the pair back;
		// not now: the loop, which runs after this engine, would step the pair a second time);
		// in this step what the Law2 does with ScGeom's penetration depth (same formula as
		// Ig2_Sphere_Sphere_ScGeom): kept while apart, a contact at once if overlapping
		const State& s1 = *Body::byId(id1, scene)->state;
		const State& s2 = *Body::byId(id2, scene)->state;
		Vector3r     l  = s2.se3.position - s1.se3.position;
		if (peri) l = (s2.se3.position + hSize * I->cellDist.cast<Real>()) - s1.se3.position;
		const Real pen = static_cast<const Sphere*>(Body::byId(id1, scene)->shape.get())->radius
		        + static_cast<const Sphere*>(Body::byId(id2, scene)->shape.get())->radius - l.norm();
		if (pen > 0) aniso_bond::lawContactStep(*lw, I, phys, pen, /*justBroke*/ true);
	}
	bondCount = n;
	if (stale) builtGeneration = -1; // rebuilt (and flags restored) at the next step
}

} // namespace yade
