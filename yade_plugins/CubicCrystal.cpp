// YADE adapter of the anisotropic crystal bond (see CubicCrystal.hpp). No physics here:
// formation, forces, moments and the time-step bound all come from crystal_bond/.
#include "CubicCrystal.hpp"

#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

#include <atomic>
#include <iostream>
#include <mutex>

namespace yade {

YADE_PLUGIN((CubicCrystalMat)(AnisoBondPhys)(Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys)(Law2_ScGeom6D_AnisoBondPhys_AnisoBond)(AnisoBondVolumetric)(AnisoBondGuard));
CREATE_LOGGER(AnisoBondGuard);
CREATE_LOGGER(AnisoBondVolumetric);

namespace {
	// Errors met inside the OpenMP interaction loop cannot be thrown there (an exception
	// leaving a parallel region terminates the process); they are queued and raised by
	// AnisoBondGuard, or logged when no guard is in the scene.
	std::mutex               errorMutex;
	std::vector<std::string> pendingErrors;
	std::atomic<long>        bondGeneration{ 0 }; // incremented whenever bonds are formed

	void recordError(const std::string& msg)
	{
		std::lock_guard<std::mutex> lock(errorMutex);
		// Printed too, so that a scene without AnisoBondGuard does not fail silently.
		if (pendingErrors.size() < 5) std::cerr << "ERROR (anisotropic bond): " << msg << std::endl;
		if (pendingErrors.size() < 1000) pendingErrors.push_back(msg);
	}

	crystal_bond::BondMaterial toCore(const CubicCrystalMat& m)
	{
		crystal_bond::BondMaterial c;
		c.C              = { m.C11, m.C12, m.C44 };
		c.formulation    = crystal_bond::parseFormulation(m.formulation);
		c.aspectN        = m.aspectN;
		c.aspectS        = m.aspectS;
		c.bendingFactor  = m.bendingFactor;
		c.twistingFactor = m.twistingFactor;
		crystal_bond::validate(c, "CubicCrystalMat '" + m.label + "' (id " + std::to_string(m.id) + ")");
		return c;
	}
} // namespace

void CubicCrystalMat::postLoad(CubicCrystalMat&) { core = toCore(*this); }

void Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::go(
        const shared_ptr<Material>& m1, const shared_ptr<Material>& m2, const shared_ptr<Interaction>& I)
{
	if (bondNow) {
#pragma omp critical(aniso_bond_now)
		{
			if (bondNowIter < 0) bondNowIter = scene->iter;
			else if (bondNowIter != scene->iter) {
				bondNow     = false;
				bondNowIter = -1;
			}
		}
	}
	if (!I->phys) {
		auto phys = shared_ptr<AnisoBondPhys>(new AnisoBondPhys());
		I->phys   = phys;
		if (bondNow || bondOnNewContacts) formBond(m1, m2, I, phys.get());
		return;
	}
	if (bondNow) {
		auto* phys = static_cast<AnisoBondPhys*>(I->phys.get());
		if (!phys->bonded) formBond(m1, m2, I, phys);
	}
}

void Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::formBond(
        const shared_ptr<Material>& m1, const shared_ptr<Material>& m2, const shared_ptr<Interaction>& I, AnisoBondPhys* phys)
{
	const Body::id_t id1 = I->getId1(), id2 = I->getId2();
	try {
		const shared_ptr<Body>& b1 = Body::byId(id1, scene);
		const shared_ptr<Body>& b2 = Body::byId(id2, scene);
		const auto*             s1 = dynamic_cast<const Sphere*>(b1->shape.get());
		const auto*             s2 = dynamic_cast<const Sphere*>(b2->shape.get());
		if (!s1 || !s2) throw std::invalid_argument("anisotropic bonds join spheres only");
		Vector3r x2 = b2->state->pos;
		if (scene->isPeriodic) x2 += scene->cell->intrShiftPos(I->cellDist);
		crystal_bond::BondGeometryOptions opt;
		opt.radiusFactor = radiusFactor;
		const crystal_bond::BondState bs = crystal_bond::formBond(
		        toCore(static_cast<const CubicCrystalMat&>(*m1)),
		        toCore(static_cast<const CubicCrystalMat&>(*m2)),
		        b1->state->pos,
		        x2,
		        s1->radius,
		        s2->radius,
		        b1->state->ori,
		        b2->state->ori,
		        opt);
		phys->stiffness = bs.stiffness;
		phys->armA      = bs.armA;
		phys->armB      = bs.armB;
		phys->normal0   = bs.normal0;
		phys->kBend     = bs.kBend;
		phys->kTwist    = bs.kTwist;
		phys->length0   = bs.length0;
		phys->area      = bs.area;
		phys->invOriA0  = b1->state->ori.normalized().conjugate();
		phys->invOriB0  = b2->state->ori.normalized().conjugate();
		phys->kn        = bs.normal0.dot(bs.stiffness * bs.normal0);
		phys->ks        = 0.5 * (bs.stiffness.trace() - phys->kn);
		phys->normalForce = phys->shearForce = phys->moment = Vector3r::Zero();
		phys->bonded                                      = true;
		++bondGeneration;
	} catch (const std::exception& e) {
		recordError("bond #" + std::to_string(id1) + "+#" + std::to_string(id2) + ": " + e.what());
	}
}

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

void AnisoBondVolumetric::build()
{
	const size_t                                 n = scene->bodies->size();
	std::vector<std::vector<Neighbour>>          nb(n);
	std::vector<std::vector<crystal_bond::Vec3>> l0(n);
	for (const auto& I : *scene->interactions) {
		if (!I->isReal()) continue;
		const auto* phys = dynamic_cast<const AnisoBondPhys*>(I->phys.get());
		if (!phys || !phys->bonded) continue;
		const auto         a = I->getId1(), b = I->getId2();
		const Vector3r     l = phys->armA - phys->armB; // x_b - x_a at formation
		nb[a].push_back({ b, I->cellDist });
		l0[a].push_back(l);
		nb[b].push_back({ a, -I->cellDist });
		l0[b].push_back(-l);
	}
	sites.clear();
	for (const auto& body : *scene->bodies) {
		if (!body) continue;
		const auto* sph = dynamic_cast<const Sphere*>(body->shape.get());
		Site        s;
		s.id = body->id;
		if (!sph || !crystal_bond::prepareVolumetricSite(l0[body->id], s.g)) continue;
		s.coeff = lambdaV * volumeFactor * 4.0 / 3.0 * M_PI * std::pow(sph->radius, 3);
		s.nb    = std::move(nb[body->id]);
		sites.push_back(std::move(s));
	}
	siteCount       = sites.size();
	builtGeneration = bondGeneration.load();
}

void AnisoBondVolumetric::action()
{
	if (builtGeneration != bondGeneration.load()) build();
	const Matrix3r hSize = scene->isPeriodic ? scene->cell->hSize : Matrix3r::Identity();
	std::vector<Matrix3r> virial(sites.size());
	std::vector<Real>     en(sites.size());
	std::string           error;
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static)
#endif
	for (long k = 0; k < (long)sites.size(); ++k) {
		const Site&                     s  = sites[k];
		const Vector3r&                 xi = Body::byId(s.id, scene)->state->pos;
		std::vector<crystal_bond::Vec3> l(s.nb.size()), f;
		for (size_t j = 0; j < s.nb.size(); ++j) {
			Vector3r xj = Body::byId(s.nb[j].id, scene)->state->pos;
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
	if (!error.empty()) throw std::runtime_error("AnisoBondVolumetric: " + error);
	Matrix3r W = Matrix3r::Zero();
	Real     E = 0;
	for (size_t k = 0; k < sites.size(); ++k) {
		W += virial[k];
		E += en[k];
	}
	const Real V = scene->isPeriodic ? scene->cell->hSize.determinant() : 1.0;
	stress       = -0.5 * (W + W.transpose()) / V;
	energy       = E;
}

void AnisoBondVolumetric::addFrequencyBound(std::vector<double>& rows, const std::vector<double>& ism)
{
	if (builtGeneration != bondGeneration.load()) build();
	for (const Site& s : sites) {
		std::vector<double>  ismNb;
		std::vector<double*> rowNb;
		for (const auto& n : s.nb) {
			ismNb.push_back(ism[n.id]);
			rowNb.push_back(&rows[2 * n.id]);
		}
		crystal_bond::accumulateVolumetricFrequencyBound(s.g, s.coeff, ism[s.id], ismNb, rows[2 * s.id], rowNb);
	}
}

Real AnisoBondGuard::computeCriticalDt()
{
	const size_t        n = scene->bodies->size();
	std::vector<double> rows(2 * n, 0.0), ism(n, 0.0), isI(n, 0.0);
	for (const auto& b : *scene->bodies) {
		if (!b || !b->isDynamic()) continue;
		ism[b->id] = b->state->mass > 0 ? 1 / std::sqrt(b->state->mass) : 0;
		const Real I = b->state->inertia.minCoeff();
		isI[b->id]   = I > 0 ? 1 / std::sqrt(I) : 0;
	}
	long count = 0;
	for (const auto& I : *scene->interactions) {
		if (!I->isReal()) continue;
		const auto* phys = dynamic_cast<const AnisoBondPhys*>(I->phys.get());
		if (!phys || !phys->bonded) continue;
		const auto a = I->getId1(), b = I->getId2();
		crystal_bond::accumulateFrequencyBound(*phys, ism[a], isI[a], ism[b], isI[b], &rows[2 * a], &rows[2 * b]);
		++count;
	}
	for (const auto& e : scene->engines)
		if (auto* vol = dynamic_cast<AnisoBondVolumetric*>(e.get())) vol->addFrequencyBound(rows, ism);
	const double w2 = rows.empty() ? 0.0 : *std::max_element(rows.begin(), rows.end());
	criticalDt      = crystal_bond::criticalTimeStepFromBound(w2);
	bondCount       = count;
	return criticalDt;
}

void AnisoBondGuard::action()
{
	{
		std::lock_guard<std::mutex> lock(errorMutex);
		if (!pendingErrors.empty()) {
			std::string msg = std::to_string(pendingErrors.size()) + " bond(s) could not be formed; first: " + pendingErrors.front();
			pendingErrors.clear();
			throw std::runtime_error(msg);
		}
	}
	const long gen = bondGeneration.load();
	if (gen != checkedGeneration || scene->dt != checkedDt) {
		if (gen != checkedGeneration) computeCriticalDt();
		checkedGeneration = gen;
		checkedDt         = scene->dt;
		if (scene->dt > criticalDt && timeStepPolicy != "off") {
			std::ostringstream msg;
			msg << "time step O.dt=" << scene->dt << " s exceeds the critical time step " << criticalDt << " s of the " << bondCount
			    << " anisotropic bonds (ratio " << scene->dt / criticalDt << "); the explicit integration would be unstable";
			if (timeStepPolicy == "error") throw std::runtime_error(msg.str());
			LOG_WARN(msg.str());
		}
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
				throw std::runtime_error(msg.str());
			}
		}
	}
}

} // namespace yade
