// YADE adapter of the time-dependent bond law (crystal_bond/creep.hpp): the creep clock.
//
// Creep at 600 C runs for hundreds of hours; the explicit dynamic step of the bonded
// spheres is nanoseconds. AnisoBondCreep decouples the two: every cycleSteps dynamic steps
// (the inertial dynamics only re-equilibrate the assembly under its loads) it advances the
// rate laws of every bond by one creep step dt_creep at the current (equilibrium) stresses,
// with dt_creep chosen so that no bond's inelastic strain grows by more than
// maxStrainIncrement in one cycle. creepTime is the physical time of creep; O.time is not.
//
// Where the parameters live: all of them on the engine. Temperature is the environment of the
// test; the creep law (rate constant, exponents, hardening, recovery, dashpots) is one law for
// every bond of the scene (one alloy, all grains), so it sits with the temperature rather than
// on each CubicCrystalMat. A multi-phase scene would need per-material creep blocks (not done).
//
// The creep state of each bond (slip resistance s, accumulated creep slip, viscous
// displacement) is kept by the engine, keyed by the bond's two body ids, and saved with it
// (O.save / O.load continue a creep run bit for bit, with the clock: creepTime, lastDt,
// cycles, lastCycleIter); the engine walks the formed bonds in the canonical order of
// AnisoBondSlip (sorted by ids, gathered once per bond generation); the inelastic
// displacement goes into the bond's plasticDisp, which the law already subtracts, so the
// law and the bonds of a scene without this engine are untouched (a scene without creep pays
// nothing). This needs AnisoPlasticBondPhys bonds: a material with tau0 > 0 or a strength.
#pragma once

#include "CubicCrystal.hpp"

#include <crystal_bond/creep.hpp>
#include <crystal_bond/creep_clock.hpp>

#include <unordered_map>

namespace yade {

namespace aniso_bond {
	// The iteration of the last creep step any AnisoBondCreep took (-1: none). Creep moves the
	// d_p of every bond, also of bonds below AnisoBondSlip's Schmid screen, which AnisoBondSlip
	// then checks for re-forming too in that iteration (a scene without creep pays nothing).
	long lastCreepStepIter();
}

class AnisoBondCreep : public GlobalEngine {
	// a bond's creep state and the bond's re-forming count when the engine last saw it: a
	// re-forming since (AnisoBondSlip) restarts the creep and dashpot displacements
	// (crystal_bond::creepOnReform, creep_record.hpp), s and Gamma are inherited
	struct BondCreepState : crystal_bond::CreepBondState {
		long reformSeen = -1; // -1: not seen yet
	};
	struct BondRef {
		shared_ptr<Interaction> I; // keeps the interaction alive while cached
		AnisoPlasticBondPhys*   phys;
		BondCreepState*         st; // into states (an unordered_map does not move its elements)
	};
	std::unordered_map<uint64_t, BondCreepState>                      states;
	std::vector<BondRef>                                       bonds;
	long                                                       builtGeneration = -1;
	void                                                       gatherBonds();
	crystal_bond::CreepLaw                                     law() const;
	crystal_bond::CreepClock                                   clock() const;
	// Energy (O.trackEnergy): a creep step at step n moves d_p between the law's force of step n
	// (old d_p) and that of step n+1 (new d_p); like any plastic increment (crystal_bond/energy.hpp)
	// it dissipates dd . (f_n + f_n+1) / 2, booked as "creepDissip" in the engine's call of step
	// n+1, after the law has applied the new d_p. The same rule as LIGGGHTS' fix aniso_bond/creep.
	struct PendingCreep {
		shared_ptr<Interaction> I;
		AnisoPlasticBondPhys*   phys;
		Vector3r                dd; // creep increment of d_p (reference frame)
		Vector3r                fr; // the law's reference-frame force of step n
		long                    reformCount = 0; // the bond's re-forming count at the creep step
	};
	std::vector<PendingCreep> pending;
	long                      pendingIter = -1; // step of the creep step whose dissipation is pending
	int                       creepIx     = -1; // O.energy index of "creepDissip"
	void                      bookPendingCreep();

public:
	void action() override;
	void postLoad(AnisoBondCreep&); // validates the law; after O.load, restores the bonds' creep states
	void preSave(AnisoBondCreep&);  // the bonds' creep states into the saved arrays
	void postSave(AnisoBondCreep&);
	boost::python::list bondStates() const;
	void cycle();                   // one creep step now, at the bonds' current forces
	void advance(long n);           // n creep steps without dynamics (forces refreshed statically)
	void resetState();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(AnisoBondCreep,GlobalEngine,"Creep clock for :yref:`AnisoPlasticBondPhys` bonds (engine-neutral law: crystal_bond/creep.hpp). Every cycleSteps dynamic steps it advances, over a creep time step dt_creep, the thermally activated slip of every bond (gamma_dot_a = A(T) (|tau_a|/s)^m sign tau_a on the bond's {111}<110> systems, from the particles' Love-Weber stress as :yref:`AnisoBondSlip`), its slip resistance (s_dot = h Gamma_dot - r(T) (s/s0)^p, s >= s0) and its series dashpots (relaxation times tauN, tauS), and moves the bond's plasticDisp accordingly. dt_creep is adaptive: the largest step for which no bond's inelastic strain grows by more than maxStrainIncrement, at most growth times the last step and at most dtMax. Rate constants are given at Tref and scaled by exp(-Q/R (1/T - 1/Tref)). Put it after the InteractionLoop and before :yref:`AnisoBondGuard`. Bad parameters raise ValueError.",
		((Real,T,873.15,Attr::triggerPostLoad,"temperature [K] (> 0)"))
		((Real,Tref,873.15,Attr::triggerPostLoad,"temperature at which the rate constants are given [K] (> 0)"))
		((Real,Q,276e3,Attr::triggerPostLoad,"activation energy of glide, recovery and the dashpots [J/mol] (>= 0)"))
		((Real,gamma0Dot,0,Attr::triggerPostLoad,"slip rate constant A at Tref [1/s] (>= 0; 0 = no creep slip)"))
		((Real,m,10,Attr::triggerPostLoad,"stress exponent of the glide rate (>= 1)"))
		((Real,s0,0,Attr::triggerPostLoad,"initial (annealed) slip resistance [Pa] (> 0 with gamma0Dot > 0)"))
		((Real,h,0,Attr::triggerPostLoad,"hardening modulus ds/dGamma [Pa] (>= 0)"))
		((Real,r0,0,Attr::triggerPostLoad,"static recovery rate at s = s0 and Tref [Pa/s] (>= 0; > 0 needs h > 0)"))
		((Real,p,10,Attr::triggerPostLoad,"recovery exponent (>= 1); steady-state Norton exponent n = m p / (m + p)"))
		((Real,tauN,0,Attr::triggerPostLoad,"relaxation time of the normal dashpot at Tref [s] (>= 0; 0 = none)"))
		((Real,tauS,0,Attr::triggerPostLoad,"relaxation time of the shear dashpot at Tref [s] (>= 0; 0 = none)"))
		((Real,volumeFactor,1.0,,"V_i = volumeFactor * 4/3 pi r_i^3 in the particles' Love-Weber stress (1/solid fraction)"))
		((long,cycleSteps,100,,"dynamic (re-equilibration) steps between two creep steps (>= 1)"))
		((Real,maxStrainIncrement,4e-5,,"bound on the inelastic strain increment of any bond in one creep step (creep slip, dashpot displacement / bond length); 4e-5: error about 1e-4 on the primary strain, none measurable on the minimum rate (docs/validation.md)"))
		((Real,growth,2.0,,"dt_creep grows by at most this factor from one creep step to the next (>= 1)"))
		((Real,dtMax,1e6,,"largest creep time step [s]"))
		((Real,creepTime,0,,"creep (physical) time [s] advanced by the clock"))
		((long,cycles,0,,"creep steps done"))
		((Real,lastDt,0,Attr::readonly,"last creep time step [s]"))
		((Real,maxRate,0,Attr::readonly,"largest creep slip rate of a bond at the last creep step [1/s]"))
		((Real,meanGamma,0,Attr::readonly,"mean accumulated creep slip of the bonds"))
		((Real,meanS,0,Attr::readonly,"mean slip resistance of the bonds [Pa]"))
		((Matrix3r,strainIncrement,Matrix3r::Zero(),Attr::readonly,"least-squares mean inelastic strain of the last creep step, sym((sum dd l^T)(sum l l^T)^-1) over the bonds (global frame): the affine deformation a stress-controlled cell needs to follow it"))
		((long,bondCount,0,Attr::readonly,"bonds advanced at the last creep step"))
		((long,lastCycleIter,-1,Attr::readonly,"iteration of the last creep step taken by the engine in O.engines (-1: none yet); saved, so that a loaded run keeps its cycle phase"))
		((std::vector<int>,savedIds,std::vector<int>(),Attr::hidden,"O.save only: body ids of the bonds whose creep state is saved (pairs)"))
		((std::vector<Real>,savedScalars,std::vector<Real>(),Attr::hidden,"O.save only: slip resistance, accumulated creep slip and the re-forming count last seen of each saved bond (files of before the count have two values per bond)"))
		((std::vector<Vector3r>,savedDisp,std::vector<Vector3r>(),Attr::hidden,"O.save only: creep and viscous displacement of each saved bond"))
		,
		,
		.def("cycle",&AnisoBondCreep::cycle,"Do one creep step now, at the bonds' current forces.")
		.def("advance",&AnisoBondCreep::advance,(boost::python::arg("n")),"Do n creep steps without dynamic steps in between; before each the bond forces are re-evaluated at the current positions (a static scene).")
		.def("resetState",&AnisoBondCreep::resetState,"Forget the creep state of all bonds (slip resistance back to s0); plasticDisp is kept.")
		.def("bondStates",&AnisoBondCreep::bondStates,"The creep state of every bond the engine has seen, sorted by ids: a list of (id1, id2, s [Pa], Gamma, creepDisp [m], viscousDisp [m]).")
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(AnisoBondCreep);

} // namespace yade
