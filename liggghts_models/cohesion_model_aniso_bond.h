/* cohesion model aniso_bond -- anisotropic crystal bonds for LIGGGHTS 3.8 (crystal-dem).

   A thin adapter over crystal_bond/ (engine-neutral core): bonds are formed with
   crystal_bond::formBond and evaluated with crystal_bond::evaluate; this file only moves
   data between LIGGGHTS and the core. No bond physics lives here.

   Use (granular pair style, normal/tangential models off so the bond is the only force):
     fix ori all property/atom crystalOrientation vector yes yes no 1 0 0 0   (w x y z)
     fix mat all crystal/material type 1 C11 221e9 C12 145e9 C44 102e9 formulation imposed
     pair_style gran model off tangential off cohesion aniso_bond &
                bond_step 0 bond_distance_factor 1.001 contact_distance_factor 1.2 radius_factor 1
     pair_coeff * *
     comm_modify vel yes        (required by pair gran anyway: ghost omega is used)

   Settings (pair_style line, after the model names; any order):
     bond_step N               bonds form at the force evaluation(s) of time step N (default 0)
     bond_distance_factor f    between particles with centre distance r <= f (ri + rj) (1.001)
     contact_distance_factor c neighbour cutoff factor (registered with the neighbour list):
                               a bond is only seen, and its history only kept across neighbour
                               rebuilds, while r < c (ri + rj). A bond that reaches 0.99 c (ri+rj)
                               stops the run with an error instead of being lost silently (1.2)
     radius_factor k           bond radius = k * harmonic mean of the radii (1)
     check_timestep yes|no     refuse to run with a time step above the critical one of the
                               bonded system (crystal_bond's Gershgorin bound over all bonds,
                               recomputed in the setup pass of every run -- so after read_restart
                               and after 'set' changed masses or radii -- and whenever bonds
                               form; printed then) (yes)

   Refused with a clear error (issue 7): a bonded atom with a mass or radius that is not finite
   and > 0 (checked where the bound is computed), a periodic box shorter than twice the
   neighbour cutoff in a periodic direction (a pair could be bonded twice, through its image;
   checked at bound passes and neighbour rebuilds), a bond_step that is not a whole number
   >= 0, fewer bonds at a bound pass than at the previous one (a bonded pair left the
   neighbour list, e.g. after 'set diameter'). A run that ends at or after bond_step with no
   bond in the whole system (none formed, none read from a restart file) ends with a WARNING
   (printed by fix crystal/material's post_run).

     volume_factor v           slip: V_i = v 4/3 pi r_i^3 in the particles' Love-Weber stress (1)
     neighbour_distance f      new neighbours (issue 8 item 3; YADE's AnisoBondSlip.neighbourDistance):
                               a particle that re-forms a bond releases its bonds beyond the
                               bonding distance and bonds its unbonded pairs within it; 0 off,
                               < 0 bond_distance_factor, > 0 a factor on ri + rj (0; block at the end)

   Per bond, the contact history holds (all symmetric, newton flag 0): the pair flag (0
   unbonded, 1 bonded, 2 broken with faces touching since, 3 broken and opened), the step of
   the last rotation update, and the blocks of the bond state table of crystal_bond/state.hpp
   this scene needs: Force (31 doubles: layout version, BondState, D_a, D_b), Slip (19: d_p,
   slip parameters, grain orientations, Gamma) when a type has tau0 > 0, Failure (17:
   strengths, psi_p, mode, contact spring, re-forming) when a type has a strength or a
   re-forming distance; offsets and names generated from the table.
   Creep (issue 10; a fix crystal/material type with creep parameters): the Slip block (d_p,
   grains) and, last, the Creep block (8: creep and dashpot displacements, slip resistance,
   accumulated creep slip), advanced by fix aniso_bond/creep (fix_aniso_bond_creep.h).
   Failure (docs/liggghts.md "Failure"): crystal_bond::failureStep after the bond's elastic
   response, crystal_bond::contactStep for broken and unbonded touching pairs, re-forming
   (crystal_bond::reform) after the slip step at YADE's geometry. Without strengths none of it
   is stored or run.
   Slip (a fix crystal/material type with tau0 > 0; docs/liggghts.md "Slip"): each local atom
   collects its Love-Weber stress from its bonds' forces during the pass of step n (into the
   fix property/atom aniso_bond_stress, restart yes), ghosts get it at the start of step n+1,
   and each bond runs crystal_bond::slipStep from it before its rotations advance, then
   evaluates its force with the new d_p: YADE's AnisoBondSlip sequence. Without slip nothing of
   this is done. Particle a is always the atom with the
   lower tag, so both processors that see a bond across their boundary compute the same
   numbers. D <- exp(omega dt) D once per time step, with the mid-step omega of
   velocity-Verlet (the one that moved the positions); setup/compute-only passes
   (shearupdate = 0) do not advance D. */

#ifdef COHESION_MODEL
COHESION_MODEL(COHESION_ANISO_BOND,aniso_bond,20)
#else

#ifndef COHESION_MODEL_ANISO_BOND_H_
#define COHESION_MODEL_ANISO_BOND_H_

#include <crystal_bond/bond.hpp>
#include <crystal_bond/contact.hpp>
#include <crystal_bond/energy.hpp>
#include <crystal_bond/failure.hpp>
#include <crystal_bond/history.hpp>
#include <crystal_bond/reform.hpp>
#include <crystal_bond/state.hpp>

#include "atom.h"
#include "cohesion_model_base.h"
#include "comm.h"
#include "compute_aniso_bond_energy.h"
#include "contact_models.h"
#include "domain.h"
#include "error.h"
#include "fix_aniso_bond_creep.h"
#include "fix_aniso_bond_volumetric.h"
#include "fix_crystal_material.h"
#include "fix_property_atom.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "force.h"
#include "pair_gran.h"
#include "update.h"

#include <mpi.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

namespace LIGGGHTS {
namespace ContactModels {

template <>
class CohesionModel<COHESION_ANISO_BOND> : public CohesionModelBase {
	// history slots (relative to histOffset_): the adapter's two, then the core's state table
	// (crystal_bond/state.hpp), whose names are generated from the table
	// (all of it when some material slips; else only its leading Force block, history::
	// kForceDoubles: 33 values per bond instead of 52)
	// (all of it when some material slips; else only its leading Force block, history::
	// kForceDoubles: 33 values per bond instead of 52), then the Failure block when some
	// material has a strength or re-forms (+17 values)
	enum { kFlag = 0, kStep = 1, kCore = 2, kSize = 2 + crystal_bond::history::kDoubles,
	       kElasticSize = 2 + crystal_bond::history::kForceDoubles };
	// kFlag values: what the pair is. Bonds form only from kUnbonded (never across a crack)
	static constexpr double kUnbonded = 0, kBonded = 1,
	                        kBroken = 2,      // broke; faces touching since: contact with the bond's stiffness
	                        kBrokenOpen = 3;  // broke and opened since: contact with the materials' stiffness

public:
	CohesionModel(LAMMPS* lmp, IContactHistorySetup* hsetup, class ContactModelBase* cmb)
	    : CohesionModelBase(lmp, hsetup, cmb)
	{
		// slip layout when fix crystal/material (defined before the pair style) has tau0 > 0;
		// failure layout when it has a strength or a re-forming distance
		FixCrystalMaterial* mat = static_cast<FixCrystalMaterial*>(modify->find_fix_style("crystal/material", 0));
		slipLayout_    = mat && mat->anySlip() && !cmb->is_wall();
		failureLayout_ = mat && mat->anyFailure() && !cmb->is_wall();
		// creep (issue 10): the Slip block holds d_p (creep moves it) and the grains'
		// orientations; the Creep block (registered below) the law's state
		creepLayout_ = mat && mat->anyCreep() && !cmb->is_wall();
		if (creepLayout_) slipLayout_ = true;
		// stored groups: Force, [Slip], [Failure]; the names are the table's
		std::vector<std::string> names = { "abond_flag", "abond_step" };
		namespace cbh = crystal_bond::history;
		for (const cbh::Group gr : { cbh::Force, cbh::Slip, cbh::Failure }) {
			if ((gr == cbh::Slip && !slipLayout_) || (gr == cbh::Failure && !failureLayout_)) continue;
			if (gr == cbh::Failure) failAt_ = static_cast<int>(names.size());
			for (int k = cbh::groupBegin(gr); k < cbh::groupBegin(gr) + cbh::groupSize(gr); ++k) names.push_back("abond_" + cbh::valueName(k));
		}
		if (creepLayout_) { // the Creep block last (fix aniso_bond/creep reads it at creepAt_)
			creepAt_ = static_cast<int>(names.size());
			for (int k = cbh::groupBegin(cbh::Creep); k < cbh::groupBegin(cbh::Creep) + cbh::groupSize(cbh::Creep); ++k)
				names.push_back("abond_" + cbh::valueName(k));
		}
		// energy (compute aniso_bond/energy defined before the pair style): the plastic bonds'
		// memory of their last force and moment (energy.hpp), after the other blocks
		energyMemory_ = (slipLayout_ || failureLayout_) && !cmb->is_wall() && modify->find_compute_style_strict("aniso_bond/energy", 0);
		if (energyMemory_) {
			energyAt_ = static_cast<int>(names.size());
			for (const char* e : { "abond_e_force0", "abond_e_force1", "abond_e_force2", "abond_e_moment0", "abond_e_moment1", "abond_e_moment2", "abond_e_step" })
				names.push_back(e);
		}
		const int n = static_cast<int>(names.size());
		for (int k = 0; k < n; ++k) {
			const int off = hsetup->add_history_value(names[k].c_str(), "0"); // symmetric: a/b are chosen by tag
			if (k == 0) histOffset_ = off;
			else if (off != histOffset_ + k) error->all(FLERR, "cohesion model aniso_bond: contact history offsets are not contiguous");
		}
		isWall_ = cmb->is_wall();
		if (isWall_) error->warning(FLERR, "cohesion model aniso_bond does not bond particles to walls (no force from walls)");
	}

	void registerSettings(Settings& settings)
	{
		settings.registerDoubleSetting("bond_step", bondStep_, 0.0);
		settings.registerDoubleSetting("bond_distance_factor", bondDistance_, 1.001);
		settings.registerDoubleSetting("contact_distance_factor", contactDistance_, 1.2);
		settings.registerDoubleSetting("radius_factor", radiusFactor_, 1.0);
		settings.registerYesNo("check_timestep", checkTimestep_, true);
		settings.registerDoubleSetting("volume_factor", volumeFactor_, 1.0);
		settings.registerDoubleSetting("neighbour_distance", neighbourDistance_, 0.0); // new neighbours (block at the end)
		settings.registerYesNo("slip_fused", slipFusedOpt_, true);          // the fused slip step (slipFused below; default yes)
		settings.registerYesNo("slip_warm_start", slipWarmStart_, false);   // its warm start on the bond's last active set
	}

	// Slip (a fix crystal/material type with tau0 > 0, defined before the pair style): the
	// per-atom Love-Weber stress of the last time step lives in a fix property/atom (6 values,
	// xx yy zz yz xz xy), so it migrates with its atom, is forward-communicated to ghosts and
	// is written to restart files (a restarted run continues bit for bit). Without slip no
	// such fix exists and nothing is accumulated or communicated.
	// LIGGGHTS keeps the per-atom contact history in pages of neighbor->pgsize doubles and
	// needs room for oneatom contacts of dnum values each (else MyPage::get returns NULL:
	// fix contacthistory crashes, or stops with "Contact history overflow"). With the bond's
	// state (2 + history::kDoubles values) the default page (100000) is too small for the
	// default oneatom (2000): enlarge it. At the pair_style line (before read_restart data
	// are unpacked into pages, in the pair's init) from the values registered so far plus a
	// margin for fixes that add history at init; at init again with the exact count.
	// old_pgsize too: Neighbor::init re-creates all lists whenever pgsize differs from
	// old_pgsize (which only neigh_modify sets), and a re-created list has lost the contact
	// history of the previous run. Lists that exist now were requested by another pair style,
	// whose requests differ, so they are re-created once anyway.
	void ensureHistoryPages(bool exact)
	{
		PairGran* pg = dynamic_cast<PairGran*>(force->pair);
		if (!pg) return;
		const bigint need = static_cast<bigint>(neighbor->oneatom) * (exact ? std::max(1, pg->dnum()) : pg->dnum_pair() + 16);
		if (need <= neighbor->pgsize) return;
		if (need > 2000000000) error->all(FLERR, "cohesion model aniso_bond: neigh_modify one is too large for the contact history pages; reduce it");
		neighbor->pgsize = neighbor->old_pgsize = static_cast<int>(need);
	}

	void postSettings(IContactHistorySetup* hsetup, ContactModelBase*)
	{
		if (isWall_) return;
		fusedPostSettings(hsetup); // the fused slip step's per-bond cache (before the pages are sized)
		ensureHistoryPages(false);
		FixCrystalMaterial* mat = static_cast<FixCrystalMaterial*>(modify->find_fix_style("crystal/material", 0));
		failureActive_ = failureLayout_;
		lean_          = !slipLayout_ && !failureLayout_;
		fusedLean_     = slipFused_ && !failureLayout_;
		slipActive_ = mat && mat->anySlip();
		neighboursPostSettings(); // new neighbours (block at the end)
		if (!slipActive_) return;
		fixStress_ = static_cast<FixPropertyAtom*>(modify->find_fix_property("anisoBondStress", "property/atom", "vector", 6, 0, "aniso_bond", false));
		if (!fixStress_) {
			const char* fixarg[15] = { "aniso_bond_stress", "all", "property/atom", "anisoBondStress", "vector", "yes", "yes", "no",
			                           "0", "0", "0", "0", "0", "0" };
			fixStress_ = modify->add_fix_property_atom(14, const_cast<char**>(fixarg), "aniso_bond");
		}
	}

	void connectToProperties(PropertyRegistry&)
	{
		if (isWall_) return;
		const char* caller = "cohesion model aniso_bond";
		if (!atom->tag_enable) error->all(FLERR, "cohesion model aniso_bond needs atom IDs (atom_modify id yes)");
		if (!atom->omega_flag || !atom->radius_flag) error->all(FLERR, "cohesion model aniso_bond needs atom_style sphere (radius, omega, torque)");
		if (!(radiusFactor_ > 0) || !std::isfinite(radiusFactor_)) error->all(FLERR, "cohesion model aniso_bond: radius_factor must be finite and > 0");
		if (!(bondDistance_ > 0) || !std::isfinite(bondDistance_)) error->all(FLERR, "cohesion model aniso_bond: bond_distance_factor must be finite and > 0");
		if (!(bondStep_ >= 0) || !std::isfinite(bondStep_) || bondStep_ != std::floor(bondStep_))
			error->all(FLERR, "cohesion model aniso_bond: bond_step must be a whole number >= 0 (bonds form only at the force evaluation of that time step)");
		if (!(contactDistance_ >= 1.0) || !std::isfinite(contactDistance_) || !(contactDistance_ > bondDistance_))
			error->all(FLERR, "cohesion model aniso_bond: contact_distance_factor must be >= 1 and > bond_distance_factor (bonds are only seen within it)");
		neighbor->register_contact_dist_factor(contactDistance_);

		fixOri_ = static_cast<FixPropertyAtom*>(modify->find_fix_property("crystalOrientation", "property/atom", "vector", 4, 0, caller, false));
		if (!fixOri_) fixOri_ = static_cast<FixPropertyAtom*>(modify->find_fix_property("crystalOrientation", "property/atom", "quaternion", 4, 0, caller, false));
		if (!fixOri_)
			error->all(FLERR, "cohesion model aniso_bond needs the crystal orientation of each atom: "
			                  "fix ID all property/atom crystalOrientation vector yes yes no 1 0 0 0 (quaternion w x y z, crystal -> global)");
		if (fixOri_->comm_forward < 4)
			error->all(FLERR, "cohesion model aniso_bond: fix property/atom crystalOrientation must communicate ghost values "
			                  "(6th argument 'yes'): bonds across processors need the partner's orientation");

		fixMat_ = static_cast<FixCrystalMaterial*>(modify->find_fix_style("crystal/material", 0));
		if (!fixMat_)
			error->all(FLERR, "cohesion model aniso_bond needs the crystal constants: fix ID all crystal/material type 1 C11 v C12 v C44 v [formulation imposed|emergent] ...");
		if (fixMat_->ntypes() < atom->ntypes)
			error->all(FLERR, "cohesion model aniso_bond: fix crystal/material was defined for fewer atom types than exist now");
		if (modify->find_fix_style("crystal/material", 1))
			error->all(FLERR, "cohesion model aniso_bond: define only one fix crystal/material (it takes several 'type T ...' blocks)");
		ensureHistoryPages(true);
		if (!(volumeFactor_ > 0) || !std::isfinite(volumeFactor_)) error->all(FLERR, "cohesion model aniso_bond: volume_factor must be finite and > 0");
		if (fixMat_->anySlip() && (!fixStress_ || !slipLayout_))
			error->all(FLERR, "cohesion model aniso_bond: fix crystal/material has a type with tau0 > 0 (slip) but was defined after the "
			                  "pair_style line: define it before pair_style (the model then keeps the per-atom stresses slip needs)");
		if (fixMat_->anyFailure() && !failureLayout_)
			error->all(FLERR, "cohesion model aniso_bond: fix crystal/material has a strength or reformDistance (failure) but was "
			                  "defined after the pair_style line: define it before pair_style (the model then keeps the failure state)");
		if (fixStress_) {
			fixStress_ = static_cast<FixPropertyAtom*>(modify->find_fix_property("anisoBondStress", "property/atom", "vector", 6, 0, caller));
			slipActive_ = true;
		}
		attachVolumetric();
		attachCreep();
		attachEnergy();
		attachNeighbours(); // new neighbours (block at the end)
	}

	// creep clock (fix aniso_bond/creep, issue 10): the fix reads and writes the bonds' Slip and
	// Creep blocks in this model's history. Together with failure parameters the fix steps the
	// intact bonds only (flag kBonded); what it refuses (re-forming) it checks itself.
	void attachCreep()
	{
		if (fixMat_->anyCreep() && !creepLayout_)
			error->all(FLERR, "cohesion model aniso_bond: fix crystal/material has creep parameters but was defined after the pair_style "
			                  "line: define it before pair_style (the model then keeps the creep state)");
		FixAnisoBondCreep* fc = static_cast<FixAnisoBondCreep*>(modify->find_fix_style("aniso_bond/creep", 0));
		if (fc && creepLayout_) fc->attach(histOffset_, creepAt_, failureLayout_ ? failAt_ : -1); // the Failure block: re-formings
	}

	// compute aniso_bond/energy (issue 8, item 6): found at every init; the plastic bonds'
	// memory exists only if the compute came before the pair style (checked)
	void attachEnergy()
	{
		energyC_ = static_cast<ComputeAnisoBondEnergy*>(modify->find_compute_style_strict("aniso_bond/energy", 0));
		lean_    = !slipLayout_ && !failureLayout_ && !energyC_;
		fusedLean_ = slipFused_ && !failureLayout_ && !energyC_;
		if (!energyC_) return;
		if ((slipLayout_ || failureLayout_) && !energyMemory_)
			error->all(FLERR, "compute aniso_bond/energy: this scene slips or fails, and the energy bookkeeping needs a per-bond memory: "
			                  "define the compute BEFORE the pair_style line");
		energyC_->attach(fixVol_);
	}

	// many-body volumetric term (fix aniso_bond/volumetric, issue 11): the fix reads the bonds
	// from this model's history at histOffset_, and adds its rows to the time-step bound. With
	// re-forming and new neighbours (issue 8) the fix keeps its sites' own references (the rule
	// of crystal_bond/volumetric.hpp), so nothing here changes for it
	void attachVolumetric()
	{
		fixVol_ = static_cast<FixAnisoBondVolumetric*>(modify->find_fix_style("aniso_bond/volumetric", 0));
		if (!fixVol_) return;
		if (modify->find_fix_style("aniso_bond/volumetric", 1)) error->all(FLERR, "define only one fix aniso_bond/volumetric");
		fixVol_->attach(histOffset_);
	}

	void beginPass(SurfacesIntersectData& sidata, ForceData&, ForceData&)
	{
		nFormedLocal_ = 0;
		nIntactLocal_ = nBrokenSeenLocal_ = 0;
		if (energyC_) energyC_->local[ComputeAnisoBondEnergy::BondElastic] = energyC_->local[ComputeAnisoBondEnergy::ContactElastic] = 0;
		timePass_     = sidata.shearupdate != 0;
		if (update->setupflag) nBreaksRunLocal_ = nReformedRunLocal_ = 0;
		// rotation increment exp(omega dt) of every owned and ghost atom, once per step (the
		// bonds of an atom all apply the same one); only on passes that advance rotations
		incStep_ = -1;
		if (!isWall_ && sidata.shearupdate) {
			const int nall = atom->nlocal + atom->nghost;
			if ((int)inc_.size() < 4 * nall) inc_.resize(4 * static_cast<size_t>(nall));
			double** omega = atom->omega;
			for (int k = 0; k < nall; ++k)
				crystal_bond::history::packQuat(crystal_bond::history::spinIncrement(vec(omega[k]), update->dt), &inc_[4 * static_cast<size_t>(k)]);
			incStep_ = static_cast<double>(update->ntimestep);
			// no rotation advanced yet in this pass (a NaN pattern: no valid D has it)
			if (memo_.size() < static_cast<size_t>(nall)) memo_.resize(nall);
			for (int k = 0; k < nall; ++k) memo_[k] = RotationMemo{ { NAN, NAN, NAN, NAN }, { NAN, NAN, NAN, NAN } };
		}
		formingNow_ = !isWall_ && update->ntimestep == static_cast<bigint>(bondStep_);
		// bound pass: the setup pass of a run (after read_restart, 'set', a new timestep...)
		// or a formation pass. The frequency bound is recomputed from all bonds; every other
		// pass only compares update->dt with it (no per-step cost)
		boundPass_ = !isWall_ && (update->setupflag || formingNow_);
		// every processor calls beginPass, so this collective call is safe: ghosts get the
		// partner's orientation before bonds form
		if (formingNow_) fixOri_->do_forward_comm();
		if (boundPass_) {
			rows_.assign(2 * static_cast<size_t>(atom->nlocal), 0.0);
			nBondsLocal_ = 0;
		}
		if (!isWall_ && (boundPass_ || neighbor->ago == 0)) checkPeriodicBox();
		if (!boundPass_) checkTimestep(); // a bound pass checks in endPass, with the new bound
		// slip: a time step (not a setup or compute-only pass) applies the slip step of each bond
		// from the stresses of the previous step (ghosts get them now: collective) and
		// accumulates this step's stresses of the local atoms
		slipPass_ = slipActive_ && !isWall_ && sidata.shearupdate;
		if (slipPass_) {
			fixStress_->do_forward_comm();
			const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
			nContrib_ = 0;
			invV_.resize(nall);
			for (int k = 0; k < nall; ++k) {
				const double r = atom->radius[k];
				invV_[k]       = 1.0 / (volumeFactor_ * 4.0 / 3.0 * M_PI * r * r * r);
			}
		}
		if (nbOn_ && !isWall_) neighbourPass(); // new neighbours (block at the end)
	}

	// a pair and its periodic image must not both be within the neighbour cutoff, or the
	// pair could be bonded twice (LIGGGHTS keeps one contact history per neighbour entry, and
	// restores them by partner tag after a rebuild). O(1); the box is the same on all ranks.
	void checkPeriodicBox()
	{
		const int per[3] = { domain->xperiodic, domain->yperiodic, domain->zperiodic };
		if (!per[0] && !per[1] && !per[2]) return;
		double width[3] = { domain->prd[0], domain->prd[1], domain->prd[2] };
		if (domain->triclinic) { // perpendicular widths of the cell (as in Comm::setup)
			const double* hi = domain->h_inv;
			width[0] = 1.0 / std::sqrt(hi[0] * hi[0] + hi[5] * hi[5] + hi[4] * hi[4]);
			width[1] = 1.0 / std::sqrt(hi[1] * hi[1] + hi[3] * hi[3]);
			width[2] = 1.0 / hi[2];
		}
		const double cut = neighbor->cutneighmax; // contact_distance_factor * max diameter + skin
		if (!(cut > 0)) return;                   // no neighbour list yet
		for (int k = 0; k < 3; ++k) {
			if (!per[k] || width[k] >= 2.0 * cut) continue;
			char msg[600];
			snprintf(msg, sizeof(msg), "cohesion model aniso_bond: the periodic box is %g long in %c, shorter than twice the "
			         "neighbour cutoff 2 * %g (contact_distance_factor * max diameter + skin): a pair and its periodic image could "
			         "both be bonded. Use a longer box (more particles) or a smaller contact_distance_factor or neighbor skin",
			         width[k], "xyz"[k], cut);
			error->all(FLERR, msg);
		}
	}

	// refuse a time step above the bound computed when the bonds formed (collective: all ranks)
	void checkTimestep()
	{
		if (!checkTimestep_ || update->dt <= criticalDt_) return;
		char msg[300];
		snprintf(msg, sizeof(msg), "cohesion model aniso_bond: time step %g exceeds the critical time step %g of the bonded "
		         "system (Gershgorin bound of crystal_bond::accumulateFrequencyBound); reduce 'timestep' or set check_timestep no",
		         update->dt, criticalDt_);
		error->all(FLERR, msg);
	}

	void endPass(SurfacesIntersectData&, ForceData&, ForceData&)
	{
		if (slipPass_) { // this step's stresses of the local atoms, for the slip of the next step
			// summed per atom in the order of the partners' tags, not in neighbour-list order:
			// the stress (hence every slip step) is then the same bit for bit whatever the
			// processor layout or the order a rebuilt list has (after read_restart, np 1 vs 2)
			// The contributions arrive in neighbour-list order, which changes only when the list
			// is rebuilt (or a bond forms or breaks): the order in which to add them is kept with
			// the sequence of (atom, partner) keys it was made for, and made again (sorted) only
			// when this step's sequence differs from that one (an O(n) comparison per step instead
			// of a sort of every contribution per step: 14 % of a slipping step, docs/performance.md).
			// The sums are those of the sorted contributions, as before, bit for bit.
			slipPass_ = false;
			const size_t n = nContrib_;
			bool         same = orderKeys_.size() == n;
			for (size_t k = 0; same && k < n; ++k) same = orderKeys_[k].atom == contrib_[k].atom && orderKeys_[k].partner == contrib_[k].partner;
			if (!same) {
				orderKeys_.resize(n);
				order_.resize(n);
				for (size_t k = 0; k < n; ++k) {
					orderKeys_[k] = { contrib_[k].atom, contrib_[k].partner };
					order_[k]     = static_cast<int>(k);
				}
				std::sort(order_.begin(), order_.end(), [this](int x, int y) {
					const ContributionKey &kx = orderKeys_[x], &ky = orderKeys_[y];
					return kx.atom != ky.atom ? kx.atom < ky.atom : kx.partner != ky.partner ? kx.partner < ky.partner : x < y;
				});
			}
			double**  s      = fixStress_->array_atom;
			const int nlocal = atom->nlocal;
			for (int k = 0; k < nlocal; ++k)
				for (int c = 0; c < 6; ++c) s[k][c] = 0;
			for (const int k : order_) {
				const Contribution& x = contrib_[k];
				for (int c = 0; c < 6; ++c) s[x.atom][c] += x.s[c];
			}
			nContrib_ = 0;
		}
		if (failureActive_ && timePass_ && update->ntimestep == update->laststep) reportCounts();
		if (!boundPass_) return;
		boundPass_ = false;
		// bonds formed in this pass and bonds that exist (each counted once, on the processor
		// that owns its lower-tag atom), and bonds that broke since the last bound pass
		bigint mine[3] = { nFormedLocal_, nBondsLocal_, nBreaksSinceBound_ }, all[3] = { 0, 0, 0 };
		MPI_Allreduce(mine, all, 3, MPI_LMP_BIGINT, MPI_SUM, world);
		nBreaksSinceBound_ = 0;
		nBondsKnown_ -= all[2]; // broken bonds are no longer bonds
		// critical time step: per-atom rows were summed over the bonds of each local atom
		// (with newton off every processor sees all bonds of its own atoms)
		if (fixVol_) fixVol_->addFrequencyBound(rows_); // the volumetric term's rows (collective)
		double w2 = 0, w2all = 0;
		for (double r : rows_) w2 = std::max(w2, r);
		MPI_Allreduce(&w2, &w2all, 1, MPI_DOUBLE, MPI_MAX, world);
		criticalDt_ = crystal_bond::criticalTimeStepFromBound(w2all);
		// fewer bonds than before, less those that broke, means a bonded pair left the neighbour list
		// (and its history with it), e.g. after 'set diameter' shrank a particle
		if (all[1] < nBondsKnown_) { // (bonds that broke are no longer counted)
			char msg[600];
			snprintf(msg, sizeof(msg), "cohesion model aniso_bond: %lld of the %lld bonds are no longer seen at step %lld (and did not "
			         "break): a bonded pair left the neighbour list, which keeps pairs within contact_distance_factor * (ri + rj) + skin; "
			         "e.g. a radius was reduced with 'set diameter', or atoms were deleted",
			         (long long)(nBondsKnown_ - all[1]), (long long)nBondsKnown_, (long long)update->ntimestep);
			error->all(FLERR, msg);
		}
		nBondsKnown_ = all[1];
		fixMat_->noteBonds(all[1], static_cast<bigint>(bondStep_), update->ntimestep);
		if (comm->me == 0 && (all[0] > 0 || (update->setupflag && all[1] > 0))) {
			char msg[300];
			if (all[0] > 0)
				snprintf(msg, sizeof(msg), "aniso_bond: %lld bonds formed at step %lld; critical time step %.17g (time step %g)\n",
				         (long long)all[0], (long long)update->ntimestep, criticalDt_, update->dt);
			else
				snprintf(msg, sizeof(msg), "aniso_bond: %lld bonds at the setup of the run at step %lld; critical time step %.17g (time step %g)\n",
				         (long long)all[1], (long long)update->ntimestep, criticalDt_, update->dt);
			if (screen) fputs(msg, screen);
			if (logfile) fputs(msg, logfile);
		}
		checkTimestep();
	}

	void endSurfacesIntersect(SurfacesIntersectData&, ForceData&, ForceData&) {}

	void surfacesIntersect(SurfacesIntersectData& sidata, ForceData& i_forces, ForceData& j_forces)
	{
		bondForce(sidata, i_forces, j_forces);
	}

	void surfacesClose(SurfacesCloseData& scdata, ForceData& i_forces, ForceData& j_forces)
	{
		if (bondForce(scdata, i_forces, j_forces)) scdata.has_force_update = true;
	}

private:
	int                 histOffset_ = 0;
	bool                isWall_     = false;
	double              bondStep_ = 0, bondDistance_ = 1.001, contactDistance_ = 1.2, radiusFactor_ = 1.0, volumeFactor_ = 1.0;
	bool                slipActive_ = false;     // some type has tau0 > 0
	bool                failureLayout_ = false;  // the history holds the Failure block (at failAt_)
	bool                failureActive_ = false;  // breakage, plastic moments and contacts are computed
	int                 failAt_        = 0;      // history index of the Failure block
	bool                timePass_      = false;  // this pass is a time step (shearupdate): state may change
	bigint              nIntactLocal_ = 0, nBrokenSeenLocal_ = 0, nBreaksRunLocal_ = 0, nReformedRunLocal_ = 0, nBreaksSinceBound_ = 0;
	bool                slipLayout_ = false;     // the history holds the whole state table
	bool                creepLayout_ = false;    // the history holds the Creep block (at creepAt_)
	int                 creepAt_     = 0;
	bool                slipPass_   = false;     // this pass applies slip and accumulates stresses
	FixPropertyAtom*    fixStress_  = nullptr;   // per-atom Love-Weber stress of the last step
	struct Contribution {
		int    atom, partner; // local index, partner's tag
		double s[6];          // D_b / (2 V_atom), xx yy zz yz xz xy
	};
	std::vector<Contribution> contrib_;          // this step's stress contributions to local atoms: [0, nContrib_)
	size_t                    nContrib_ = 0;     // (the vector only grows: no per-pass clear or push_back)
	struct ContributionKey {
		int atom, partner;
	};
	std::vector<ContributionKey> orderKeys_;     // the keys of the contributions order_ was sorted for
	std::vector<int>             order_;         // contrib_ indices in (atom, partner tag) order
	std::vector<double> invV_;                   // 1 / V_i of owned + ghost atoms
	FixPropertyAtom*    fixOri_ = nullptr;
	FixCrystalMaterial* fixMat_ = nullptr;
	FixAnisoBondVolumetric* fixVol_ = nullptr; // many-body volumetric term, if defined
	bool                formingNow_   = false;
	bool                boundPass_    = false; // recompute the frequency bound in this pass
	bigint              nFormedLocal_ = 0;
	bigint              nBondsLocal_  = 0;
	bigint              nBondsKnown_  = 0;     // bonds in the system at the last bound pass
	bool                checkTimestep_ = true;
	double              criticalDt_    = INFINITY;
	std::vector<double> rows_;           // frequency-bound rows of local atoms (2 per atom)
	std::vector<double> inc_;            // exp(omega dt) per owned+ghost atom (w x y z)
	double              incStep_ = -1;   // step inc_ was computed for
	crystal_bond::BondRecord scratch_;   // unpacked bond, overwritten for every bond
	bool                lean_ = false;   // elastic-only scene (no Slip, Failure block, no energy compute): ForceView path

	// energy bookkeeping (compute aniso_bond/energy; nothing of it without the compute)
	ComputeAnisoBondEnergy*        energyC_      = nullptr;
	bool                           energyMemory_ = false; // the history holds the memory block (at energyAt_)
	int                            energyAt_     = 0;
	crystal_bond::BondEnergyMemory mem_;                  // this bond's memory (scratch)
	crystal_bond::Vec3             dDp_ = crystal_bond::Vec3::Zero(); // this bond's d_p change in this pass (slip, re-forming)
	void loadMemory(const double* h)
	{
		const double* m = h + energyAt_;
		mem_.force      = crystal_bond::Vec3(m[0], m[1], m[2]);
		mem_.moment     = crystal_bond::Vec3(m[3], m[4], m[5]);
		mem_.step       = static_cast<long>(m[6]);
	}
	// stored and dissipated energy of one intact-bond law step (energy.hpp), counted by the
	// owner of atom a (each bond once); a time step also keeps the memory and the dissipation
	template <class Bond>
	void tallyBond(double* h, const Bond& b, const crystal_bond::BondResponse& r, const crystal_bond::Vec3& dPsiP, bool broke, int a)
	{
		typedef ComputeAnisoBondEnergy E;
		const bool local = a < atom->nlocal;
		if (!energyMemory_) { // elastic scene: stored energy only
			if (local) energyC_->local[E::BondElastic] += r.energy;
			return;
		}
		crystal_bond::BondEnergyMemory m = mem_;
		const crystal_bond::BondEnergyStep e = crystal_bond::bondEnergyStep(b, r, dDp_, dPsiP, broke, static_cast<long>(update->ntimestep), m);
		if (local) {
			double* t = energyC_->local;
			t[E::BondElastic] += e.elastic;
			if (timePass_) {
				t[E::Slip] += e.slip;
				t[E::Bending] += e.bending;
				t[E::Twisting] += e.twisting;
				t[E::Breakage] += e.breakage;
			}
		}
		if (!timePass_) return; // a setup or compute-only pass keeps no memory
		double* hm = h + energyAt_;
		for (int k = 0; k < 3; ++k) { hm[k] = m.force[k]; hm[3 + k] = m.moment[k]; }
		hm[6] = static_cast<double>(m.step);
	}

	// The Force fields that evaluateForces reads, as a view of the history (no copy): the
	// members have the names of the state table's fields (crystal_bond::evaluate is a template
	// over the bond type), at the table's offsets. No plasticDisp / plasticRot member: the core
	// then uses its compile-time zeros, as for an elastic BondState.
	struct ForceView {
		Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> stiffness; // stored row-major
		Eigen::Map<const crystal_bond::Vec3> armA, armB, normal0;
		double kBend, kTwist;
		explicit ForceView(const double* c)
		    : stiffness(c + crystal_bond::history::offset::stiffness), armA(c + crystal_bond::history::offset::armA),
		      armB(c + crystal_bond::history::offset::armB), normal0(c + crystal_bond::history::offset::normal0),
		      kBend(c[crystal_bond::history::offset::kBend]), kTwist(c[crystal_bond::history::offset::kTwist]) {}
	};

	// D <- exp(omega dt) D for atom k's bond with rotation D (history::advanceRotation with the
	// atom's increment of this step). All bonds of an atom that formed at the same step carry
	// the same D bit for bit, so the result of the last call for atom k is reused when D is the
	// same (compared bit for bit): the same numbers, one quaternion product and normalisation
	// per atom instead of one per bond end (measured: 10 % of an elastic scene's pair time).
	struct RotationMemo { double in[4], out[4]; };
	std::vector<RotationMemo> memo_; // per owned + ghost atom, reset by beginPass
	crystal_bond::Quat advanced(int k, const crystal_bond::Quat& D)
	{
		RotationMemo& m = memo_[k];
		const double d[4] = { D.w(), D.x(), D.y(), D.z() };
		if (std::memcmp(d, m.in, sizeof d) == 0) return crystal_bond::Quat(m.out[0], m.out[1], m.out[2], m.out[3]); // bits, not ==: -0 != +0
		const crystal_bond::Quat r = crystal_bond::history::advanceRotation(D, crystal_bond::history::unpackQuat(&inc_[4 * static_cast<size_t>(k)]));
		std::memcpy(m.in, d, sizeof d);
		m.out[0] = r.w(); m.out[1] = r.x(); m.out[2] = r.y(); m.out[3] = r.z();
		return r;
	}

	// the bond's two rotations brought to step `now` and stored in its history (kRotA, kRotB,
	// kStep): in the usual case (one step since the last update) from the atoms' per-step
	// increments, otherwise from their spins over the steps missed (the force pass and the
	// new-neighbour pre-pass both call it; always inlined: it is on the force pass's hot path, where
	// it was written out before)
#if defined(__GNUC__)
	__attribute__((always_inline))
#endif
	inline void advanceBondRotations(double* h, int a, int b, crystal_bond::Quat& Da, crystal_bond::Quat& Db, double now)
	{
		namespace history = crystal_bond::history;
		if (now == h[kStep] + 1 && now == incStep_) {
			Da = advanced(a, Da);
			Db = advanced(b, Db);
		} else {
			const double dt = update->dt * (now - h[kStep]);
			Da = history::advanceRotation(Da, vec(atom->omega[a]), dt);
			Db = history::advanceRotation(Db, vec(atom->omega[b]), dt);
		}
		history::packQuat(Da, h + kCore + history::kRotA);
		history::packQuat(Db, h + kCore + history::kRotB);
		h[kStep] = now;
	}

	// inverse square roots of mass and moment of inertia (solid sphere) of atom k of bond
	// ta-tb; stops with an error for a mass or radius that is not finite and > 0 (a zero
	// mass would give an infinite frequency, i.e. a silently meaningless bound)
	void inverseRootInertia(int k, int ta, int tb, double& im, double& iI)
	{
		const double m = atom->rmass ? atom->rmass[k] : atom->mass[atom->type[k]];
		const double r = atom->radius[k];
		if (!(m > 0) || !std::isfinite(m) || !(r > 0) || !std::isfinite(r)) {
			char what[400];
			snprintf(what, sizeof(what), "atom %d has mass %g and radius %g; a bonded atom needs a finite mass > 0 and radius > 0 "
			         "(%s, e.g. set ... density/diameter/mass)", atom->tag[k], m, r,
			         atom->rmass ? "per-atom mass" : "per-type mass");
			fail(ta, tb, what);
		}
		im = 1.0 / std::sqrt(m);
		iI = 1.0 / std::sqrt(0.4 * m * r * r);
	}

	static crystal_bond::Vec3 vec(const double* v) { return crystal_bond::Vec3(v[0], v[1], v[2]); }

	// this bond's dipole into the stresses of its local atoms (with newton off every owner sees
	// all bonds of its atoms)
	__attribute__((noinline)) void addStress(int a, int b, const crystal_bond::Vec3& forceOnB)
	{
		// crystal_bond::bondDipole D = -sym(f (x) l), its six components on plain doubles (the
		// same expressions, so the same bits)
		double** x = atom->x;
		const double l0 = x[b][0] - x[a][0], l1 = x[b][1] - x[a][1], l2 = x[b][2] - x[a][2];
		const double f0 = forceOnB[0], f1 = forceOnB[1], f2 = forceOnB[2];
		const double D[6] = { -0.5 * (f0 * l0 + f0 * l0), -0.5 * (f1 * l1 + f1 * l1), -0.5 * (f2 * l2 + f2 * l2),
		                      -0.5 * (f1 * l2 + f2 * l1), -0.5 * (f0 * l2 + f2 * l0), -0.5 * (f0 * l1 + f1 * l0) };
		const int    nlocal = atom->nlocal;
		// each record written field by field in place (issue 8 "Speed", 2026-12-15 eighth session:
		// push_back of a braced temporary stored the six products on the stack and copied them
		// as 16-byte packets, a failed store forwarding per packet: half of addStress' samples)
		if (a < nlocal) putContribution(a, atom->tag[b], 0.5 * invV_[a], D);
		if (b < nlocal) putContribution(b, atom->tag[a], 0.5 * invV_[b], D);
	}
	inline void putContribution(int k, int partner, double w, const double* D)
	{
		if (nContrib_ == contrib_.size()) contrib_.resize(2 * nContrib_ + 64);
		Contribution& c = contrib_[nContrib_++];
		c.atom          = k;
		c.partner       = partner;
		for (int i = 0; i < 6; ++i) c.s[i] = w * D[i];
	}

	__attribute__((noinline, cold)) void failLayout(int ta, int tb, double layout)
	{
		char what[300];
		snprintf(what, sizeof(what), "its contact history has layout version %g, this build expects %g (crystal_bond/state.hpp): "
		         "a restart file from another aniso_bond build cannot be continued", layout, crystal_bond::kLayoutVersion);
		fail(ta, tb, what);
	}

	// the mean sigma = (sigma_a + sigma_b) / 2 of two atoms' Love-Weber stresses (xx yy zz yz xz
	// xy), component by component: the bits of the Eigen expression 0.5 * (A + B) it replaces
	// (one rounding each; that expression was an out-of-line Eigen loop, 3.6 % of a fused slip
	// run's samples, issue 8 "Speed" 2026-12-15 eighth session)
	static crystal_bond::Mat3 meanStress(const double* sa, const double* sb)
	{
		const double xx = 0.5 * (sa[0] + sb[0]), yy = 0.5 * (sa[1] + sb[1]), zz = 0.5 * (sa[2] + sb[2]);
		const double yz = 0.5 * (sa[3] + sb[3]), xz = 0.5 * (sa[4] + sb[4]), xy = 0.5 * (sa[5] + sb[5]);
		crystal_bond::Mat3 m;
		m(0, 0) = xx, m(1, 0) = xy, m(2, 0) = xz;
		m(0, 1) = xy, m(1, 1) = yy, m(2, 1) = yz;
		m(0, 2) = xz, m(1, 2) = yz, m(2, 2) = zz;
		return m;
	}

	// one slip step of the bond in history h (crystal_bond::slipStep of the state table):
	// updates d_p in bs and in the history, and Gamma in the history
	// (noinline: kept out of the elastic bond loop, which it would otherwise bloat)
	__attribute__((noinline)) void slip(double* h, crystal_bond::BondRecord& bs, int a, int b, const crystal_bond::Quat& Da, const crystal_bond::Quat& Db)
	{
		using namespace crystal_bond;
		history::unpackGroup<history::Slip>(h + kCore, bs);
		double** s = fixStress_->array_atom;
		const Mat3 sigma = meanStress(s[a], s[b]);
		try {
			slipStep(bs, sigma, midRotationMatrix(Da, Db)); // (bond.hpp: R of the normalised mid-quaternion, to round-off)
		} catch (const std::exception& e) {
			fail(atom->tag[a], atom->tag[b], e.what());
		}
		history::detail::put(bs.plasticDisp, h + kCore + history::offset::plasticDisp);
		history::detail::put(bs.slipGamma, h + kCore + history::offset::slipGamma);
	}

	// --- The fused slip step (issue 8 "Speed"; docs/liggghts.md "Fused slip step") ---------------
	// pair_style ... slip_fused yes: the slip step of step n, which this model already runs in the
	// force pass of step n+1 (before the bond's force, from the stresses of step n and the
	// rotations of step n: the contract's order), is run on the bond's history in place
	// (crystal_bond::slipStepPacked) instead of through a record, with a per-bond cache of 11
	// values after the other history blocks (crystal_bond::fusedslip: one grain or not, the
	// grain's orientation matrix, the last accepted active set), and in a scene without the
	// Failure block or the energy compute the force is evaluated from a view of the history
	// (SlipForceView) instead of the record. The same numbers bit for bit as slip_fused no (same
	// core functions on the same values in the same order); slip_warm_start yes (needs
	// slip_fused) starts each bond's projection at the set its last plastic step was accepted on
	// (the projection to round-off, not bit for bit). A restart file of a fused run has the
	// cache in its history: read it with the same pair_style line.
	// Default yes since 2026-12-15 (ninth session, issue 8 "Speed"): the same forces as
	// slip_fused no and cheaper. It applies only where a type slips (tau0 > 0): a scene without
	// slip (elastic, or creep without tau0) gets no cache and runs as before, so slip_fused
	// says nothing there; slip_fused no keeps the record path (and the 11 fewer history values
	// a restart file of an unfused run has).
	bool slipFusedOpt_ = true;   // the pair_style keyword
	bool slipFused_ = false, slipWarmStart_ = false; // slipFused_: the keyword, where some type slips
	bool fusedLean_ = false; // the force from SlipForceView (slip_fused, no Failure block, no energy compute)
	int  fusedAt_   = -1;    // history index of the cache block (relative to histOffset_)
	void fusedPostSettings(IContactHistorySetup* hsetup)
	{
		FixCrystalMaterial* mat = static_cast<FixCrystalMaterial*>(modify->find_fix_style("crystal/material", 0));
		const bool slips = slipLayout_ && mat && mat->anySlip();
		if (slipWarmStart_ && !slips)
			error->all(FLERR, "cohesion model aniso_bond: slip_warm_start yes needs slip: a fix crystal/material type with tau0 > 0, "
			                  "defined before the pair_style line");
		if (slipWarmStart_ && !slipFusedOpt_) error->all(FLERR, "cohesion model aniso_bond: slip_warm_start yes needs slip_fused yes (the default)");
		slipFused_ = slipFusedOpt_ && slips;
		if (!slipFused_) return;
		if (fusedAt_ >= 0) return; // (settings parsed again)
		const char* names[crystal_bond::fusedslip::kDoubles] = { "abond_fused_set", "abond_fused_grain", "abond_fused_Qa0", "abond_fused_Qa1",
		                                                        "abond_fused_Qa2", "abond_fused_Qa3", "abond_fused_Qa4", "abond_fused_Qa5",
		                                                        "abond_fused_Qa6", "abond_fused_Qa7", "abond_fused_Qa8" };
		for (int k = 0; k < crystal_bond::fusedslip::kDoubles; ++k) {
			const int off = hsetup->add_history_value(names[k], "0") - histOffset_;
			if (k == 0) fusedAt_ = off;
			else if (off != fusedAt_ + k) error->all(FLERR, "cohesion model aniso_bond: contact history offsets of the fused slip cache are not contiguous");
		}
	}
	void resetFused(double* h)
	{
		if (fusedAt_ < 0) return;
		for (int k = 0; k < crystal_bond::fusedslip::kDoubles; ++k) h[fusedAt_ + k] = 0;
	}
	// a 3x3 stored row-major in the history, read as the record's (column-major) Mat3 is: the
	// core's scalar evaluation takes the storage order from Flags for its order of summation
	// (bond.hpp scalar::m3), so this gives the record's bits
	struct RowStoredAsRecord {
		const double* p;
		enum { Flags = 0 };
		double operator()(int r, int c) const { return p[3 * r + c]; }
	};
	// the fields evaluateForces reads for a slipping bond, as a view of the history (ForceView
	// plus d_p, the stiffness read as the record's)
	struct SlipForceView {
		RowStoredAsRecord                   stiffness;
		Eigen::Map<const crystal_bond::Vec3> armA, armB, normal0, plasticDisp;
		double                               kBend, kTwist;
		explicit SlipForceView(const double* c)
		    : stiffness{ c + crystal_bond::history::offset::stiffness }, armA(c + crystal_bond::history::offset::armA),
		      armB(c + crystal_bond::history::offset::armB), normal0(c + crystal_bond::history::offset::normal0),
		      plasticDisp(c + crystal_bond::history::offset::plasticDisp), kBend(c[crystal_bond::history::offset::kBend]),
		      kTwist(c[crystal_bond::history::offset::kTwist]) {}
	};
	// the fused slip step of the bond in history h: d_p and Gamma in the history and d_p in bs
	// (what the rest of the pass reads of it)
	void slipFusedStep(double* h, crystal_bond::BondRecord& bs, int a, int b, const crystal_bond::Quat& Da, const crystal_bond::Quat& Db)
	{
		using namespace crystal_bond;
		double** s = fixStress_->array_atom;
		const Mat3 sigma = meanStress(s[a], s[b]);
		try {
			slipStepPacked(h + kCore, h + fusedAt_, sigma, midRotationMatrix(Da, Db), slipWarmStart_);
		} catch (const std::exception& e) {
			fail(atom->tag[a], atom->tag[b], e.what());
		}
		history::detail::get(h + kCore + history::offset::plasticDisp, bs.plasticDisp);
	}

	void fail(int ta, int tb, const char* what)
	{
		char msg[1200];
		snprintf(msg, sizeof(msg), "cohesion model aniso_bond, bond %d-%d: %s", ta, tb, what);
		error->one(FLERR, msg);
	}

	// counts of the pass that ends a run (failure scenes), printed: intact bonds, broken pairs
	// still in the neighbour lists, breaks and re-formings during the run (collective)
	void reportCounts()
	{
		bigint mine[4] = { nIntactLocal_, nBrokenSeenLocal_, nBreaksRunLocal_, nReformedRunLocal_ }, all[4] = { 0, 0, 0, 0 };
		MPI_Allreduce(mine, all, 4, MPI_LMP_BIGINT, MPI_SUM, world);
		if (comm->me != 0) return;
		char msg[400];
		snprintf(msg, sizeof(msg), "aniso_bond: step %lld: %lld intact bonds, %lld broken pairs in the neighbour lists; "
		         "%lld bonds broke and %lld re-formed during this run\n", (long long)update->ntimestep, (long long)all[0],
		         (long long)all[1], (long long)all[2], (long long)all[3]);
		if (screen) fputs(msg, screen);
		if (logfile) fputs(msg, logfile);
	}

	// add a pair force (on b) and the torques on a and b to i and j
	static void apply(bool iIsA, const crystal_bond::Vec3& fB, const crystal_bond::Vec3& tA, const crystal_bond::Vec3& tB, ForceData& i_forces,
	                  ForceData& j_forces)
	{
		// scalar by scalar: an Eigen expression here (-fB) read the values the evaluation has just
		// stored as scalars back as 2-double packets (a failed store forwarding each)
		const crystal_bond::Vec3 &tI = iIsA ? tA : tB, &tJ = iIsA ? tB : tA;
		for (int k = 0; k < 3; ++k) {
			const double f = fB[k];
			i_forces.delta_F[k] += iIsA ? -f : f;
			i_forces.delta_torque[k] += tI[k];
			j_forces.delta_F[k] += iIsA ? f : -f;
			j_forces.delta_torque[k] += tJ[k];
		}
	}

	// Contact of a broken or unbonded pair (crystal_bond::contactStep): compression only,
	// Coulomb friction, the tangential spring in the Failure block. Stiffness from the broken
	// bond's K while its faces stayed in contact since the break (flag kBroken), else from
	// the materials (YADE's rule: its broken interaction is dropped once apart and a new
	// contact gets the materials' stiffness). A setup or compute-only pass (shearupdate 0)
	// evaluates the stored spring without an increment and changes nothing. Returns whether
	// a force update is to be recorded (pairs that keep a history are listed by
	// compute pair/gran/local, with a zero force when apart).
	// justBroke: the bond broke in this pass (kept as kBroken for this step even when apart,
	// as YADE keeps the broken interaction for the step of the break)
	__attribute__((noinline)) bool contactForce(SurfacesCloseData& sd, double* h, int a, int b, bool iIsA, ForceData& i_forces, ForceData& j_forces,
	                                            bool justBroke = false)
	{
		using namespace crystal_bond;
		double* const hf   = h + failAt_;
		const double  flag = h[kFlag];
		const int*    type = atom->type;
		const double  mu   = std::min(fixMat_->friction(type[a]), fixMat_->friction(type[b]));
		ContactParams cp;
		if (flag == kBroken) {
			BondRecord& bs = scratch_;
			history::unpackGroup<history::Force, history::Fixed>(h + kCore, bs);
			cp = brokenBondContactParams(bs, mu);
		} else {
			const BondMaterial &ma = fixMat_->material(type[a]), &mb = fixMat_->material(type[b]);
			cp = pairContactParams(ma.C.C11, ma.C.C44, mb.C.C11, mb.C.C44, atom->radius[a], atom->radius[b], radiusFactor_, mu);
		}
		double** x = atom->x;
		double** v = atom->v;
		double** w = atom->omega;
		const int    o = offsetOf(history::offset::contactShear);
		Vec3         shear(hf[o], hf[o + 1], hf[o + 2]);
		const Vec3   shear0 = shear;
		const ContactResponse c = contactStep(shear, cp, vec(x[a]), vec(x[b]), atom->radius[a], atom->radius[b], vec(v[a]), vec(v[b]), vec(w[a]), vec(w[b]),
		                                      timePass_ ? update->dt : 0.0);
		if (energyC_ && a < atom->nlocal) { // stored in the springs; friction (YADE's rule: a spring that lets go dissipates)
			double* e = energyC_->local;
			e[ComputeAnisoBondEnergy::ContactElastic] += c.elastic;
			if (timePass_) e[ComputeAnisoBondEnergy::Friction] += c.friction + (!c.touching && cp.ks > 0 ? 0.5 * shear0.squaredNorm() / cp.ks : 0.0);
			// broke in this step with its faces overlapping: the contact keeps part of the energy
			// booked as released (energy.hpp, contactTakeover)
			if (timePass_ && justBroke) e[ComputeAnisoBondEnergy::Breakage] -= contactTakeover(c, update->dt);
		}
		if (timePass_) {
			hf[o] = shear[0]; hf[o + 1] = shear[1]; hf[o + 2] = shear[2];
			if (flag == kBroken && !c.touching && !justBroke) h[kFlag] = kBrokenOpen;
		}
		if (flag == kUnbonded && !c.touching) { // an unbonded pair apart keeps no history
			if (sd.contact_flags) *sd.contact_flags &= ~CONTACT_COHESION_MODEL;
			return false;
		}
		if (sd.contact_flags) *sd.contact_flags |= CONTACT_COHESION_MODEL;
		if (flag != kUnbonded && a < atom->nlocal) ++nBrokenSeenLocal_;
		if (c.touching) apply(iIsA, c.force, c.torqueA, c.torqueB, i_forces, j_forces);
		return true;
	}

	// offset of a Failure field in the stored Failure block
	static constexpr int offsetOf(int tableOffset) { return tableOffset - crystal_bond::history::groupBegin(crystal_bond::history::Failure); }

	// Re-forming (crystal_bond::reform, YADE's AnisoBondSlip sequence): after the slip step of
	// step n (applied in this pass, n+1, before the rotations advance), a bond that slipped
	// past its re-forming distance is formed anew at the geometry of step n: x(n) = x(n+1) -
	// dt v(n+1/2) (velocity Verlet: the velocity that moved the positions), rotations and
	// crystal orientations D(n), D(n) Q0, carrying the old bond's force and moment.
	__attribute__((noinline)) void reformBond(double* h, crystal_bond::BondRecord& bs, int a, int b, crystal_bond::Quat& Da, crystal_bond::Quat& Db)
	{
		using namespace crystal_bond;
		if (slipFused_) history::unpackGroup<history::Slip>(h + kCore, bs); // the fused step left it in the history only
		double** x = atom->x;
		double** v = atom->v;
		const double dt = update->dt;
		const Vec3   xa = vec(x[a]) - dt * vec(v[a]), xb = vec(x[b]) - dt * vec(v[b]);
		BondResponse old;
		if (energyC_) evaluate(bs, xa, xb, Da, Db, old); // + energy, rotation (energy.hpp)
		else evaluateForces(bs, xa, xb, Da, Db, old);
		const Quat   Qa = (Da * bs.grainA).normalized(), Qb = (Db * bs.grainB).normalized();
		const double ra = atom->radius[a], rb = atom->radius[b];
		BondGeometryOptions opt;
		opt.radiusFactor = std::sqrt(bs.area / M_PI) * (ra + rb) / (2 * ra * rb); // the bond's own
		const int* type = atom->type;
		try {
			const BondState nb = formBond<BondState>(fixMat_->material(type[a]), fixMat_->material(type[b]), xa, xb, ra, rb, Qa, Qb, opt);
			// energy (YADE's AnisoBondSlip): this step's slip as seen from the new bond, and the
			// change of stored energy of the swap (reformDissip)
			double correction = 0;
			if (energyC_ && mem_.step == static_cast<long>(update->ntimestep) - 1) dDp_ = carryEnergyMemory(bs, nb, old.rotation, dDp_, mem_, correction);
			reform(bs, nb, Qa, Qb, old.force, old.moment);
			if (energyC_ && a < atom->nlocal)
				energyC_->local[ComputeAnisoBondEnergy::Reform] += old.energy - carriedEnergy(nb, old.force, old.moment, bs.plasticDisp) - correction;
		} catch (const std::invalid_argument& e) {
			fail(atom->tag[a], atom->tag[b], (std::string("re-forming: ") + e.what()).c_str());
		}
		history::packGroup<history::Force>(bs, h + kCore);
		history::packGroup<history::Slip>(bs, h + kCore);
		history::packGroupAt<history::Failure>(bs, h + failAt_);
		resetFused(h); // new grains: the fused step's cache is made again
		if (creepLayout_) { // creep (issue 10): s and Gamma inherited, creep and dashpot parts restart (creep_record.hpp)
			history::unpackGroupAt<history::Creep>(h + creepAt_, bs);
			creepOnReform(bs);
			history::packGroupAt<history::Creep>(bs, h + creepAt_);
		}
		Da = Db = Quat::Identity();
		if (a < atom->nlocal) ++nReformedRunLocal_;
	}

	// returns true when the pair has a force update (bond, contact, or a broken pair kept)
	bool bondForce(SurfacesCloseData& sd, ForceData& i_forces, ForceData& j_forces)
	{
		using namespace crystal_bond;
		if (sd.is_wall || !sd.contact_history) return false;
		double* const h   = &sd.contact_history[histOffset_];
		const int     i   = sd.i, j = sd.j;
		const int*    tag = atom->tag;
		const bool    iIsA = tag[i] < tag[j];
		const int     a = iIsA ? i : j, b = iIsA ? j : i;
		double**      x = atom->x;

		if (h[kFlag] != kBonded) {
			if (h[kFlag] == kReleased) return releasedContact(sd, h, a, b, iIsA, i_forces, j_forces, false); // new neighbours
			const double rf = bondDistance_ * sd.radsum;
			if (h[kFlag] != kUnbonded || !formingNow_ || sd.rsq > rf * rf) { // never across a crack
				if (failureActive_) return contactForce(sd, h, a, b, iIsA, i_forces, j_forces);
				if (sd.contact_flags) *sd.contact_flags &= ~CONTACT_COHESION_MODEL;
				return false;
			}
			const int* type = atom->type;
			if (!fixMat_->has(type[a]) || !fixMat_->has(type[b]))
				fail(tag[a], tag[b], ("no fix crystal/material block for atom type " + std::to_string(fixMat_->has(type[a]) ? type[b] : type[a])).c_str());
			double** q = fixOri_->array_atom;
			try {
				BondGeometryOptions opt;
				opt.radiusFactor = radiusFactor_;
				const Quat Qa(q[a][0], q[a][1], q[a][2], q[a][3]), Qb(q[b][0], q[b][1], q[b][2], q[b][3]);
				BondRecord r = formBond<BondRecord>(fixMat_->material(type[a]), fixMat_->material(type[b]), vec(x[a]), vec(x[b]),
				                                    atom->radius[a], atom->radius[b], Qa, Qb, opt);
				setSlipParameters(r, fixMat_->hardening(type[a]), fixMat_->hardening(type[b]), fixMat_->crystalConstants(type[a]),
				                  fixMat_->crystalConstants(type[b]), checkedOrientation(Qa, "a"), checkedOrientation(Qb, "b"));
				history::packGroup<history::Force>(r, h + kCore);
				if (slipLayout_) history::packGroup<history::Slip>(r, h + kCore);
				resetFused(h);
				if (creepLayout_) history::packGroupAt<history::Creep>(r, h + creepAt_); // creep state from zero
				if (failureLayout_) {
					setFailureParameters(r, fixMat_->failure(type[a]), fixMat_->failure(type[b]), fixMat_->reformDistance(type[a]),
					                     fixMat_->reformDistance(type[b]));
					history::packGroupAt<history::Failure>(r, h + failAt_);
				}
			} catch (const std::invalid_argument& e) {
				fail(tag[a], tag[b], e.what());
			}
			h[kFlag] = kBonded;
			h[kStep] = static_cast<double>(update->ntimestep);
			if (energyMemory_) h[energyAt_ + 6] = -2; // no force applied yet (energy.hpp: first order once)
			if (a < atom->nlocal) ++nFormedLocal_; // counted once per bond over all processors
		}
		if (sd.contact_flags) *sd.contact_flags |= CONTACT_COHESION_MODEL;

		if (energyMemory_) loadMemory(h);
		dDp_.setZero();
		if (nbPass_) takePendingSlip(h); // new neighbours: this bond's slip step ran in neighbourPass
		BondRecord& bs = scratch_; // reused: constructing a BondState per bond costs ~7 % of the pair time
		// the fixed force fields (BondState + layout slot) into bs, the rotations into locals:
		// the elastic path reads nothing else (measured: unpacking the rotations through the
		// record instead cost 13 % of an elastic scene's pair time). An elastic-only scene
		// (lean_) copies nothing: its force is evaluated from a view of the history (ForceView),
		// bs is only filled for a bound pass
		const double layout = h[kCore + history::offset::layout];
		if (layout != kLayoutVersion) failLayout(tag[a], tag[b], layout);
		if (!(lean_ || fusedLean_) || boundPass_) history::unpackGroup<history::Force, history::Fixed>(h + kCore, bs);
		if (slipLayout_) history::detail::get(h + kCore + history::offset::plasticDisp, bs.plasticDisp); // else stays 0
		if (failureLayout_) history::unpackGroupAt<history::Failure>(h + failAt_, bs); // else plasticRot stays 0
		Quat Da = history::unpackQuat(h + kCore + history::kRotA), Db = history::unpackQuat(h + kCore + history::kRotB);
		if (boundPass_) { // setup or formation pass: every bond enters the frequency bound
			const int nlocal = atom->nlocal;
			double ima, iIa, imb, iIb, rowsA[2] = { 0, 0 }, rowsB[2] = { 0, 0 };
			inverseRootInertia(a, tag[a], tag[b], ima, iIa);
			inverseRootInertia(b, tag[a], tag[b], imb, iIb);
			accumulateFrequencyBound(bs, ima, iIa, imb, iIb, rowsA, rowsB);
			if (a < nlocal) { rows_[2 * a] += rowsA[0]; rows_[2 * a + 1] += rowsA[1]; ++nBondsLocal_; }
			if (b < nlocal) { rows_[2 * b] += rowsB[0]; rows_[2 * b + 1] += rowsB[1]; }
		}
		const double now = static_cast<double>(update->ntimestep);
		if (sd.shearupdate && now > h[kStep]) {
			// slip step from the stresses of the previous step, with the rotations of that step
			// (as YADE's AnisoBondSlip after that step's forces): d_p for this step's force
			if (slipPass_ && h[kCore + history::offset::tau0] > 0) {
				const Vec3 dp0 = bs.plasticDisp;
				if (slipFused_) slipFusedStep(h, bs, a, b, Da, Db);
				else slip(h, bs, a, b, Da, Db);
				if (energyC_) dDp_ = bs.plasticDisp - dp0;
				if (failureLayout_ && bs.reformDistance > 0 && needsReform(bs)) reformBond(h, bs, a, b, Da, Db);
			}
			advanceBondRotations(h, a, b, Da, Db, now);
		}

		const double rmax = 0.99 * contactDistance_ * sd.radsum;
		if (sd.rsq > rmax * rmax) {
			char what[300];
			snprintf(what, sizeof(what), "stretched to r = %g > 0.99 * contact_distance_factor * (ri+rj) = %g; beyond the "
			         "neighbour cutoff the bond would be lost. Increase contact_distance_factor (pair_style ... aniso_bond contact_distance_factor c)",
			         std::sqrt(sd.rsq), rmax);
			fail(tag[a], tag[b], what);
		}

		if (nbOn_ && timePass_ && h[failAt_ + offsetOf(history::offset::failureMode)] == -1) // new neighbours: released
			return releaseBond(sd, h, bs, a, b, iIsA, Da, Db, i_forces, j_forces);
		BondResponse out;
		if (lean_) {
			evaluateForces(ForceView(h + kCore), vec(x[a]), vec(x[b]), Da, Db, out); // the same template, no copy
		} else if (fusedLean_) {
			evaluateForces(SlipForceView(h + kCore), vec(x[a]), vec(x[b]), Da, Db, out); // the record's bits, no copy
		} else if (!failureLayout_) {
			if (!energyC_) evaluateForces(bs, vec(x[a]), vec(x[b]), Da, Db, out); // force, torques only: no diagnostics needed here
			else {
				evaluate(bs, vec(x[a]), vec(x[b]), Da, Db, out);
				tallyBond(h, bs, out, Vec3::Zero(), false, a);
			}
		} else if (failureStepOf(h, bs, a, b, Da, Db, out)) { // broke in this step: from now on a contact
			return contactForce(sd, h, a, b, iIsA, i_forces, j_forces, true);
		}
		if (slipPass_) addStress(a, b, out.force); // Love-Weber stresses of the local atoms
		if (failureActive_ && a < atom->nlocal) ++nIntactLocal_; // counted for the report of a failure scene only
		apply(iIsA, out.force, out.torqueA, out.torqueB, i_forces, j_forces);
		return true;
	}

	// Response of an intact bond of a failure scene (the Failure block unpacked in bs):
	// elastic response, then crystal_bond::failureStep (moments capped by plastic bending and
	// twisting, breakage in tension or at the rotation limit). A time step stores the new
	// failure state; a setup or compute-only pass evaluates it on a copy and changes nothing.
	// Returns true when the bond broke in this step (then it is a contact from now on).
	__attribute__((noinline)) bool failureStepOf(double* h, crystal_bond::BondRecord& bs, int a, int b, const crystal_bond::Quat& Da,
	                                             const crystal_bond::Quat& Db, crystal_bond::BondResponse& out)
	{
		using namespace crystal_bond;
		double** x = atom->x;
		evaluate(bs, vec(x[a]), vec(x[b]), Da, Db, out);
		FailureState st{ bs.plasticRot, bs.plasticRotAcc, BondMode::Intact };
		const BondMode m = failureStep(bs, st, bs.failureParams(), out);
		if (energyC_) {
			const Vec3 dPsiP = st.plasticRot - bs.plasticRot;
			bs.plasticRot    = st.plasticRot; // (bs is scratch) energy.hpp reads the new psi_p
			tallyBond(h, bs, out, dPsiP, m != BondMode::Intact, a);
		}
		if (!timePass_) return false;
		double* const hf = h + failAt_;
		history::detail::put(st.plasticRot, hf + offsetOf(history::offset::plasticRot));
		hf[offsetOf(history::offset::plasticRotAcc)] = st.plasticRotAcc;
		if (m == BondMode::Intact) return false;
		hf[offsetOf(history::offset::failureMode)] = static_cast<int>(m);
		h[kFlag]                                    = kBroken;
		if (a < atom->nlocal) { ++nBreaksRunLocal_; ++nBreaksSinceBound_; }
		return true;
	}

	// --- New neighbours (issue 8, item 3) -------------------------------------------------
	// The rule of crystal_bond/reform.hpp, as YADE's AnisoBondSlip applies it (docs/theory.md
	// "New neighbours", docs/liggghts.md "New neighbours"): a particle that re-forms one of its
	// bonds in a step updates its neighbourhood: its bonds beyond the bonding distance are
	// released (no crack), its unbonded pairs within it are bonded (never across a crack),
	// stress-free in shear with the contact's normal force (neighbourBondStart), Gamma the mean
	// of the particles' bonds (inheritedSlip). Setting: pair_style ... neighbour_distance f
	// (YADE's AnisoBondSlip.neighbourDistance: 0 off, the default; < 0 the formation factor
	// bond_distance_factor; > 0 a factor on ri + rj).
	// Sequence: YADE decides after the forces of step n (AnisoBondSlip), at the geometry of step
	// n; here the slip step of step n runs at the start of pass n+1 (see reformBond). So when the
	// rule is on, the start of each time pass (neighbourPass, end of beginPass) first runs, for
	// every bond of the neighbour list, what bondForce would run at its start (slip step,
	// re-forming, rotation update), which tells every local atom whether it re-formed a bond;
	// the flags, the atoms' slip sums and current crystal orientations go to the ghosts (forward
	// communication), and every processor applies the rule to its list entries at the geometry
	// of step n, x - dt v. Both processors that hold a pair across their boundary (newton off)
	// take the same decision from the same inputs. Then the pass computes the forces: a bond
	// released in this pass leaves as a break would (its mid-step energy to reformDissip, then
	// a contact with the bond's stiffness while its faces touch: pair flag kReleased), a new bond
	// acts from this pass on, as YADE's from step n+1. Steps in which no particle re-formed cost
	// one MPI_Allreduce; a deck without neighbour_distance runs none of this.
	static constexpr double kReleased = 4; // released by the rule, faces touching since: contact with the bond's stiffness; may bond again
	double           neighbourDistance_ = 0;     // the setting
	bool             nbOn_              = false; // the rule is on (neighbour_distance != 0)
	bool             nbPass_            = false; // neighbourPass ran the bonds' slip steps in this pass
	double           nbFactor_          = 0;     // bonding distance factor
	FixPropertyAtom* fixNb_             = nullptr; // per atom: re-formed flag, # slipping bonds, sum Gamma, crystal orientation w x y z
	std::unordered_map<const double*, crystal_bond::Vec3> nbPending_; // d_p change of this pass per bond (energy bookkeeping)
	bigint           nbReleasedRun_ = 0, nbNewRun_ = 0, nbUpdatesRun_ = 0; // this run, counted by the owner of a
	struct NbSlip { int atom, partner; double gamma; };
	std::vector<NbSlip> nbSlip_;

	void neighboursPostSettings()
	{
		nbOn_ = neighbourDistance_ != 0;
		if (!nbOn_) return;
		fixNb_ = static_cast<FixPropertyAtom*>(modify->find_fix_property("anisoBondNeighbours", "property/atom", "vector", 7, 0, "aniso_bond", false));
		if (!fixNb_) {
			const char* fixarg[15] = { "aniso_bond_neighbours", "all", "property/atom", "anisoBondNeighbours", "vector", "yes", "yes", "no",
			                           "0", "0", "0", "1", "0", "0", "0" };
			fixNb_ = modify->add_fix_property_atom(15, const_cast<char**>(fixarg), "aniso_bond");
		}
	}

	void attachNeighbours()
	{
		try {
			crystal_bond::validateNeighbourDistance(neighbourDistance_, "cohesion model aniso_bond");
		} catch (const std::invalid_argument& e) {
			error->all(FLERR, e.what());
		}
		if (!nbOn_) return;
		bool reforms = false;
		for (int t = 1; t <= atom->ntypes; ++t) reforms |= fixMat_->has(t) && fixMat_->reformDistance(t) > 0;
		if (!reforms || !failureLayout_ || !slipLayout_)
			error->all(FLERR, "cohesion model aniso_bond: neighbour_distance needs re-forming bonds (a fix crystal/material type with tau0 > 0 "
			                  "and reformDistance > 0, defined before pair_style): a particle updates its neighbourhood when it re-forms a bond");
		nbFactor_ = neighbourDistance_ < 0 ? bondDistance_ : neighbourDistance_;
		if (!(contactDistance_ > nbFactor_))
			error->all(FLERR, "cohesion model aniso_bond: neighbour_distance must be below contact_distance_factor (the pairs within the "
			                  "bonding distance must be in the neighbour lists)");
		fixNb_ = static_cast<FixPropertyAtom*>(modify->find_fix_property("anisoBondNeighbours", "property/atom", "vector", 7, 0, "cohesion model aniso_bond"));
	}

	void takePendingSlip(const double* h)
	{
		const auto it = nbPending_.find(h);
		if (it != nbPending_.end()) dDp_ = it->second;
	}

	bool reformsType(int t) const { return fixMat_->has(t) && fixMat_->reformDistance(t) > 0; }

	// at the end of beginPass (collective: every processor calls it in every pass)
	void neighbourPass()
	{
		using namespace crystal_bond;
		nbPass_ = false;
		if (update->setupflag) nbReleasedRun_ = nbNewRun_ = nbUpdatesRun_ = 0;
		double**  nb = fixNb_->array_atom;
		const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
		if (formingNow_) { // bonds form now with the crystal orientations: the atoms' orientations start from them
			double** q = fixOri_->array_atom;
			for (int k = 0; k < nall; ++k) {
				if (!fixMat_->has(atom->type[k])) continue;
				try {
					history::packQuat(checkedOrientation(Quat(q[k][0], q[k][1], q[k][2], q[k][3]), "crystalOrientation"), nb[k] + 3);
				} catch (const std::invalid_argument& e) {
					fail(atom->tag[k], atom->tag[k], e.what());
				}
			}
			return;
		}
		if (!slipPass_) return;
		nbPass_ = true;
		nbPending_.clear();
		PairGran*  pg   = static_cast<PairGran*>(force->pair);
		NeighList* list = pg->list;
		NeighList* hl   = pg->listgranhistory;
		const int  dnum = pg->dnum();
		const int* tag  = atom->tag;
		double**   x    = atom->x;
		double*    rad  = atom->radius;
		const double cd2 = neighbor->contactDistanceFactor * neighbor->contactDistanceFactor;
		const double now = static_cast<double>(update->ntimestep);
		for (int k = 0; k < nall; ++k) nb[k][0] = 0;
		// visit every list entry that the pass will evaluate (within the contact distance)
		auto each = [&](auto&& fn) {
			if (!list || !hl) return;
			for (int ii = 0; ii < list->inum; ++ii) {
				const int i    = list->ilist[ii];
				double*   hall = hl->firstdouble[i];
				if (!hall) continue;
				const int* jl = list->firstneigh[i];
				for (int jj = 0; jj < list->numneigh[i]; ++jj) {
					const int    j  = jl[jj] & NEIGHMASK;
					const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
					const double rs = rad[i] + rad[j];
					if (!(dx * dx + dy * dy + dz * dz < cd2 * rs * rs)) continue;
					const bool iIsA = tag[i] < tag[j];
					fn(hall + static_cast<size_t>(jj) * dnum + histOffset_, iIsA ? i : j, iIsA ? j : i);
				}
			}
		};
		// 1. what bondForce runs at its start, for every bond: slip step, re-forming, rotations
		bigint reformed = 0;
		each([&](double* h, int a, int b) {
			if (h[kFlag] != kBonded || !(now > h[kStep])) return;
			BondRecord& bs     = scratch_;
			const double layout = h[kCore + history::offset::layout];
			if (layout != kLayoutVersion) failLayout(tag[a], tag[b], layout);
			history::unpackGroup<history::Force, history::Fixed>(h + kCore, bs);
			history::detail::get(h + kCore + history::offset::plasticDisp, bs.plasticDisp);
			history::unpackGroupAt<history::Failure>(h + failAt_, bs);
			Quat Da = history::unpackQuat(h + kCore + history::kRotA), Db = history::unpackQuat(h + kCore + history::kRotB);
			if (energyMemory_) loadMemory(h);
			dDp_.setZero();
			if (h[kCore + history::offset::tau0] > 0) {
				const Vec3 dp0 = bs.plasticDisp;
				if (slipFused_) slipFusedStep(h, bs, a, b, Da, Db);
				else slip(h, bs, a, b, Da, Db);
				if (energyC_) dDp_ = bs.plasticDisp - dp0;
				if (bs.reformDistance > 0 && needsReform(bs)) {
					reformBond(h, bs, a, b, Da, Db);
					if (a < nlocal) nb[a][0] = 1;
					if (b < nlocal) nb[b][0] = 1;
					++reformed;
				}
			}
			advanceBondRotations(h, a, b, Da, Db, now);
			if (energyMemory_) { // reformBond may have carried the memory over to the new bond
				double* hm = h + energyAt_;
				for (int k = 0; k < 3; ++k) { hm[k] = mem_.force[k]; hm[3 + k] = mem_.moment[k]; }
				hm[6] = static_cast<double>(mem_.step);
			}
			if (energyC_) nbPending_[h] = dDp_;
		});
		bigint any = 0;
		MPI_Allreduce(&reformed, &any, 1, MPI_LMP_BIGINT, MPI_SUM, world);
		if (any > 0) {
			// new bonds: the critical time step from all bonds again, and checked (as YADE's guard
			// recomputes its bound at every bond change); collective
			bigint made = updateNeighbourhoods(each), all = 0;
			MPI_Allreduce(&made, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
			if (all > 0) neighbourBound(each);
		}
		// 2. the atoms' crystal orientations to this step (for new bonds of the next step), with
		// the increments the bonds' rotations got
		for (int k = 0; k < nlocal; ++k) {
			const Quat Q = history::advanceRotation(history::unpackQuat(nb[k] + 3), history::unpackQuat(&inc_[4 * static_cast<size_t>(k)]));
			history::packQuat(Q, nb[k] + 3);
		}
		if (update->ntimestep == update->laststep) reportNeighbours();
	}

	// returns the number of new bonds counted here (by the owner of a)
	template <class Each>
	bigint updateNeighbourhoods(Each& each)
	{
		using namespace crystal_bond;
		double**  nb = fixNb_->array_atom;
		const int nlocal = atom->nlocal;
		const int* type = atom->type;
		const int* tag  = atom->tag;
		double**   x    = atom->x;
		double**   v    = atom->v;
		double*    rad  = atom->radius;
		const double dt  = update->dt;
		const double now = static_cast<double>(update->ntimestep);
		// the local atoms' slip sums (bonds with tau0 > 0, after this step's slip and re-forming,
		// before any new bond), added in partner-tag order: the same bits under any layout
		nbSlip_.clear();
		each([&](double* h, int a, int b) {
			if (h[kFlag] != kBonded || !(h[kCore + history::offset::tau0] > 0)) return;
			const double gm = h[kCore + history::offset::slipGamma];
			if (a < nlocal) nbSlip_.push_back({ a, tag[b], gm });
			if (b < nlocal) nbSlip_.push_back({ b, tag[a], gm });
		});
		std::sort(nbSlip_.begin(), nbSlip_.end(), [](const NbSlip& p, const NbSlip& q) { return p.atom != q.atom ? p.atom < q.atom : p.partner < q.partner; });
		for (int k = 0; k < nlocal; ++k) nb[k][1] = nb[k][2] = 0;
		for (const NbSlip& e : nbSlip_) { nb[e.atom][1] += 1; nb[e.atom][2] += e.gamma; }
		for (int k = 0; k < nlocal; ++k) nbUpdatesRun_ += nb[k][0] != 0;
		fixNb_->do_forward_comm(); // flags, slip sums and orientations of the ghosts (collective)
		bigint made = 0;
		each([&](double* h, int a, int b) {
			if (nb[a][0] == 0 && nb[b][0] == 0) return;
			if (!reformsType(type[a]) || !reformsType(type[b])) return;
			const Vec3   xa = vec(x[a]) - dt * vec(v[a]), xb = vec(x[b]) - dt * vec(v[b]); // step n (see reformBond)
			const Vec3   l  = xb - xa;
			const double L  = l.norm(), ra = rad[a], rb = rad[b];
			const bool   within = withinBondingDistance(L, ra, rb, nbFactor_);
			double* const hf   = h + failAt_;
			const double  flag = h[kFlag];
			if (flag == kBonded) {
				double& mode = hf[offsetOf(history::offset::failureMode)];
				if (!within && mode == 0) {
					mode = -1; // released in this pass (releaseBond)
					if (a < nlocal) ++nbReleasedRun_;
				}
				return;
			}
			if (!within || (flag != kUnbonded && flag != kReleased)) return; // never across a crack
			// what the pair's contact applied in step n (zero with a gap) and stores
			Vec3   F = Vec3::Zero();
			double E = 0;
			const double delta = ra + rb - L;
			const double mu    = std::min(fixMat_->friction(type[a]), fixMat_->friction(type[b]));
			if (delta > 0 && L > 0) {
				ContactParams cp;
				if (flag == kReleased) {
					BondRecord& old = scratch_;
					history::unpackGroup<history::Force, history::Fixed>(h + kCore, old);
					cp = brokenBondContactParams(old, mu);
				} else {
					const BondMaterial &ma = fixMat_->material(type[a]), &mb = fixMat_->material(type[b]);
					cp = pairContactParams(ma.C.C11, ma.C.C44, mb.C.C11, mb.C.C44, ra, rb, radiusFactor_, mu);
				}
				const int  o = offsetOf(history::offset::contactShear);
				const Vec3 shear(hf[o], hf[o + 1], hf[o + 2]);
				const double Fn = cp.kn * delta;
				F = Fn * (l / L) + shear;
				E = contactSpringEnergy(cp, Fn, shear);
			}
			BondRecord r;
			try {
				BondGeometryOptions opt;
				opt.radiusFactor = radiusFactor_;
				const Quat Qa = history::unpackQuat(nb[a] + 3), Qb = history::unpackQuat(nb[b] + 3);
				r = formBond<BondRecord>(fixMat_->material(type[a]), fixMat_->material(type[b]), xa, xb, ra, rb, Qa, Qb, opt);
				setSlipParameters(r, fixMat_->hardening(type[a]), fixMat_->hardening(type[b]), fixMat_->crystalConstants(type[a]),
				                  fixMat_->crystalConstants(type[b]), checkedOrientation(Qa, "a"), checkedOrientation(Qb, "b"));
				setFailureParameters(r, fixMat_->failure(type[a]), fixMat_->failure(type[b]), fixMat_->reformDistance(type[a]),
				                     fixMat_->reformDistance(type[b]));
			} catch (const std::invalid_argument& e) {
				fail(tag[a], tag[b], (std::string("new neighbour: ") + e.what()).c_str());
			}
			const NeighbourBondStart st = neighbourBondStart(r, F, E);
			r.plasticDisp = r.plasticDisp0 = st.plasticDisp;
			r.slipGamma   = r.tau0 > 0 ? inheritedSlip(static_cast<int>(nb[a][1]), nb[a][2], static_cast<int>(nb[b][1]), nb[b][2]) : 0.0;
			// the new bond acts from this pass on: its rotations advance to this step now (and it
			// has no slip step in this pass: YADE's new bond slips first after its first force)
			r.rotA = advanced(a, Quat::Identity());
			r.rotB = advanced(b, Quat::Identity());
			history::packGroup<history::Force>(r, h + kCore);
			history::packGroup<history::Slip>(r, h + kCore);
			history::packGroupAt<history::Failure>(r, h + failAt_);
			resetFused(h);
			h[kFlag] = kBonded;
			h[kStep] = now;
			if (energyMemory_) { // the force the pair applied in step n, in the bond's convention (reform.hpp)
				double* hm = h + energyAt_;
				for (int k = 0; k < 3; ++k) { hm[k] = st.memoryForce[k]; hm[3 + k] = 0; }
				hm[6] = now - 1;
			}
			if (energyC_) {
				nbPending_[h] = st.slipIncrement;
				if (a < nlocal) energyC_->local[ComputeAnisoBondEnergy::Reform] += st.swapEnergy;
			}
			if (a < nlocal) { ++nbNewRun_; ++made; --nBreaksSinceBound_; } // one more bond for the bound pass' count
		});
		return made;
	}

	// the Gershgorin bound of all bonds (the bound pass' rows, crystal_bond::accumulateFrequencyBound),
	// with the bonds to be released in this pass still in (on the safe side); then checkTimestep
	template <class Each>
	void neighbourBound(Each& each)
	{
		using namespace crystal_bond;
		const int  nlocal = atom->nlocal;
		const int* tag    = atom->tag;
		std::vector<double> rows(2 * static_cast<size_t>(nlocal), 0.0);
		each([&](double* h, int a, int b) {
			if (h[kFlag] != kBonded) return;
			BondRecord& bs = scratch_;
			history::unpackGroup<history::Force, history::Fixed>(h + kCore, bs);
			history::detail::get(h + kCore + history::offset::plasticDisp, bs.plasticDisp);
			history::unpackGroupAt<history::Failure>(h + failAt_, bs);
			double ima, iIa, imb, iIb, rowsA[2] = { 0, 0 }, rowsB[2] = { 0, 0 };
			inverseRootInertia(a, tag[a], tag[b], ima, iIa);
			inverseRootInertia(b, tag[a], tag[b], imb, iIb);
			accumulateFrequencyBound(bs, ima, iIa, imb, iIb, rowsA, rowsB);
			if (a < nlocal) { rows[2 * a] += rowsA[0]; rows[2 * a + 1] += rowsA[1]; }
			if (b < nlocal) { rows[2 * b] += rowsB[0]; rows[2 * b + 1] += rowsB[1]; }
		});
		if (fixVol_) fixVol_->addFrequencyBound(rows); // volumetric term: the sites of the new bonds (collective)
		double w2 = 0, w2all = 0;
		for (double r : rows) w2 = std::max(w2, r);
		MPI_Allreduce(&w2, &w2all, 1, MPI_DOUBLE, MPI_MAX, world);
		criticalDt_ = criticalTimeStepFromBound(w2all);
		checkTimestep();
	}

	// a bond the rule released in this pass: it leaves as a break would, without a crack (its
	// mid-step energy booked as reformDissip, YADE's law), then the contact of its faces
	bool releaseBond(SurfacesCloseData& sd, double* h, crystal_bond::BondRecord& bs, int a, int b, bool iIsA, const crystal_bond::Quat& Da,
	                 const crystal_bond::Quat& Db, ForceData& i_forces, ForceData& j_forces)
	{
		using namespace crystal_bond;
		typedef ComputeAnisoBondEnergy EC;
		double** x = atom->x;
		if (energyC_) {
			BondResponse out;
			evaluate(bs, vec(x[a]), vec(x[b]), Da, Db, out);
			double* t = energyC_->local;
			const double br = t[EC::Breakage];
			tallyBond(h, bs, out, Vec3::Zero(), true, a);
			t[EC::Reform] += t[EC::Breakage] - br;
			t[EC::Breakage] = br;
		}
		double* const hf = h + failAt_;
		hf[offsetOf(history::offset::failureMode)] = 0;
		const int o = offsetOf(history::offset::contactShear);
		hf[o] = hf[o + 1] = hf[o + 2] = 0;
		h[kFlag] = kReleased;
		if (a < atom->nlocal) {
			++nBreaksSinceBound_;
			if (boundPass_) --nBondsLocal_; // counted above in this pass
		}
		return releasedContact(sd, h, a, b, iIsA, i_forces, j_forces, true);
	}

	// the contact of a released pair: that of a broken bond whose faces touch since (the bond's
	// stiffness; contactForce with kBroken), booked as reformDissip instead of breakage, no
	// crack: once apart it is an unbonded pair again (YADE drops the interaction)
	bool releasedContact(SurfacesCloseData& sd, double* h, int a, int b, bool iIsA, ForceData& i_forces, ForceData& j_forces, bool justReleased)
	{
		typedef ComputeAnisoBondEnergy EC;
		double* t = energyC_ ? energyC_->local : nullptr;
		const double br   = t ? t[EC::Breakage] : 0;
		const bigint seen = nBrokenSeenLocal_;
		h[kFlag] = kBroken;
		const bool r = contactForce(sd, h, a, b, iIsA, i_forces, j_forces, justReleased);
		h[kFlag] = h[kFlag] == kBrokenOpen ? kUnbonded : kReleased;
		nBrokenSeenLocal_ = seen; // not a broken pair
		if (t) {
			t[EC::Reform] += t[EC::Breakage] - br;
			t[EC::Breakage] = br;
		}
		return r;
	}

	void reportNeighbours()
	{
		bigint mine[3] = { nbReleasedRun_, nbNewRun_, nbUpdatesRun_ }, all[3] = { 0, 0, 0 };
		MPI_Allreduce(mine, all, 3, MPI_LMP_BIGINT, MPI_SUM, world);
		if (comm->me != 0) return;
		char msg[300];
		snprintf(msg, sizeof(msg), "aniso_bond: step %lld: new neighbours: %lld bonds released and %lld new bonds formed during this run "
		         "(%lld neighbourhood updates)\n", (long long)update->ntimestep, (long long)all[0], (long long)all[1], (long long)all[2]);
		if (screen) fputs(msg, screen);
		if (logfile) fputs(msg, logfile);
	}
	// --- end new neighbours ---
};

} // namespace ContactModels
} // namespace LIGGGHTS

#endif // COHESION_MODEL_ANISO_BOND_H_
#endif
