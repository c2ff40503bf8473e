"""Reproduction of the paper's figures and claims from the model (``millvib reproduce``)."""
