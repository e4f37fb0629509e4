"""Search the per-angle timing of a sample session's technique (how sessions.py got its numbers).

Usage::

    python tools/samplegen/tune.py li-baoquan-k45

Keeps the session's start posture, its posture when the skis leave the edge and its
take-off duration, and searches the knee/hip/ankle delays and the fraction of each
cycloidal law reached at the edge (neck fixed: delay 0.04 s, fraction 0.9) for the
lowest plate-force peak whose force stays above 0.55 body weight up to the edge, with
no target angle past the joint limits. Prints the rounded timing to copy into
``sessions.py``. Differential evolution with a fixed seed: the same answer each run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from samplegen.build import athlete_segments, jump_spec  # noqa: E402
from samplegen.sessions import session_by_id, technique_through  # noqa: E402
from samplegen.simulate import normal_force_n, posture_rad  # noqa: E402

#: Largest target angles a joint may be driven to (ankle, knee, hip, neck) [deg].
JOINT_LIMITS_DEG = np.array([106.0, 180.0, 175.0, 150.0])
NECK_DELAY_S, NECK_FRACTION = 0.04, 0.9
MIN_FORCE_BODY_WEIGHTS = 0.55
#: Bounds: ankle, knee, hip delay [s]; ankle, knee, hip fraction at the edge [-].
BOUNDS = [(0.0, 0.12), (0.0, 0.08), (0.0, 0.08), (0.3, 1.0), (0.3, 1.0), (0.3, 1.0)]
#: Sessions whose technique is defined by its timing: the hip leads, the knee waits.
SESSION_BOUNDS = {
    "li-baoquan-k45-hip-first": [(0.0, 0.12), (0.03, 0.08), (0.0, 0.02), (0.3, 1.0),
                                 (0.3, 0.6), (0.65, 1.0)],
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("session")
    args = parser.parse_args(argv)
    spec = session_by_id(args.session)
    segments = athlete_segments(spec)
    duration = spec.takeoff_duration_s
    base = jump_spec(spec, segments)
    start = tuple(law.start_deg for law in spec.technique.laws)
    end = tuple(np.degrees(posture_rad(base, np.float64(duration))))
    body_weight = spec.athlete.body_mass_kg * base.gravity_mps2
    t = np.linspace(0.0, duration, 81)

    def force(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        technique = technique_through(
            start, end, duration_s=duration, delays_s=(x[0], x[1], x[2], NECK_DELAY_S),
            fractions=(x[3], x[4], x[5], NECK_FRACTION))
        targets = np.array([law.target_deg for law in technique.laws])
        trial = base.__class__(**{**base.__dict__, "technique": technique})
        # v1 only enters through the lift, a few newtons: a constant is close enough.
        return normal_force_n(trial, t, np.full(t.size, spec.initial_speed_mps)), targets

    def cost(x: np.ndarray) -> float:
        f, targets = force(x)
        over_limit = np.sum(np.maximum(targets - JOINT_LIMITS_DEG, 0.0))
        too_low = max(0.0, MIN_FORCE_BODY_WEIGHTS * body_weight - f.min())
        return f.max() / body_weight + 100.0 * over_limit + 0.05 * too_low

    bounds = SESSION_BOUNDS.get(spec.session_id, BOUNDS)
    result = differential_evolution(cost, bounds, seed=0, maxiter=60, popsize=12, tol=1e-6,
                                    polish=False)
    x = np.round(result.x, 3)
    f, targets = force(x)
    print(f"delays_s=({x[0]}, {x[1]}, {x[2]}, {NECK_DELAY_S}), "
          f"fractions=({x[3]}, {x[4]}, {x[5]}, {NECK_FRACTION})")
    print(f"peak {f.max():.0f} N = {f.max() / body_weight:.2f} body weights, "
          f"minimum {f.min():.0f} N, targets {np.round(targets, 1)} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
