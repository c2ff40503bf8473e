"""Fixed-step integrators: the readable reference RK4 and its compiled twin."""
