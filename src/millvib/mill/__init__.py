"""The three-degree-of-freedom mill: structure matrices, modal analysis, equations of motion."""
