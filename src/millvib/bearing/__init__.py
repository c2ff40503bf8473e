"""Tapered roller bearing.

Modules: ``kinematics`` (cage and roller angles, characteristic frequencies f_axis, FTF,
BPFO, BPFI, BSF), ``faults`` (the inner elliptical pit as an effective contact length, eqs.
(6)-(12); the outer rectangular pit as a release, eqs. (13)-(17)), ``contact`` (Palmgren
stiffness and the bearing force F_b, the readable numpy reference).
"""
