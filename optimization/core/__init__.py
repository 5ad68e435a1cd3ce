"""The trajectory core, for any number of joints: the plane is the arm with joint 3 held still.

Modules: :mod:`~optimization.core.limits` (the limits of a joint set and the efforts they bound),
:mod:`~optimization.core.motion` (paths, time laws and motions with analytic derivatives),
:mod:`~optimization.core.timing` (toppra's time-optimal profile, the smoothing, the one uniform
rescale, straight joint-space segments), :mod:`~optimization.core.kto` (the one Drake KTO program
and its SNOPT solve), :mod:`~optimization.core.effort` (vectorised torque bounds for KTO),
:mod:`~optimization.core.bounds` (rates and the problem's parts bounded between samples, the one
interval-halving loop), :mod:`~optimization.core.certificate` (the one certificate),
:mod:`~optimization.core.corridor` (what a corridor is), :mod:`~optimization.core.outcome` (what an
optimisation returns), :mod:`~optimization.core.samples` (the sampled trajectory and its metrics).
"""
