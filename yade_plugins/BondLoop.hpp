// The lean bond path (issue 11 item 2): AnisoBondLoop (BondLoop.cpp) and the two halves of
// the bond law it shares with Law2_ScGeom6D_AnisoBondPhys_AnisoBond (BondLaw.cpp). A header of
// its own, so that CubicCrystal.hpp (and everything that includes it) is untouched.
#pragma once

#include "CubicCrystal.hpp"

namespace yade {
namespace aniso_bond {
	// One step of a formed bond by the law (its scene, energy indices): the response into r,
	// the phys' forces, failure and energy updated; false when the bond broke in this step
	// (then no bond force; the pair is a contact from now on). Applies no force: the caller
	// adds -r.force, r.force, r.torqueA, r.torqueB to bodies 1 and 2.
	bool lawBondStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, crystal_bond::BondResponse& r);
	// The contact law of an unbonded or broken pair with the overlap penetrationDepth
	// (r1 + r2 - distance, as ScGeom's); adds its forces; false when apart (to be erased).
	bool lawContactStep(Law2_ScGeom6D_AnisoBondPhys_AnisoBond& law, Interaction* I, AnisoBondPhys* phys, Real penetrationDepth, bool justBroke = false);
} // namespace aniso_bond

// --- lean bond path (issue 11 item 2): AnisoBondLoop, yade_plugins/BondLoop.cpp ---
// The law is total-Lagrangian (positions, orientations, the cell shift and the formation
// state), so formed bonds need none of ScGeom6D's incremental geometry nor the functor
// dispatch, which cost most of a bond-step in the InteractionLoop. This engine visits the
// formed bonds directly and runs the same Law2 code on them; it marks their interactions
// with functorCache.geomExists = false, the InteractionLoop's own short-cut for pairs that
// have no geometry functor, so the loop skips them, and hands a pair back (the flag reset)
// when its bond breaks. The InteractionLoop keeps creating interactions, forming bonds and
// running contacts.
class AnisoBondLoop : public GlobalEngine {
	struct BondRef {
		shared_ptr<Interaction> I; // keeps the interaction alive while cached
		AnisoBondPhys*          phys;
	};
	std::vector<BondRef>                               bonds;
	long                                               builtGeneration = -1;
	shared_ptr<Law2_ScGeom6D_AnisoBondPhys_AnisoBond> law;
	void                                               findLaw();
	void                                               gather();

public:
	void action() override;
	void release(); // hand every cached bond back to the InteractionLoop
	virtual ~AnisoBondLoop() { release(); }
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(AnisoBondLoop,GlobalEngine,"Lean path for bonded scenes: computes the forces of all formed :yref:`AnisoBondPhys` bonds directly from the bodies' positions, orientations and the periodic shift (the law is total-Lagrangian), with the same code as :yref:`Law2_ScGeom6D_AnisoBondPhys_AnisoBond` (elasticity, failure, energy), in parallel over bonds (OpenMP, static schedule over a list sorted by body ids: the same sums for a given thread count, and O.save/O.load continues bit for bit). The :yref:`InteractionLoop` skips these pairs (no ScGeom6D update, no dispatch) and keeps creating interactions, forming bonds and running contacts; a bond that breaks is handed back to it. Put it right before the InteractionLoop (it refuses any other place: bonds formed inside the loop are computed by it in their first step). The interactions' ScGeom6D of bonds handled here is not updated (stale). Removing this engine from O.engines (or :yref:`release<AnisoBondLoop.release>`) hands all bonds back; do not set dead=True (the loop would keep skipping them).",
		((long,bondCount,0,Attr::readonly,"bonds computed by this engine in the last step"))
		,
		,
		.def("release",&AnisoBondLoop::release,"Hand every bond back to the InteractionLoop (before removing or disabling this engine).")
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(AnisoBondLoop);
// --- end lean bond path ---

} // namespace yade
