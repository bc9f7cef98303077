"""Whole-body dynamics of a realized motion: finite differences and the multibody ZMP."""
