"""The agent-based model: growing, dividing, surface-adhering spherocylinders.

Kernels (pure, numba-compiled, unvalidated): :mod:`.geometry` (segment closest
points), :mod:`.contact` (cell-cell Hertz contact), :mod:`.surface`
(cell-surface elasticity and adhesion), :mod:`.drag` (friction and the
constrained mobility solve), :mod:`.neighbours` (cell lists), :mod:`.forces`
(assembly), :mod:`.integrator` (the compiled RKF45 step loop).  The stateful
driver is :class:`.simulation.Simulation`.
"""
