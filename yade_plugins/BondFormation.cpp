// Bond formation: CubicCrystalMat validation and the Ip2 functor (YADE adapter; the
// physics is crystal_bond::formBond).
#include "BondRegistry.hpp"
#include "CubicCrystal.hpp"

#include <core/Omega.hpp>
#include <core/Scene.hpp>
#include <pkg/common/Sphere.hpp>

#include <atomic>
#include <iostream>
#include <mutex>

namespace yade {

YADE_PLUGIN((CubicCrystalMat)(AnisoBondPhys)(AnisoPlasticBondPhys)(Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys));

namespace aniso_bond {
	namespace {
		std::mutex               errorMutex;
		std::vector<std::string> pendingErrors;
		std::atomic<long>        generation{ 0 };
	}
	void recordError(const std::string& msg)
	{
		std::lock_guard<std::mutex> lock(errorMutex);
		if (pendingErrors.size() < 5) std::cerr << "ERROR (anisotropic bond): " << msg << std::endl;
		if (pendingErrors.size() < 1000) pendingErrors.push_back(msg);
	}
	std::vector<std::string> takeErrors()
	{
		std::lock_guard<std::mutex> lock(errorMutex);
		std::vector<std::string>    out;
		out.swap(pendingErrors);
		return out;
	}
	long bondGeneration() { return generation.load(); }
	void bumpBondGeneration() { ++generation; }
} // namespace aniso_bond

namespace {
	std::string who(const CubicCrystalMat& m) { return "CubicCrystalMat '" + m.label + "' (id " + std::to_string(m.id) + ")"; }

	crystal_bond::BondMaterial toCore(const CubicCrystalMat& m)
	{
		crystal_bond::BondMaterial c;
		c.C              = { m.C11, m.C12, m.C44 };
		c.formulation    = crystal_bond::parseFormulation(m.formulation);
		c.aspectN        = m.aspectN;
		c.aspectS        = m.aspectS;
		c.bendingFactor  = m.bendingFactor;
		c.twistingFactor = m.twistingFactor;
		c.grainBoundary  = crystal_bond::parseGrainBoundaryRule(m.grainBoundaryRule);
		if (!(m.grainBoundaryStrength > 0) || !std::isfinite(m.grainBoundaryStrength))
			throw std::invalid_argument(who(m) + ": grainBoundaryStrength must be finite and > 0 (got " + std::to_string(m.grainBoundaryStrength) + ")");
		crystal_bond::validate(c, who(m));
		if (!(m.density > 0) || !std::isfinite(m.density))
			throw std::invalid_argument(who(m) + ": density must be finite and > 0 (got " + std::to_string(m.density) + " kg/m^3)");
		return c;
	}

	// the slip parameters of a material (tau0 = 0: no slip), validated
	crystal_bond::Hardening toHardening(const CubicCrystalMat& m)
	{
		crystal_bond::Hardening h;
		if (!(m.tau0 >= 0) || !std::isfinite(m.tau0)) throw std::invalid_argument(who(m) + ": tau0 must be finite and >= 0 (0 = no slip)");
		h.law    = crystal_bond::parseHardeningLaw(m.hardening);
		h.tau0   = m.tau0;
		h.h0     = m.h0;
		h.tauSat = m.tauSat;
		if (m.tau0 > 0) crystal_bond::validate(h, who(m));
		if (!m.crystalConstants.allFinite() || (m.crystalConstants != Vector3r::Zero() && !(m.crystalConstants.minCoeff() > 0)))
			throw std::invalid_argument(who(m) + ": crystalConstants must be finite and > 0 (or all zero)");
		if (m.crystalConstants != Vector3r::Zero())
			crystal_bond::validate(crystal_bond::CubicConstants{ m.crystalConstants[0], m.crystalConstants[1], m.crystalConstants[2] }, who(m) + " crystalConstants");
		return h;
	}

	crystal_bond::FailureParams toFailure(const CubicCrystalMat& m)
	{
		crystal_bond::FailureParams p;
		p.tensileStrength  = m.tensileStrength;
		p.bendingStrength  = m.bendingStrength;
		p.twistingStrength = m.twistingStrength;
		p.rotationLimit    = m.rotationLimit;
		crystal_bond::validate(p, who(m));
		crystal_bond::validate(crystal_bond::ContactParams{ 0, 0, m.friction }, who(m) + " friction");
		crystal_bond::validateReformDistance(m.reformDistance, who(m));
		return p;
	}

	// contact stiffness of a pair: the axial and shear scale of a bond between them
	void setContactStiffness(AnisoBondPhys* phys, const CubicCrystalMat& m1, const CubicCrystalMat& m2, Real r1, Real r2, Real radiusFactor)
	{
		const Real Rc = radiusFactor * 2 * r1 * r2 / (r1 + r2), A = M_PI * Rc * Rc, L = r1 + r2;
		phys->kn       = A / L * 0.5 * (m1.C11 + m2.C11);
		phys->ks       = A / L * 0.5 * (m1.C44 + m2.C44);
		phys->friction = std::min(m1.friction, m2.friction);
	}
} // namespace

crystal_bond::BondMaterial aniso_bond::coreMaterial(const CubicCrystalMat& m) { return toCore(m); }

void aniso_bond::storeBond(AnisoBondPhys& phys, const crystal_bond::BondState& bs, const Quaternionr& ori1, const Quaternionr& ori2)
{
	phys.stiffness = bs.stiffness;
	phys.armA      = bs.armA;
	phys.armB      = bs.armB;
	phys.normal0   = bs.normal0;
	phys.kBend     = bs.kBend;
	phys.kTwist    = bs.kTwist;
	phys.length0   = bs.length0;
	phys.area      = bs.area;
	phys.invOriA0  = ori1.normalized().conjugate();
	phys.invOriB0  = ori2.normalized().conjugate();
	phys.kn        = bs.normal0.dot(bs.stiffness * bs.normal0); // axial and mean shear, for tools that expect them
	phys.ks        = 0.5 * (bs.stiffness.trace() - phys.kn);
}

void CubicCrystalMat::postLoad(CubicCrystalMat&)
{
	toCore(*this);
	toHardening(*this);
	toFailure(*this);
}

void Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::postLoad(Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys&)
{
	crystal_bond::BondGeometryOptions opt;
	opt.radiusFactor = radiusFactor;
	crystal_bond::validate(opt, "Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys");
}

bool Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::pyGetBondNow() const
{
	return bondNowIter >= 0 && bondNowIter >= Omega::instance().getScene()->iter;
}

void Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::pySetBondNow(bool v) { bondNowIter = v ? Omega::instance().getScene()->iter : -1; }

void Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::go(
        const shared_ptr<Material>& m1, const shared_ptr<Material>& m2, const shared_ptr<Interaction>& I)
{
	const bool bondNow = (bondNowIter == scene->iter); // read-only here: see pySetBondNow
	if (!I->phys) {
		// the plastic state only for pairs whose materials need it (elastic bonds stay small)
		auto needsPlastic = [](const CubicCrystalMat& m) {
			return m.tau0 > 0 || m.tensileStrength > 0 || m.bendingStrength > 0 || m.twistingStrength > 0 || m.reformDistance > 0;
		};
		const bool plastic = needsPlastic(static_cast<const CubicCrystalMat&>(*m1)) || needsPlastic(static_cast<const CubicCrystalMat&>(*m2));
		auto       phys    = plastic ? shared_ptr<AnisoBondPhys>(new AnisoPlasticBondPhys()) : shared_ptr<AnisoBondPhys>(new AnisoBondPhys());
		I->phys            = phys;
		const auto* s1 = dynamic_cast<const Sphere*>(Body::byId(I->getId1(), scene)->shape.get());
		const auto* s2 = dynamic_cast<const Sphere*>(Body::byId(I->getId2(), scene)->shape.get());
		if (s1 && s2)
			setContactStiffness(phys.get(), static_cast<const CubicCrystalMat&>(*m1), static_cast<const CubicCrystalMat&>(*m2), s1->radius, s2->radius, radiusFactor);
		if (bondNow || bondOnNewContacts) formBond(m1, m2, I, phys.get());
		return;
	}
	if (bondNow) {
		auto* phys = static_cast<AnisoBondPhys*>(I->phys.get());
		if (!phys->bonded && !phys->broken) formBond(m1, m2, I, phys); // never across a crack
	}
}

// --- new neighbours (issue 8 item 3) ---
AnisoBondPhys* Ip2_CubicCrystalMat_CubicCrystalMat_AnisoBondPhys::bondPair(const shared_ptr<Interaction>& I)
{
	const shared_ptr<Body>& b1 = Body::byId(I->getId1(), scene);
	const shared_ptr<Body>& b2 = Body::byId(I->getId2(), scene);
	if (!I->phys) go(b1->material, b2->material, I); // the pair's phys (contact stiffness), as the loop makes it
	auto* phys = dynamic_cast<AnisoBondPhys*>(I->phys.get());
	if (!phys) return nullptr;
	if (!phys->bonded && !phys->broken) formBond(b1->material, b2->material, I, phys);
	return phys->bonded ? phys : nullptr;
}
// --- end new neighbours ---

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
		aniso_bond::storeBond(*phys, bs, b1->state->ori, b2->state->ori);
		const auto& c1 = static_cast<const CubicCrystalMat&>(*m1);
		const auto& c2 = static_cast<const CubicCrystalMat&>(*m2);
		phys->friction    = std::min(c1.friction, c2.friction);
		phys->broken      = false;
		phys->normalForce = phys->shearForce = phys->moment = Vector3r::Zero();
		if (phys->plastic) {
			// failure, re-forming and slip parameters: mean of the two materials' (the same when one)
			auto*                             pp = static_cast<AnisoPlasticBondPhys*>(phys);
			const crystal_bond::FailureParams f1 = toFailure(c1), f2 = toFailure(c2);
			pp->strengths      = 0.5 * Vector3r(f1.tensileStrength + f2.tensileStrength, f1.bendingStrength + f2.bendingStrength,
                                                 f1.twistingStrength + f2.twistingStrength);
			pp->rotationLimit  = 0.5 * (f1.rotationLimit + f2.rotationLimit);
			pp->reformDistance = 0.5 * (c1.reformDistance + c2.reformDistance);
			pp->reformCount    = 0;
			pp->plasticRot     = Vector3r::Zero();
			pp->plasticRotAcc  = 0;
			pp->failureMode    = 0;
			const crystal_bond::Hardening h1 = toHardening(c1), h2 = toHardening(c2);
			pp->plasticDisp = pp->plasticDisp0 = Vector3r::Zero();
			pp->slipGamma                      = 0;
			pp->slipping                       = false;
			if (h1.tau0 > 0 && h2.tau0 > 0) {
				if (h1.law != h2.law) throw std::invalid_argument("the two materials of a slipping bond need the same hardening law");
				pp->hardeningLaw    = static_cast<int>(h1.law);
				pp->hardeningParams = 0.5 * Vector3r(h1.tau0 + h2.tau0, h1.h0 + h2.h0, h1.tauSat + h2.tauSat);
				pp->tauC            = pp->hardeningParams[0];
				auto crystal        = [](const CubicCrystalMat& m) {
                                        return m.crystalConstants != Vector3r::Zero() ? m.crystalConstants : Vector3r(m.C11, m.C12, m.C44);
				};
				pp->crystalConstants = 0.5 * (crystal(c1) + crystal(c2));
			} else {
				pp->tauC = 0;
			}
		}
		// grain boundary (issue 9): misorientation of the two grains, and their strength factor
		const double mis  = crystal_bond::cubicMisorientation(b1->state->ori, b2->state->ori);
		phys->misorientation = mis * 180.0 / M_PI;
		if (phys->plastic) {
			auto*        pp = static_cast<AnisoPlasticBondPhys*>(phys);
			const double gb = crystal_bond::grainBoundaryStrengthFactor(mis, c1.grainBoundaryStrength, c2.grainBoundaryStrength);
			pp->strengths *= gb;
			pp->hardeningParams[0] *= gb; // tau0
			pp->hardeningParams[2] *= gb; // tauSat
			pp->tauC = pp->hardeningParams[0];
		}
		phys->bonded                                      = true;
		aniso_bond::bumpBondGeneration();
	} catch (const std::exception& e) {
		aniso_bond::recordError("bond #" + std::to_string(id1) + "+#" + std::to_string(id2) + ": " + e.what());
	}
}

} // namespace yade
