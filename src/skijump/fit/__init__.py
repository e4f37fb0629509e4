"""skijump.fit: from an ingested session to the optimizer's inputs, with diagnostics.

:func:`fit_session` is the stage's entry point; the modules hold the steps
(filtering, kinematics, anthropometry, events, force, aero) as plain
functions that can be used alone.
"""

from skijump.fit.force import ForceSamples, fit_force
from skijump.fit.session import fit_session, force_samples

__all__ = ["fit_session", "fit_force", "force_samples", "ForceSamples"]
