// The creep clock (YADE adapter; the law is crystal_bond/creep.hpp, the clock's arithmetic
// crystal_bond/creep_clock.hpp). Gathers each bond's local stress (Love-Weber, as
// AnisoBondSlip) and elastic displacement, calls the core and scatters the inelastic
// displacement into the bond's plasticDisp.
#include "Creep.hpp"
#include "BondRegistry.hpp"

#include <crystal_bond/creep_record.hpp> // creepOnReform

#include <core/Scene.hpp>

#include <algorithm>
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

crystal_bond::CreepClock AnisoBondCreep::clock() const
{
	crystal_bond::CreepClock k;
	k.maxStrainIncrement = maxStrainIncrement;
	k.growth             = growth;
	k.dtMax              = dtMax;
	return k;
}

namespace {
	uint64_t bondKey(Body::id_t a, Body::id_t b) { return (uint64_t(uint32_t(a)) << 32) | uint32_t(b); }
	long     creepStepIter = -1;
}

long aniso_bond::lastCreepStepIter() { return creepStepIter; }

void AnisoBondCreep::postLoad(AnisoBondCreep&)
{
	crystal_bond::validate(law(), "AnisoBondCreep");
	// O.load: the bonds' creep states come back from the saved arrays (preSave); from then on
	// the map holds them and the arrays are emptied (so that a later attribute change, which
	// also calls postLoad, cannot bring back an old state)
	if (!savedIds.empty()) {
		const size_t nb = savedIds.size() / 2;
		const size_t ns = nb > 0 ? savedScalars.size() / nb : 2; // 3 scalars per bond (2 in files of before the re-forming count)
		if (savedIds.size() != 2 * nb || (ns != 2 && ns != 3) || savedScalars.size() != ns * nb || savedDisp.size() != 2 * nb)
			throw std::runtime_error("AnisoBondCreep: the saved creep state is inconsistent (" + std::to_string(savedIds.size()) + " ids, "
			                         + std::to_string(savedScalars.size()) + " scalars, " + std::to_string(savedDisp.size()) + " vectors)");
		states.clear();
		for (size_t k = 0; k < nb; ++k) {
			BondCreepState st;
			st.s                                                   = savedScalars[ns * k];
			st.Gamma                                               = savedScalars[ns * k + 1];
			st.reformSeen                                          = ns == 3 ? long(savedScalars[ns * k + 2]) : -1;
			st.creepDisp                                           = savedDisp[2 * k];
			st.viscousDisp                                         = savedDisp[2 * k + 1];
			states[bondKey(savedIds[2 * k], savedIds[2 * k + 1])] = st;
		}
		builtGeneration = -1; // the cached bond list points into the old map
		savedIds.clear();
		savedScalars.clear();
		savedDisp.clear();
	}
}

void AnisoBondCreep::preSave(AnisoBondCreep&)
{
	// the creep state of every bond, in the order of the bond ids (the file does not depend on
	// the hash map's layout)
	std::vector<uint64_t> keys;
	keys.reserve(states.size());
	for (const auto& kv : states) keys.push_back(kv.first);
	std::sort(keys.begin(), keys.end());
	savedIds.clear();
	savedScalars.clear();
	savedDisp.clear();
	for (uint64_t key : keys) {
		const BondCreepState& st = states.at(key);
		savedIds.push_back(int(int32_t(uint32_t(key >> 32))));
		savedIds.push_back(int(int32_t(uint32_t(key & 0xffffffffu))));
		savedScalars.push_back(st.s);
		savedScalars.push_back(st.Gamma);
		savedScalars.push_back(Real(st.reformSeen));
		savedDisp.push_back(st.creepDisp);
		savedDisp.push_back(st.viscousDisp);
	}
}

void AnisoBondCreep::postSave(AnisoBondCreep&)
{
	savedIds.clear();
	savedScalars.clear();
	savedDisp.clear();
}

void AnisoBondCreep::resetState()
{
	states.clear();
	builtGeneration = -1;
}

boost::python::list AnisoBondCreep::bondStates() const
{
	std::vector<uint64_t> keys;
	for (const auto& kv : states) keys.push_back(kv.first);
	std::sort(keys.begin(), keys.end());
	boost::python::list out;
	for (uint64_t key : keys) {
		const crystal_bond::CreepBondState& st = states.at(key);
		out.append(boost::python::make_tuple(int(int32_t(uint32_t(key >> 32))), int(int32_t(uint32_t(key & 0xffffffffu))), st.s, st.Gamma,
		                                     st.creepDisp, st.viscousDisp));
	}
	return out;
}

void AnisoBondCreep::gatherBonds()
{
	// in canonical order (sortedFormedBonds, CubicCrystal.hpp; as AnisoBondSlip): the particles'
	// stress sums and the mean strain do not depend on the interaction container's history, so
	// O.save / O.load continues bit for bit
	bonds.clear();
	for (const FormedBondRef& f : sortedFormedBonds(scene)) {
		const shared_ptr<Interaction>& I  = f.I;
		const AnisoBondPhys*           ph = f.phys;
		const auto                     a = I->getId1(), b = I->getId2();
		if (!ph->plastic)
			throw std::runtime_error("AnisoBondCreep: bond #" + std::to_string(a) + "+#" + std::to_string(b)
			                         + " is an elastic-only AnisoBondPhys; creep moves the bonds' plasticDisp, which only AnisoPlasticBondPhys "
			                           "has: give the CubicCrystalMat tau0 > 0 or a tensileStrength > 0");
		auto it = states.find(bondKey(a, b));
		if (it == states.end()) {
			BondCreepState s0st;
			s0st.s = s0;
			it     = states.emplace(bondKey(a, b), s0st).first;
		}
		// unordered_map keeps its elements in place when it grows: the pointer stays valid
		bonds.push_back({ I, static_cast<AnisoPlasticBondPhys*>(const_cast<AnisoBondPhys*>(ph)), &it->second });
	}
	builtGeneration = aniso_bond::bondGeneration();
}

void AnisoBondCreep::action()
{
	if (cycleSteps < 1) throw std::invalid_argument("AnisoBondCreep.cycleSteps must be >= 1 (got " + std::to_string(cycleSteps) + ")");
	if (lastCycleIter < 0) lastCycleIter = scene->iter; // the first creep step after the first cycleSteps steps
	if (pendingIter >= 0) bookPendingCreep();
	if (scene->iter - lastCycleIter < cycleSteps) return;
	cycle();
	lastCycleIter = scene->iter;
}

void AnisoBondCreep::advance(long n)
{
	for (long k = 0; k < n; ++k) {
		// forces at the current positions and plastic displacements (the scene does not move)
		if (builtGeneration != aniso_bond::bondGeneration()) gatherBonds();
		for (const BondRef& br : bonds) {
			crystal_bond::BondResponse r;
			bondResponse(scene, *br.I, *br.phys, r);
			br.phys->normalForce = r.normalForce;
			br.phys->shearForce  = r.shearForce;
		}
		cycle();
		// a static scene: no law step follows, so no second half to book (the law books no
		// stored energy in advance() either); the energy balance is for dynamic runs
		pending.clear();
		pendingIter = -1;
	}
}

void AnisoBondCreep::bookPendingCreep()
{
	// the law of this step has run with the new d_p: its force is f_n+1 (energyMemory). A bond that
	// broke in this step is booked dd . f_n / 2: the rest is in its breakage release, which
	// energy.hpp measures from the plastic state the law knew, the new one. A stale pending step
	// (the engine not called in the next step) falls back to first order, dd . f_n.
	// A bond re-formed since the creep step (AnisoBondSlip, after this engine) is booked dd . f_n:
	// its memory now holds the new bond's force, in the new bond's frame (creep_clock.hpp).
	using crystal_bond::CreepBooking;
	Real       D     = 0;
	const bool fresh = (scene->iter == pendingIter + 1);
	for (const PendingCreep& q : pending) {
		if (!q.phys) continue; // a bond whose step raised (the engine raised too)
		CreepBooking b = CreepBooking::Broke;
		if (!fresh) b = CreepBooking::Stale;
		else if (q.phys->reformCount != q.reformCount) b = CreepBooking::Reformed;
		else if (q.phys->bonded && q.phys->energyMemory.step == scene->iter) b = CreepBooking::Same;
		D += crystal_bond::creepDissipation(q.dd, q.fr, b == CreepBooking::Same ? q.phys->energyMemory.force : Vector3r::Zero(), b);
	}
	if (scene->trackEnergy) scene->energy->add(D, "creepDissip", creepIx, /*reset*/ false);
	pending.clear();
	pendingIter = -1;
}

void AnisoBondCreep::cycle()
{
	const crystal_bond::CreepLaw c = law();
	crystal_bond::validate(c, "AnisoBondCreep");
	const crystal_bond::CreepClock clk = clock();
	crystal_bond::validate(clk, "AnisoBondCreep");
	if (builtGeneration != aniso_bond::bondGeneration()) gatherBonds();
	const long N = bonds.size();
	// 0. bonds re-formed since this engine last saw them: creep and dashpot parts restart (the
	// re-forming turned d_p - d_p0 into the new bond's geometry; creep_record.hpp)
	for (long k = 0; k < N; ++k) {
		BondCreepState& st = *bonds[k].st;
		if (st.reformSeen >= 0 && st.reformSeen != bonds[k].phys->reformCount) crystal_bond::creepOnReform(st);
		st.reformSeen = bonds[k].phys->reformCount;
	}
	// 1. the current branches and the Love-Weber stress of every particle
	std::vector<Vector3r>   l(N); // current branch x_b - x_a (for the mean strain)
	std::vector<Matrix3r>   sig(c.slips() ? scene->bodies->size() : 0, Matrix3r::Zero());
	const std::vector<Real> invV = c.slips() ? inverseParticleVolumes(scene, volumeFactor) : std::vector<Real>();
	for (long k = 0; k < N; ++k) {
		l[k] = bondBranch(scene, *bonds[k].I);
		if (c.slips()) addBondDipole(sig, invV, *bonds[k].I, *bonds[k].phys, l[k]);
	}
	// 2. rates at the current state: the step bound
	static const Matrix3r Z3 = Matrix3r::Zero();
	static const Vector3r Z  = Vector3r::Zero();
	std::vector<Matrix3r> sr(c.slips() ? N : 0);
	std::vector<Matrix3r> Rm(N);
	std::vector<Vector3r> e(c.viscous() ? N : 0);
	Real                  rateMax = 0, viscMax = 0;
	std::string           error;
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static) reduction(max : rateMax, viscMax)
#endif
	for (long k = 0; k < N; ++k) {
		const BondRef& br = bonds[k];
		try {
			const State* s1 = Body::byId(br.I->getId1(), scene)->state.get();
			const State* s2 = Body::byId(br.I->getId2(), scene)->state.get();
			Rm[k]           = crystal_bond::midRotation(s1->ori * br.phys->invOriA0, s2->ori * br.phys->invOriB0).toRotationMatrix();
			if (c.slips()) {
				sr[k]             = Rm[k].transpose() * (0.5 * (sig[br.I->getId1()] + sig[br.I->getId2()])) * Rm[k];
				const Matrix3r Qa = br.phys->invOriA0.conjugate().toRotationMatrix(), Qb = br.phys->invOriB0.conjugate().toRotationMatrix();
				rateMax           = std::max(rateMax, crystal_bond::creepBondRate(*br.st, sr[k], Qa, Qb, c));
			}
			if (c.viscous()) {
				crystal_bond::BondResponse r;
				bondResponse(scene, *br.I, *br.phys, r);
				e[k]    = r.relDisp;
				viscMax = std::max(viscMax, crystal_bond::dashpotStrain(e[k], br.phys->length0));
			}
		} catch (const std::exception& ex) {
#ifdef YADE_OPENMP
#pragma omp critical(aniso_creep_error)
#endif
			if (error.empty()) error = ex.what();
		}
	}
	if (!error.empty()) throw std::runtime_error("AnisoBondCreep: " + error);
	Real dt;
	try {
		dt = crystal_bond::creepStepSize(clk, c, rateMax, viscMax, lastDt);
	} catch (const std::exception& ex) {
		throw std::runtime_error(std::string("AnisoBondCreep: ") + ex.what());
	}
	// 3. advance every bond (independent: each writes only its own phys and state)
	std::vector<Matrix3r> dl(N);
	// energy: the law ran in this step, so each bond's energyMemory holds its force f_n
	const bool track = scene->trackEnergy;
	if (pendingIter >= 0) bookPendingCreep(); // cycle() called twice in one step (scripts)
	if (track) {
		pending.assign(N, PendingCreep{});
		pendingIter = scene->iter;
	}
#ifdef YADE_OPENMP
#pragma omp parallel for schedule(static)
#endif
	for (long k = 0; k < N; ++k) {
		const BondRef& br = bonds[k];
		try {
			const Matrix3r Qa = br.phys->invOriA0.conjugate().toRotationMatrix(), Qb = br.phys->invOriB0.conjugate().toRotationMatrix();
			// the current branch in the reference frame: the plastic velocity gradient acts on the
			// current lattice vector, so the creep strain rate stays gamma_dot (a.s)(a.m) at finite
			// strain (the formation branch l0 would lag it by the factor l0/l: -4 % at 4 % strain)
			const Vector3r dd = crystal_bond::creepBondStep(*br.st, c, c.slips() ? sr[k] : Z3, Qa, Qb, Rm[k].transpose() * l[k], br.phys->stiffness,
			                                                br.phys->normal0, c.viscous() ? e[k] : Z, dt);
			br.phys->plasticDisp += dd;
			if (track) pending[k] = PendingCreep{ br.I, br.phys, dd, br.phys->energyMemory.force, br.phys->reformCount };
			dl[k] = crystal_bond::CreepMeanStrain::dyad(Rm[k] * dd, l[k]);
		} catch (const std::exception& ex) {
#ifdef YADE_OPENMP
#pragma omp critical(aniso_creep_error)
#endif
			if (error.empty()) error = "bond #" + std::to_string(br.I->getId1()) + "+#" + std::to_string(br.I->getId2()) + ": " + ex.what();
		}
	}
	if (!error.empty()) throw std::runtime_error("AnisoBondCreep: " + error);
	crystal_bond::CreepMeanStrain ms;
	Real                          Gsum = 0, Ssum = 0;
	for (long k = 0; k < N; ++k) { // serial sums: the same numbers for any thread count
		ms.add(dl[k], l[k]);
		Gsum += bonds[k].st->Gamma;
		Ssum += bonds[k].st->s;
	}
	strainIncrement = ms.strain();
	creepStepIter   = scene->iter;
	crystal_bond::CreepClockState cs{ creepTime, lastDt, cycles };
	cs.record(dt);
	creepTime = cs.creepTime;
	lastDt    = cs.lastDt;
	cycles    = cs.cycles;
	maxRate   = rateMax;
	bondCount = N;
	meanGamma = N ? Gsum / N : 0;
	meanS     = N ? Ssum / N : 0;
}

} // namespace yade
