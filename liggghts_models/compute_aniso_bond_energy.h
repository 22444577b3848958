/* compute aniso_bond/energy -- the bond energies of the aniso_bond cohesion model (issue 8,
   item 6), with the core's bookkeeping (crystal_bond/energy.hpp), the names of YADE's O.energy.
   Header-only; part of crystal-dem, not of LIGGGHTS.

   Syntax (BEFORE the pair_style line: the model then keeps, per plastic bond, the force and
   moment of its last step that the second-order formulas need):
     compute ID all aniso_bond/energy
     pair_style gran model off tangential off cohesion aniso_bond ...
     thermo_style custom step c_ID[1] c_ID[4] c_ID      # c_ID: the sum of the nine [J]

   Global vector (extensive, summed over processors, each bond counted once: by the processor
   that owns its lower-tag atom), [J]:
     1 bondElastic       stored in the intact bonds at the last force evaluation
     2 contactElastic    stored in the springs of broken / unbonded touching pairs
     3 volumetricElastic fix aniso_bond/volumetric's energy (0 without that fix)
     4 slipDissip        work of crystallographic slip          (cumulative, from the pair
     5 bendingDissip     work of plastic bending                 style's first run; not
     6 twistingDissip    work of plastic twisting                written to restart files:
     7 breakageRelease   elastic energy released by breakage     after read_restart they
     8 frictionDissip    Coulomb sliding of contacts             count from zero again)
     9 reformDissip      change of stored energy when a slipped bond is swapped for a
                         re-formed one (either sign)
   Scalar: the sum of the nine. With the time-centred kinetic energy (docs/liggghts.md,
   "Energy") the balance  work of external forces = stored + kinetic + dissipated  closes.

   Why the per-bond memory: energy.hpp charges a plastic increment against the mean of the
   bond's forces before and after it (exact for the leapfrog / velocity Verlet); the force of
   the previous step is kept in the contact history (7 values per bond: reference-frame force,
   moment, step), only when this compute exists and some material slips or fails. An elastic
   scene with the compute stores nothing more (its bonds only have stored energy); a scene
   without the compute pays nothing (no full response, no tallies). */

#ifdef COMPUTE_CLASS

ComputeStyle(aniso_bond/energy,ComputeAnisoBondEnergy)

#else

#ifndef LMP_COMPUTE_ANISO_BOND_ENERGY_H
#define LMP_COMPUTE_ANISO_BOND_ENERGY_H

#include "compute.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "modify.h"
#include "update.h"

#include <mpi.h>

namespace LAMMPS_NS {

class ComputeAnisoBondEnergy : public Compute {
public:
	enum { BondElastic, ContactElastic, VolumetricElastic, Slip, Bending, Twisting, Breakage, Friction, Reform, kN };

	ComputeAnisoBondEnergy(LAMMPS* lmp, int& iarg, int narg, char** arg) : Compute(lmp, iarg, narg, arg)
	{
		if (iarg != narg) error->all(FLERR, "compute aniso_bond/energy takes no arguments: compute ID all aniso_bond/energy");
		scalar_flag = vector_flag = 1;
		size_vector = kN;
		extscalar = extvector = 1;
		vector = vec_;
		for (int k = 0; k < kN; ++k) local[k] = vec_[k] = 0;
	}

	void init()
	{
		// (the aniso_bond model attaches itself at its init, which comes first; a run before any
		// pair style, e.g. the 'run 0' that 'set property/atom' needs, has nothing to count)
		if (!attached_ && force->pair)
			error->all(FLERR, "compute aniso_bond/energy needs pair_style gran ... cohesion aniso_bond (defined after the compute)");
	}

	// the aniso_bond model (constructed after this compute) finds it and fills local[];
	// volumetric: fix aniso_bond/volumetric, whose compute_scalar is already summed
	void attach(Fix* volumetric)
	{
		attached_ = true;
		fixVol_   = volumetric;
	}

	void compute_vector()
	{
		invoked_vector = update->ntimestep;
		MPI_Allreduce(local, vec_, kN, MPI_DOUBLE, MPI_SUM, world);
		vec_[VolumetricElastic] = fixVol_ ? fixVol_->compute_scalar() : 0.0; // collective
	}

	double compute_scalar()
	{
		invoked_scalar = update->ntimestep;
		compute_vector();
		double s = 0;
		for (int k = 0; k < kN; ++k) s += vec_[k];
		return scalar = s;
	}

	// this processor's share (the model writes it): stored energies of the last force
	// evaluation (VolumetricElastic unused here), dissipation accumulated over time steps
	double local[kN];

private:
	double vec_[kN];
	bool   attached_ = false;
	Fix*   fixVol_   = nullptr;
};

} // namespace LAMMPS_NS

#endif
#endif
