// The creep clock (YADE adapter; the law is crystal_bond/creep.hpp). Gathers each bond's
// local stress (Love-Weber, as AnisoBondSlip) and elastic displacement, calls the core and
// scatters the inelastic displacement into the bond's plasticDisp.
#include "Creep.hpp"
#include "BondRegistry.hpp"

#include <core/Scene.hpp>

#include <sstream>

namespace yade {

YADE_PLUGIN((AnisoBondCreep));
CREATE_LOGGER(AnisoBondCreep);

crystal_bond::CreepLaw AnisoBondCreep::law() const
{
	crystal_bond::CreepLaw c;
	c.T         = T;
	c.Tref      = Tref;
	c.Q         = Q;
	c.gamma0Dot = gamma0Dot;
	c.m         = m;
	c.s0        = s0;
	c.h         = h;
	c.r0        = r0;
	c.p         = p;
	c.tauN      = tauN;
	c.tauS      = tauS;
	return c;
}

void AnisoBondCreep::postLoad(AnisoBondCreep&) { crystal_bond::validate(law(), "AnisoBondCreep"); }

void AnisoBondCreep::resetState() { states.clear(); }

void AnisoBondCreep::action()
{
	if (cycleSteps < 1) throw std::invalid_argument("AnisoBondCreep.cycleSteps must be >= 1 (got " + std::to_string(cycleSteps) + ")");
	if (lastCycleIter < 0) lastCycleIter = scene->iter; // the first creep step after the first cycleSteps steps
	if (scene->iter - lastCycleIter < cycleSteps) return;
	cycle();
	lastCycleIter = scene->iter;
}

void AnisoBondCreep::advance(long n)
{
	for (long k = 0; k < n; ++k) {
		// forces at the current positions and plastic displacements (the scene does not move)
		for (const auto& I : *scene->interactions) {
			const AnisoBondPhys* ph = formedBond(I);
			if (!ph || !ph->plastic) continue;
			auto*                      pp = static_cast<AnisoPlasticBondPhys*>(const_cast<AnisoBondPhys*>(ph));
			crystal_bond::BondResponse r;
			bondResponse(scene, *I, *pp, r);
			pp->normalForce = r.normalForce;
			pp->shearForce  = r.shearForce;
		}
		cycle();
	}
}

void AnisoBondCreep::cycle()
{
	const crystal_bond::CreepLaw c = law();
	crystal_bond::validate(c, "AnisoBondCreep");
	if (!(maxStrainIncrement > 0) || !(growth >= 1) || !(dtMax > 0))
		throw std::invalid_argument("AnisoBondCreep: maxStrainIncrement and dtMax must be > 0 and growth >= 1");
	// 1. the bonds, their creep state, and the Love-Weber stress of every particle
	struct Item {
		Interaction*                   I;
		AnisoPlasticBondPhys*          phys;
		crystal_bond::CreepBondState*  st;
		Vector3r                       l; // current branch x_b - x_a (for the mean strain)
	};
	std::vector<Item>     items;
	const size_t          n = scene->bodies->size();
	std::vector<Matrix3r> sig(c.slips() ? n : 0, Matrix3r::Zero());
	const std::vector<Real> invV = c.slips() ? inverseParticleVolumes(scene, volumeFactor) : std::vector<Real>();
	for (const auto& I : *scene->interactions) {
		const AnisoBondPhys* ph = formedBond(I);
		if (!ph) continue;
		const auto a = I->getId1(), b = I->getId2();
		if (!ph->plastic)
			throw std::runtime_error("AnisoBondCreep: bond #" + std::to_string(a) + "+#" + std::to_string(b)
			                         + " is an elastic-only AnisoBondPhys; creep moves the bonds' plasticDisp, which only AnisoPlasticBondPhys "
			                           "has: give the CubicCrystalMat tau0 > 0 or a tensileStrength > 0");
		const Vector3r l = bondBranch(scene, *I);
		if (c.slips()) addBondDipole(sig, invV, *I, *ph, l);
		const uint64_t key = (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
		auto           it  = states.find(key);
		if (it == states.end()) {
			crystal_bond::CreepBondState s0st;
			s0st.s = c.s0;
			it     = states.emplace(key, s0st).first;
		}
		items.push_back({ I.get(), static_cast<AnisoPlasticBondPhys*>(const_cast<AnisoBondPhys*>(ph)), &it->second, l });
	}
	// 2. rates at the current state: the step bound
	const long             N = items.size();
	std::vector<Matrix3r>  sr(c.slips() ? N : 0);
	std::vector<Matrix3r>  Rm(N);
	std::vector<Vector3r>  e(c.viscous() ? N : 0);
	Real                   rateMax = 0, viscMax = 0;
	std::string            error;
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static) reduction(max : rateMax, viscMax)
#endif
	for (long k = 0; k < N; ++k) {
		const Item& it = items[k];
		try {
			const State* s1 = Body::byId(it.I->getId1(), scene)->state.get();
			const State* s2 = Body::byId(it.I->getId2(), scene)->state.get();
			Rm[k]           = crystal_bond::midRotation(s1->ori * it.phys->invOriA0, s2->ori * it.phys->invOriB0).toRotationMatrix();
			if (c.slips()) {
				sr[k]          = Rm[k].transpose() * (0.5 * (sig[it.I->getId1()] + sig[it.I->getId2()])) * Rm[k];
				const Matrix3r Qa = it.phys->invOriA0.conjugate().toRotationMatrix(), Qb = it.phys->invOriB0.conjugate().toRotationMatrix();
				rateMax = std::max(rateMax, crystal_bond::creepBondRate(*it.st, sr[k], Qa, Qb, c));
			}
			if (c.viscous()) {
				crystal_bond::BondResponse r;
				bondResponse(scene, *it.I, *it.phys, r);
				e[k]    = r.relDisp;
				viscMax = std::max(viscMax, e[k].norm() / it.phys->length0);
			}
		} catch (const std::exception& ex) {
#ifdef YADE_OPENMP
#pragma omp critical(aniso_creep_error)
#endif
			if (error.empty()) error = ex.what();
		}
	}
	if (!error.empty()) throw std::runtime_error("AnisoBondCreep: " + error);
	Real dt = dtMax;
	if (rateMax > 0) dt = std::min(dt, maxStrainIncrement / rateMax);
	if (viscMax > 0) dt = std::min(dt, maxStrainIncrement / viscMax * crystal_bond::maxwellShortestTime(c));
	if (lastDt > 0) dt = std::min(dt, growth * lastDt);
	if (!std::isfinite(dt) || !(dt > 0))
		throw std::runtime_error("AnisoBondCreep: creep time step is not finite and > 0 (" + std::to_string(dt) + " s; rate " + std::to_string(rateMax) + " 1/s)");
	// 3. advance every bond (independent: each writes only its own phys and state)
	Matrix3r DL = Matrix3r::Zero(), LL = Matrix3r::Zero();
	Real     Gsum = 0, Ssum = 0;
	std::vector<Matrix3r> dl(N);
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static)
#endif
	for (long k = 0; k < N; ++k) {
		const Item& it = items[k];
		try {
			Vector3r dd = Vector3r::Zero();
			if (c.slips()) {
				const Matrix3r Qa = it.phys->invOriA0.conjugate().toRotationMatrix(), Qb = it.phys->invOriB0.conjugate().toRotationMatrix();
				// the current branch in the reference frame: the plastic velocity gradient acts on the
				// current lattice vector, so the creep strain rate stays gamma_dot (a.s)(a.m) at finite
				// strain (the formation branch l0 would lag it by the factor l0/l: -4 % at 4 % strain)
				dd += crystal_bond::creepBondSlip(*it.st, sr[k], Qa, Qb, c, Rm[k].transpose() * it.l, dt);
			}
			if (c.viscous()) {
				const Vector3r dv = crystal_bond::maxwellIncrement(it.phys->stiffness, it.phys->normal0, e[k], c, dt);
				it.st->viscousDisp += dv;
				dd += dv;
			}
			if (!dd.allFinite()) throw std::runtime_error("non-finite creep displacement");
			it.phys->plasticDisp += dd;
			dl[k] = (Rm[k] * dd) * it.l.transpose();
		} catch (const std::exception& ex) {
#ifdef YADE_OPENMP
#pragma omp critical(aniso_creep_error)
#endif
			if (error.empty()) error = "bond #" + std::to_string(it.I->getId1()) + "+#" + std::to_string(it.I->getId2()) + ": " + ex.what();
		}
	}
	if (!error.empty()) throw std::runtime_error("AnisoBondCreep: " + error);
	for (long k = 0; k < N; ++k) { // serial sums: the same numbers for any thread count
		DL += dl[k];
		LL += items[k].l * items[k].l.transpose();
		Gsum += items[k].st->Gamma;
		Ssum += items[k].st->s;
	}
	const Matrix3r E = N > 0 && std::abs(LL.determinant()) > 0 ? Matrix3r(DL * LL.inverse()) : Matrix3r::Zero();
	strainIncrement  = 0.5 * (E + E.transpose());
	lastDt           = dt;
	maxRate          = rateMax;
	creepTime += dt;
	++cycles;
	bondCount = N;
	meanGamma = N ? Gsum / N : 0;
	meanS     = N ? Ssum / N : 0;
}

} // namespace yade
