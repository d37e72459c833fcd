"""Beacon placement: candidate poses, coverage models, the objective, and (in ``search``) solvers.

The problem a solver sees is :class:`beaconnav.placement.problem.PlacementProblem`; build one
from a map and a path with :func:`beaconnav.placement.build.build_problem`.
"""
