"""Tapered roller bearing: kinematics, raceway faults, contact stiffness and force."""
