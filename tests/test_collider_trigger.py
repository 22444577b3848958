"""PeriCollideTrigger (yade_plugins/ColliderTrigger.hpp): YADE's collider in a periodic cell whose
size changes runs only when the Verlet margin requires it, and finds the same contacts, in the
same steps, as YADE's collider run in every step (which is what YADE does while the cell's edge
moves faster than 1 m/s, e.g. in every step of the tensile test). tests/yade/case_collider_trigger.py;
docs/performance.md, "The tensile test's step"."""


def test_trigger_finds_the_contacts_that_close_through_the_periodic_image(yade):
    # Non-dynamic spheres drifting at 1e-9 m/s in a cell whose x edge shrinks by 2 R in 200 steps
    # with homoDeform 0: pairs across the x faces close in through the image offset alone. Measured
    # (2026-12-15): 221 contacts formed in the every-step run (201 at the end); the trigger ran the
    # collider 7 times instead of 199 and had the same real-contact set in each of the 200 steps;
    # without its cell term the per-body test alone ran it twice and lost contacts from step 101 on
    # (136 at the end): the cell term is what makes it exact.
    r = yade("tests/yade/case_collider_trigger.py", args=("kinematic", "steps=200"))
    every, on, nocell = r["every"], r["on"], r["nocell"]
    assert every["collider_runs"] >= 199 and every["edge_speed"] > 1  # YADE's test: every step
    assert every["new_contacts"] > 150, every["new_contacts"]  # the scene makes contacts
    assert on["first_step_differing"] == -1  # the same set in every step
    assert on["dpos_over_R"] == 0.0  # nothing moves by force here: identical
    assert on["collider_runs"] < 20, on["collider_runs"]  # measured 7
    assert nocell["first_step_differing"] > 0 and nocell["contacts_end"] < 0.8 * every["contacts_end"], nocell


def test_trigger_keeps_the_contacts_of_a_deforming_packing(yade):
    # Free spheres (homoDeform 2, as in the tensile test), 10 % lateral compression and 20 %
    # extension in 200 steps, random velocities of 3 m/s: 813 contacts formed. Measured
    # (2026-12-15): the trigger ran the collider 15 times instead of 199, the same real-contact set
    # in every step, positions 9.5e-15 R apart at the end (the interaction container's order
    # changes with the collider's schedule, so the force sums add in another order: round-off).
    r = yade("tests/yade/case_collider_trigger.py", args=("dynamic", "steps=200"))
    every, on = r["every"], r["on"]
    assert every["collider_runs"] >= 199 and every["new_contacts"] > 500, every
    assert on["first_step_differing"] == -1
    assert on["dpos_over_R"] < 1e-12, on["dpos_over_R"]  # round-off (measured 9.5e-15)
    assert on["collider_runs"] < 40, on["collider_runs"]  # measured 15
