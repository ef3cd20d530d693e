"""nicol_drake: a learned motion planner for NICOL's right arm on Drake.

Importing the package is light: Drake, torch, OMPL and Ray load in the modules that use them.
"""

__version__ = "0.1.0"
