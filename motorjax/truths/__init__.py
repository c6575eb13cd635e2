"""Truth mechanisms: faults the virtual rig makes otherwise than the diagnosis' candidates.

A candidate of the effect library (:mod:`motorjax.effects`) is the reduced formula the
diagnosis fits. A rig whose truth carried that same formula would judge the diagnosis
on its own code (an inverse crime). A truth mechanism is a more physical model of the
same fault, applied to the rig's running twin (``RigSettings.mechanisms``,
:func:`motorjax.rig.measure`): each is an equinox module whose ``apply(motor)`` returns
the motor with the fault built in.

| candidate (its formula) | truth mechanism |
|---|---|
| ``outer_race_defect`` (a smooth bump that presses the balls harder) | :class:`~motorjax.truths.races.OuterRaceSpall`: a flat-bottomed spall of finite length, which the balls drop into along a path set by their radius and smoothed over their contact width |
| ``inner_race_defect`` (the same bump on the turning ring) | :class:`~motorjax.truths.races.InnerRaceSpall`: that spall on the inner race |
| ``race_waviness`` (one order) | :class:`~motorjax.truths.races.WavinessSpectrum`: many orders with random phases |

Causes outside the library, whose right verdict is "unexplained" or a name flagged as a
possible stand-in: :class:`~motorjax.truths.races.BallSizeVariation` (an oversized ball:
lines at the cage frequency) and :func:`~motorjax.truths.rotor.with_weak_magnet` (a
weakened magnet: rotor-bound radial force waves at 1X, 3X, 5X and 7X).

The truth cannot differ from its candidate for ``contact_angle``: the candidate shifts
the bearing law's own contact angle and clearance (the contact circles of thesis
Fig. 4.2), which is what a different fit or wear changes, not a reduced stand-in for it.

Not yet made otherwise (the diagnosis benchmark's family then uses the candidate's own
formula, and its case files say so): ``ball_defect``, ``misalignment``,
``rotor_em_forces``, ``joint_compliance``, ``lamination_damping``, ``sensor_mass``.
Their physical versions act on the structure, the rotor or the bearing's geometry rather
than on the running twin's races: a spall on a spinning ball, a seat offset or tilt,
unbalanced magnetic pull from the air-gap permeance, a compliant interface layer in the
FE before reduction, a frequency-dependent loss, a stud-mounted sensor with its rotary
inertia and mount stiffness.
"""
