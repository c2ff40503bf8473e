"""The compiled twin of the physics (private): the bearing and mill terms of
:mod:`millvib.bearing` and :mod:`millvib.mill.model` as small numba functions, each naming its
readable twin (``scalars``), the roller sums and pit marks built from them (``forces``), and
the packed layout of the model constants they read (``packing``, generated from the fields of
:class:`millvib.mill.model.ModelConstants`). :mod:`millvib.integrate` drives them with its
generic numerics (the RK4 tableau, the step plan, the loops); ``tests/backends`` holds the twin
to the reference.
"""
