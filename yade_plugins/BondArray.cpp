// The lean bond path (issue 11 item 2): AnisoBondArray owns the formed bonds outside the
// interaction container and computes them from a flat array, with the law's own code
// (aniso_bond::lawBondStep for bonds that can break, crystal_bond::evaluate through
// bondResponse's gather for elastic ones; physics in crystal_bond/).
//
// Why outside the container: an InteractionLoop that only looks up a bonded interaction and
// its two bodies and skips it already costs about half of CohFrict's whole loop on the 10k
// scene (docs/performance.md, "Lean bond path"), which leaves nothing for the bond itself.
// Out of the container, the collider would re-create each pair at its next bound inversion
// or re-initialisation: the collider asks this engine (PairVeto, YADE patch 01) first.
//
// The life of a bond here:
//   formed by the Ip2 in the InteractionLoop (bondNow, bondOnNewContacts), computed there by
//   the Law2 in that step; at the next step this engine (which runs before the collider)
//   takes it out of the container into its array, vetoes the pair, and computes it from then
//   on; if it breaks, it is computed in that step as the Law2 would (its contact at once when
//   the faces overlap), and at the next step it goes back into the container with its phys,
//   so the InteractionLoop runs it as a contact (or drops it when apart), as the default path.
#include "BondArray.hpp"
#include "BondRegistry.hpp"

#include <core/InteractionLoop.hpp>
#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

#include <algorithm>
#ifdef YADE_OPENMP
#include <omp.h>
#endif

namespace yade {

#ifndef CRYSTAL_DEM_LEAN
// YADE without the collider's pair veto (patch 01): no AnisoBondArray, so no bond is ever held
// outside the interaction container (what the guard, elasticEnergy and sortedFormedBonds ask).
const std::vector<shared_ptr<Interaction>>* aniso_bond::arrayBonds(const Scene*) { return nullptr; }
#else
YADE_PLUGIN((AnisoBondArray));
CREATE_LOGGER(AnisoBondArray);

const std::vector<shared_ptr<Interaction>>* aniso_bond::arrayBonds(const Scene* scene)
{
	for (const auto& e : scene->engines)
		if (const auto* a = dynamic_cast<const AnisoBondArray*>(e.get())) return a->bonds.empty() ? nullptr : &a->bonds;
	return nullptr;
}

AnisoBondArray::~AnisoBondArray()
{
	// the collider must not call a destroyed veto; the bonds are not handed back here (the
	// scene may be going away): release() does that
	if (collider && collider->pairVeto == this) collider->pairVeto = nullptr;
}

void AnisoBondArray::postLoad(AnisoBondArray&)
{
	// after O.load: the array from the saved bonds; the collider's veto (not saved) is set again
	// at the first step, before the collider runs
	rebuild();
	collider.reset();
	gatheredGeneration = -1;
	gatheredFrom       = nullptr;
}

bool AnisoBondArray::vetoPair(Body::id_t id1, Body::id_t id2) const
{
	if (id1 > id2) std::swap(id1, id2);
	if (id1 < 0 || static_cast<size_t>(id1) + 1 >= vetoStart.size()) return false;
	const auto b = vetoPartner.begin() + vetoStart[id1], e = vetoPartner.begin() + vetoStart[id1 + 1];
	return std::binary_search(b, e, id2);
}

// Right after ForceResetter and before the collider: the forces it adds must survive the reset,
// and it must hand broken bonds back and set the veto before the collider runs. The Law2 is the
// one of the InteractionLoop (its energy indices; it forms the bonds and runs the contacts).
void AnisoBondArray::checkScene()
{
	law.reset();
	bool seenSelf = false, colliderBefore = false;
	for (const auto& e : scene->engines) {
		if (e.get() == this) {
			seenSelf = true;
			continue;
		}
		const std::string name = e->getClassName();
		if (name == "AnisoBondSlip" || name == "AnisoBondCreep" || name == "AnisoBondVolumetric")
			throw std::runtime_error("AnisoBondArray (lean bond path) does not support " + name
			                         + " (slip, re-forming, new neighbours, creep and the volumetric term read and change bonds in the "
			                           "interaction container): use the default path (no AnisoBondArray)");
		if (dynamic_cast<Collider*>(e.get()) && !seenSelf) colliderBefore = true;
		if (auto* loop = dynamic_cast<InteractionLoop*>(e.get())) {
			if (!seenSelf)
				throw std::runtime_error("AnisoBondArray must come before the InteractionLoop in O.engines (right after ForceResetter)");
			for (const auto& f : loop->lawDispatcher->functors)
				if (auto l = YADE_PTR_DYN_CAST<Law2_ScGeom6D_AnisoBondPhys_AnisoBond>(f)) law = l;
		}
	}
	if (colliderBefore)
		throw std::runtime_error("AnisoBondArray must come before the collider in O.engines (right after ForceResetter): it hands broken "
		                         "bonds back and sets the collider's veto before the collider runs");
	if (!law)
		throw std::runtime_error("AnisoBondArray needs an InteractionLoop after it with Law2_ScGeom6D_AnisoBondPhys_AnisoBond (which forms "
		                         "the bonds and runs the contacts of unbonded and broken pairs)");
	law->scene = scene; // the InteractionLoop sets it only when it runs, after this engine
}

void AnisoBondArray::registerVeto()
{
	shared_ptr<Collider> c;
	for (const auto& e : scene->engines)
		if (auto cc = YADE_PTR_DYN_CAST<Collider>(e)) {
			if (c) throw std::runtime_error("AnisoBondArray: more than one collider in O.engines");
			c = cc;
		}
	if (!c) throw std::runtime_error("AnisoBondArray needs a collider (InsertionSortCollider) in O.engines");
	if (c == collider && c->pairVeto == this) return;
	if (c->pairVeto && c->pairVeto != this) throw std::runtime_error("AnisoBondArray: the collider's pair veto is taken by another engine");
	if (collider && collider != c && collider->pairVeto == this) collider->pairVeto = nullptr;
	c->pairVeto = this;
	collider    = c;
	removeFromContainer(); // pairs created while there was no veto (the first step after O.load)
}

// Interactions of pairs this engine owns that are in the container too: created by the collider
// while the veto was not set (after O.load, a new collider). Not yet real (the InteractionLoop
// has not run since): erased, so the pair stays one bond.
void AnisoBondArray::removeFromContainer()
{
	if (bonds.empty()) return;
	std::vector<std::pair<Body::id_t, Body::id_t>> drop;
	for (const auto& I : *scene->interactions)
		if (vetoPair(I->getId1(), I->getId2())) {
			const auto it = std::lower_bound(
			        bonds.begin(), bonds.end(), std::make_pair(std::min(I->getId1(), I->getId2()), std::max(I->getId1(), I->getId2())),
			        [](const shared_ptr<Interaction>& b, const std::pair<Body::id_t, Body::id_t>& p) {
				        return std::make_pair(b->getId1(), b->getId2()) < p;
			        });
			if (it != bonds.end() && it->get() == I.get()) continue; // the bond itself (not expected)
			drop.emplace_back(I->getId1(), I->getId2());
		}
	for (const auto& p : drop) scene->interactions->erase(p.first, p.second);
	vetoed += drop.size();
}

void AnisoBondArray::handBack()
{
	bool any = false;
	for (char b : broke) any = any || b;
	if (!any) return;
	std::vector<shared_ptr<Interaction>> keep;
	keep.reserve(bonds.size());
	for (size_t k = 0; k < bonds.size(); ++k) {
		if (!broke[k]) {
			keep.push_back(bonds[k]);
			continue;
		}
		// a contact from now on (or dropped by the law when apart), in the InteractionLoop
		if (Body::byId(bonds[k]->getId1(), scene) && Body::byId(bonds[k]->getId2(), scene)) scene->interactions->insert(bonds[k]);
		++handedBack;
	}
	bonds.swap(keep);
	rebuild();
}

// The formed bonds in the container (formed by the Ip2 in the last step, or handed over by
// release()/O.load) into the array; one walk of the container per bond generation.
void AnisoBondArray::gather()
{
	const long gen = aniso_bond::bondGeneration();
	if (gen == gatheredGeneration && gatheredFrom == scene->interactions.get()) return;
	std::vector<shared_ptr<Interaction>> found;
	for (const auto& I : *scene->interactions)
		if (formedBond(I)) found.push_back(I);
	for (const auto& I : found) scene->interactions->erase(I->getId1(), I->getId2(), I->linIx);
	if (!found.empty()) {
		bonds.insert(bonds.end(), found.begin(), found.end());
		rebuild();
	}
	gatheredGeneration = gen;
	gatheredFrom       = scene->interactions.get();
}

void AnisoBondArray::flush()
{
	if (!pending) return;
	pending       = false;
	const long n  = slots.size();
	const long nx = xs.size();
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static)
#endif
	for (long k = 0; k < n; ++k) {
		const Slot& s = slots[k];
		if (s.plastic || broke[k] || s.id1 >= nx || s.id2 >= nx || !states[s.id1] || !states[s.id2]) continue;
		// the step's own evaluation (action(), elastic branch) on the inputs it had
		const ElasticBond& b  = consts[k];
		Vector3r           x2 = xs[s.id2];
		if (lastPeri) x2 += lastHSize * s.cellDist;
		crystal_bond::BondResponse r;
		crystal_bond::evaluate(b, xs[s.id1], x2, qs[s.id1] * b.invOriA0, qs[s.id2] * b.invOriB0, r);
		AnisoBondPhys& phys = *s.phys;
		phys.normalForce    = r.normalForce;
		phys.shearForce     = r.shearForce;
		phys.moment         = r.moment;
	}
}

void AnisoBondArray::rebuild()
{
	flush(); // with the slots, consts and inputs of the last step, before they are rebuilt
	// canonical order: the static schedule then gives the same force sums whatever the
	// history of the container (O.save / O.load continues bit for bit)
	std::sort(bonds.begin(), bonds.end(), [](const shared_ptr<Interaction>& x, const shared_ptr<Interaction>& y) {
		return std::make_pair(x->getId1(), x->getId2()) < std::make_pair(y->getId1(), y->getId2());
	});
	slots.clear();
	slots.reserve(bonds.size());
	consts.clear();
	consts.reserve(bonds.size());
	Body::id_t maxId = -1;
	for (const auto& I : bonds) {
		auto* phys = dynamic_cast<AnisoBondPhys*>(I->phys.get());
		if (!phys) throw std::runtime_error("AnisoBondArray: a bond without AnisoBondPhys (corrupt saved scene?)");
		if (I->getId1() > I->getId2()) I->swapOrder(); // never expected (formedBond pairs come ordered)
		slots.push_back({ I->getId1(), I->getId2(), I->cellDist.cast<Real>(), phys, I.get(), phys->plastic });
		consts.push_back({ phys->stiffness, phys->armA, phys->armB, phys->normal0, phys->kBend, phys->kTwist, phys->invOriA0, phys->invOriB0 });
		maxId = std::max(maxId, I->getId2());
	}
	// a bond read back unbonded (saved in the step it broke) goes back at the next step
	broke.assign(slots.size(), 0);
	for (size_t k = 0; k < slots.size(); ++k) broke[k] = !slots[k].phys->bonded;
	vetoStart.assign(maxId + 2, 0);
	for (const Slot& s : slots) ++vetoStart[s.id1 + 1];
	for (size_t i = 1; i < vetoStart.size(); ++i) vetoStart[i] += vetoStart[i - 1];
	vetoPartner.resize(slots.size());
	for (size_t k = 0; k < slots.size(); ++k) vetoPartner[k] = slots[k].id2; // sorted by (id1, id2): rows are contiguous and sorted
}

void AnisoBondArray::release()
{
	flush();
	if (collider && collider->pairVeto == this) collider->pairVeto = nullptr;
	collider.reset();
	if (scene)
		for (const auto& I : bonds)
			if (Body::byId(I->getId1(), scene) && Body::byId(I->getId2(), scene)) scene->interactions->insert(I);
	bonds.clear();
	rebuild();
	gatheredGeneration = -1;
}

void AnisoBondArray::action()
{
	checkScene();
	handBack();   // the bonds that broke in the last step: contacts from this step on
	registerVeto();
	gather();     // bonds formed in the last step
	const long n = slots.size();
	bondCount    = n;
	if (n == 0) return;
	// every body's state once per step (a body deleted since: nullptr, its bonds dropped below),
	// and its position and orientation in contiguous arrays, which the bond loop reads
	const auto&  bodies = *scene->bodies;
	const size_t nb     = bodies.size();
	states.assign(nb, nullptr);
	xs.resize(nb);
	qs.resize(nb);
	for (size_t i = 0; i < nb; ++i)
		if (bodies[i]) {
			const State* st = bodies[i]->state.get();
			states[i]       = st;
			xs[i]           = st->pos;
			qs[i]           = st->ori;
		}
	const bool     peri   = scene->isPeriodic;
	const Matrix3r hSize  = peri ? scene->cell->hSize : Matrix3r::Identity();
	const bool     energy = scene->trackEnergy;
	Law2_ScGeom6D_AnisoBondPhys_AnisoBond& lw = *law;
	bool       gone  = false;
	const bool defer = deferForces;
	const int  skip  = debugSkip; // 0 but in the diagnostic builds of the cost bounds
	const bool sums  = perBodySums;
	// Each bond writes only its own phys and slot flag. Forces: each thread sums its bonds' forces
	// and torques per body in its own arrays (perBodySums), then adds each body's sum once to its
	// buffer of YADE's force container: 20,000 calls a step instead of 4 per bond (165,528 on the
	// 10k scene, each an out-of-line call with two omp_get_thread_num()). The buffers are empty
	// here (ForceResetter ran just before), so the sums are the very additions, in the same order,
	// of adding each bond's force to the buffer: the same bits as !perBodySums. With a static
	// schedule over the sorted array the sums are the same for a given thread count.
	int threads = 1;
#ifdef YADE_OPENMP
	threads = omp_get_max_threads();
#endif
	if (static_cast<int>(accF.size()) < threads) {
		accF.resize(threads);
		accT.resize(threads);
	}
#ifdef YADE_OPENMP
#pragma omp parallel reduction(|| : gone)
#endif
	{
	int t = 0;
#ifdef YADE_OPENMP
	t = omp_get_thread_num();
#endif
	std::vector<Vector3r>& F = accF[t];
	std::vector<Vector3r>& T = accT[t];
	if (sums) {
		F.assign(nb, Vector3r::Zero());
		T.assign(nb, Vector3r::Zero());
	}
#ifdef YADE_OPENMP
#pragma omp for schedule(static) nowait
#endif
	for (long k = 0; k < n; ++k) {
		const Slot& s = slots[k];
		if (broke[k]) continue; // broke in the last step (saved so): handed back at the next step
		const State* s1 = static_cast<size_t>(s.id2) < states.size() ? states[s.id1] : nullptr;
		const State* s2 = s1 ? states[s.id2] : nullptr;
		if (!s1 || !s2) {
			gone = true;
			continue;
		}
		crystal_bond::BondResponse r;
		if (!s.plastic) {
			if (skip == 2) { // diagnostic: no evaluation, only the force sums below
				r.force = r.torqueA = r.torqueB = Vector3r::Zero();
			} else {
				// the Law2's elastic bond step (lawBondStep, !plastic: bondResponse) from the arrays
				const ElasticBond& b  = consts[k];
				Vector3r           x2 = xs[s.id2];
				if (peri) x2 += hSize * s.cellDist;
				crystal_bond::evaluate(b, xs[s.id1], x2, qs[s.id1] * b.invOriA0, qs[s.id2] * b.invOriB0, r);
				if (energy) scene->energy->add(r.energy, "bondElastic", lw.bondElasticIx, /*reset*/ true);
				if (!defer && skip == 0) { // the forces users and the stress read (else on flush())
					AnisoBondPhys& phys = *s.phys;
					phys.normalForce    = r.normalForce;
					phys.shearForce     = r.shearForce;
					phys.moment         = r.moment;
				}
			}
		} else if (!aniso_bond::lawBondStep(lw, s.I, s.phys, r)) {
			// broke in this step: what the Law2 does with ScGeom's penetration depth (the same
			// formula as Ig2_Sphere_Sphere_ScGeom): kept while apart, its contact at once if the
			// faces overlap; back into the container at the next step (not now: the
			// InteractionLoop of this step would step it a second time)
			broke[k] = 1;
			Vector3r x2 = s2->pos;
			if (peri) x2 += hSize * s.cellDist;
			const Real pen = static_cast<const Sphere*>(Body::byId(s.id1, scene)->shape.get())->radius
			        + static_cast<const Sphere*>(Body::byId(s.id2, scene)->shape.get())->radius - (x2 - s1->pos).norm();
			if (pen > 0) aniso_bond::lawContactStep(lw, s.I, s.phys, pen, /*justBroke*/ true);
			continue;
		}
		if (sums) {
			F[s.id1] -= r.force;
			F[s.id2] += r.force;
			T[s.id1] += r.torqueA;
			T[s.id2] += r.torqueB;
		} else {
			scene->forces.addForce(s.id1, -r.force);
			scene->forces.addForce(s.id2, r.force);
			scene->forces.addTorque(s.id1, r.torqueA);
			scene->forces.addTorque(s.id2, r.torqueB);
		}
	}
	if (sums) // this thread's sums into its own buffer (a body no bond of this thread touched: 0, skipped)
		for (size_t i = 0; i < nb; ++i) {
			if (F[i] != Vector3r::Zero()) scene->forces.addForce(static_cast<Body::id_t>(i), F[i]);
			if (T[i] != Vector3r::Zero()) scene->forces.addTorque(static_cast<Body::id_t>(i), T[i]);
		}
	} // omp parallel
	// with !defer every elastic phys was written: nothing pending
	pending   = defer && skip == 0;
	lastHSize = hSize;
	lastPeri  = peri;
	if (gone) { // bonds of deleted bodies: dropped (as the InteractionLoop erases such pairs)
		std::vector<shared_ptr<Interaction>> keep;
		for (size_t k = 0; k < bonds.size(); ++k) {
			const Body::id_t a = slots[k].id1, b = slots[k].id2;
			if (static_cast<size_t>(b) < states.size() && states[a] && states[b]) keep.push_back(bonds[k]);
		}
		bonds.swap(keep);
		rebuild(); // (a bond that broke in this step keeps its flag: rebuild reads phys->bonded)
		aniso_bond::bumpBondGeneration();
	}
}

#endif // CRYSTAL_DEM_LEAN

} // namespace yade
