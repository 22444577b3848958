// When YADE's InsertionSortCollider must run in a deforming periodic cell (docs/performance.md,
// "The tensile test's step"). Not bond physics: scheduling of YADE's own collider.
#pragma once

#include <core/GlobalEngine.hpp>
#include <lib/base/Math.hpp>

namespace yade {

class InsertionSortCollider;

class PeriCollideTrigger : public GlobalEngine {
	long     seenActions = -1; // the collider's numAction at the previous call
	long     prevIter    = -1; // the step of the previous call
	bool     haveRef     = false;
	Matrix3r hPrev       = Matrix3r::Zero(); // the cell at the previous call
	Matrix3r hRef        = Matrix3r::Zero(); // the cell at the collider's last run
	InsertionSortCollider* findCollider() const;

public:
	void action() override;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(PeriCollideTrigger,GlobalEngine,"Decides, in a periodic cell whose shape changes (Cell.velGrad), whether the :yref:`InsertionSortCollider` has to run in this step; put it right before the collider. YADE's NewtonIntegrator makes the collider run in EVERY step in which the cell's size changes faster than 1 m/s (it puts the cell's squared edge velocity into maxVelocitySq, which the collider compares with 1), whatever the Verlet margin: in a tensile test of 10,000 spheres this is every step. This engine replaces that test by the exact condition of the Verlet scheme in a deforming periodic cell: since the collider's last run, a pair whose enlarged bounds did not overlap then can have come within the detection distance only if, for one of its bodies, its displacement from the bound's refPos (max component) plus the change of the cell (the largest row sum of |hSize - hSize at the last run|, which bounds the change of the periodic image offset hSize*cellDist for |cellDist| <= 1) reached the bound's sweepLength. It sets NewtonIntegrator.maxVelocitySq to 2 (run) or 0.5 (no need); the collider's other reasons to run (body count, dirty interactions, doSort) are untouched. Does nothing in a non-periodic scene, without a Verlet stride (verletDist <= 0), before it has seen one collider run, or after a step in which it was not called (dead, or not in O.engines).",
		((long,runs,0,Attr::readonly,"collider runs this engine asked for (the displacement or the cell change reached a sweep length)"))
		((long,skips,0,Attr::readonly,"steps in which YADE's own test would have run the collider and this engine found no need"))
		((bool,cellTerm,true,,"add the cell's change to each body's displacement (the condition above); false leaves the per-body test alone, which misses pairs that close in through the periodic image offset (tests/test_collider_trigger.py shows it does): for that test only"))
		((Real,cellChange,0,Attr::readonly,"largest row sum of |hSize - hSize at the collider's last run| at the last call [m]"))
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(PeriCollideTrigger);

} // namespace yade
