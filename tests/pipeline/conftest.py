import sys
import types

import pipeline_fakes
import pytest


@pytest.fixture
def fake_stages(monkeypatch):
    """The stand-in stages of :mod:`pipeline_fakes`, in this process, undone after the test."""
    import skijump.fit
    import skijump.ingest
    import skijump.optimize
    import skijump.viz

    for module, name in ((skijump.ingest, "read_session"), (skijump.fit, "fit_session"),
                         (skijump.optimize, "solve"), (skijump.viz, "write_recording"),
                         (skijump.viz, "write_posture_png")):
        monkeypatch.setattr(module, name, getattr(pipeline_fakes, name), raising=False)
    try:
        import skijump.pipeline.results as results
    except ImportError:
        results = types.ModuleType("skijump.pipeline.results")
        monkeypatch.setitem(sys.modules, "skijump.pipeline.results", results)
    monkeypatch.setattr(results, "write_stages_csv", pipeline_fakes.write_stages_csv,
                        raising=False)
    return pipeline_fakes
