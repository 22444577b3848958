/* fix crystal/material -- per-atom-type cubic crystal constants for the aniso_bond
   cohesion model (liggghts_models/cohesion_model_aniso_bond.h). Header-only; part of the
   crystal-dem project, not of LIGGGHTS.

   Syntax:
     fix ID all crystal/material type T C11 v C12 v C44 v [formulation imposed|emergent]
                                 [aspectN a] [aspectS a] [bending_factor f] [twisting_factor f]
                                 [tau0 v] [hardening perfect|linear|voce] [h0 v] [tauSat v]
                                 [crystal_constants C11 C12 C44]
                                 [tensileStrength v] [bendingStrength v] [twistingStrength v]
                                 [rotationLimit v] [friction v] [reformDistance v]
                                 [T v] [Tref v] [Q v] [gamma0Dot v] [m v] [s0 v] [h v] [r0 v] [p v]
                                 [tauN v] [tauS v]        (creep, see creepLaw below)
                                 [type T2 ...]
   Failure, contact and re-forming (issue 8; names and meaning of YADE's CubicCrystalMat,
   crystal_bond/failure.hpp, contact.hpp, reform.hpp): tensileStrength [Pa] (bond breaks when
   the normal traction passes it), bendingStrength, twistingStrength [Pa] (outer-fibre
   stresses of the yield moments; plastic bending/twisting beyond), rotationLimit [rad]
   (breakage at this accumulated plastic rotation), all 0 by default (mode off); friction
   (Coulomb coefficient of broken and unbonded touching pairs, default 0.5 as YADE's; a pair
   takes the smaller of its two types'); reformDistance (fraction of the bond radius; a
   slipping bond re-forms after slipping that far; 0 = never). Any strength or reformDistance
   > 0 in some type switches on the failure state and the contacts (the history then holds
   the Failure block of crystal_bond/state.hpp); without them nothing of it is stored or
   computed.
   Slip (issue 8; the parameters of YADE's CubicCrystalMat): tau0 the critical resolved shear
   stress [Pa] (0, the default: no slip, nothing is computed for slip), hardening law with h0
   [Pa] and tauSat [Pa] (crystal_bond::validate(Hardening)), crystal_constants the single
   crystal's C11 C12 C44 [Pa] used as local moduli by the return mapping (default, or all
   zero: the contact-level C11 C12 C44).
   Constants are contact-level C* in Pa (see crystal_bond/stiffness.hpp). Every atom type
   that takes part in a bond needs a block. The constants are validated by crystal_bond
   (Born criteria, finite aspects) and an invalid set stops the run with crystal_bond's
   message; every value must be a finite number ('nan', 'inf' are refused here).
   Not stored in restart files: repeat the fix after read_restart.

   The fix also ends every run with a WARNING when the aniso_bond model took part in the run,
   the run reached or passed bond_step, and no bond exists in the whole system (none formed
   at bond_step, none came from a restart file): the bond_step was never reached, or no pair
   was within bond_distance_factor at it (issue 7, item 8). */

#ifdef FIX_CLASS

FixStyle(crystal/material,FixCrystalMaterial)

#else

#ifndef LMP_FIX_CRYSTAL_MATERIAL_H
#define LMP_FIX_CRYSTAL_MATERIAL_H

#include <crystal_bond/contact.hpp>
#include <crystal_bond/creep.hpp>
#include <crystal_bond/failure.hpp>
#include <crystal_bond/hardening.hpp>
#include <crystal_bond/reform.hpp>
#include <crystal_bond/stiffness.hpp>

#include "atom.h"
#include "error.h"
#include "fix.h"
#include "update.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace LAMMPS_NS {

class FixCrystalMaterial : public Fix {
public:
	FixCrystalMaterial(class LAMMPS* lmp, int narg, char** arg) : Fix(lmp, narg, arg)
	{
		const int ntypes = atom->ntypes;
		mats_.assign(ntypes + 1, crystal_bond::BondMaterial());
		hard_.assign(ntypes + 1, crystal_bond::Hardening());
		crystal_.assign(ntypes + 1, crystal_bond::CubicConstants{ 0, 0, 0 });
		set_.assign(ntypes + 1, 0);
		fail_.assign(ntypes + 1, crystal_bond::FailureParams());
		friction_.assign(ntypes + 1, 0.5);
		reform_.assign(ntypes + 1, 0.0);
		creep_.assign(ntypes + 1, crystal_bond::CreepLaw());
		creepSet_.assign(ntypes + 1, 0);
		int iarg = 3;
		if (iarg >= narg) error->all(FLERR, "fix crystal/material: expected 'type T C11 v C12 v C44 v ...'");
		while (iarg < narg) {
			if (strcmp(arg[iarg], "type") != 0 || iarg + 1 >= narg)
				error->all(FLERR, (std::string("fix crystal/material: expected 'type T', got '") + arg[iarg] + "'").c_str());
			const int t = static_cast<int>(number(arg[iarg + 1], "type"));
			if (t < 1 || t > ntypes)
				error->all(FLERR, (std::string("fix crystal/material: atom type ") + arg[iarg + 1] + " out of range 1.." + std::to_string(ntypes)).c_str());
			iarg += 2;
			crystal_bond::BondMaterial m;
			crystal_bond::Hardening    h;
			crystal_bond::CubicConstants cc{ 0, 0, 0 };
			crystal_bond::FailureParams  fp;
			double                       friction = 0.5, reformDistance = 0;
			crystal_bond::CreepLaw       creep;
			bool                         gotCreep = false;
			bool got[3] = { false, false, false };
			while (iarg < narg && strcmp(arg[iarg], "type") != 0) {
				const std::string key = arg[iarg];
				if (iarg + 1 >= narg) error->all(FLERR, ("fix crystal/material: keyword '" + key + "' needs a value").c_str());
				const char* val = arg[iarg + 1];
				if (key == "C11") { m.C.C11 = number(val, "C11"); got[0] = true; }
				else if (key == "C12") { m.C.C12 = number(val, "C12"); got[1] = true; }
				else if (key == "C44") { m.C.C44 = number(val, "C44"); got[2] = true; }
				else if (key == "aspectN") m.aspectN = number(val, "aspectN");
				else if (key == "aspectS") m.aspectS = number(val, "aspectS");
				else if (key == "bending_factor") m.bendingFactor = number(val, "bending_factor");
				else if (key == "twisting_factor") m.twistingFactor = number(val, "twisting_factor");
				else if (key == "tau0") h.tau0 = number(val, "tau0");
				else if (key == "h0") h.h0 = number(val, "h0");
				else if (key == "tauSat") h.tauSat = number(val, "tauSat");
				else if (key == "tensileStrength") fp.tensileStrength = number(val, "tensileStrength");
				else if (key == "bendingStrength") fp.bendingStrength = number(val, "bendingStrength");
				else if (key == "twistingStrength") fp.twistingStrength = number(val, "twistingStrength");
				else if (key == "rotationLimit") fp.rotationLimit = number(val, "rotationLimit");
				else if (key == "friction") friction = number(val, "friction");
				else if (key == "reformDistance") reformDistance = number(val, "reformDistance");
				else if (key == "hardening") {
					try { h.law = crystal_bond::parseHardeningLaw(val); }
					catch (const std::invalid_argument& e) { error->all(FLERR, (std::string("fix crystal/material: ") + e.what()).c_str()); }
				} else if (key == "crystal_constants") {
					if (iarg + 3 >= narg) error->all(FLERR, "fix crystal/material: crystal_constants needs three values C11 C12 C44");
					cc = { number(arg[iarg + 1], "crystal_constants C11"), number(arg[iarg + 2], "crystal_constants C12"),
					       number(arg[iarg + 3], "crystal_constants C44") };
					iarg += 2; // + 2 below
				}
				else if (key == "formulation") {
					try { m.formulation = crystal_bond::parseFormulation(val); }
					catch (const std::invalid_argument& e) { error->all(FLERR, (std::string("fix crystal/material: ") + e.what()).c_str()); }
				} else if (creepKeyword(key, val, creep)) gotCreep = true;
				else
					error->all(FLERR, ("fix crystal/material: unknown keyword '" + key + "' (C11 C12 C44 formulation aspectN aspectS bending_factor twisting_factor tau0 hardening h0 tauSat crystal_constants tensileStrength bendingStrength twistingStrength rotationLimit friction reformDistance; creep: T Tref Q gamma0Dot m s0 h r0 p tauN tauS)").c_str());
				iarg += 2;
			}
			if (!got[0] || !got[1] || !got[2])
				error->all(FLERR, ("fix crystal/material: type " + std::to_string(t) + " needs all of C11, C12, C44").c_str());
			const std::string who = "fix crystal/material type " + std::to_string(t);
			try {
				crystal_bond::validate(m, who);
				// as YADE's CubicCrystalMat: tau0 >= 0 (0 = no slip); a slipping material's
				// hardening and crystal constants are validated by the core
				if (!(h.tau0 >= 0)) throw std::invalid_argument(who + ": tau0 must be finite and >= 0 (0 = no slip)");
				if (h.tau0 > 0) crystal_bond::validate(h, who);
				const bool ccZero = cc.C11 == 0 && cc.C12 == 0 && cc.C44 == 0;
				if (!ccZero) {
					if (!(cc.C11 > 0 && cc.C12 > 0 && cc.C44 > 0)) throw std::invalid_argument(who + ": crystal_constants must be > 0 (or all zero)");
					crystal_bond::validate(cc, who + " crystal_constants");
				} else
					cc = m.C; // the contact-level constants
				// failure, contact and re-forming: the core's checks (YADE's CubicCrystalMat runs the same)
				crystal_bond::validate(fp, who);
				crystal_bond::validate(crystal_bond::ContactParams{ 0, 0, friction }, who + " friction");
				crystal_bond::validateReformDistance(reformDistance, who);
				if (reformDistance > 0 && !(h.tau0 > 0))
					throw std::invalid_argument(who + ": reformDistance > 0 needs tau0 > 0 (only slipping bonds re-form)");
			} catch (const std::invalid_argument& e) {
				error->all(FLERR, e.what());
			}
			setCreep(t, creep, gotCreep, who);
			mats_[t] = m;
			hard_[t] = h;
			crystal_[t] = cc;
			fail_[t]     = fp;
			friction_[t] = friction;
			reform_[t]   = reformDistance;
			set_[t]  = 1;
		}
	}

	int setmask() override { return 0; }

	// called by the aniso_bond model after each pass that counted all bonds (setup of a run,
	// formation): the number of bonds in the whole system (same on all processors)
	void noteBonds(bigint nBonds, bigint bondStep, bigint step)
	{
		nBonds_     = nBonds;
		bondStep_   = bondStep;
		noteStep_   = step;
		noted_      = true;
	}

	void post_run() override
	{
		// only if the model reported during this run (it may have been replaced since)
		if (!noted_ || noteStep_ < update->firststep || nBonds_ != 0 || update->ntimestep < bondStep_) return;
		char msg[600];
		snprintf(msg, sizeof(msg), "aniso_bond: the run ended at step %lld, at or after bond_step %lld, and no bond exists "
		         "(none formed at bond_step, none read from a restart file): bonds form only at the force evaluation of step "
		         "bond_step, between particles within bond_distance_factor * (ri + rj); check bond_step (the run must include it) "
		         "and bond_distance_factor", (long long)update->ntimestep, (long long)bondStep_);
		error->warning(FLERR, msg);
	}

	bool has(int type) const { return type >= 1 && type < (int)set_.size() && set_[type]; }
	const crystal_bond::BondMaterial& material(int type) const { return mats_[type]; }
	const crystal_bond::Hardening& hardening(int type) const { return hard_[type]; }
	const crystal_bond::CubicConstants& crystalConstants(int type) const { return crystal_[type]; }
	// some type slips (tau0 > 0): the model then keeps per-atom stresses
	bool anySlip() const
	{
		for (size_t t = 1; t < set_.size(); ++t)
			if (set_[t] && hard_[t].tau0 > 0) return true;
		return false;
	}
	int ntypes() const { return (int)mats_.size() - 1; }
	const crystal_bond::FailureParams& failure(int type) const { return fail_[type]; }
	double friction(int type) const { return friction_[type]; }
	double reformDistance(int type) const { return reform_[type]; }
	// some type has a strength or re-forms: the model then keeps the Failure block of the
	// state table (plastic rotation, mode, contact spring, re-forming) and computes contacts
	bool anyFailure() const
	{
		for (size_t t = 1; t < set_.size(); ++t)
			if (set_[t] && (fail_[t].any() || fail_[t].rotationLimit > 0 || reform_[t] > 0)) return true;
		return false;
	}

	// Creep (issue 10): the time-dependent law of crystal_bond/creep.hpp per type, with the
	// names of YADE's AnisoBondCreep: T Tref [K], Q [J/mol], gamma0Dot [1/s], m, s0 [Pa], h [Pa],
	// r0 [Pa/s], p, tauN tauS [s]. A type with any of them creeps (validated by the core:
	// "temperature T must be finite and > 0 K", "activation energy Q must be finite and >= 0",
	// ...); a law with neither slip (gamma0Dot > 0) nor a dashpot (tauN, tauS > 0) is refused
	// (it would do nothing). fix aniso_bond/creep advances the creeping bonds
	// (fix_aniso_bond_creep.h); their history then holds the Creep block of the state table.
	bool creeps(int type) const { return type >= 1 && type < (int)creepSet_.size() && creepSet_[type]; }
	const crystal_bond::CreepLaw& creepLaw(int type) const { return creep_[type]; }
	bool anyCreep() const
	{
		for (size_t t = 1; t < creepSet_.size(); ++t)
			if (creepSet_[t]) return true;
		return false;
	}

private:
	std::vector<crystal_bond::CreepLaw> creep_;
	std::vector<char>                   creepSet_;

	bool creepKeyword(const std::string& key, const char* val, crystal_bond::CreepLaw& c)
	{
		double* slot = key == "T" ? &c.T : key == "Tref" ? &c.Tref : key == "Q" ? &c.Q : key == "gamma0Dot" ? &c.gamma0Dot
		             : key == "m" ? &c.m : key == "s0" ? &c.s0 : key == "h" ? &c.h : key == "r0" ? &c.r0 : key == "p" ? &c.p
		             : key == "tauN" ? &c.tauN : key == "tauS" ? &c.tauS : nullptr;
		if (!slot) return false;
		*slot = number(val, key.c_str());
		return true;
	}

	void setCreep(int t, const crystal_bond::CreepLaw& c, bool given, const std::string& who)
	{
		creepSet_[t] = 0;
		if (!given) return;
		try {
			crystal_bond::validate(c, who);
			if (!c.slips() && !c.viscous())
				throw std::invalid_argument(who + ": creep parameters without gamma0Dot > 0 or a dashpot (tauN, tauS > 0) do nothing: give one");
		} catch (const std::invalid_argument& e) {
			error->all(FLERR, e.what());
		}
		creep_[t]    = c;
		creepSet_[t] = 1;
	}

	std::vector<crystal_bond::BondMaterial> mats_;
	std::vector<crystal_bond::Hardening>    hard_;
	std::vector<crystal_bond::CubicConstants> crystal_;
	std::vector<char>                       set_;
	std::vector<crystal_bond::FailureParams> fail_;
	std::vector<double>                     friction_, reform_;
	bool                                    noted_ = false;
	bigint                                  nBonds_ = 0, bondStep_ = 0, noteStep_ = 0;

	double number(const char* s, const char* what)
	{
		char* end = nullptr;
		errno     = 0;
		const double v = strtod(s, &end);
		if (end == s || *end != '\0' || errno == ERANGE || !std::isfinite(v))
			error->all(FLERR, (std::string("fix crystal/material: value of ") + what + " is not a finite number: '" + s + "'").c_str());
		return v;
	}
};

} // namespace LAMMPS_NS

#endif
#endif
