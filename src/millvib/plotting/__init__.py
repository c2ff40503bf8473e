"""Figures: data in, matplotlib Figure out. Nothing here computes physics."""
