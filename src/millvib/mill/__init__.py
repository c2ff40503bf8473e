"""The three-degree-of-freedom mill.

Modules: ``structure`` (mass, damping and stiffness matrices of Table 1, modal analysis, the
static operating point and the modes linearised there), ``model`` (the equations of motion
(20)-(25): the bearing force on the work roll, the right-hand side of the state equation, the
speed schedule of a run-up).
"""
