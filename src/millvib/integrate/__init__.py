"""Time integration: the readable reference and its compiled twin.

- :mod:`.plan`: the run plan (output grid and integration steps) and the resolution rule.
- :mod:`.events`: closed-form event times of the bearing force at constant speed and the
  event-aligned step boundaries built on them.
- :mod:`.rk4`: the classical RK4 tableau with its continuous extension and the readable
  integrators (the reference), with a fixed step or on step boundaries with dense output.
- :mod:`.kernels`: the compiled engine's Python entry points (one run, batches, the bearing
  force at given (t, u)) and its documented deviations from the reference.
- :mod:`.packing`: the model constants as one float64 vector (the ``P_*`` layout), the speed
  schedule's table, and the numerical constants the compiled parts share.
- :mod:`.scalars`: scalar twins of the reference functions (contact law, angles, pit
  geometry, release terms, roller stiffness), each naming the function it twins.
- :mod:`.loops`: the roller workspace, pit marks, the roller sum of eq. (21), the RK4 time
  loop around eq. (25) with a fixed step (and at variable speed) and the force loop.
- :mod:`.stepping`: the compiled RK4 time loop on event-aligned step boundaries.
"""
