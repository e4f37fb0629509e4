"""The shared core: the body model, the settings and the records passed between stages.

The four stages (ingest, fit, optimize, viz) import only from here and
:mod:`skijump.errors`, never from each other; :mod:`skijump.pipeline` composes them.
"""
