"""skijump.optimize: the take-off model and the staged programs NP(1..n).

``solve(problem) -> StagedSolution`` is the stage API; the formulas of the
paper are in :mod:`skijump.optimize.model`, one function each.
"""

from skijump.optimize.solve import MOMENTUM_MODELS, SOLVERS, solve, solve_stages

__all__ = ["solve", "solve_stages", "SOLVERS", "MOMENTUM_MODELS"]
