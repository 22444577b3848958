// The lean bond path (issue 11 item 2): AnisoBondArray, an engine that owns the scene's formed
// bonds outside YADE's InteractionContainer and computes them from a flat array
// (yade_plugins/BondArray.cpp; docs/performance.md "Lean bond path", docs/usage.md).
// It needs the collider's per-pair veto (engines/patches/yade/01-collider-pair-veto.patch):
// without it the collider would re-create every bonded pair as a new interaction.
#pragma once

#include "CubicCrystal.hpp"

#include <pkg/common/Collider.hpp>

namespace yade {

namespace aniso_bond {
	// The law's two halves (BondLaw.cpp; the Law2 runs them in the InteractionLoop, this engine
	// outside it): one step of a formed bond, false when it broke in this step; the contact
	// law of an unbonded or broken pair with overlap penetrationDepth, false when apart.
	bool lawBondStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, crystal_bond::BondResponse& r);
	bool lawContactStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, Real penetrationDepth, bool justBroke);
	// The formed bonds an AnisoBondArray of this scene holds outside the interaction container
	// (nullptr when there is none): what the guard's bound, the law's elasticEnergy and
	// sortedFormedBonds add to the container's bonds.
	const std::vector<shared_ptr<Interaction>>* arrayBonds(const Scene* scene);
} // namespace aniso_bond

#ifdef CRYSTAL_DEM_LEAN // built only against a YADE with the pair-veto patch (yade_plugins/CMakeLists.txt)
class AnisoBondArray : public GlobalEngine, public PairVeto {
	// One formed bond of the flat array, in (id1, id2) order. What the step reads besides the
	// phys: the two ids and the cell shift (constant for a bond; the cell's hSize is not).
	struct Slot {
		Body::id_t     id1, id2;
		Vector3r       cellDist; // I->cellDist as reals (hSize * cellDist is the shift of body 2)
		AnisoBondPhys* phys;
		Interaction*   I;
		bool           plastic; // AnisoPlasticBondPhys: failure through the law's own bond step
	};
	// What crystal_bond::evaluate reads of an elastic bond (the members of AnisoBondPhys it uses,
	// same names and types, so the arithmetic is the Law2's), copied at formation time into a
	// contiguous array: the step streams it instead of visiting each phys object (an elastic
	// bond's reference state never changes; a plastic one is read from its phys).
	struct ElasticBond {
		Matrix3r    stiffness;
		Vector3r    armA, armB, normal0;
		Real        kBend, kTwist;
		Quaternionr invOriA0, invOriB0;
	};
	// The forces of an elastic bond are written into its phys object only when someone reads them
	// (flush()): writing 41,382 scattered phys objects every step cost 0.40x CohFrict's whole
	// step on the 10k scene, more than evaluating the bonds (docs/performance.md, "Lean bond path at
	// the tight margin"). Nothing is stored meanwhile: flush() evaluates each elastic bond again
	// from xs, qs (the positions and orientations of the last step, which the step read) and the
	// cell of that step, the same function on the same inputs, so the same forces bit for bit.
	Matrix3r                 lastHSize = Matrix3r::Identity(); // the cell of the last step (periodic)
	bool                     lastPeri  = false;
	bool                     pending   = false; // the elastic phys objects lack the last step's forces
	std::vector<std::vector<Vector3r>> accF, accT; // per thread: its bonds' force and torque sums per body
	std::vector<Slot>        slots;        // bonds[k] <-> slots[k]
	std::vector<ElasticBond> consts;       // slots[k]'s reference state (elastic slots)
	std::vector<Vector3r>    xs;           // per body id, this step: position
	std::vector<Quaternionr> qs;           //                         orientation
	std::vector<char>        broke;        // slots broken in the last step: handed back at the next one
	std::vector<const State*> states;       // per body id, refreshed every step (nullptr: no body)
	std::vector<int>         vetoStart;    // CSR of the vetoed pairs by their smaller id
	std::vector<Body::id_t>  vetoPartner;  // the larger ids, sorted within each row
	shared_ptr<Collider>     collider;     // the collider whose pairVeto is this (cleared on destruction)
	shared_ptr<Law2_ScGeom6D_AnisoBondPhys_AnisoBond> law;
	long                     gatheredGeneration = -1;
	InteractionContainer*    gatheredFrom       = nullptr;

	void checkScene();          // engine order, law, unsupported engines (throws)
	void registerVeto();        // this as the collider's pairVeto; drops pairs it re-created
	void handBack();            // broken bonds back into the container
	void gather();              // formed bonds of the container into the array
	void rebuild();             // slots and the veto from bonds (sorted)
	void removeFromContainer(); // bonds that are in the container too (after O.load, a re-registration)

public:
	bool vetoPair(Body::id_t id1, Body::id_t id2) const override;
	void action() override;
	void flush(); // the elastic bonds' forces of the last step into their phys (evaluated again: see lastHSize)
	void preSave(AnisoBondArray&) { flush(); } // O.save writes the phys objects with the bonds
	void release(); // every bond back into the container, the veto cleared
	void postLoad(AnisoBondArray&);
	virtual ~AnisoBondArray();
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(AnisoBondArray,GlobalEngine,"Lean path for bonded scenes (issue 11 item 2): owns the formed :yref:`AnisoBondPhys` bonds outside the interaction container, in a flat array sorted by body ids, and computes them straight into the force container (the law is total-Lagrangian: positions, orientations, the cell shift and the formation state; no ScGeom6D, no dispatch), in parallel over bonds (static schedule, YADE's per-thread force buffers: the same sums for a given thread count). The same code as :yref:`Law2_ScGeom6D_AnisoBondPhys_AnisoBond` (elasticity, failure, energy). The collider is told not to re-create these pairs (a per-pair veto, patch engines/patches/yade/01). A bond that breaks goes back into the interaction container with its phys, and the InteractionLoop runs its contact from the next step. Put it right after ForceResetter, before the collider (it refuses any other place). Supported: elastic bonds, failure (strengths), bonds formed during the run (bondOnNewContacts, bondNow), O.energy, AnisoBondGuard, O.save/O.load. Refused (error): AnisoBondSlip, AnisoBondCreep, AnisoBondVolumetric in O.engines (slip, re-forming, new neighbours, creep, the volumetric term). Call :yref:`release<AnisoBondArray.release>` before removing this engine from O.engines.",
		((vector<shared_ptr<Interaction>>,bonds,,Attr::readonly,"the bonds this engine owns (not in O.interactions), sorted by (id1, id2); saved with the scene"))
		((long,bondCount,0,Attr::readonly,"bonds computed by this engine in the last step"))
		((long,handedBack,0,Attr::readonly,"bonds that broke and were handed back to the interaction container (total)"))
		((long,vetoed,0,Attr::readonly,"pairs the collider re-created and this engine removed again (total; 0 unless the veto was missing, e.g. right after O.load)"))
		((bool,deferForces,true,,"write the elastic bonds' forces (normalForce, shearForce, moment) into their phys objects only when they are read: :yref:`flush<AnisoBondArray.flush>` (which ys.bonds(), O.save and release() call) evaluates them again from the positions and orientations of the last step, bit for bit the forces of that step. False: into the phys objects every step (slower: scattered writes). Reading ``lean.bonds[k].phys.normalForce`` directly needs a flush() first."))
		((bool,perBodySums,true,,"sum each thread's bond forces per body before adding them to the force container (one call per body instead of four per bond; the same bits); false: every bond's forces added one by one"))
		((int,debugSkip,0,,"diagnostic only, wrong physics when not 0 (the cost bounds of docs/performance.md): 1 = evaluate the elastic bonds and apply their forces but never write them into the phys (not even on flush); 2 = evaluate no elastic bond, only the four force-container calls per bond, of zero forces"))
		,
		,
		.def("flush",&AnisoBondArray::flush,"Write the elastic bonds' forces of the last step into their phys objects (see deferForces); ys.bonds() calls it.")
		.def("release",&AnisoBondArray::release,"Hand every bond back to the interaction container (the InteractionLoop computes them from the next step) and clear the collider's veto; call it before removing this engine from O.engines.")
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(AnisoBondArray);
#endif // CRYSTAL_DEM_LEAN

} // namespace yade
