// PeriCollideTrigger (ColliderTrigger.hpp): YADE's collider in a deforming periodic cell only
// when the Verlet margin requires it. Why (docs/performance.md, "The tensile test's step"):
// NewtonIntegrator sets maxVelocitySq = |d(cell size)/dt|^2 [m^2/s^2] whenever the cell's size
// changes and the collider runs when maxVelocitySq >= 1, so a cell pulled at more than 1 m/s
// (a 40 mm cell at 588 1/s: 23 m/s) re-sorts and re-checks every pair in every step.
//
// The condition used instead. At the collider's last run (cell h_r) the bounds of bodies i and
// j (each the body's detection box around refPos_i, enlarged by sweepLength_i) did not overlap
// for the image offset h_r s. Now body i is within d_i = |pos_i - refPos_i|_max of its refPos,
// and the image offset is h s = h_r s + (h - h_r) s, with |(h - h_r) s|_max <= c = the largest
// row sum of |h - h_r| for |s|_max <= 1 (pairs closer than half the cell). The gap along the
// separating axis has then shrunk by at most d_i + d_j + c, so the pair cannot be within its
// detection distance if d_i + c < sweepLength_i and d_j + c < sweepLength_j (c counted for
// both bodies: a margin of c over the exact d_i + d_j + c < sweepLength_i + sweepLength_j).
// Without the cell term this is NewtonIntegrator's own per-body test (saveMaximaDisplacement).
#include "ColliderTrigger.hpp"

#include <core/Scene.hpp>
#include <pkg/common/InsertionSortCollider.hpp>
#include <pkg/dem/NewtonIntegrator.hpp>

#include <algorithm>

namespace yade {

YADE_PLUGIN((PeriCollideTrigger));

InsertionSortCollider* PeriCollideTrigger::findCollider() const
{
	for (const auto& e : scene->engines)
		if (auto* c = dynamic_cast<InsertionSortCollider*>(e.get())) return c->dead ? nullptr : c;
	return nullptr;
}

void PeriCollideTrigger::action()
{
	InsertionSortCollider* col = scene->isPeriodic ? findCollider() : nullptr;
	const bool             continuous = seenActions >= 0 && prevIter == scene->iter - 1; // called in the previous step too
	prevIter                          = scene->iter;
	if (!col || !col->newton || col->verletDist <= 0) {
		haveRef = false;
		return;
	}
	const Matrix3r& h = scene->cell->hSize;
	if (col->numAction != seenActions) { // the collider ran after the previous call, with the cell of that call
		haveRef     = continuous && seenActions >= 0;
		hRef        = hPrev;
		seenActions = col->numAction;
	}
	hPrev = h;
	if (!haveRef) return; // YADE's own test decides until a run has been seen
	Real& flag = col->newton->maxVelocitySq;
	if (flag == 0) return; // nothing integrated yet: the collider runs anyway
	cellChange = cellTerm ? (h - hRef).cwiseAbs().rowwise().sum().maxCoeff() : 0.0;
	bool need  = false;
	for (const auto& b : *scene->bodies) {
		if (!b || !b->bound) continue; // no bound: not collided (clumps), as NewtonIntegrator
		const Vector3r d    = b->state->pos - b->bound->refPos;
		const Real     dmax = d.cwiseAbs().maxCoeff() + cellChange;
		if (dmax > 0 && !(dmax < b->bound->sweepLength)) {
			need = true;
			break;
		}
	}
	if (need) ++runs;
	else if (flag >= 1) ++skips;
	flag = need ? 2 : 0.5; // the values NewtonIntegrator uses (>= 1: run; in (0, 1): no need)
}

} // namespace yade
