// Serial engines: the many-body volumetric term and the guard (errors, critical time
// step, NaN check). Physics in crystal_bond/volumetric.hpp and crystal_bond/bond.hpp.
#include "BondRegistry.hpp"
#include "CubicCrystal.hpp"
#include "Creep.hpp" // aniso_bond::lastCreepStepIter (creep with re-forming)
#include "FusedSlip.hpp"

#include <crystal_bond/slip_pending.hpp>
#include <crystal_bond/timestep.hpp>
#include <core/InteractionLoop.hpp>

#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>
#include <pkg/dem/Ig2_Sphere_Sphere_ScGeom.hpp>
#include <pkg/dem/NewtonIntegrator.hpp>
#include <pkg/common/PeriodicEngines.hpp>

#ifdef YADE_OPENMP
#include <omp.h>
#endif
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <sstream>
#include <map>
#include <tuple>

namespace yade {

YADE_PLUGIN((AnisoBondVolumetric)(AnisoBondSlip)(AnisoBondGuard));
CREATE_LOGGER(AnisoBondGuard);
CREATE_LOGGER(AnisoBondSlip);
CREATE_LOGGER(AnisoBondVolumetric);

void AnisoBondVolumetric::postLoad(AnisoBondVolumetric&)
{
	crystal_bond::validateVolumetric(lambdaV, volumeFactor, "AnisoBondVolumetric");
	builtGeneration = -1; // the site coefficients lambdaV V_i change
	// O.load: the sites' references come back from the saved arrays (preSave); the arrays are
	// emptied then, so that a later attribute change (which also calls postLoad) keeps the state
	if (!savedSites.empty()) {
		size_t nNb = 0;
		for (size_t k = 1; k < savedSites.size(); k += 2) nNb += size_t(savedSites[k]);
		if (savedSites.size() % 2 || savedNeighbours.size() != 4 * nNb || savedL0.size() != nNb)
			throw std::runtime_error("AnisoBondVolumetric: the saved site references are inconsistent (" + std::to_string(savedSites.size()) + " site entries, "
			                         + std::to_string(savedNeighbours.size()) + " neighbour entries, " + std::to_string(savedL0.size()) + " vectors)");
		sites.clear();
		size_t c = 0;
		for (size_t k = 0; k < savedSites.size(); k += 2) {
			Site s;
			s.id    = savedSites[k];
			s.coeff = 0;
			for (int j = 0; j < savedSites[k + 1]; ++j, ++c) {
				s.nb.push_back({ savedNeighbours[4 * c], Vector3i(savedNeighbours[4 * c + 1], savedNeighbours[4 * c + 2], savedNeighbours[4 * c + 3]) });
				s.l0.push_back(savedL0[c]);
			}
			sites.push_back(std::move(s)); // g from l0 at the next build (the same arithmetic as before the save)
		}
		referencesBuilt = true;
		prevPos.clear();
		savedSites.clear();
		savedNeighbours.clear();
		savedL0.clear();
	}
}

void AnisoBondVolumetric::preSave(AnisoBondVolumetric&)
{
	savedSites.clear();
	savedNeighbours.clear();
	savedL0.clear();
	for (const Site& s : sites) {
		savedSites.push_back(s.id);
		savedSites.push_back(int(s.nb.size()));
		for (size_t j = 0; j < s.nb.size(); ++j) {
			savedNeighbours.push_back(s.nb[j].id);
			for (int d = 0; d < 3; ++d) savedNeighbours.push_back(s.nb[j].cellDist[d]);
			savedL0.push_back(s.l0[j]);
		}
	}
}

void AnisoBondVolumetric::postSave(AnisoBondVolumetric&)
{
	savedSites.clear();
	savedNeighbours.clear();
	savedL0.clear();
}

namespace {
	std::vector<crystal_bond::VolumetricKey> volumetricKeys(const std::vector<Body::id_t>& ids, const std::vector<Vector3i>& shifts)
	{
		std::vector<crystal_bond::VolumetricKey> k(ids.size());
		for (size_t j = 0; j < ids.size(); ++j) {
			k[j].id = ids[j];
			for (int d = 0; d < 3; ++d) k[j].shift[d] = shifts[j][d];
		}
		return k;
	}
}

void AnisoBondVolumetric::build(bool commit)
{
	crystal_bond::validateVolumetric(lambdaV, volumeFactor, "AnisoBondVolumetric");
	const size_t                                 n = scene->bodies->size();
	std::vector<std::vector<Neighbour>>          nb(n);
	std::vector<std::vector<crystal_bond::Vec3>> arm(n);
	bool                                         anyBond = false;
	for (const FormedBondRef& f : sortedFormedBonds(scene)) {
		const auto     a = f.I->getId1(), b = f.I->getId2();
		const Vector3r l = f.phys->armA - f.phys->armB; // x_b - x_a at formation
		nb[a].push_back({ b, f.I->cellDist });
		arm[a].push_back(l);
		nb[b].push_back({ a, -f.I->cellDist });
		arm[b].push_back(-l);
		anyBond = true;
	}
	// each site's neighbours in a canonical order (id, then periodic shift): the sums then do not
	// depend on the interaction container's history, so a saved and reloaded run continues bit
	// for bit, and two neighbour sets compare element by element
	for (size_t i = 0; i < n; ++i) {
		std::vector<size_t> order(nb[i].size());
		for (size_t k = 0; k < order.size(); ++k) order[k] = k;
		auto key = [&](size_t k) { return std::make_tuple(nb[i][k].id, nb[i][k].cellDist[0], nb[i][k].cellDist[1], nb[i][k].cellDist[2]); };
		std::sort(order.begin(), order.end(), [&](size_t x, size_t y) { return key(x) < key(y); });
		std::vector<Neighbour>          nbs;
		std::vector<crystal_bond::Vec3> l0s;
		for (size_t k : order) nbs.push_back(nb[i][k]), l0s.push_back(arm[i][k]);
		nb[i].swap(nbs);
		arm[i].swap(l0s);
	}
	auto coeffOf = [&](const Sphere* sph) { return lambdaV * volumeFactor * 4.0 / 3.0 * M_PI * std::pow(sph->radius, 3); };
	std::vector<Site> out;
	if (!referencesBuilt) {
		// the first sites: references from the bonds' formation arms
		for (const auto& body : *scene->bodies) {
			if (!body) continue;
			const auto* sph = dynamic_cast<const Sphere*>(body->shape.get());
			Site        s;
			s.id = body->id;
			if (!sph || !crystal_bond::prepareVolumetricSite(arm[body->id], s.g)) continue;
			s.coeff = coeffOf(sph);
			s.nb    = std::move(nb[body->id]);
			s.l0    = std::move(arm[body->id]);
			out.push_back(std::move(s));
		}
		if (commit) referencesBuilt = anyBond;
	} else {
		// later: each site by the rule (crystal_bond::updateVolumetricReference)
		const Matrix3r    hSize = scene->isPeriodic ? scene->cell->hSize : Matrix3r::Identity();
		const bool        book  = commit && scene->trackEnergy && prevPos.size() == n && prevIter == scene->iter - 1;
		std::vector<long> siteOf(n, -1);
		for (size_t k = 0; k < sites.size(); ++k)
			if (sites[k].id >= 0 && size_t(sites[k].id) < n) siteOf[sites[k].id] = long(k);
		auto vectors = [&](Body::id_t i, const std::vector<Neighbour>& nbs, std::vector<crystal_bond::Vec3>& l, std::vector<crystal_bond::Vec3>* dl) {
			const Vector3r xi = Body::byId(i, scene)->state->pos;
			l.resize(nbs.size());
			if (dl) dl->resize(nbs.size());
			for (size_t j = 0; j < nbs.size(); ++j) {
				Vector3r xj = Body::byId(nbs[j].id, scene)->state->pos;
				if (scene->isPeriodic) xj += hSize * nbs[j].cellDist.cast<Real>();
				l[j] = xj - xi;
				if (dl) {
					Vector3r pj = prevPos[nbs[j].id];
					if (scene->isPeriodic) pj += prevHSize * nbs[j].cellDist.cast<Real>();
					(*dl)[j] = l[j] - (pj - prevPos[i]);
				}
			}
		};
		long   changes = 0;
		double swap    = 0;
		for (const auto& body : *scene->bodies) {
			if (!body) continue;
			const auto* sph = dynamic_cast<const Sphere*>(body->shape.get());
			if (!sph) continue;
			const Body::id_t i   = body->id;
			const Site*      old = siteOf[i] >= 0 ? &sites[siteOf[i]] : nullptr;
			if (old && old->nb == nb[i]) { // the same neighbours (re-formings keep the pairs): the site as it is
				out.push_back(*old);
				out.back().coeff = coeffOf(sph);
				if (out.back().g.empty() && !crystal_bond::prepareVolumetricSite(out.back().l0, out.back().g)) out.pop_back();
				continue;
			}
			if (!old && nb[i].size() < 3) continue; // no site before, none now
			std::vector<crystal_bond::Vec3> lOld, lNew, dlOld, dlNew, l0New, gOld;
			std::vector<Body::id_t>         oid, nid;
			std::vector<Vector3i>           osh, nsh;
			if (old) {
				vectors(i, old->nb, lOld, book ? &dlOld : nullptr);
				for (const auto& k : old->nb) oid.push_back(k.id), osh.push_back(k.cellDist);
				gOld = old->g;
				if (gOld.empty()) crystal_bond::prepareVolumetricSite(old->l0, gOld);
			}
			vectors(i, nb[i], lNew, book ? &dlNew : nullptr);
			for (const auto& k : nb[i]) nid.push_back(k.id), nsh.push_back(k.cellDist);
			static const std::vector<crystal_bond::Vec3> none;
			crystal_bond::VolumetricSiteUpdate u;
			try {
				u = crystal_bond::updateVolumetricReference(volumetricKeys(oid, osh), old ? old->l0 : none, lOld, volumetricKeys(nid, nsh), lNew, l0New);
			} catch (const std::exception& e) {
				throw std::runtime_error("AnisoBondVolumetric: body #" + std::to_string(i) + ": " + e.what());
			}
			if (u == crystal_bond::VolumetricSiteUpdate::None) continue;
			Site s;
			s.id    = i;
			s.coeff = coeffOf(sph);
			if (u != crystal_bond::VolumetricSiteUpdate::Ended) {
				s.nb = nb[i];
				s.l0 = l0New;
				crystal_bond::prepareVolumetricSite(s.l0, s.g);
			}
			++changes;
			if (book) {
				try {
					swap += crystal_bond::volumetricSwapEnergy(s.coeff, gOld, lOld, dlOld, s.g, lNew, dlNew);
				} catch (const std::exception& e) {
					throw std::runtime_error("AnisoBondVolumetric: body #" + std::to_string(i) + ": " + e.what());
				}
			}
			if (u != crystal_bond::VolumetricSiteUpdate::Ended) out.push_back(std::move(s));
		}
		if (commit) {
			siteChangeCount += changes;
			if (book && changes) {
				swapEnergy += swap;
				scene->energy->add(swap, "reformDissip", reformIx, false);
			}
		}
	}
	if (commit) {
		sites.swap(out);
		siteCount       = sites.size();
		builtGeneration = aniso_bond::bondGeneration();
	} else scratchSites.swap(out);
}

const std::vector<AnisoBondVolumetric::Site>& AnisoBondVolumetric::currentSites()
{
	// The guard asks between two steps, after AnisoBondSlip may have changed bonds: the sites
	// those changes lead to, without committing them (the engine makes the change, and books its
	// energy, at its own next evaluation, where the leapfrog's forces switch)
	if (builtGeneration == aniso_bond::bondGeneration()) return sites;
	if (!referencesBuilt || builtGeneration == -1) {
		build(true);
		return sites;
	}
	build(false);
	return scratchSites;
}

void AnisoBondVolumetric::action()
{
	if (builtGeneration != aniso_bond::bondGeneration()) build();
	const Matrix3r hSize = scene->isPeriodic ? scene->cell->hSize : Matrix3r::Identity();
	std::vector<Matrix3r> virial(sites.size());
	std::vector<Real>     en(sites.size());
	std::string           error;
	// the bodies' positions in one array: each site reads its own and its ~8 neighbours', and
	// reaching them through Body -> State took most of this engine's own time (perf, tensile test of
	// docs/performance.md "The tensile test's step"); the same numbers, so results are unchanged
	std::vector<Vector3r> pos(scene->bodies->size(), Vector3r::Zero());
	for (const auto& b : *scene->bodies)
		if (b) pos[b->id] = b->state->pos;
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static)
#endif
	for (long k = 0; k < (long)sites.size(); ++k) {
		const Site&                     s  = sites[k];
		const Vector3r&                 xi = pos[s.id];
		std::vector<crystal_bond::Vec3> l(s.nb.size()), f;
		for (size_t j = 0; j < s.nb.size(); ++j) {
			Vector3r xj = pos[s.nb[j].id];
			if (scene->isPeriodic) xj += hSize * s.nb[j].cellDist.cast<Real>();
			l[j] = xj - xi;
		}
		try {
			const auto r = crystal_bond::evaluateVolumetricSite(l, s.g, s.coeff, f);
			en[k]        = r.energy;
		} catch (const std::exception& e) {
#pragma omp critical(aniso_volumetric_error)
			error = "body #" + std::to_string(s.id) + ": " + e.what();
			virial[k] = Matrix3r::Zero();
			continue;
		}
		Vector3r sum = Vector3r::Zero();
		Matrix3r w   = Matrix3r::Zero();
		for (size_t j = 0; j < s.nb.size(); ++j) {
			scene->forces.addForce(s.nb[j].id, f[j]);
			sum += f[j];
			w += f[j] * l[j].transpose();
		}
		scene->forces.addForce(s.id, -sum);
		virial[k] = w;
	}
	if (!error.empty()) {
		// The forces added above sit in YADE's per-thread buffers, which ForceResetter does not
		// clear (reset() zeroes only the summed array; sync() zeroes the buffers). Unsynced, they
		// would be added to the next step after the exception, e.g. after the user restores the
		// state and runs again: that made every trial after a first blow-up blow up at once in the
		// time-step bisection (docs/theory.md, 'Critical time step'). Sum them now, so the next
		// ForceResetter drops them.
		scene->forces.sync();
		throw std::runtime_error("AnisoBondVolumetric: " + error);
	}
	Matrix3r W = Matrix3r::Zero();
	Real     E = 0;
	for (size_t k = 0; k < sites.size(); ++k) {
		W += virial[k];
		E += en[k];
	}
	const Real V = scene->isPeriodic ? scene->cell->hSize.determinant() : 1.0;
	stress       = -0.5 * (W + W.transpose()) / V;
	energy       = E;
	if (scene->trackEnergy) {
		scene->energy->add(E, "volumetricElastic", energyIx, /*reset*/ true);
		// the positions of this evaluation, for the energy of a site change at the next one
		prevPos.resize(scene->bodies->size());
		for (const auto& b : *scene->bodies)
			if (b) prevPos[b->id] = b->state->pos;
		prevHSize = scene->isPeriodic ? scene->cell->hSize : Matrix3r::Identity();
		prevIter  = scene->iter;
	}
}

void AnisoBondVolumetric::addFrequencyBound(std::vector<double>& rows, const std::vector<double>& ism)
{
	for (const Site& s : currentSites()) {
		std::vector<double>  ismNb;
		std::vector<double*> rowNb;
		for (const auto& n : s.nb) {
			ismNb.push_back(ism[n.id]);
			rowNb.push_back(&rows[2 * n.id]);
		}
		crystal_bond::accumulateVolumetricFrequencyBound(s.g, s.coeff, ism[s.id], ismNb, rows[2 * s.id], rowNb);
	}
}

void AnisoBondVolumetric::addFrequencySites(std::vector<crystal_bond::FrequencySite>& out)
{
	const Matrix3r hSize = scene->isPeriodic ? scene->cell->hSize : Matrix3r::Identity();
	for (const Site& s : currentSites()) {
		crystal_bond::FrequencySite f;
		f.centre          = s.id;
		f.coeff           = s.coeff;
		f.g               = s.g;
		const Vector3r xi = Body::byId(s.id, scene)->state->pos;
		for (const auto& n : s.nb) {
			Vector3r xj = Body::byId(n.id, scene)->state->pos;
			if (scene->isPeriodic) xj += hSize * n.cellDist.cast<Real>();
			f.nb.push_back(n.id);
			f.l.push_back(xj - xi);
		}
		out.push_back(std::move(f));
	}
}

std::vector<Real> inverseParticleVolumes(const Scene* scene, Real volumeFactor)
{
	std::vector<Real> invV(scene->bodies->size(), 0.0);
	for (const auto& b : *scene->bodies) {
		if (!b) continue;
		if (const auto* sph = dynamic_cast<const Sphere*>(b->shape.get())) invV[b->id] = 1.0 / (volumeFactor * 4.0 / 3.0 * M_PI * std::pow(sph->radius, 3));
	}
	return invV;
}

void AnisoBondSlip::gatherBonds()
{
	// in canonical order (sortedFormedBonds, CubicCrystal.hpp): the particles' stress sums do
	// not depend on the interaction container's history, so O.save / O.load continues bit for bit
	bonds.clear();
	lines.clear();
	records.clear();
	anyReforms = false;
	start.clear(); // the parallel sum's incidence lists, built when first needed
	// the slip table is built anew; an entry of the old one whose bond stays keeps its dipole and
	// step (the law may have written this step's dipoles before a re-forming or a break, found
	// by the fused pass or this step's own, bumped the generation)
	auto next = boost::make_shared<aniso_bond::SlipTable>();
	for (const FormedBondRef& f : sortedFormedBonds(scene)) {
		AnisoPlasticBondPhys* pp = f.phys->plastic ? static_cast<AnisoPlasticBondPhys*>(f.phys) : nullptr;
		if (pp && !(pp->tauC > 0)) pp = nullptr;
		bonds.push_back({ f.I, f.phys, pp });
		const long k = pp ? (long)records.size() : -1;
		lines.push_back({ f.I->getId1(), f.I->getId2(), k, f.phys, f.I.get() });
		if (!pp) continue;
		SlipRecord r;
		r.id1      = f.I->getId1();
		r.id2      = f.I->getId2();
		r.pp       = pp;
		r.I        = f.I.get();
		r.tauC     = pp->tauC;
		r.slipping = pp->slipping;
		records.push_back(r);
		next->c.push_back(aniso_bond::slipConstants(*pp));
		aniso_bond::LawDipole d;
		if (const aniso_bond::LawDipole* old = table ? table->entry(pp->slipTableId, pp->slipIndex) : nullptr) d = *old;
		next->dip.push_back(d);
		pp->slipIndex    = k;
		pp->slipTableId  = next->id;
		pp->slipOneGrain = next->c.back().oneGrain;
		if (next->c.back().reformLimit > 0) anyReforms = true;
	}
	table = next;
	if (Law2_ScGeom6D_AnisoBondPhys_AnisoBond* law = fusedLaw()) law->slipTable = table;
	builtGeneration = aniso_bond::bondGeneration();
	mirrorsStale    = false; // read from the phys just now
}

// inverseParticleVolumes (the same expression), per body only when its radius changed
void AnisoBondSlip::updateInverseVolumes()
{
	const long n = scene->bodies->size();
	if (invVFactor != volumeFactor || (long)invV.size() != n) {
		invV.assign(n, 0.0);
		invVRadius.assign(n, -1.0); // no radius is negative: every sphere is computed
		invVFactor = volumeFactor;
	}
	const int sphereIndex = Sphere::getClassIndexStatic();
	for (const auto& b : *scene->bodies) {
		if (!b) continue;
		const Shape*  sh  = b->shape.get();
		const Sphere* sph = (sh && sh->getClassIndex() == sphereIndex) ? static_cast<const Sphere*>(sh) : dynamic_cast<const Sphere*>(sh);
		if (!sph) {
			invV[b->id] = 0.0, invVRadius[b->id] = -1.0;
			continue;
		}
		if (sph->radius == invVRadius[b->id]) continue;
		invVRadius[b->id] = sph->radius;
		invV[b->id]       = 1.0 / (volumeFactor * 4.0 / 3.0 * M_PI * std::pow(sph->radius, 3));
	}
}

// The members of SlipConstants that do not depend on the grain frames (both builders below).
static void slipConstantsBesidesFrames(const AnisoPlasticBondPhys& pp, aniso_bond::SlipConstants& c)
{
	c.invOriA0     = pp.invOriA0;
	c.invOriB0     = pp.invOriB0;
	c.l0           = pp.armA - pp.armB;
	c.plasticDisp0 = pp.plasticDisp0;
	c.reformLimit  = pp.reformDistance > 0 ? pp.reformDistance * std::sqrt(pp.area / M_PI) : 0;
	c.cc           = crystal_bond::CubicConstants{ pp.crystalConstants[0], pp.crystalConstants[1], pp.crystalConstants[2] };
	c.h.law        = static_cast<crystal_bond::HardeningLaw>(pp.hardeningLaw);
	c.h.tau0       = pp.hardeningParams[0];
	c.h.h0         = pp.hardeningParams[1];
	c.h.tauSat     = pp.hardeningParams[2];
}

aniso_bond::SlipConstants aniso_bond::slipConstants(const AnisoPlasticBondPhys& pp)
{
	SlipConstants c;
	c.Qa       = pp.invOriA0.conjugate().toRotationMatrix();
	c.Qb       = pp.invOriB0.conjugate().toRotationMatrix();
	c.oneGrain = crystal_bond::oneGrainBond(c.Qa, c.Qb);
	slipConstantsBesidesFrames(pp, c);
	return c;
}

void aniso_bond::lawSlipConstants(const AnisoPlasticBondPhys& pp, SlipConstants& c)
{
	// slipConstants' expressions, so the same numbers
	c.Qa = pp.invOriA0.conjugate().toRotationMatrix();
	if (pp.slipOneGrain >= 0) {
		c.oneGrain = pp.slipOneGrain;
		if (c.oneGrain) c.Qb = c.Qa;
		else c.Qb = pp.invOriB0.conjugate().toRotationMatrix();
	} else {
		c.Qb       = pp.invOriB0.conjugate().toRotationMatrix();
		c.oneGrain = crystal_bond::oneGrainBond(c.Qa, c.Qb);
	}
	slipConstantsBesidesFrames(pp, c);
}

aniso_bond::SlipOutcome aniso_bond::slipBond(Scene* scene, Interaction& I, AnisoPlasticBondPhys& pp, const SlipConstants& c, const Matrix3r* sig,
                                             const Quaternionr* oris, const Vector3r* pos, const Matrix3r& hSize, bool periodic, long iter,
                                             bool trackEnergy, int& reformIx)
{
	const Body::id_t         id1 = I.getId1(), id2 = I.getId2();
	AnisoPlasticBondPhys*    phys = &pp;
	SlipOutcome              out;
	const crystal_bond::Quat R  = crystal_bond::midRotation(oris[id1] * c.invOriA0, oris[id2] * c.invOriB0);
	const Matrix3r           Rm = R.toRotationMatrix();
	const Matrix3r           sr = Rm.transpose() * (0.5 * (sig[id1] + sig[id2])) * Rm;
	crystal_bond::SlipBondState st{ phys->plasticDisp, phys->slipGamma };
	const auto                  r = crystal_bond::bondSlipStep(st, sr, c.Qa, c.Qb, c.oneGrain, c.cc, c.h, c.l0); // slip_pending.hpp
	if (trackEnergy) phys->slipSinceLaw += st.plasticDisp - phys->plasticDisp; // charged by the next law step (energy.hpp)
	phys->plasticDisp = st.plasticDisp;
	phys->slipGamma   = st.Gamma;
	phys->tauC        = c.h.tauC(st.Gamma);
	phys->slipping    = !r.elastic;
	out.slipped       = phys->slipping;
	// re-form a bond that slipped past its re-forming distance (reform.hpp), at the bodies'
	// positions and orientations of step iter
	if (c.reformLimit > 0 && (phys->plasticDisp - c.plasticDisp0).norm() > c.reformLimit) {
		const shared_ptr<Body>& b1 = Body::byId(id1, scene);
		const shared_ptr<Body>& b2 = Body::byId(id2, scene);
		Vector3r                x1, x2;
		if (pos) x1 = pos[id1], x2 = pos[id2];
		else x1 = b1->state->pos, x2 = b2->state->pos;
		if (periodic) x2 += hSize * I.cellDist.cast<Real>(); // = Cell::intrShiftPos
		const Quaternionr&         q1 = oris[id1];
		const Quaternionr&         q2 = oris[id2];
		crystal_bond::BondResponse resp;
		crystal_bond::evaluate(*phys, x1, x2, q1 * phys->invOriA0, q2 * phys->invOriB0, resp); // = bondResponse at that step
		const Real r1 = static_cast<const Sphere*>(b1->shape.get())->radius, r2 = static_cast<const Sphere*>(b2->shape.get())->radius;
		crystal_bond::BondGeometryOptions opt;
		opt.radiusFactor = std::sqrt(phys->area / M_PI) * (r1 + r2) / (2 * r1 * r2); // the bond's own
		const crystal_bond::BondState nb = crystal_bond::formBond(aniso_bond::coreMaterial(static_cast<const CubicCrystalMat&>(*b1->material)),
		                                                          aniso_bond::coreMaterial(static_cast<const CubicCrystalMat&>(*b2->material)), x1,
		                                                          x2, r1, r2, q1, q2, opt);
		Vector3r dp, pr;
		crystal_bond::carryOver(nb, resp.force, resp.moment, dp, pr);
		if (trackEnergy) {
			// the energy change of swapping the old bond for the new one that carries its
			// force, and this step's slip as seen from the new bond (charged by the next law step)
			double swap = resp.energy - crystal_bond::carriedEnergy(nb, resp.force, resp.moment, dp), correction = 0;
			if (phys->energyMemory.step == iter)
				phys->slipSinceLaw = crystal_bond::carryEnergyMemory(*phys, nb, resp.rotation, phys->slipSinceLaw, phys->energyMemory, correction);
			scene->energy->add(swap - correction, "reformDissip", reformIx, false);
		}
		aniso_bond::storeBond(*phys, nb, q1, q2);
		phys->slipOneGrain = -1; // new frames: decided again at the next gather
		phys->plasticDisp  = dp;
		phys->plasticDisp0 = dp;
		phys->plasticRot   = pr;
		++phys->reformCount;
		out.reformed = true;
		aniso_bond::bumpBondGeneration(); // the records of this bond are rebuilt before the next step's use
	}
	return out;
}

void aniso_bond::runPendingSlip(Scene* scene, Interaction& I, AnisoPlasticBondPhys& pp, PendingSlip& P, int& reformIx)
{
	const Body::id_t id1 = I.getId1(), id2 = I.getId2();
	// the screen of AnisoBondSlip::action, on the same stress
	if (crystal_bond::belowAnySchmidLimit(0.5 * (P.sig[id1] + P.sig[id2]), pp.tauC)) {
		if (pp.slipping) pp.slipping = false;
		return;
	}
	try {
		SlipConstants c;
		lawSlipConstants(pp, c);
		const SlipOutcome o = slipBond(scene, I, pp, c, P.sig.data(), P.oris.data(), P.pos.empty() ? nullptr : P.pos.data(), P.hSize, P.periodic,
                                       P.iter, P.trackEnergy, reformIx);
		if (o.slipped) P.slipped += 1;
		if (o.reformed) P.reformed += 1;
	} catch (const std::exception& e) {
		std::lock_guard<std::mutex> lock(P.errorMutex);
		if (P.error.empty()) P.error = "bond #" + std::to_string(id1) + "+#" + std::to_string(id2) + ": " + e.what();
	}
}

// fused is the default (2026-12-15, ninth session: the whole suite passes fused);
// CRYSTAL_DEM_SLIP_FUSED=0 in the environment makes the default order the default (to run a
// test suite unfused), 1 (or unset) the fused order; any other value is reported on stderr
// (once) and ignored (the ctor runs at plugin registration too, where it must not throw)
bool aniso_bond::fusedSlipDefault()
{
	const char* v = std::getenv("CRYSTAL_DEM_SLIP_FUSED");
	if (!v || !*v) return true;
	const std::string s(v);
	if (s == "0") return false;
	if (s != "1") {
		static std::once_flag warned;
		std::call_once(warned, [&s] {
			std::cerr << "crystal-dem: CRYSTAL_DEM_SLIP_FUSED='" << s << "' is neither 0 nor 1: ignored (AnisoBondSlip.fused defaults to True)" << std::endl;
		});
	}
	return true;
}

AnisoBondSlip::~AnisoBondSlip() = default;

// Whether this step's slip steps may wait for the next force pass (fused): only inside a run of
// known length that continues (O.run(n): not its last step; O.step() and an unbounded O.run()
// leave stopAtIter at or below the next iteration), so that the state seen from Python after
// a run is that of its last step; never when a periodic engine (PyRunner, recorders) after this
// engine or before the InteractionLoop may run before the next force pass (it would read the
// state of the step before); never with creep
// (AnisoBondCreep moves d_p between the force pass and this engine, and its crept bonds'
// re-forming check is made here) nor with new neighbours (their bonds form, serially, between
// the re-formings of this step and the next force pass).
bool AnisoBondSlip::deferThisStep() const
{
	if (!fused || neighbourDistance != 0) return false;
	const long iter = scene->iter;
	if (!(scene->stopAtIter > iter + 1)) return false;
	if (scene->stopAtTime > 0 && scene->time + scene->dt >= scene->stopAtTime) return false;
	// a periodic engine between the InteractionLoop and this engine sees the same state in both
	// orders (the law's pass of this step done, this step's slip not yet): it does not count
	bool afterLoop = false, afterThis = false;
	for (const auto& e : scene->engines) {
		if (!e) continue;
		if (e.get() == this) {
			afterThis = true;
			continue;
		}
		if (dynamic_cast<const InteractionLoop*>(e.get())) afterLoop = true;
		if (e->dead) continue;
		if (dynamic_cast<const AnisoBondCreep*>(e.get())) return false;
		const auto* pe = dynamic_cast<const PeriodicEngine*>(e.get());
		if (!pe || (afterLoop && !afterThis)) continue;
		if (pe->nDo >= 0 && pe->nDone >= pe->nDo) continue; // done for good
		if (pe->firstIterRun > 0 && pe->nDone == 0) {         // runs first at firstIterRun
			if (pe->firstIterRun == iter || pe->firstIterRun == iter + 1) return false;
			continue;
		}
		if (pe->nDone == 0) return false; // its first call (initRun)
		if (pe->realPeriod > 0) return false;
		if (pe->iterPeriod > 0 && iter + 1 - pe->iterLast >= pe->iterPeriod) return false;
		if (pe->virtPeriod > 0 && scene->time + scene->dt - pe->virtLast >= pe->virtPeriod) return false;
	}
	return true;
}

// the law ran the slip steps this engine deferred last time (in this step's force pass): its
// counts, and its first error, raised here as the engine's own would have been
void AnisoBondSlip::collectPending()
{
	if (!pending || pending->iter < 0) return;
	pending->iter = -1;
	reformedCount += pending->reformed.get();
	slippingCount = pending->slipped.get();
	pending->slipped.reset();
	pending->reformed.reset();
	mirrorsStale = true;
	if (!pending->error.empty()) {
		const std::string e = pending->error;
		pending->error.clear();
		throw std::runtime_error("AnisoBondSlip: " + e);
	}
}

void AnisoBondSlip::action()
{
	collectPending(); // fused: the slip steps deferred last step ran in this step's force pass
	if (builtGeneration != aniso_bond::bondGeneration()) gatherBonds();
	// the scene's law writes the dipoles into this engine's table (a law put in after the last
	// gather, e.g. new O.engines, gets it here; it has written none this step: computed below)
	Law2_ScGeom6D_AnisoBondPhys_AnisoBond* sceneLaw = fusedLaw();
	if (sceneLaw && sceneLaw->slipTable != table) sceneLaw->slipTable = table;
	Law2_ScGeom6D_AnisoBondPhys_AnisoBond* law   = fused ? sceneLaw : nullptr;
	const bool                             defer = law && deferThisStep();
	// 1. Love-Weber stress of every particle from the forces the law computed this step. A bond
	// that can slip brings its dipole from the law's own pass (its slip-table entry, stamped with the step);
	// any other (elastic, or a bond the law did not step this time) is computed here, the same way.
	const long nBodies = scene->bodies->size();
	sig.assign(nBodies, Matrix3r::Zero());
	updateInverseVolumes();
	const long                      iter = scene->iter;
	const aniso_bond::LawDipole*    tab  = table->dip.data();
	const aniso_bond::SlipConstants* con = table->c.data();
	auto dipoleOf = [this, iter, tab](const BondLine& b, Matrix3r& D) -> bool {
		if (b.rec >= 0 && tab[b.rec].iter == iter) {
			const Real* d = tab[b.rec].d;
			D << d[0], d[3], d[4], d[3], d[1], d[5], d[4], d[5], d[2];
			return true;
		}
		D = crystal_bond::bondDipole(b.phys->normalForce + b.phys->shearForce, bondBranch(scene, *b.I));
		return false;
	};
	// fused: the bonds that can slip but whose dipole is not the law's (the law did not step
	// them in this iteration, so it will not run their slip step either): slipped here
	unstepped.clear();
	int threads = 1;
#ifdef YADE_OPENMP
	threads = omp_get_max_threads();
#endif
	if (threads == 1 || lines.size() < 1024) {
		Matrix3r D;
		for (const BondLine& b : lines) {
			if (!dipoleOf(b, D) && defer && b.rec >= 0) unstepped.push_back(b.rec);
			sig[b.id1] += 0.5 * invV[b.id1] * D;
			sig[b.id2] += 0.5 * invV[b.id2] * D;
		}
	} else {
		// The same sums in parallel, bit for bit: each bond's dipole first (independent), then
		// each particle adds its bonds' dipoles in the order of the bond list, i.e. the very
		// additions, in the same order, that the serial pass above makes into sig[i], so the
		// stresses do not depend on the thread count. The particles' bond lists (counting sort
		// of the list's incidences) depend only on the list: built once per bond generation.
		const long nb = lines.size();
		if ((long)start.size() != nBodies + 1) {
			start.assign(nBodies + 1, 0);
			inc.resize(2 * nb);
			for (const BondLine& b : lines) ++start[b.id1 + 1], ++start[b.id2 + 1];
			for (long i = 0; i < nBodies; ++i) start[i + 1] += start[i];
			std::vector<long> fill(start.begin(), start.end() - 1);
			for (long k = 0; k < nb; ++k) inc[fill[lines[k].id1]++] = k, inc[fill[lines[k].id2]++] = k;
		}
		dip.resize(nb);
		stamped.resize(nb);
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static)
#endif
		for (long k = 0; k < nb; ++k) stamped[k] = dipoleOf(lines[k], dip[k]);
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static)
#endif
		for (long i = 0; i < nBodies; ++i)
			for (long c = start[i]; c < start[i + 1]; ++c) sig[i] += 0.5 * invV[i] * dip[inc[c]];
		if (defer)
			for (long k = 0; k < nb; ++k)
				if (!stamped[k] && lines[k].rec >= 0) unstepped.push_back(lines[k].rec);
	}
	const bool trackEnergy = scene->trackEnergy;
	if (defer) {
		// fused: keep this step's stresses, orientations (and positions and cell, for
		// re-forming) for the law's next pass, which runs every stamped bond's slip step
		if (!pending) pending = boost::make_shared<aniso_bond::PendingSlip>();
		aniso_bond::PendingSlip& P = *pending;
		P.sig.swap(sig);
		P.oris.resize(nBodies);
		if (anyReforms) P.pos.resize(nBodies);
		else P.pos.clear();
		for (const auto& b : *scene->bodies)
			if (b) {
				P.oris[b->id] = b->state->ori;
				if (anyReforms) P.pos[b->id] = b->state->pos;
			}
		P.hSize       = scene->cell->hSize;
		P.periodic    = scene->isPeriodic;
		P.trackEnergy = trackEnergy;
		P.iter        = iter;
		law->pendingSlip = pending;
		++deferredCount;
		// the few the law did not step (none in the scenes measured): their slip step now
		long count = 0, reformed = 0;
		for (long k : unstepped) {
			SlipRecord& rec = records[k];
			if (crystal_bond::belowAnySchmidLimit(0.5 * (P.sig[rec.id1] + P.sig[rec.id2]), rec.pp->tauC)) {
				if (rec.pp->slipping) rec.pp->slipping = false;
				continue;
			}
			try {
				const aniso_bond::SlipOutcome o = aniso_bond::slipBond(
				        scene, *rec.I, *rec.pp, con[k], P.sig.data(), P.oris.data(), nullptr, P.hSize, P.periodic, iter, trackEnergy, reformIx);
				count += o.slipped;
				reformed += o.reformed;
			} catch (const std::exception& e) {
				throw std::runtime_error("AnisoBondSlip: bond #" + std::to_string(rec.id1) + "+#" + std::to_string(rec.id2) + ": " + e.what());
			}
		}
		slippingCount += count; // the law's count of the last step's slip (collectPending) and these
		reformedCount += reformed;
		mirrorsStale = true;
		return;
	}
	if (mirrorsStale) { // the law stepped the bonds since the records were read
		for (SlipRecord& rec : records) rec.tauC = rec.pp->tauC, rec.slipping = rec.pp->slipping;
		mirrorsStale = false;
	}
	// bonds that may slip: those whose local stress passes the frame-free screen (slip.hpp,
	// belowAnySchmidLimit); the others are elastic this step whatever their orientation
	slipList.clear();
	// creep (AnisoBondCreep, before this engine) moved every bond's d_p in this iteration: a bond
	// below the screen may have crept past its re-forming distance, so it joins the list (its
	// slip step is elastic, an exact no-op, then the re-forming check; LIGGGHTS checks every
	// slipping bond after its slip step). Only in iterations with a creep step.
	const bool crept = aniso_bond::lastCreepStepIter() == scene->iter;
	for (long k = 0; k < (long)records.size(); ++k) {
		SlipRecord& rec = records[k];
		if (crystal_bond::belowAnySchmidLimit(0.5 * (sig[rec.id1] + sig[rec.id2]), rec.tauC)) {
			if (rec.slipping) rec.pp->slipping = rec.slipping = false;
			if (!(crept && con[k].reformLimit > 0 && (rec.pp->plasticDisp - con[k].plasticDisp0).norm() > con[k].reformLimit)) continue;
		}
		slipList.push_back(k);
	}
	// the bodies' orientations in one array (one visit per body instead of two per slipping bond)
	if (!slipList.empty()) {
		oris.resize(nBodies);
		for (const auto& b : *scene->bodies)
			if (b) oris[b->id] = b->state->ori;
	}
	// 2. return mapping of each slipping bond in its reference frame, and 3. re-forming
	// (aniso_bond::slipBond, FusedSlip.hpp: the same function the fused law runs)
	long count = 0;
	// Bonds are independent here (each writes only its own phys and record; the stresses are read
	// only), so the loop runs in parallel and gives the same numbers for any thread count. An
	// error cannot leave the parallel region: the first is kept and raised after it.
	std::string    error;
	long           reformed = 0;
	const Matrix3r hSize    = scene->cell->hSize;
	const bool     periodic = scene->isPeriodic;
	reformedAt.assign(slipList.size(), 0); // written by bond k only
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : count, reformed)
#endif
	for (long k = 0; k < (long)slipList.size(); ++k) {
		SlipRecord& rec = records[slipList[k]];
		try {
			const aniso_bond::SlipOutcome o = aniso_bond::slipBond(
			        scene, *rec.I, *rec.pp, con[slipList[k]], sig.data(), oris.data(), nullptr, hSize, periodic, iter, trackEnergy, reformIx);
			rec.tauC     = rec.pp->tauC;
			rec.slipping = o.slipped;
			count += o.slipped;
			if (o.reformed) {
				++reformed;
				reformedAt[k] = 1;
			}
		} catch (const std::exception& e) {
#ifdef YADE_OPENMP
#pragma omp critical(aniso_slip_error)
#endif
			if (error.empty()) error = "bond #" + std::to_string(rec.id1) + "+#" + std::to_string(rec.id2) + ": " + e.what();
		}
	}
	if (!error.empty()) throw std::runtime_error("AnisoBondSlip: " + error);
	reformedCount += reformed;
	slippingCount = count;
	// 4. the particles that re-formed a bond update their neighbourhoods (serial; only in steps
	// with re-forming, so a scene without it pays nothing)
	if (reformed > 0 && neighbourDistance != 0) {
		std::vector<Body::id_t> ids;
		for (size_t k = 0; k < slipList.size(); ++k)
			if (reformedAt[k]) ids.push_back(records[slipList[k]].id1), ids.push_back(records[slipList[k]].id2);
		updateNeighbourhoods(ids);
	}
}

// the scene's bond law (the fused mode runs the slip steps in it; both modes share the slip table)
Law2_ScGeom6D_AnisoBondPhys_AnisoBond* AnisoBondSlip::fusedLaw() const
{
	for (const auto& e : scene->engines)
		if (const auto* l = dynamic_cast<const InteractionLoop*>(e.get()))
			for (const auto& f : l->lawDispatcher->functors)
				if (auto* law = dynamic_cast<Law2_ScGeom6D_AnisoBondPhys_AnisoBond*>(f.get())) return law;
	return nullptr;
}

// Fused: run the deferred slip steps now, as the law's next pass would (the same function on
// the same inputs), so that the slip state is that of the last step.
void AnisoBondSlip::flush()
{
	if (!pending || pending->iter < 0) return;
	if (builtGeneration != aniso_bond::bondGeneration()) gatherBonds();
	aniso_bond::PendingSlip& P  = *pending;
	const long               it = P.iter;
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(dynamic, 64)
#endif
	for (long k = 0; k < (long)records.size(); ++k) {
		SlipRecord& rec = records[k];
		if (table->dip[k].iter == it) aniso_bond::runPendingSlip(scene, *rec.I, *rec.pp, P, reformIx);
	}
	collectPending();
}

void AnisoBondSlip::preSave(AnisoBondSlip&) { flush(); }

void AnisoBondSlip::postLoad(AnisoBondSlip&) { crystal_bond::validateNeighbourDistance(neighbourDistance, "AnisoBondSlip"); }

// New neighbours (issue 8 item 3; the rule is crystal_bond/reform.hpp's, docs/theory.md "New
// neighbours"). ids: particles that re-formed a bond in this step. Serial, in a canonical order
// (particles by id, pairs by ids), so the result does not depend on the interaction
// container's order or on which particle of a pair is first.
void AnisoBondSlip::updateNeighbourhoods(std::vector<Body::id_t>& ids)
{
	std::sort(ids.begin(), ids.end());
	ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
	// the formation rule: our Ip2 (radiusFactor, the materials' parameters) and the detection factor
	shared_ptr<InteractionLoop>                             loop;
	Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys*      ip2    = nullptr;
	Real                                                    factor = neighbourDistance;
	for (const auto& e : scene->engines)
		if (auto l = boost::dynamic_pointer_cast<InteractionLoop>(e)) {
			for (const auto& f : l->physDispatcher->functors)
				if (auto* p = dynamic_cast<Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys*>(f.get())) ip2 = p, loop = l;
			if (loop == l && factor < 0)
				for (const auto& f : l->geomDispatcher->functors)
					if (auto* g = dynamic_cast<Ig2_Sphere_Sphere_ScGeom*>(f.get())) factor = g->interactionDetectionFactor;
		}
	if (!ip2) return;
	if (factor < 0) factor = 1.0;
	auto reforms = [](const Body& b) {
		const auto* m = dynamic_cast<const CubicCrystalMat*>(b.material.get());
		return m && m->reformDistance > 0 && dynamic_cast<const Sphere*>(b.shape.get());
	};
	auto radius = [](const Body& b) { return static_cast<const Sphere*>(b.shape.get())->radius; };
	std::vector<shared_ptr<Interaction>> toBond;
	for (Body::id_t i : ids) {
		const shared_ptr<Body>& bi = Body::byId(i, scene);
		if (!bi || !reforms(*bi)) continue;
		for (const auto& kv : bi->intrs) {
			const shared_ptr<Interaction>& I  = kv.second;
			const shared_ptr<Body>&        b1 = Body::byId(I->getId1(), scene);
			const shared_ptr<Body>&        b2 = Body::byId(I->getId2(), scene);
			if (!b1 || !b2 || !reforms(*b1) || !reforms(*b2)) continue;
			const bool within = crystal_bond::withinBondingDistance(bondBranch(scene, *I).norm(), radius(*b1), radius(*b2), factor);
			auto*      phys   = dynamic_cast<AnisoBondPhys*>(I->phys.get());
			if (I->isReal() && phys && phys->bonded) {
				if (!within && phys->plastic && static_cast<AnisoPlasticBondPhys*>(phys)->failureMode == 0) {
					static_cast<AnisoPlasticBondPhys*>(phys)->failureMode = -1; // the law releases it in the next step
					++releasedCount;
				}
			} else if (within && !(phys && phys->broken) && (!I->phys || phys))
				toBond.push_back(I);
		}
	}
	if (toBond.empty()) return;
	std::sort(toBond.begin(), toBond.end(), [](const shared_ptr<Interaction>& x, const shared_ptr<Interaction>& y) {
		return std::make_pair(x->getId1(), x->getId2()) < std::make_pair(y->getId1(), y->getId2());
	});
	toBond.erase(std::unique(toBond.begin(), toBond.end()), toBond.end());
	// the particles' slip before any of these bonds forms (inherited hardening)
	std::map<Body::id_t, std::pair<int, double>> slipOf;
	for (const auto& I : toBond)
		for (Body::id_t id : { I->getId1(), I->getId2() })
			if (!slipOf.count(id)) {
				std::pair<int, double> s{ 0, 0.0 };
				for (const auto& kv : Body::byId(id, scene)->intrs) {
					const auto* p = dynamic_cast<const AnisoBondPhys*>(kv.second->phys.get());
					if (kv.second->isReal() && p && p->bonded && p->plastic && static_cast<const AnisoPlasticBondPhys*>(p)->hardeningParams[0] > 0)
						++s.first, s.second += static_cast<const AnisoPlasticBondPhys*>(p)->slipGamma;
				}
				slipOf[id] = s;
			}
	const Matrix3r hSize = scene->isPeriodic ? scene->cell->hSize : Matrix3r::Identity();
	for (const auto& I : toBond) {
		const shared_ptr<Body>& b1 = Body::byId(I->getId1(), scene);
		const shared_ptr<Body>& b2 = Body::byId(I->getId2(), scene);
		// what the pair's contact applied in this step (zero for a pair with a gap) and stores
		Vector3r contactForce = Vector3r::Zero();
		double   contactEnergy = 0;
		if (I->isReal()) {
			const auto* c = static_cast<const AnisoBondPhys*>(I->phys.get());
			contactForce  = c->normalForce + c->shearForce;
			contactEnergy = crystal_bond::contactSpringEnergy(crystal_bond::ContactParams{ c->kn, c->ks, c->friction }, c->normalForce.norm(), c->contactShear);
		} else {
			// a pair with a gap has no geometry (the law dropped it): make it as the loop would
			bool swap = false;
			if (!I->functorCache.geom) I->functorCache.geom = loop->geomDispatcher->getFunctor2D(b1->shape, b2->shape, swap);
			if (!I->functorCache.geom || swap) continue;
			const Vector3r shift2 = scene->isPeriodic ? Vector3r(hSize * I->cellDist.cast<Real>()) : Vector3r::Zero();
			if (!I->functorCache.geom->go(b1->shape, b2->shape, *b1->state, *b2->state, shift2, /*force*/ true, I)) continue;
			I->iterMadeReal = scene->iter;
		}
		AnisoBondPhys* phys = ip2->bondPair(I);
		if (!phys || !phys->plastic) continue;
		auto*                                  pp = static_cast<AnisoPlasticBondPhys*>(phys);
		const auto                             sa = slipOf[I->getId1()], sb = slipOf[I->getId2()];
		const crystal_bond::NeighbourBondStart st = crystal_bond::neighbourBondStart(*pp, contactForce, contactEnergy);
		pp->plasticDisp = pp->plasticDisp0 = st.plasticDisp;
		if (pp->hardeningParams[0] > 0) {
			crystal_bond::Hardening h;
			h.law         = static_cast<crystal_bond::HardeningLaw>(pp->hardeningLaw);
			h.tau0        = pp->hardeningParams[0];
			h.h0          = pp->hardeningParams[1];
			h.tauSat      = pp->hardeningParams[2];
			pp->slipGamma = crystal_bond::inheritedSlip(sa.first, sa.second, sb.first, sb.second);
			pp->tauC      = h.tauC(pp->slipGamma);
		}
		if (scene->trackEnergy) {
			pp->energyMemory.force  = st.memoryForce;
			pp->energyMemory.moment = Vector3r::Zero();
			pp->energyMemory.step   = scene->iter;
			pp->slipSinceLaw        = st.slipIncrement;
			if (st.swapEnergy != 0) scene->energy->add(st.swapEnergy, "reformDissip", reformIx, false);
		}
		++newBondCount;
	}
}

void AnisoBondGuard::postLoad(AnisoBondGuard&)
{
	if (timeStepPolicy != "error" && timeStepPolicy != "warn" && timeStepPolicy != "off") {
		const std::string bad = timeStepPolicy;
		timeStepPolicy        = validPolicy; // keep the last valid choice, not a silent 'warn'
		throw std::invalid_argument("AnisoBondGuard.timeStepPolicy must be 'error', 'warn' or 'off' (got '" + bad + "')");
	}
	validPolicy = timeStepPolicy;
	if (estimate != "gershgorin" && estimate != "lanczos") {
		const std::string bad = estimate;
		estimate              = validEstimate;
		throw std::invalid_argument("AnisoBondGuard.estimate must be 'gershgorin' or 'lanczos' (got '" + bad + "')");
	}
	if (!(safetyFactor > 0 && safetyFactor < 1)) {
		const Real bad = safetyFactor;
		safetyFactor   = validSafety;
		std::ostringstream msg;
		msg << "AnisoBondGuard.safetyFactor must be in (0, 1) (got " << bad << ")";
		throw std::invalid_argument(msg.str());
	}
	if (estimate != validEstimate || safetyFactor != validSafety) checkedGeneration = -1; // recompute at the next step
	validEstimate = estimate;
	validSafety   = safetyFactor;
}

Real AnisoBondGuard::computeCriticalDt()
{
	const size_t        n = scene->bodies->size();
	std::vector<double> rows(2 * n, 0.0), ism(n, 0.0), isI(n, 0.0);
	std::vector<char>   bonded(n, 0);
	long                count = 0;
	for (const auto& I : *scene->interactions)
		if (formedBond(I)) {
			bonded[I->getId1()] = bonded[I->getId2()] = 1;
			++count;
		}
	const auto* held = aniso_bond::arrayBonds(scene); // lean bond path: bonds outside the container
	if (held)
		for (const auto& I : *held)
			if (formedBond(I)) {
				bonded[I->getId1()] = bonded[I->getId2()] = 1;
				++count;
			}
	for (const auto& b : *scene->bodies) {
		if (!b || !bonded[b->id]) continue;
		crystal_bond::inverseRootInertia(
		        b->isDynamic(), b->state->mass, b->state->inertia.minCoeff(), ism[b->id], isI[b->id], "body #" + std::to_string(b->id));
	}
	for (const auto& I : *scene->interactions) {
		const AnisoBondPhys* phys = formedBond(I);
		if (!phys) continue;
		const auto a = I->getId1(), b = I->getId2();
		crystal_bond::accumulateFrequencyBound(*phys, ism[a], isI[a], ism[b], isI[b], &rows[2 * a], &rows[2 * b]);
	}
	if (held)
		for (const auto& I : *held)
			if (const AnisoBondPhys* phys = formedBond(I)) {
				const auto a = I->getId1(), b = I->getId2();
				crystal_bond::accumulateFrequencyBound(*phys, ism[a], isI[a], ism[b], isI[b], &rows[2 * a], &rows[2 * b]);
			}
	for (const auto& e : scene->engines)
		if (auto* vol = dynamic_cast<AnisoBondVolumetric*>(e.get())) vol->addFrequencyBound(rows, ism);
	const double w2 = rows.empty() ? 0.0 : *std::max_element(rows.begin(), rows.end());
	// YADE's non-viscous local damping scales each acceleration component by 1 -+ damping; in
	// the fastest (period-2) mode it is always 1 + damping, so the damped leapfrog's limit is
	// 2/(omega_max sqrt(1 + damping)) (docs/theory.md, 'Damping'): both estimates include it
	damping          = integratorDamping();
	const Real slow  = crystal_bond::dampedStepFactor(damping);
	gershgorinDt     = slow * crystal_bond::criticalTimeStepFromBound(w2);
	criticalDt       = gershgorinDt;
	bondCount        = count;
	if (estimate == "lanczos") {
		lanczosEstimate(ism, isI);
		lanczosDt *= slow;
		// both are safe; the Gershgorin one is rigorous, so never report less than it
		criticalDt = std::max(gershgorinDt, safetyFactor * lanczosDt);
	} else {
		lanczosDt         = -1;
		lanczosIterations = 0;
		lanczosResidual   = 0;
	}
	return criticalDt;
}

// The bonded system at its current state as the core's FrequencySystem: every body's inverse
// square-root mass and inertia (0 for fixed or unbonded bodies; the smallest principal
// inertia, as the bound), each formed bond with its plastic state and the current pair
// state, in canonical order (so the estimate does not depend on the interaction container's
// history), and the volumetric sites; then crystal_bond::estimateCriticalTimeStep.
void AnisoBondGuard::lanczosEstimate(const std::vector<double>& ism, const std::vector<double>& isI)
{
	crystal_bond::FrequencySystem sys;
	sys.invSqrtMass.assign(6 * ism.size(), 0.0);
	for (size_t i = 0; i < ism.size(); ++i)
		for (int k = 0; k < 3; ++k) {
			sys.invSqrtMass[6 * i + k]     = ism[i];
			sys.invSqrtMass[6 * i + 3 + k] = isI[i];
		}
	const std::vector<FormedBondRef>& formed = sortedFormedBonds(scene); // shared with AnisoBondSlip / AnisoBondCreep
	sys.bonds.reserve(formed.size());
	for (const FormedBondRef& f : formed) {
		const Interaction* const   I    = f.I.get();
		const AnisoBondPhys* const phys = f.phys;
		crystal_bond::FrequencyBond fb;
		fb.stiffness = phys->stiffness;
		fb.armA      = phys->armA;
		fb.armB      = phys->armB;
		fb.normal0   = phys->normal0;
		fb.kBend     = phys->kBend;
		fb.kTwist    = phys->kTwist;
		fb.length0   = phys->length0;
		fb.area      = phys->area;
		if (phys->plastic) {
			const auto* pp = static_cast<const AnisoPlasticBondPhys*>(phys);
			fb.plasticDisp = pp->plasticDisp;
			fb.plasticRot  = pp->plasticRot;
		}
		fb.a      = I->getId1();
		fb.b      = I->getId2();
		fb.branch = bondBranch(scene, *I);
		fb.Da     = Body::byId(fb.a, scene)->state->ori * phys->invOriA0;
		fb.Db     = Body::byId(fb.b, scene)->state->ori * phys->invOriB0;
		sys.bonds.push_back(fb);
	}
	for (const auto& e : scene->engines)
		if (auto* vol = dynamic_cast<AnisoBondVolumetric*>(e.get())) vol->addFrequencySites(sys.sites);
	crystal_bond::LanczosOptions o;
	o.safetyFactor    = safetyFactor;
	const auto est    = crystal_bond::estimateCriticalTimeStep(sys, o);
	lanczosDt         = est.limitDt;
	lanczosIterations = est.iterations;
	lanczosResidual   = est.residual;
}

// The largest non-viscous damping of the active NewtonIntegrators (0 without one); a
// damping outside [0, 1) is refused: 1 - damping <= 0 turns accelerations around.
Real AnisoBondGuard::integratorDamping() const
{
	Real d = 0;
	for (const auto& e : scene->engines)
		if (const auto* n = dynamic_cast<const NewtonIntegrator*>(e.get())) {
			if (n->dead) continue;
			if (!(n->damping >= 0 && n->damping < 1)) {
				std::ostringstream msg;
				msg << "NewtonIntegrator.damping must be in [0, 1) for the critical time step (got " << n->damping << ")";
				throw std::invalid_argument(msg.str());
			}
			d = std::max(d, n->damping);
		}
	return d;
}

// Everything the bound depends on besides the bonds themselves (their generation is
// compared separately): volumetric engines with their parameters, and the bodies' masses,
// inertias and fixedness.
void AnisoBondGuard::boundInputs(std::vector<double>& in) const
{
	in.clear();
	for (const auto& e : scene->engines)
		if (const auto* vol = dynamic_cast<const AnisoBondVolumetric*>(e.get())) {
			in.push_back(static_cast<double>(reinterpret_cast<std::uintptr_t>(vol)));
			in.push_back(vol->lambdaV);
			in.push_back(vol->volumeFactor);
		}
	in.push_back(-1); // separator
	for (const auto& e : scene->engines) // the integrators' damping (it scales the step)
		if (const auto* n = dynamic_cast<const NewtonIntegrator*>(e.get())) in.push_back(n->dead ? -1.0 : static_cast<double>(n->damping));
	in.push_back(-1);
	for (const auto& b : *scene->bodies) {
		if (!b) continue;
		in.push_back(b->isDynamic() ? b->state->mass : 0.0);
		in.push_back(b->isDynamic() ? b->state->inertia.minCoeff() : 0.0);
	}
}

// The NaN check must see every force of the step, so the volumetric term has to come first.
void AnisoBondGuard::checkEngineOrder() const
{
	bool seenSelf = false;
	for (const auto& e : scene->engines) {
		if (e.get() == this) seenSelf = true;
		else if (seenSelf && dynamic_cast<const AnisoBondVolumetric*>(e.get()))
			throw std::runtime_error("AnisoBondGuard must come after AnisoBondVolumetric in O.engines (its NaN and time-step checks "
			                         "must see the volumetric forces and stiffness): put the guard right before NewtonIntegrator");
	}
}

void AnisoBondGuard::action()
{
	// Every error raised here leaves the forces of this step in YADE's per-thread buffers,
	// which the next ForceResetter does not clear; they would be added to the next step (a
	// refused step followed by a run at a smaller O.dt would apply this step's forces twice).
	// sync() sums and clears the buffers, so the next step starts from zero.
	auto fail = [this](const std::string& msg) {
		scene->forces.sync();
		throw std::runtime_error(msg);
	};
	const std::vector<std::string> errors = aniso_bond::takeErrors();
	if (!errors.empty()) fail(std::to_string(errors.size()) + " bond(s) could not be formed; first: " + errors.front());
	try {
		checkEngineOrder();
	} catch (const std::runtime_error& e) {
		fail(e.what());
	}
	const long gen = aniso_bond::bondGeneration();
	boundInputs(scratchInputs);
	if (gen != checkedGeneration || scratchInputs != checkedInputs) {
		try {
			computeCriticalDt();
		} catch (const std::invalid_argument& e) {
			fail(std::string("AnisoBondGuard: ") + e.what());
		}
		checkedGeneration = gen;
		checkedInputs.swap(scratchInputs);
		warnedDt = -1;
	}
	// checked on every step: a refused step stays refused until dt or the bound changes
	if (scene->dt > criticalDt && timeStepPolicy != "off") {
		std::ostringstream msg;
		msg << "time step O.dt=" << scene->dt << " s exceeds the critical time step " << criticalDt << " s of the " << bondCount
		    << " anisotropic bonds (ratio " << scene->dt / criticalDt << "); the explicit integration would be unstable";
		if (timeStepPolicy == "error") fail(msg.str());
		if (warnedDt != scene->dt) LOG_WARN(msg.str());
		warnedDt = scene->dt;
	}
	if (nanCheckPeriod > 0 && scene->iter % nanCheckPeriod == 0) {
		scene->forces.sync();
		for (const auto& b : *scene->bodies) {
			if (!b) continue;
			const Vector3r& f = scene->forces.getForce(b->id);
			const Vector3r& t = scene->forces.getTorque(b->id);
			if (!f.allFinite() || !t.allFinite() || !b->state->pos.allFinite()) {
				std::ostringstream msg;
				msg << "non-finite force, torque or position on body #" << b->id << " at step " << scene->iter << " (O.dt=" << scene->dt
				    << ", criticalDt=" << criticalDt << ")";
				fail(msg.str()); // (already synced above)
			}
		}
	}
}

} // namespace yade

