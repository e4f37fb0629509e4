"""skijump: the optimal ski-jump take-off for an athlete, from film and force plate.

Guan, Li & Yu (1991), "Optimization of the take-off movement of ski jumping
with the method of mathematical programming", read as in ``docs/model.md``.
Stages: :mod:`skijump.ingest` → :mod:`skijump.fit` → :mod:`skijump.optimize` →
:mod:`skijump.viz`, composed by :mod:`skijump.pipeline`.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("skijump")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0+unknown"

__all__ = ["__version__"]
