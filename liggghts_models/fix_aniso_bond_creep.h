/* fix aniso_bond/creep -- the creep clock (issue 10) for the aniso_bond cohesion model.
   Header-only; part of crystal-dem, not of LIGGGHTS.

   Why: creep at 600 C runs for hundreds of hours, the dynamic time step of the bonded spheres
   is nanoseconds. The clock decouples them as YADE's AnisoBondCreep does (docs/theory.md "The
   creep clock"): every cycleSteps dynamic steps (the inertial dynamics only re-equilibrate the
   assembly under its loads) it advances the time-dependent law of every creeping bond
   (crystal_bond/creep.hpp: thermally activated slip with hardening and recovery, Maxwell
   dashpots) by one creep step dt_creep at the bonds' current stresses, dt_creep adaptive (no
   bond's inelastic strain grows by more than maxStrainIncrement in one step, at most growth
   times the last step, at most dtMax). The creep time is the clock's, not LIGGGHTS' time.

   Syntax (after pair_style gran ... cohesion aniso_bond; the law per atom type is in fix
   crystal/material: T Tref Q gamma0Dot m s0 h r0 p tauN tauS, defined before the pair style):
     fix ID all aniso_bond/creep [cycleSteps N] [maxStrainIncrement e] [growth g] [dtMax s]
                                 [volumeFactor v]
       cycleSteps          dynamic steps between two creep steps (100); creep steps happen at
                           the end of the time steps that are multiples of N
       maxStrainIncrement  4e-5; growth 2; dtMax 1e6 s (YADE's defaults and names)
       volumeFactor        V_i = v 4/3 pi r_i^3 in the particles' Love-Weber stress (1)
     f_ID: the creep time [s]; f_ID[1..8]: creep time [s], last dt_creep [s], creep steps done,
     largest creep-slip rate of a bond at the last step [1/s], mean accumulated creep slip,
     mean slip resistance [Pa], creeping (intact) bonds at the last step (each counted once),
     creepDissip [J]: the work the creep steps dissipated (cumulative, only with compute
     aniso_bond/energy; 0 without it)
   Restart: the creep time, the last step and the count are written to restart files (repeat
   the fix line with the same ID after read_restart); the bonds' creep state is in their
   contact history (Creep block of crystal_bond/state.hpp).

   How (all arithmetic in crystal_bond/creep_record.hpp and creep_clock.hpp, YADE's
   AnisoBondCreep::cycle):
   1. every intact creeping bond in the pair's neighbour list is evaluated at the current
      positions (crystal_bond::evaluate, with its d_p: the forces the pair computed in this
      step) and its dipole -sym(f (x) l) / (2 V) goes to its local atoms, summed per atom in
      the order of the partners' tags (the same numbers under any processor layout);
   2. ghosts get the stresses (forward communication);
   3. each bond's creep-slip rate and dashpot strain at its local stress R^T (s_a + s_b)/2 R;
      maxima over all processors; dt_creep (crystal_bond::creepStepSize);
   4. each bond: crystal_bond::creepBondStep (slip and dashpot into d_p, state into the
      Creep block). With newton off a bond across two processors (or across the periodic
      boundary of one) has a history copy per side; each is advanced with identical inputs.
   Failure together with creep (strengths in fix crystal/material): only intact bonds (history
   flag 1) creep and enter the Love-Weber stresses, as YADE's AnisoBondCreep walks only the
   formed bonds. A bond breaks in the pair's force pass (crystal_bond::failureStep), which both
   history copies of a newton-off pair run with identical inputs, so both copies (and every
   processor) drop it at the same step; a bond that broke in the step of a creep step is not
   stepped (the pair runs before end_of_step). The broken bond's creep state stays frozen in
   its history.
   Energy (compute aniso_bond/energy defined): a creep step moves d_p between the force of step
   n (old d_p) and that of step n+1 (new d_p); as any plastic increment (crystal_bond/energy.hpp)
   it dissipates dd . (f_n + f_n+1)/2 (reference-frame forces), booked at post_force of step
   n+1, when the new d_p has taken effect in the forces (so the books at step n, with the old
   d_p in the stored energy, hold none of it). A bond that broke in step n+1 is booked
   dd . f_n / 2 only: the rest is in its breakage release, which energy.hpp measures from the
   plastic state the pair knew, the new one. (Should both atoms of a bond leave this processor
   at the neighbour rebuild of step n+1, it is booked the same way: first order for that bond.)
   creepDissip is f_ID[8]; the balance is then
   external work = stored + kinetic + c_E dissipation + f_ID[8].
   Re-forming together with creep (reformDistance > 0, which needs tau0 > 0): the pair checks
   d_p - d_p0 after its slip step, which runs at the start of step n+1 after this fix's creep
   step at the end of step n, so the check sees both (YADE: AnisoBondCreep before AnisoBondSlip,
   which then also checks the bonds below its Schmid screen in a step with a creep step). The
   re-formed bond inherits s and Gamma of the creep law, its creepDisp and viscousDisp restart
   at zero (crystal_bond::creepOnReform, creep_record.hpp; docs/theory.md "Creep with
   re-forming"). A creep increment whose bond re-forms before its second half is booked is
   booked dd . f_n (crystal_bond::creepDissipation, Reformed: first order).
   Refused: no aniso_bond pair style, no type with creep parameters, fix crystal/material after
   the pair style, creeping types with different laws (one law per scene, as YADE's), a bond
   between a creeping and a non-creeping type, bad clock parameters. */

#ifdef FIX_CLASS

FixStyle(aniso_bond/creep,FixAnisoBondCreep)

#else

#ifndef LMP_FIX_ANISO_BOND_CREEP_H
#define LMP_FIX_ANISO_BOND_CREEP_H

#include <crystal_bond/creep_record.hpp>
#include <crystal_bond/energy.hpp>
#include <crystal_bond/history.hpp>
#include <crystal_bond/state.hpp>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "fix_crystal_material.h"
#include "force.h"
#include "lmptype.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_gran.h"
#include "update.h"

#include <mpi.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixAnisoBondCreep : public Fix {
public:
	FixAnisoBondCreep(class LAMMPS* lmp, int narg, char** arg) : Fix(lmp, narg, arg)
	{
		for (int k = 3; k < narg; k += 2) {
			if (k + 1 >= narg) error->all(FLERR, ("fix aniso_bond/creep: keyword '" + std::string(arg[k]) + "' needs a value").c_str());
			const std::string key = arg[k];
			const double      v   = number(arg[k + 1], key.c_str());
			if (key == "cycleSteps") {
				if (v != std::floor(v) || !(v >= 1) || v > 1e9) error->all(FLERR, "fix aniso_bond/creep: cycleSteps must be a whole number >= 1");
				cycleSteps_ = static_cast<int>(v);
			} else if (key == "maxStrainIncrement") clock_.maxStrainIncrement = v;
			else if (key == "growth") clock_.growth = v;
			else if (key == "dtMax") clock_.dtMax = v;
			else if (key == "volumeFactor") volumeFactor_ = v;
			else error->all(FLERR, ("fix aniso_bond/creep: unknown keyword '" + key + "' (cycleSteps maxStrainIncrement growth dtMax volumeFactor)").c_str());
		}
		try {
			crystal_bond::validate(clock_, "fix aniso_bond/creep");
		} catch (const std::invalid_argument& e) {
			error->all(FLERR, e.what());
		}
		if (!(volumeFactor_ > 0)) error->all(FLERR, "fix aniso_bond/creep: volumeFactor must be finite and > 0");
		nevery         = cycleSteps_;
		restart_global = 1;
		scalar_flag    = 1;
		vector_flag    = 1;
		size_vector    = 8;
		global_freq    = 1;
		extscalar      = 0;
		extvector      = 0;
		comm_forward   = 6;
	}

	int setmask() { return FixConst::END_OF_STEP | FixConst::POST_FORCE; }

	// the aniso_bond model attaches at every init (connectToProperties) with the offsets of its
	// history: the adapter's slots at histOffset (flag, step, then the Force and Slip blocks of
	// the state table), the Creep block at histOffset + creepAt, the Failure block at
	// histOffset + failAt (-1: the scene stores none; then no bond re-forms)
	void attach(int histOffset, int creepAt, int failAt = -1)
	{
		histOffset_ = histOffset;
		creepAt_    = creepAt;
		failAt_     = failAt;
		attached_   = true;
	}

	void init()
	{
		if (!attached_ || !dynamic_cast<PairGran*>(force->pair))
			error->all(FLERR, "fix aniso_bond/creep needs pair_style gran ... cohesion aniso_bond with creep parameters in fix crystal/material "
			                  "(T Tref Q gamma0Dot m s0 h r0 p tauN tauS), defined before the pair style");
		mat_ = static_cast<FixCrystalMaterial*>(modify->find_fix_style("crystal/material", 0));
		if (!mat_ || !mat_->anyCreep()) error->all(FLERR, "fix aniso_bond/creep: no atom type of fix crystal/material has creep parameters");
		// one creep law for the scene (as YADE's AnisoBondCreep): the clock's step bound uses it
		law_ = nullptr;
		for (int t = 1; t <= mat_->ntypes(); ++t) {
			if (!mat_->creeps(t)) continue;
			if (!law_) law_ = &mat_->creepLaw(t);
			else if (!sameLaw(*law_, mat_->creepLaw(t)))
				error->all(FLERR, "fix aniso_bond/creep: the atom types of fix crystal/material have different creep laws; the clock takes one "
				                  "law for the scene (as YADE's AnisoBondCreep): give every creeping type the same T Tref Q gamma0Dot m s0 h r0 p tauN tauS");
		}
		if (modify->find_fix_style("aniso_bond/creep", 1)) error->all(FLERR, "define only one fix aniso_bond/creep");
		// creep dissipation only when the energy compute exists (a scene without it pays nothing)
		tallyEnergy_ = modify->find_compute_style_strict("aniso_bond/energy", 0) != nullptr;
		pendingStep_ = -1;
		pending_.clear();
	}

	void end_of_step() { cycle(); }

	// the last creep step's dissipation dd . (f_n + f_n+1) / 2, with the forces the pair has just
	// computed at step n+1 (the new d_p); bonds that broke in this pass are not intact any more
	// and are booked dd . f_n / 2, the rest being in their breakage release (collective)
	void post_force(int)
	{
		if (!tallyEnergy_ || pendingStep_ < 0 || update->ntimestep != pendingStep_ + 1) return;
		using namespace crystal_bond;
		namespace cbh = crystal_bond::history;
		const int* tag  = atom->tag;
		double**   x    = atom->x;
		double     mine = 0, all = 0;
		const auto less = [](const Pending& p, const Pending& q) { return p.ta != q.ta ? p.ta < q.ta : p.tb < q.tb; };
		forEachIntactBond([&](double* h, int a, int b) {
			// the bonds whose lower-tag atom was owned here at the creep step, whichever copy
			// of them is here now (a may have moved to another processor since); each once
			const Pending key{ tag[a], tag[b], Vec3::Zero(), Vec3::Zero(), 0, false };
			const auto    it = std::lower_bound(pending_.begin(), pending_.end(), key, less);
			if (it == pending_.end() || it->ta != key.ta || it->tb != key.tb || it->booked) return;
			it->booked = true;
			if (reformCountOf(h) != it->reformCount) { // re-formed by the pair since the creep step
				mine += creepDissipation(it->dd, it->fr, Vec3::Zero(), CreepBooking::Reformed);
				return;
			}
			BondRecord& r = scratch_;
			cbh::unpackGroup<cbh::Force>(h + 2, r);
			cbh::unpackGroup<cbh::Slip>(h + 2, r);
			BondResponse out;
			evaluate(r, vec(x[a]), vec(x[b]), r.rotA, r.rotB, out);
			mine += creepDissipation(it->dd, it->fr, referenceForce(out), CreepBooking::Same);
		});
		for (const Pending& q : pending_)
			if (!q.booked) mine += creepDissipation(q.dd, q.fr, Vec3::Zero(), CreepBooking::Broke); // broke in this step
		MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_SUM, world);
		creepDissip_ += all;
		pendingStep_ = -1;
		pending_.clear();
	}

	double compute_scalar() { return state_.creepTime; }

	double compute_vector(int k)
	{
		const double v[8] = { state_.creepTime, state_.lastDt, static_cast<double>(state_.cycles), maxRate_, meanGamma_, meanS_, static_cast<double>(bondCount_),
			                  creepDissip_ };
		return k >= 0 && k < 8 ? v[k] : 0.0;
	}

	void write_restart(FILE* fp)
	{
		double list[3] = { state_.creepTime, state_.lastDt, static_cast<double>(state_.cycles) };
		if (comm->me == 0) {
			int size = static_cast<int>(sizeof(list));
			fwrite(&size, sizeof(int), 1, fp);
			fwrite(list, sizeof(double), 3, fp);
		}
	}

	void restart(char* buf)
	{
		const double* list = reinterpret_cast<const double*>(buf);
		state_.creepTime   = list[0];
		state_.lastDt      = list[1];
		state_.cycles      = static_cast<long>(list[2]);
	}

	int pack_comm(int n, int* list, double* buf, int, int*)
	{
		for (int k = 0; k < n; ++k)
			for (int c = 0; c < 6; ++c) buf[6 * k + c] = sigma_[6 * static_cast<size_t>(list[k]) + c];
		return 6;
	}

	void unpack_comm(int n, int first, double* buf)
	{
		for (int k = 0; k < n; ++k)
			for (int c = 0; c < 6; ++c) sigma_[6 * static_cast<size_t>(first + k) + c] = buf[6 * k + c];
	}

	double memory_usage() { return 0; }

	// one creep step now (collective)
	void cycle()
	{
		using namespace crystal_bond;
		namespace cbh = crystal_bond::history;
		const int  nlocal = atom->nlocal, nall = nlocal + atom->nghost;
		const int* tag  = atom->tag;
		const int* type = atom->type;
		double**   x    = atom->x;
		bonds_.clear();
		contrib_.clear();
		// 1. the creeping bonds, their response now, the Love-Weber stresses of the local atoms
		forEachIntactBond([&](double* h, int a, int b) {
			if (!mat_->creeps(type[a]) && !mat_->creeps(type[b])) return;
			if (!mat_->creeps(type[a]) || !mat_->creeps(type[b]))
				fail(tag[a], tag[b], "one of the two atom types of this bond has creep parameters, the other not (fix crystal/material)");
			CreepBond bd;
			bd.h = h, bd.a = a, bd.b = b;
			BondRecord& r = bd.r;
			cbh::unpackGroup<cbh::Force>(h + 2, r);
			cbh::unpackGroup<cbh::Slip>(h + 2, r);
			cbh::unpackGroupAt<cbh::Creep>(h + creepAt_, r);
			if (r.layout != kLayoutVersion) fail(tag[a], tag[b], "contact history of another layout version (crystal_bond/state.hpp)");
			BondResponse out;
			evaluate(r, vec(x[a]), vec(x[b]), r.rotA, r.rotB, out);
			bd.e = out.relDisp;
			bd.l = vec(x[b]) - vec(x[a]);
			bd.R = midRotation(r.rotA, r.rotB).toRotationMatrix();
			bd.fr = referenceForce(out); // f_n of energy.hpp (reference frame)
			const Mat3 D = bondDipole(out.force, bd.l);
			for (const int k : { a, b }) {
				if (k >= nlocal) continue;
				const double w = 0.5 / (volumeFactor_ * 4.0 / 3.0 * M_PI * std::pow(atom->radius[k], 3));
				contrib_.push_back({ k, tag[k == a ? b : a], { w * D(0, 0), w * D(1, 1), w * D(2, 2), w * D(1, 2), w * D(0, 2), w * D(0, 1) } });
			}
			bonds_.push_back(bd);
		});
		std::sort(contrib_.begin(), contrib_.end(), [](const Contribution& p, const Contribution& q) {
			return p.atom != q.atom ? p.atom < q.atom : p.partner < q.partner;
		});
		sigma_.assign(6 * static_cast<size_t>(nall), 0.0);
		for (const Contribution& c : contrib_)
			for (int k = 0; k < 6; ++k) sigma_[6 * static_cast<size_t>(c.atom) + k] += c.s[k];
		// 2. the partners' stresses on ghosts (collective)
		comm->forward_comm_fix(this);
		// 3. rates at the current state: the step bound over all processors
		const CreepLaw& c = *law_;
		double mine[2] = { 0, 0 }, all[2] = { 0, 0 }; // largest creep-slip rate, largest dashpot strain
		for (CreepBond& bd : bonds_) {
			bd.sl = localCreepStress(0.5 * (stressOf(bd.a) + stressOf(bd.b)), bd.R);
			const CreepBondRates q = creepBondRates(bd.r, bd.sl, bd.e, c);
			mine[0]                = std::max(mine[0], q.slipRate);
			mine[1]                = std::max(mine[1], q.viscous);
		}
		MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_MAX, world);
		double dt = 0;
		try {
			dt = creepStepSize(clock_, c, all[0], all[1], state_.lastDt);
		} catch (const std::exception& e) {
			error->all(FLERR, (std::string("fix aniso_bond/creep: ") + e.what()).c_str());
		}
		// 4. advance every bond (each history copy: identical inputs on every processor)
		double sums[3] = { 0, 0, 0 }, sumsAll[3] = { 0, 0, 0 }; // bonds counted once, Gamma, s
		if (tallyEnergy_) pending_.clear();
		for (CreepBond& bd : bonds_) {
			Vec3 dd = Vec3::Zero();
			try {
				dd = creepBondStep(bd.r, bd.sl, bd.R, bd.l, bd.e, c, dt);
			} catch (const std::exception& e) {
				fail(tag[bd.a], tag[bd.b], e.what());
			}
			if (tallyEnergy_ && bd.a < nlocal) pending_.push_back({ tag[bd.a], tag[bd.b], dd, bd.fr, reformCountOf(bd.h), false }); // booked at the next post_force
			cbh::detail::put(bd.r.plasticDisp, bd.h + 2 + cbh::offset::plasticDisp);
			cbh::packGroupAt<cbh::Creep>(bd.r, bd.h + creepAt_);
			if (bd.a < nlocal) { // the owner of the lower-tag atom counts the bond
				sums[0] += 1;
				sums[1] += bd.r.creepGamma;
				sums[2] += bd.r.creepS;
			}
		}
		MPI_Allreduce(sums, sumsAll, 3, MPI_DOUBLE, MPI_SUM, world);
		if (tallyEnergy_) {
			std::sort(pending_.begin(), pending_.end(), [](const Pending& p, const Pending& q) {
				return p.ta != q.ta ? p.ta < q.ta : p.tb < q.tb;
			});
			pendingStep_ = update->ntimestep;
		}
		state_.record(dt);
		maxRate_   = all[0];
		bondCount_ = static_cast<bigint>(sumsAll[0]);
		meanGamma_ = sumsAll[0] > 0 ? sumsAll[1] / sumsAll[0] : 0;
		meanS_     = sumsAll[0] > 0 ? sumsAll[2] / sumsAll[0] : 0;
	}

private:
	struct CreepBond {
		double*                       h;
		int                           a, b; // local indices (b may be a ghost image), a = lower tag
		crystal_bond::BondRecord      r;
		crystal_bond::Vec3            e, l; // elastic displacement (reference frame), current branch
		crystal_bond::Mat3            R, sl; // mid-rotation, local stress
		crystal_bond::Vec3            fr;    // reference-frame force now (energy.hpp's f_n)
	};
	struct Pending { // a creep increment whose dissipation waits for the force of the next step
		int                ta, tb; // tags, ta < tb
		crystal_bond::Vec3 dd, fr;  // the increment of d_p, the reference-frame force before it
		double             reformCount; // the bond's re-forming count at the creep step
		bool               booked;
	};
	bool                      tallyEnergy_ = false; // compute aniso_bond/energy exists
	double                    creepDissip_ = 0;     // cumulative [J], all processors
	bigint                    pendingStep_ = -1;    // step of the creep step whose second half is pending
	std::vector<Pending>      pending_;             // sorted by tags; bonds owned here
	crystal_bond::BondRecord  scratch_;
	struct Contribution {
		int    atom, partner; // local index, partner's tag
		double s[6];          // xx yy zz yz xz xy
	};
	crystal_bond::CreepClock  clock_;
	crystal_bond::CreepClockState state_;   // creep time, last step, steps done (restart)
	int                       cycleSteps_ = 100;
	const crystal_bond::CreepLaw* law_ = nullptr; // the scene's creep law
	double                    volumeFactor_ = 1.0;
	int                       histOffset_ = 0, creepAt_ = 0, failAt_ = -1;
	bool                      attached_ = false;
	FixCrystalMaterial*       mat_      = nullptr;
	double                    maxRate_ = 0, meanGamma_ = 0, meanS_ = 0;
	bigint                    bondCount_ = 0;
	std::vector<CreepBond>         bonds_;
	std::vector<Contribution> contrib_;
	std::vector<double>       sigma_; // 6 per owned + ghost atom

	static crystal_bond::Vec3 vec(const double* v) { return crystal_bond::Vec3(v[0], v[1], v[2]); }

	// The intact bonds of the pair's neighbour list (history flag 1, kBonded of
	// cohesion_model_aniso_bond.h) as this processor sees them: f(h, a, b), h the bond's history
	// at histOffset, a the lower-tag atom (local indices; either may be a ghost image). With
	// newton off a bond across two processors (or across the periodic boundary of one) is
	// visited once per history copy. The one walk of both passes of this fix (the creep step and
	// the booking of its dissipation).
	template <class F>
	void forEachIntactBond(F&& f)
	{
		PairGran*  pg   = static_cast<PairGran*>(force->pair);
		NeighList* list = pg->list;
		NeighList* hl   = pg->listgranhistory;
		if (!list || !hl) return;
		const int* tag  = atom->tag;
		const int  dnum = pg->dnum();
		for (int ii = 0; ii < list->inum; ++ii) {
			const int i    = list->ilist[ii];
			double*   hall = hl->firstdouble[i];
			if (!hall) continue;
			for (int jj = 0; jj < list->numneigh[i]; ++jj) {
				double* h = hall + static_cast<size_t>(jj) * dnum + histOffset_;
				if (h[0] != 1.0) continue;
				const int  j    = list->firstneigh[i][jj] & NEIGHMASK;
				const bool iIsA = tag[i] < tag[j];
				f(h, iIsA ? i : j, iIsA ? j : i);
			}
		}
	}

	// how many times the bond of history h (at histOffset) was re-formed (0 without a Failure block)
	double reformCountOf(const double* h) const
	{
		namespace cbh = crystal_bond::history;
		return failAt_ < 0 ? 0.0 : h[failAt_ + cbh::offset::reformCount - cbh::groupBegin(cbh::Failure)];
	}

	crystal_bond::Mat3 stressOf(int k) const
	{
		const double*      s = &sigma_[6 * static_cast<size_t>(k)];
		crystal_bond::Mat3 m;
		m << s[0], s[5], s[4], s[5], s[1], s[3], s[4], s[3], s[2];
		return m;
	}

	static bool sameLaw(const crystal_bond::CreepLaw& p, const crystal_bond::CreepLaw& q)
	{
		return p.T == q.T && p.Tref == q.Tref && p.Q == q.Q && p.gamma0Dot == q.gamma0Dot && p.m == q.m && p.s0 == q.s0 && p.h == q.h && p.r0 == q.r0
		       && p.p == q.p && p.tauN == q.tauN && p.tauS == q.tauS;
	}

	void fail(int ta, int tb, const char* what)
	{
		char msg[800];
		snprintf(msg, sizeof(msg), "fix aniso_bond/creep, bond %d-%d: %s", ta, tb, what);
		error->one(FLERR, msg);
	}

	double number(const char* s, const char* what)
	{
		char*        end = nullptr;
		const double v   = strtod(s, &end);
		if (end == s || *end != '\0' || !std::isfinite(v))
			error->all(FLERR, (std::string("fix aniso_bond/creep: value of ") + what + " is not a finite number: '" + s + "'").c_str());
		return v;
	}
};

} // namespace LAMMPS_NS

#endif // LMP_FIX_ANISO_BOND_CREEP_H
#endif
