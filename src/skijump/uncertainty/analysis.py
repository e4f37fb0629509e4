"""Monte Carlo over the input uncertainties: 90% intervals and Sobol' indices of the headline.

The draws are SALib's Saltelli design over the active sources (spread > 0), one
uniform factor each (:mod:`skijump.uncertainty.sources`): N base rows give
N (D + 2) draws, from which the Sobol' first-order and total indices of the gain
come (Saltelli 2010 / Jansen estimators, ``SALib.analyze.sobol``). The design
holds only 2N distinct values of each factor, so the intervals come from N (D + 2)
plain draws instead: its A and B rows and N D further independent ones. What each
draw re-runs:

- a draw that changes the film or the sync (digitising, calibration scale, the
  control points, sync) is refitted (``fit_session`` on the perturbed session). Its
  film is drawn about the fit's model of the film (:func:`~skijump.uncertainty.
  sources.model_film`: the low-passed landmarks on the fit's centre-of-mass path),
  not about the film itself: a parametric bootstrap, so that a draw carries the
  film's noise once (docs/uncertainty.md, "What a draw of the film is made from").
  Every refit chooses the low-pass's cut-off again by residual analysis, as the
  nominal fit did (``hold_cutoff`` holds the nominal's). The fast path fills the
  film's gaps from the model; ``brute=True`` leaves them for the refit to bridge.
  Draws of the Saltelli design that share the fit factors share one refit; the
  events' timing moves where the fit is read, without a refit;
- every draw's staged programs are solved on its perturbed problem, all draws
  together (:func:`skijump.optimize.batch.solve_many`, every stage still proved), or
  one after another with a given ``solve`` (the distance objective);
- with ``consistent_draws``, the design's first plain draws are solved through the
  consistent model too, for its own intervals, each warm-started from the nominal
  consistent optimum (the local optimum reached from there).

The distance gain, where the session has a hill, is each draw's take-offs flown
(``distance``, which the pipeline gives); without it, the nominal one moved by the
flight's sensitivities at the filmed take-off times the draw's change of speed and
angle (a linearisation).

Nothing here is proved: the intervals are Monte Carlo estimates with their
``mc_error``; the Sobol' indices of a small design are rough (their SALib
confidence is reported beside them).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from skijump.core.hill import SessionFlights
from skijump.core.model import normal_force
from skijump.core.records import (
    ConsistentSolution,
    FitResult,
    Session,
    StagedSolution,
    SyncSettings,
    TakeoffProblem,
)
from skijump.errors import SessionError
from skijump.uncertainty.sources import (
    FIT_SOURCES,
    SOURCES,
    Source,
    metres_per_px,
    model_film,
    perturb_calibration,
    perturb_points,
    resolve_spreads,
    source_generator,
)

__all__ = ["QUANTITIES", "LEVEL", "Interval", "SourceIndex", "UncertaintyResult",
           "ModelIntervals", "run_uncertainty", "interval", "verdict"]

logger = logging.getLogger(__name__)

#: The quantities every draw reports, in this order (``summary.json`` ``uncertainty.intervals``).
QUANTITIES: tuple[str, ...] = ("filmed_final_speed_mps", "final_speed_mps", "takeoff_angle_deg",
                               "speed_gain_mps", "distance_gain_m")
#: The intervals' probability: from the 5% to the 95% quantile.
LEVEL = 0.9
#: The quantity the Sobol' indices are of.
INDEX_OF = "speed_gain_mps"
#: Bootstrap resamples for an interval's Monte Carlo error.
_MC_RESAMPLES = 200
#: A share of faster draws at least this makes the verdict say the optimum is faster.
CONFIDENT_SHARE = 0.95

Solver = Callable[[TakeoffProblem], StagedSolution]
#: A draw's distance gain [m]: its fit and an edge velocity (v1, v2) [m/s], flown.
Distance = Callable[[FitResult, NDArray[np.float64]], float]


def _finite_dict(record: Any) -> dict[str, float | None]:
    """A dataclass of numbers as JSON-ready values (NaN and inf as ``None``)."""
    return {k: (v if math.isfinite(v) else None) for k, v in dataclasses.asdict(record).items()}


@dataclass(frozen=True)
class Interval:
    """A quantity's nominal value and its interval at :data:`LEVEL`.

    ``mc_error``: the bootstrap standard error of the interval's ends (the larger
    of the two), in the quantity's unit.
    """

    nominal: float
    low: float
    high: float
    mc_error: float

    def as_dict(self) -> dict[str, float | None]:
        return _finite_dict(self)


@dataclass(frozen=True)
class SourceIndex:
    """Sobol' first-order and total index of the gain for one source, with SALib's 95% conf."""

    first: float
    total: float
    first_conf: float = 0.0
    total_conf: float = 0.0

    def as_dict(self) -> dict[str, float | None]:
        return _finite_dict(self)


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def verdict(faster_share: float, draws: int, *, counted: bool = False) -> str:
    """The plain sentence on a gain: faster in at least :data:`CONFIDENT_SHARE` of the draws,
    or no gain beyond the model's error (NaN ``faster_share``: none of ``draws`` had one);
    ``counted``: the sentence says how many draws the share is of."""
    if not math.isfinite(faster_share):
        return f"no interval: none of the {draws} draws had an answer (docs/uncertainty.md)"
    share = 100.0 * faster_share
    of = f"{draws} draws" if counted else "draws"
    if faster_share >= CONFIDENT_SHARE:
        return f"the optimum is faster in {share:.0f}% of {of}"
    return f"no gain beyond the model's error (the optimum is faster in {share:.0f}% of {of})"


def _faster_share(gains: NDArray[np.float64]) -> float:
    """The share of the finite ``gains`` above 0 (NaN without any)."""
    finite = gains[np.isfinite(gains)]
    return float(np.mean(finite > 0)) if finite.size else math.nan


#: The consistent model's quantities, drawn with ``[uncertainty] consistent_draws``.
CONSISTENT_QUANTITIES: tuple[str, ...] = ("final_speed_mps", "takeoff_angle_deg",
                                          "speed_gain_mps")


@dataclass(frozen=True)
class ModelIntervals:
    """Another model's intervals, from its own (fewer) draws (``uncertainty.consistent``).

    ``draws`` of the paper's draws (the plain rows of the Saltelli design, A then B)
    were solved again through the model; ``failed`` of them had no answer.
    """

    model: str
    draws: int
    failed: int
    intervals: Mapping[str, Interval]
    faster_share: float = math.nan

    def verdict(self) -> str:
        """A plain sentence on the model's gain, with the number of its draws (fewer than the
        paper's: docs/uncertainty.md, "Each model")."""
        return verdict(self.faster_share, self.draws, counted=True)

    def as_dict(self) -> dict[str, Any]:
        return {"model": self.model, "draws": self.draws, "failed": self.failed,
                "intervals": {k: v.as_dict() for k, v in self.intervals.items()},
                "faster_share": _finite(self.faster_share), "verdict": self.verdict()}


@dataclass(frozen=True)
class UncertaintyResult:
    """What :func:`run_uncertainty` found (``summary.json`` ``uncertainty``)."""

    draws: int
    evaluations: int
    failed: int
    seed: int
    level: float
    brute: bool
    spreads: Mapping[str, float]
    intervals: Mapping[str, Interval]
    indices: Mapping[str, SourceIndex]
    faster_share: float
    speed_band_mps: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    consistent: ModelIntervals | None = None
    interval_draws: int = 0
    bands: Mapping[str, NDArray[np.float64]] | None = None

    def verdict(self) -> str:
        """A plain sentence on the gain."""
        return verdict(self.faster_share, self.evaluations)

    def as_dict(self) -> dict[str, Any]:
        return {
            "draws": self.draws,
            "evaluations": self.evaluations,
            "interval_draws": self.interval_draws,
            "failed": self.failed,
            "seed": self.seed,
            "level": self.level,
            "model": "paper",  # the staged NP(1..n); the consistent model's is `consistent`
            "method": "brute force" if self.brute else "fast path",
            "spreads": dict(self.spreads),
            "intervals": {k: v.as_dict() for k, v in self.intervals.items()},
            "indices": {k: v.as_dict() for k, v in self.indices.items()},
            "faster_share": _finite(self.faster_share),
            "verdict": self.verdict(),
            "optimal_speed_band_mps": None if self.speed_band_mps is None else {
                "low": [_finite(v) for v in self.speed_band_mps[0]],
                "high": [_finite(v) for v in self.speed_band_mps[1]]},
            "consistent": None if self.consistent is None else self.consistent.as_dict(),
        }

    def speed_band(self) -> NDArray[np.float64] | None:
        """:attr:`speed_band_mps` as an array (2, n + 1) for the recording, or None."""
        return None if self.speed_band_mps is None else np.array(self.speed_band_mps)


def interval(values: NDArray[np.float64], nominal: float, *, rng: np.random.Generator,
             level: float = LEVEL) -> Interval:
    """The central ``level`` interval of ``values`` (NaN dropped) and its bootstrap error."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return Interval(nominal, math.nan, math.nan, math.nan)
    tails = [(1.0 - level) / 2.0, (1.0 + level) / 2.0]
    low, high = np.quantile(finite, tails)
    picks = rng.integers(0, finite.size, size=(_MC_RESAMPLES, finite.size))
    ends = np.quantile(finite[picks], tails, axis=1)
    return Interval(nominal, float(low), float(high), float(np.max(np.std(ends, axis=1))))


def _collapsed(nominal: float) -> Interval:
    """The interval when nothing is uncertain (every spread 0): the nominal value itself."""
    return Interval(nominal, nominal, nominal, 0.0)


def _headline(fitted: FitResult, solution: StagedSolution) -> tuple[float, float, float, float]:
    """Filmed speed [m/s] and angle [rad] at the edge, optimal speed [m/s] and angle [rad]."""
    _, velocity = fitted.kinematics.state_at(fitted.takeoff_end_s)
    return (float(np.hypot(*velocity)), math.atan2(velocity[1], velocity[0]),
            float(solution.speed_mps[-1]), solution.takeoff_angle_rad)


@dataclass(frozen=True)
class _Nominal:
    session: Session
    fitted: FitResult
    headline: tuple[float, float, float, float]
    flights: SessionFlights | None
    #: The fit's model of the film (:func:`model_film`) where the film has the landmark at
    #: all, gaps filled; NaN for a landmark never filmed (the arms of a film without them).
    film_model_m: NDArray[np.float64]

    def quantities(self, headline: tuple[float, float, float, float]) -> NDArray[np.float64]:
        filmed, filmed_angle, final, angle = headline
        distance = math.nan
        if self.flights is not None:
            f0, fa0, v0, a0 = self.headline
            per_speed = self.flights.distance_per_speed_m_per_mps
            per_angle = self.flights.distance_per_angle_m_per_deg
            distance = self.flights.distance_gain_m + \
                per_speed * ((final - v0) - (filmed - f0)) + \
                per_angle * math.degrees((angle - a0) - (filmed_angle - fa0))
        return np.array([filmed, final, math.degrees(angle), final - filmed, distance])


def _refit(nominal: _Nominal, spreads: Mapping[Source, float], factors: Mapping[Source, float],
           seed: int, *, brute: bool, hold_cutoff: bool) -> FitResult:
    from skijump import fit

    session, fitted = nominal.session, nominal.fitted
    rng = {s: source_generator(seed, s, factors.get(s, 0.0)) for s in FIT_SOURCES}
    noise_m = spreads[Source.DIGITISING] * metres_per_px(session)
    scale = spreads[Source.CALIBRATION] * float(rng[Source.CALIBRATION].standard_normal())
    offset = fitted.film_offset_s + \
        spreads[Source.SYNC] * float(rng[Source.SYNC].standard_normal())
    # The brute force's film has the film's gaps, for its refit to bridge again.
    base = np.where(np.isnan(session.film.position_m), np.nan, nominal.film_model_m) \
        if brute else nominal.film_model_m
    points = perturb_points(base, noise_m=noise_m, scale=scale, rng=rng[Source.DIGITISING])
    points = perturb_calibration(session, points, noise_px=spreads[Source.CALIBRATION_POINTS],
                                 rng=rng[Source.CALIBRATION_POINTS])
    perturbed = dataclasses.replace(
        session, film=dataclasses.replace(session.film, position_m=points),
        sync=SyncSettings(film_offset_s=offset),
        filter=dataclasses.replace(session.filter, cutoff_hz=fitted.filter_cutoff_hz)
        if hold_cutoff else session.filter)
    return fit.fit_session(perturbed)


def _shift_events(fitted: FitResult, session: Session, spread_s: float,
                  rng: np.random.Generator) -> FitResult:
    """The fit with take-off start and end each moved by a uniform error of SD ``spread_s``.

    What the events decide moves with them: the filmed speed read at the end, and,
    where the session leaves them to the film ("auto"), T, θ⁰ read at the start from
    the fitted kinematics, v⁰ the nominal's moved by :func:`_velocity_change`, and the
    filmed force domain's limits (widened to take in θ⁰). The fit's
    force-integration window stays the nominal one (a second-order effect).
    """
    from skijump.fit.session import force_domain_limits, force_samples

    if spread_s <= 0:
        return fitted
    half = spread_s * math.sqrt(3.0)  # a uniform over ±half has SD spread_s
    start = fitted.takeoff_start_s + float(rng.uniform(-half, half))
    end = fitted.takeoff_end_s + float(rng.uniform(-half, half))
    settings, problem = session.optimize, fitted.problem
    posture, _ = fitted.kinematics.state_at(start)
    changes: dict[str, Any] = {}
    if settings.takeoff_duration_s is None:
        changes["takeoff_duration_s"] = end - start
    if settings.initial_velocity_mps is None:
        changes["initial_velocity_mps"] = problem.initial_velocity_mps + _velocity_change(
            fitted, start - fitted.takeoff_start_s)
    if settings.initial_posture_rad is None:
        changes["initial_posture_rad"] = posture
        if problem.posture_limits_rad is not None:
            samples = force_samples(fitted.kinematics, start, end, fps=session.film.fps)
            changes["posture_limits_rad"] = force_domain_limits(samples, posture)
    return dataclasses.replace(fitted, takeoff_start_s=start, takeoff_end_s=end,
                               problem=dataclasses.replace(problem, **changes))


def _velocity_change(fitted: FitResult, shift_s: float) -> NDArray[np.float64]:
    """The centre of mass's velocity change [m/s] (2,) from take-off start to ``shift_s`` [s]
    after it (before it where negative): the slope of the fitted velocity over the first
    two film frames at or after the start, times the shift.

    Not the velocity read at the shifted start (``Kinematics.state_at``): the nominal v⁰
    is the force-integrated trajectory's at the start itself, and the frame before it
    carries the differentiated film, up to 0.1 m/s off it on the generated sessions, so
    that every draw's v⁰ (and its optimum) lay below the nominal's, whatever its shift
    (docs/uncertainty.md, "The nominal outside its own interval").
    """
    kinematics = fitted.kinematics
    after = np.flatnonzero(kinematics.time_s >= fitted.takeoff_start_s - 1e-9)[:2]
    if after.size < 2:
        return np.zeros(2)
    velocity = kinematics.com_velocity_mps[after]
    slope = (velocity[1] - velocity[0]) / float(np.diff(kinematics.time_s[after])[0])
    return np.asarray(np.where(np.isfinite(slope), slope, 0.0) * shift_s, dtype=np.float64)


def _lognormal(rng: np.random.Generator, spread: float, size: int | None = None) -> Any:
    """exp(spread z), z standard normal: a positive factor with relative spread ≈ ``spread``."""
    return np.exp(spread * rng.standard_normal(size))


def _perturb_problem(fitted: FitResult, session: Session, spreads: Mapping[Source, float],
                     factors: Mapping[Source, float], seed: int) -> TakeoffProblem:
    from skijump.core.records import ForceCoefficients
    from skijump.core.settings import ForceFitMethod
    from skijump.fit import ForceSamples, force_samples
    from skijump.fit.force import fit_coefficients, fit_force

    def gen(source: Source) -> np.random.Generator:
        return source_generator(seed, source, factors.get(source, 0.0))

    problem = fitted.problem
    changes: dict[str, Any] = {}
    if spreads[Source.SEGMENTS] > 0 and problem.segments is not None:
        rng = gen(Source.SEGMENTS)
        segments = problem.segments
        inertia = segments.inertia_kgm2 * _lognormal(rng, spreads[Source.SEGMENTS], 7)
        mass = segments.mass_kg * _lognormal(rng, spreads[Source.SEGMENTS], 7)
        mass *= segments.mass_kg.sum() / mass.sum()
        changes["segments"] = dataclasses.replace(segments, inertia_kgm2=inertia, mass_kg=mass)
        changes["inertia_kgm2"] = inertia[1:]
    elif spreads[Source.SEGMENTS] > 0:
        changes["inertia_kgm2"] = problem.inertia_kgm2 * _lognormal(
            gen(Source.SEGMENTS), spreads[Source.SEGMENTS], 6)
    if spreads[Source.FRONTAL_AREA] > 0:
        changes["frontal_area_m2"] = problem.frontal_area_m2 * _lognormal(
            gen(Source.FRONTAL_AREA), spreads[Source.FRONTAL_AREA], 4)
    if spreads[Source.LIFT_DRAG] > 0:
        changes["lift_drag_ratio"] = problem.lift_drag_ratio * float(
            _lognormal(gen(Source.LIFT_DRAG), spreads[Source.LIFT_DRAG]))
    if spreads[Source.AIR_DENSITY] > 0:
        changes["air_density_kgpm3"] = problem.air_density_kgpm3 * float(
            _lognormal(gen(Source.AIR_DENSITY), spreads[Source.AIR_DENSITY]))
    if spreads[Source.FORCE_FIT] > 0:
        samples = force_samples(fitted.kinematics, fitted.takeoff_start_s, fitted.takeoff_end_s,
                                fps=session.film.fps)
        predicted = normal_force(samples.knee_rad, samples.hip_rad, problem.force)
        residual = samples.force_n - predicted
        rng = gen(Source.FORCE_FIT)
        resampled = predicted + spreads[Source.FORCE_FIT] * rng.choice(residual, residual.size)
        drawn = ForceSamples(samples.knee_rad, samples.hip_rad, resampled, samples.time_s)
        method = session.optimize.force_fit
        changes["force"] = fit_force(drawn, method=method).coefficients \
            if method is ForceFitMethod.SIX_POINT else \
            ForceCoefficients.from_array(fit_coefficients(drawn, method=method))
    return dataclasses.replace(problem, **changes) if changes else problem


def _solve_all(problems: Mapping[int, TakeoffProblem], solve: Solver | None,
               nominal: StagedSolution) -> dict[int, StagedSolution | Exception]:
    """Every draw's staged optimum: together (``optimize.batch``) unless ``solve`` is given.

    Together: the certified branch and bound of every draw at once, stage by stage,
    warm-started from the nominal optimum, each stage still proved
    (:func:`skijump.optimize.batch.solve_many`). ``solve`` (the pipeline's distance
    objective, on the grid): one draw after another.
    """
    from skijump.optimize.batch import solve_many

    rows = list(problems)
    if solve is None:
        return dict(zip(rows, solve_many([problems[r] for r in rows], warm_start=nominal),
                        strict=True))
    out: dict[int, StagedSolution | Exception] = {}
    for row in rows:
        try:
            out[row] = solve(problems[row])
        except (SessionError, ValueError, np.linalg.LinAlgError) as error:
            out[row] = error
    return out


#: The optimal curves the recording draws a band around (:class:`StagedSolution` fields).
BAND_CURVES: tuple[str, ...] = ("speed_mps", "velocity_mps", "posture_rad", "force_n")


def _curve_bands(solved: Mapping[int, StagedSolution], nominal: StagedSolution
                 ) -> dict[str, NDArray[np.float64]] | None:
    """The 5% and 95% quantiles of the draws' optimal curves after each stage (the
    recording's bands), over the draws with the nominal's number of stages; None without
    any. Keys :data:`BAND_CURVES`, each (2, n + 1, ...): low, high."""
    same = [d for d in solved.values() if d.speed_mps.shape == nominal.speed_mps.shape]
    if not same:
        return None
    tails = [(1.0 - LEVEL) / 2.0, (1.0 + LEVEL) / 2.0]
    return {name: np.quantile(np.array([getattr(d, name) for d in same]), tails, axis=0)
            for name in BAND_CURVES}


def _plain_rows(rows: int, dimensions: int) -> list[int]:
    """The Saltelli design's rows that are plain draws of every source: A's, then B's.

    SALib lays the design out in blocks of D + 2 rows, [A_i, AB_i^1..AB_i^D, B_i]; the A
    and B rows are two scrambled Sobol' samples of the joint distribution.
    """
    block = dimensions + 2
    return list(range(0, rows, block)) + list(range(block - 1, rows, block))


def _consistent_intervals(nominal: ConsistentSolution, fits: Mapping[int, FitResult],
                          solved: Mapping[int, StagedSolution], filmed_speed_mps: float,
                          rows: list[int], seed: int, *, distance: Distance | None,
                          nominal_distance_gain_m: float | None) -> ModelIntervals:
    """The consistent model's intervals over the draws in ``rows`` (beyond the paper).

    Each draw's fit (with its drawn problem) and staged optimum go through
    :func:`skijump.optimize.solve_consistent` warm-started from the nominal (``warm``:
    film and plate reconciled from the nominal's reconciliation, the optimum sought from
    the nominal's alone, the multi-start only where that fails), so that a draw's answer
    is the local optimum reached from the nominal's (docs/uncertainty.md, "Each model");
    its gain is over the draw's own filmed speed, and with ``distance`` (a hill) its
    take-off is flown for ``distance_gain_m``. A draw without an answer counts in
    ``failed``, and so does one whose answer the judge would refuse as the nominal's:
    a take-off that does not leave the table upwards (``consistent-takeoff-angle``).
    """
    from skijump.errors import OptimizeError
    from skijump.judge.checks import leaves_upwards
    from skijump.optimize import solve_consistent

    found = []
    failed = len(rows) - len(fits)
    for row, fit_draw in fits.items():
        try:
            motion = solve_consistent(fit_draw, solved[row], warm=nominal).optimum
        except (OptimizeError, ValueError, np.linalg.LinAlgError) as error:
            logger.debug("consistent draw %d failed: %s", row, error)
            failed += 1
            continue
        if not leaves_upwards(motion.com_velocity_mps[-1]):
            logger.debug("consistent draw %d is implausible: it leaves the table at %+.2f deg",
                         row, math.degrees(motion.takeoff_angle_rad))
            failed += 1
            continue
        _, velocity = fit_draw.kinematics.state_at(fit_draw.takeoff_end_s)
        flown = math.nan
        if distance is not None and nominal_distance_gain_m is not None:
            try:
                flown = distance(fit_draw, np.asarray(motion.com_velocity_mps[-1]))
            except (SessionError, ValueError) as error:
                logger.debug("consistent draw %d's flight failed: %s", row, error)
        found.append([motion.final_speed_mps, math.degrees(motion.takeoff_angle_rad),
                      motion.final_speed_mps - float(np.hypot(*velocity)), flown])
    values = np.array(found).reshape(-1, 4)
    nominals = _consistent_nominals(nominal, filmed_speed_mps, nominal_distance_gain_m)
    rng = np.random.default_rng([seed, 2])
    return ModelIntervals("consistent", len(rows), failed, {
        q: interval(values[:, i], value, rng=rng) for i, (q, value) in enumerate(
            nominals.items())}, faster_share=_faster_share(values[:, 2]))


def _consistent_nominals(nominal: ConsistentSolution, filmed_speed_mps: float,
                         nominal_distance_gain_m: float | None) -> dict[str, float]:
    """The consistent model's nominal quantities (:data:`CONSISTENT_QUANTITIES`, then
    ``distance_gain_m`` with a hill): its speed [m/s] and angle [deg] at the edge, its gain
    over the filmed speed [m/s] and its distance gain [m]."""
    centre = nominal.optimum
    found = dict(zip(CONSISTENT_QUANTITIES, (
        centre.final_speed_mps, math.degrees(centre.takeoff_angle_rad),
        centre.final_speed_mps - filmed_speed_mps), strict=True))
    if nominal_distance_gain_m is not None:
        found["distance_gain_m"] = nominal_distance_gain_m
    return found


def _design(active: list[Source], draws: int, seed: int) -> NDArray[np.float64]:
    from SALib.sample import sobol as sobol_sample

    spec = {"num_vars": len(active), "names": [s.value for s in active],
            "bounds": [[0.0, 1.0]] * len(active)}
    return np.asarray(sobol_sample.sample(spec, draws, calc_second_order=False, scramble=True,
                                          seed=seed % 2**32), dtype=np.float64)


def _extra_plain(active: list[Source], draws: int, seed: int) -> NDArray[np.float64]:
    """N D further plain draws of every source (independent uniforms), for the intervals.

    A Saltelli design of N base rows holds only 2N distinct values of each factor (every
    AB row repeats A's or B's): the intervals would rest on 2N values of the source that
    dominates them (16 at the default N = 8; on kang-jian-k90 the calibration's), so
    their ends scattered from one seed to another by about half their width. These rows,
    with the design's A and B rows, make N (D + 2) draws with a distinct value of every
    factor each (docs/uncertainty.md, "Coverage").
    """
    return np.random.default_rng([seed, 3]).random((draws * len(active), len(active)))


def _indices(active: list[Source], values: NDArray[np.float64], seed: int
             ) -> dict[str, SourceIndex]:
    from SALib.analyze import sobol as sobol_analyze

    out = {s.value: SourceIndex(0.0, 0.0) for s in Source}
    finite = values[np.isfinite(values)]
    if not active or finite.size < values.size or float(np.var(finite)) == 0.0:
        if finite.size < values.size:
            logger.info("Sobol' indices left at 0: %d draws failed", values.size - finite.size)
        return out
    spec = {"num_vars": len(active), "names": [s.value for s in active],
            "bounds": [[0.0, 1.0]] * len(active)}
    found = sobol_analyze.analyze(spec, values, calc_second_order=False, num_resamples=100,
                                  seed=seed % 2**32)
    for i, source in enumerate(active):
        out[source.value] = SourceIndex(float(found["S1"][i]), float(found["ST"][i]),
                                        float(found["S1_conf"][i]), float(found["ST_conf"][i]))
    return out


def run_uncertainty(session: Session, fitted: FitResult, solution: StagedSolution, *,
                    flights: SessionFlights | None = None, solve: Solver | None = None,
                    draws: int | None = None, seed: int | None = None,
                    spreads: Mapping[str, float] | None = None,
                    brute: bool = False, consistent: ConsistentSolution | None = None,
                    consistent_draws: int | None = None,
                    distance: Distance | None = None,
                    hold_cutoff: bool = False) -> UncertaintyResult | None:
    """Intervals and Sobol' indices of the headline over the input uncertainties.

    Parameters
    ----------
    session, fitted, solution
        The nominal run: what ingest read, its fit and its staged optimum.
    flights
        The nominal flights over the session's hill (for ``distance_gain_m``), or None.
    solve
        Solves a perturbed problem, one draw after another (the pipeline passes its
        distance objective through this); None: every draw's certified staged
        optimum at once (:func:`skijump.optimize.batch.solve_many`).
    draws, seed, spreads
        Override the session's ``[uncertainty]`` (``draws``: the Saltelli base N, a
        power of two; ``spreads`` by source name, the rest from the defaults).
    brute
        The reference the fast path is checked against (bench/uncertainty_bench.py):
        only the intervals' plain draws are made (the indices are left at 0), each
        refitted from its drawn film with the film's gaps left in it (gaps bridged and
        the cut-off chosen again by the refit); pass ``solve`` to solve each on its own
        and ``distance`` to fly it.
    distance
        A draw's distance gain [m] from its fit and the optimum's edge velocity, flown
        (the pipeline passes :func:`skijump.pipeline.flights.flown_gain_m`); None: the
        nominal's moved by the flight's sensitivities (a linearisation).
    hold_cutoff
        Refit with the low-pass's cut-off at the nominal fit's (True) instead of chosen
        again by residual analysis on each drawn film, as the nominal fit chose it
        (False, the default; a session's own ``filter.cutoff_hz`` is kept either way).
    consistent, consistent_draws
        The nominal consistent optimum (None: not drawn) and how many of the draws to
        solve through it too (``[uncertainty] consistent_draws`` by default; at most the
        design's 2N plain rows): :func:`skijump.optimize.solve_consistent` on each, a
        third of a second a draw on the sample, warm-started from ``consistent``.

    Returns
    -------
    UncertaintyResult or None
        None when ``draws`` is 0 (the uncertainty is off).
    """
    settings = session.uncertainty
    draws = settings.draws if draws is None else draws
    seed = settings.seed if seed is None else seed
    if draws <= 0:
        return None
    resolved = resolve_spreads(session, fitted, spreads)
    active = [s for s in Source if resolved[s] > 0]
    never_filmed = np.all(np.isnan(session.film.position_m), axis=0)
    film_model = np.where(never_filmed, np.nan, model_film(fitted, fps=session.film.fps))
    nominal = _Nominal(session, fitted, _headline(fitted, solution), flights, film_model)
    nominal_values = nominal.quantities(nominal.headline)

    fit_active = [s for s in active if s in FIT_SOURCES]
    saltelli = _design(active, draws, seed) if active else np.zeros((0, 0))
    design = np.vstack([saltelli, _extra_plain(active, draws, seed)]) if active else saltelli
    plain = _plain_rows(saltelli.shape[0], len(active)) + \
        list(range(saltelli.shape[0], design.shape[0]))
    values = np.tile(nominal_values, (max(design.shape[0], 1), 1))
    refits: dict[tuple[float, ...], FitResult | None] = {}
    failed = 0
    drawn_fits: dict[int, FitResult] = {}
    problems: dict[int, TakeoffProblem] = {}
    # The brute force is the intervals' reference: only their (plain) draws are made.
    for row_index in (plain if brute else range(design.shape[0])):
        row = design[row_index]
        factors = dict(zip(active, (float(u) for u in row), strict=True))
        key = tuple(factors[s] for s in fit_active)
        try:
            if not fit_active:
                refitted: FitResult | None = fitted
            elif key in refits:
                refitted = refits[key]
            else:
                refitted = refits[key] = _refit(
                    nominal, resolved, factors, seed, brute=brute,
                    hold_cutoff=hold_cutoff)
            if refitted is None:
                raise SessionError("its refit failed")
            refitted = _shift_events(refitted, session, resolved[Source.EVENTS],
                                     source_generator(seed, Source.EVENTS,
                                                      factors.get(Source.EVENTS, 0.0)))
            problems[row_index] = _perturb_problem(refitted, session, resolved, factors, seed)
            drawn_fits[row_index] = refitted
        except (SessionError, ValueError, np.linalg.LinAlgError) as error:
            if fit_active and key not in refits:
                refits[key] = None
            logger.debug("uncertainty draw %d failed: %s", row_index, error)
            failed += 1
            values[row_index] = math.nan
    solved: dict[int, StagedSolution] = {}
    for row_index, drawn in _solve_all(problems, solve, solution).items():
        if isinstance(drawn, Exception):
            logger.debug("uncertainty draw %d failed: %s", row_index, drawn)
            failed += 1
            values[row_index] = math.nan
        else:
            solved[row_index] = drawn
            values[row_index] = nominal.quantities(_headline(drawn_fits[row_index], drawn))
            if distance is not None and flights is not None:
                try:
                    values[row_index, QUANTITIES.index("distance_gain_m")] = distance(
                        drawn_fits[row_index], drawn.velocity_mps[-1])
                except (SessionError, ValueError) as error:
                    logger.debug("uncertainty draw %d's flight failed: %s", row_index, error)
                    values[row_index] = math.nan
                    failed += 1
    bands = _curve_bands({r: solved[r] for r in plain if r in solved}, solution) \
        if active else None
    band = None if bands is None else (tuple(float(v) for v in bands["speed_mps"][0]),
                                       tuple(float(v) for v in bands["speed_mps"][1]))
    wanted = settings.consistent_draws if consistent_draws is None else consistent_draws
    beyond = None
    consistent_gain_m = None if flights is None or flights.consistent is None \
        else flights.consistent.distance_m - flights.filmed.distance_m
    if consistent is not None and wanted > 0 and active:
        rows = plain[:wanted]
        fits = {r: dataclasses.replace(drawn_fits[r], problem=problems[r],
                                       segments=problems[r].segments or drawn_fits[r].segments)
                for r in rows if r in solved}
        beyond = _consistent_intervals(
            consistent, fits, solved, nominal.headline[0], rows, seed, distance=distance,
            nominal_distance_gain_m=consistent_gain_m)
    elif consistent is not None and wanted > 0:  # nothing uncertain: the nominal itself
        nominals = _consistent_nominals(consistent, nominal.headline[0], consistent_gain_m)
        beyond = ModelIntervals("consistent", 0, 0, {q: _collapsed(v) for q, v in nominals.items()},
                                faster_share=float(nominals["speed_gain_mps"] > 0))
    if failed:
        logger.warning("%d of %d uncertainty draws failed (left out of the intervals)", failed,
                       design.shape[0])
    rng = np.random.default_rng([seed, 1])
    plain_values = values[plain] if active else values
    intervals = {q: interval(plain_values[:, i], float(nominal_values[i]), rng=rng) if active
                 else _collapsed(float(nominal_values[i]))
                 for i, q in enumerate(QUANTITIES)
                 if q != "distance_gain_m" or flights is not None}
    gain = values[:saltelli.shape[0], QUANTITIES.index(INDEX_OF)]
    faster = _faster_share(plain_values[:, QUANTITIES.index(INDEX_OF)])
    return UncertaintyResult(
        draws=draws, evaluations=len(plain) if brute else int(design.shape[0]), failed=failed,
        seed=seed, level=LEVEL,
        brute=brute, spreads={s.value: resolved[s] for s in SOURCES},
        intervals=intervals, indices=_indices([] if brute else active, gain, seed),
        faster_share=faster,
        speed_band_mps=band, consistent=beyond, interval_draws=len(plain) if active else 0,
        bands=bands)
