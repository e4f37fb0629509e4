"""Writers for what ``skijump run`` adds to the optimisation's files (OUTPUTS.md).

``stages.csv`` is written by :mod:`skijump.pipeline.results` (shared with
``skijump optimize``); this module writes the rest of a session's results:
``kinematics.csv``, ``fit.json``, the full ``summary.json`` (optimal against
filmed) and ``config.toml``, the session's configuration with every default
and every ``"auto"`` made explicit. Degrees appear here, at the file edge.

Numbers are written in full precision (``repr`` of a float), missing values as
an empty CSV cell or JSON ``null``.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime as dt
import io
import json
import math
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from skijump import __version__
from skijump.core.atomic import write_text_atomic
from skijump.core.body import POSTURE_KEYS, SEGMENTS, posture_to_degrees_dict
from skijump.core.hill import SessionFlights, hill_catalogue
from skijump.core.records import (
    ConsistentMotion,
    ConsistentSolution,
    FitResult,
    Kinematics,
    Session,
    StagedSolution,
    TakeoffProblem,
)
from skijump.core.settings import FRONTAL_AREA_KEYS, INERTIA_KEYS, TakeoffModel
from skijump.ingest._text import load_toml
from skijump.judge import Verdict, judge_result

if TYPE_CHECKING:
    from skijump.uncertainty import UncertaintyResult

__all__ = [
    "RESULTS_FORMAT",
    "SessionSummary",
    "summarise",
    "ModelOutcome",
    "OPTIMAL_MOTION_COLUMNS",
    "write_optimal_motion_csv",
    "write_kinematics_csv",
    "write_fit_json",
    "summary_dict",
    "write_summary_json",
    "resolved_config",
    "write_config_toml",
    "to_toml",
]

#: OUTPUTS.md "results format 1".
RESULTS_FORMAT = 1

KINEMATICS_COLUMNS: tuple[str, ...] = (
    "frame", "time_s", *(f"{k}_deg" for k in POSTURE_KEYS), "com_x_m", "com_y_m",
    "com_v1_mps", "com_v2_mps", "force_n",
)


def _number(value: float) -> float | None:
    """A float for JSON: ``None`` for NaN or infinity (JSON has neither)."""
    value = float(value)
    return value if math.isfinite(value) else None


def _cell(value: float) -> str:
    value = float(value)
    return repr(value) if math.isfinite(value) else ""


def _json_text(data: Mapping[str, Any]) -> str:
    return json.dumps(data, indent=2, allow_nan=False, ensure_ascii=False) + "\n"


@dataclass(frozen=True)
class ModelOutcome:
    """One model's take-off at the edge (``summary.json``'s ``paper`` and ``consistent``).

    Speed [m/s], take-off angle atan2(v2, v1) [deg], posture [deg], the
    largest normal force the model asks of the table [N] and the distance it
    flies on the session's hill [m] (NaN, ``null`` in JSON, without a hill profile).
    """

    final_speed_mps: float
    takeoff_angle_deg: float
    final_posture_deg: dict[str, float]
    peak_force_n: float
    distance_m: float = math.nan

    def as_dict(self) -> dict[str, Any]:
        return {"final_speed_mps": _number(self.final_speed_mps),
                "takeoff_angle_deg": _number(self.takeoff_angle_deg),
                "final_posture_deg": {k: _number(v) for k, v in self.final_posture_deg.items()},
                "peak_force_n": _number(self.peak_force_n),
                "distance_m": _number(self.distance_m)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None) -> ModelOutcome | None:
        if data is None:
            return None

        def num(value: Any) -> float:
            return math.nan if value is None else float(value)

        return cls(final_speed_mps=num(data["final_speed_mps"]),
                   takeoff_angle_deg=num(data["takeoff_angle_deg"]),
                   final_posture_deg={k: num(v) for k, v in data["final_posture_deg"].items()},
                   peak_force_n=num(data["peak_force_n"]),
                   distance_m=num(data.get("distance_m")))


def paper_outcome(solution: StagedSolution) -> ModelOutcome:
    """The staged optimum's last stage (the paper's model)."""
    return ModelOutcome(final_speed_mps=float(solution.speed_mps[-1]),
                        takeoff_angle_deg=math.degrees(solution.takeoff_angle_rad),
                        final_posture_deg=posture_to_degrees_dict(solution.posture_rad[-1]),
                        peak_force_n=float(np.max(solution.force_n[1:])))


def consistent_outcome(solution: ConsistentSolution) -> ModelOutcome:
    """The consistent optimum at the edge (beyond the paper)."""
    motion = solution.optimum
    return ModelOutcome(final_speed_mps=motion.final_speed_mps,
                        takeoff_angle_deg=math.degrees(motion.takeoff_angle_rad),
                        final_posture_deg=posture_to_degrees_dict(motion.posture_rad[-1]),
                        peak_force_n=float(np.max(motion.normal_force_n)))


def consistent_terms(solution: ConsistentSolution) -> dict[str, Any]:
    """``summary.json``'s ``consistent_solver``: what was tried and what it rests on."""
    filmed = solution.filmed
    return {
        "optimum": "local" if solution.improved else "filmed (no start beat it)",
        "objective": solution.objective.value,
        "objective_value": _number(solution.objective_value),
        "filmed_objective_value": _number(solution.filmed_objective_value),
        "starts": [{"name": s.name, "status": s.status, "objective": _number(s.objective),
                    "max_violation": _number(s.max_violation)} for s in solution.starts],
        "reconcile_status": solution.reconcile_status,
        "filmed_model_speed_mps": _number(filmed.final_speed_mps),
        "filmed_model_peak_force_n": _number(float(np.max(filmed.normal_force_n))),
        "capacity_margin_n": _number(solution.capacity_margin_n),
        "cop_bounds_m": [_number(v) for v in solution.cop_bounds_m],
        "filmed_within_foot": bool(solution.filmed_within_foot),
        "posture_bounds_deg": {k: [_number(np.degrees(solution.posture_bounds_rad[0, i])),
                                   _number(np.degrees(solution.posture_bounds_rad[1, i]))]
                               for i, k in enumerate(POSTURE_KEYS)},
        "rate_bounds_degps": {k: _number(np.degrees(solution.rate_bounds_radps[i]))
                              for i, k in enumerate(POSTURE_KEYS)},
        "peak_joint_torque_nm": {k: _number(float(np.max(np.abs(
            solution.optimum.joint_torque_nm[:, i])))) for i, k in enumerate(POSTURE_KEYS)},
        "torque_bounds_nm": None if solution.torque_bounds_nm is None else {
            k: _number(float(v)) for k, v in zip(POSTURE_KEYS, solution.torque_bounds_nm,
                                                 strict=False)},
    }


@dataclass(frozen=True)
class SessionSummary:
    """The headline of a session: the optimal take-off against the filmed one.

    Speeds in m/s, angles in degrees (this record exists to be written and shown).
    The take-off angle is atan2(v2, v1) of the centre of mass at the end of
    take-off, in the table frame. ``peak_force_n`` is the largest F(θ3, θ4) the
    optimum asks of the table, ``filmed_peak_force_n`` the largest normal force
    measured during take-off [N]: far apart, the optimum rests on F where it
    was never measured. ``plausible`` and ``warnings`` ((code, message)
    pairs) are the verdict of :mod:`skijump.judge` (docs/plausibility.md).
    """

    session_id: str
    final_speed_mps: float
    takeoff_angle_deg: float
    final_posture_deg: dict[str, float]
    filmed_final_speed_mps: float
    filmed_takeoff_angle_deg: float
    filmed_final_posture_deg: dict[str, float]
    input_hash: str
    method: str
    peak_force_n: float = math.nan
    filmed_peak_force_n: float = math.nan
    plausible: bool = True
    warnings: tuple[tuple[str, str], ...] = ()
    objective: str = "speed"  # what each NP(j) maximised: "speed" (the paper) or "distance"
    hill_profile: str = ""  # the flown hill's name; "" when the session has no profile
    filmed_distance_m: float = math.nan
    optimal_distance_m: float = math.nan
    distance_per_speed_m_per_mps: float = math.nan
    distance_per_v2_m_per_mps: float = math.nan
    distance_per_angle_m_per_deg: float = math.nan
    uncertainty: Mapping[str, Any] | None = None  # docs/uncertainty.md; None when it is off
    athlete_id: str = ""  # ``[athlete] id`` (the session's own id when not given)
    session_date: str = ""  # ``[session] date``, ISO 8601; "" when not given
    software_version: str = __version__
    results_format: int = RESULTS_FORMAT
    model: str = "paper"
    paper: ModelOutcome | None = None
    consistent: ModelOutcome | None = None
    consistent_solver: dict[str, Any] | None = None

    @property
    def distance_gain_m(self) -> float:
        """Optimal minus filmed distance on the session's hill [m] (NaN without a hill)."""
        return self.optimal_distance_m - self.filmed_distance_m

    @property
    def speed_gain_mps(self) -> float:
        """Optimal minus filmed speed at the end of take-off [m/s]."""
        return self.final_speed_mps - self.filmed_final_speed_mps

    @property
    def speed_gain_interval_mps(self) -> tuple[float, float]:
        """The 90% interval (low, high) [m/s] of :attr:`speed_gain_mps`, the leading model's
        gain: the paper's, or with ``model = "consistent"`` the consistent model's where it
        was drawn; NaN when the uncertainty is off (or that model was not drawn)."""
        block = self.uncertainty or {}
        if self.model == "consistent":
            block = block.get("consistent") or {}
        found = block.get("intervals", {}).get("speed_gain_mps") or {}
        low, high = found.get("low"), found.get("high")
        return (math.nan if low is None else float(low), math.nan if high is None else float(high))

    def posture_differences_deg(self) -> list[tuple[str, float]]:
        """Optimal minus filmed final posture per joint [deg], largest magnitude first."""
        diffs = [(k, self.final_posture_deg[k] - self.filmed_final_posture_deg[k])
                 for k in POSTURE_KEYS]
        return sorted(diffs, key=lambda item: -abs(item[1]) if math.isfinite(item[1]) else 0.0)

    def as_dict(self) -> dict[str, Any]:
        return {
            "results_format": self.results_format,
            "session_id": self.session_id,
            "athlete_id": self.athlete_id,
            "session_date": self.session_date or None,
            "final_speed_mps": _number(self.final_speed_mps),
            "takeoff_angle_deg": _number(self.takeoff_angle_deg),
            "final_posture_deg": {k: _number(v) for k, v in self.final_posture_deg.items()},
            "filmed_final_speed_mps": _number(self.filmed_final_speed_mps),
            "filmed_takeoff_angle_deg": _number(self.filmed_takeoff_angle_deg),
            "filmed_final_posture_deg": {k: _number(v)
                                         for k, v in self.filmed_final_posture_deg.items()},
            "speed_gain_mps": _number(self.speed_gain_mps),
            "peak_force_n": _number(self.peak_force_n),
            "filmed_peak_force_n": _number(self.filmed_peak_force_n),
            "plausible": self.plausible,
            "warnings": [{"code": code, "message": message} for code, message in self.warnings],
            "objective": self.objective,
            "hill_profile": self.hill_profile or None,
            "filmed_distance_m": _number(self.filmed_distance_m),
            "optimal_distance_m": _number(self.optimal_distance_m),
            "distance_gain_m": _number(self.distance_gain_m),
            "distance_per_speed_m_per_mps": _number(self.distance_per_speed_m_per_mps),
            "distance_per_v2_m_per_mps": _number(self.distance_per_v2_m_per_mps),
            "distance_per_angle_m_per_deg": _number(self.distance_per_angle_m_per_deg),
            "uncertainty": None if self.uncertainty is None else dict(self.uncertainty),
            "method": self.method,
            "software_version": self.software_version,
            "input_hash": self.input_hash,
            "model": self.model,
            "paper": None if self.paper is None else self.paper.as_dict(),
            "consistent": None if self.consistent is None else self.consistent.as_dict(),
            "consistent_solver": self.consistent_solver,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SessionSummary:
        """Read back what :meth:`as_dict` wrote (``null`` becomes NaN)."""

        def num(value: Any) -> float:
            return math.nan if value is None else float(value)

        return cls(
            session_id=str(data["session_id"]),
            athlete_id=str(data.get("athlete_id") or data["session_id"]),
            session_date=str(data.get("session_date") or ""),
            final_speed_mps=num(data["final_speed_mps"]),
            takeoff_angle_deg=num(data["takeoff_angle_deg"]),
            final_posture_deg={k: num(v) for k, v in data["final_posture_deg"].items()},
            filmed_final_speed_mps=num(data["filmed_final_speed_mps"]),
            filmed_takeoff_angle_deg=num(data["filmed_takeoff_angle_deg"]),
            filmed_final_posture_deg={k: num(v)
                                      for k, v in data["filmed_final_posture_deg"].items()},
            input_hash=str(data["input_hash"]),
            method=str(data["method"]),
            peak_force_n=num(data.get("peak_force_n")),
            filmed_peak_force_n=num(data.get("filmed_peak_force_n")),
            plausible=bool(data.get("plausible", True)),
            warnings=tuple((str(w["code"]), str(w["message"])) for w in data.get("warnings", [])),
            objective=str(data.get("objective", "speed")),
            hill_profile=str(data.get("hill_profile") or ""),
            filmed_distance_m=num(data.get("filmed_distance_m")),
            optimal_distance_m=num(data.get("optimal_distance_m")),
            distance_per_speed_m_per_mps=num(data.get("distance_per_speed_m_per_mps")),
            distance_per_v2_m_per_mps=num(data.get("distance_per_v2_m_per_mps")),
            distance_per_angle_m_per_deg=num(data.get("distance_per_angle_m_per_deg")),
            uncertainty=data.get("uncertainty"),
            software_version=str(data["software_version"]),
            results_format=int(data["results_format"]),
            model=str(data.get("model", "paper")),
            paper=ModelOutcome.from_dict(data.get("paper")),
            consistent=ModelOutcome.from_dict(data.get("consistent")),
            consistent_solver=data.get("consistent_solver"),
        )


def summarise(session: Session, fit: FitResult, solution: StagedSolution, *,
              input_hash: str, verdict: Verdict | None = None,
              flights: SessionFlights | None = None,
              consistent: ConsistentSolution | None = None,
              consistent_notes: Mapping[str, Any] | None = None,
              uncertainty: UncertaintyResult | None = None) -> SessionSummary:
    """The headline: the optimum of ``optimize.model`` against the film at the end of take-off.

    ``verdict``: :func:`skijump.judge.judge_result`'s (of the paper's optimum and
    the consistent one), computed here when not given. ``flights``: both take-offs flown over the
    session's hill (:func:`skijump.pipeline.flights.fly_session`), None without
    a hill profile. Both models are in the summary (``paper``, ``consistent``);
    the top-level keys are the leading model's. ``consistent_notes`` join
    ``consistent_solver`` as they are; their ``error`` says why the consistent
    model has no answer (``consistent`` then ``None``).
    ``uncertainty``: :func:`skijump.uncertainty.run_uncertainty`'s (of the paper's staged
    optimum), None when it is off.
    """
    if verdict is None:
        verdict = judge_result(session, fit, solution, consistent)
    kin = fit.kinematics
    posture, velocity = kin.state_at(fit.takeoff_end_s)
    on_table = (kin.time_s >= fit.takeoff_start_s) & (kin.time_s <= fit.takeoff_end_s)
    measured = kin.force_n[on_table]
    measured = measured[np.isfinite(measured)]
    paper = paper_outcome(solution)
    beyond = None if consistent is None else consistent_outcome(consistent)
    if flights is not None:  # the distances each model's take-off flies
        paper = dataclasses.replace(paper, distance_m=flights.optimal.distance_m)
        if beyond is not None and flights.consistent is not None:
            beyond = dataclasses.replace(beyond, distance_m=flights.consistent.distance_m)
    leading = session.optimize.model
    lead, method = paper, solution.method.value
    if leading is TakeoffModel.CONSISTENT and beyond is not None:
        lead, method = beyond, "consistent"
    notes = {k: _number(v) if isinstance(v, float) else v
             for k, v in (consistent_notes or {}).items()}
    terms = (consistent_terms(consistent) | notes) if consistent is not None else (notes or None)
    return SessionSummary(
        session_id=session.session_id,
        athlete_id=session.athlete.id or session.session_id,
        session_date="" if session.date is None else session.date.isoformat(),
        final_speed_mps=lead.final_speed_mps,
        takeoff_angle_deg=lead.takeoff_angle_deg,
        final_posture_deg=lead.final_posture_deg,
        filmed_final_speed_mps=float(np.hypot(*velocity)),
        filmed_takeoff_angle_deg=math.degrees(math.atan2(velocity[1], velocity[0])),
        filmed_final_posture_deg=posture_to_degrees_dict(posture),
        input_hash=input_hash,
        method=method,
        peak_force_n=lead.peak_force_n,
        filmed_peak_force_n=float(measured.max()) if measured.size else math.nan,
        plausible=verdict.plausible,
        warnings=tuple((w.code.value, w.message) for w in verdict.warnings),
        objective=session.optimize.objective.value,
        model=leading.value, paper=paper, consistent=beyond, consistent_solver=terms,
        uncertainty=None if uncertainty is None else uncertainty.as_dict(),
        **_flight_fields(flights),
    )


def _flight_fields(flights: SessionFlights | None) -> dict[str, Any]:
    """The summary's distance fields from the flights (none without a hill profile)."""
    if flights is None:
        return {}
    return {"hill_profile": flights.hill_name,
            "filmed_distance_m": flights.filmed.distance_m,
            "optimal_distance_m": flights.optimal.distance_m,
            "distance_per_speed_m_per_mps": flights.distance_per_speed_m_per_mps,
            "distance_per_v2_m_per_mps": flights.distance_per_v2_m_per_mps,
            "distance_per_angle_m_per_deg": flights.distance_per_angle_m_per_deg}


#: Columns of ``optimal_motion.csv`` (OUTPUTS.md), in order.
OPTIMAL_MOTION_COLUMNS: tuple[str, ...] = (
    "time_s", "ankle_deg", "knee_deg", "hip_deg", "neck_deg", "com_x_m", "com_y_m",
    "com_v1_mps", "com_v2_mps", "ankle_x_m", "ankle_y_m", "normal_force_n",
    "force_capacity_n", "cop_x_m", "cop_heel_x_m", "cop_toe_x_m", "ankle_torque_nm",
    "knee_torque_nm", "hip_torque_nm", "neck_torque_nm")


def write_optimal_motion_csv(path: str | Path, motion: ConsistentMotion) -> None:
    """``optimal_motion.csv`` (the consistent optimum) or ``filmed_motion.csv`` (the filmed
    take-off through the same model), one row per node of its grid (OUTPUTS.md)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(OPTIMAL_MOTION_COLUMNS)
    posture_deg = np.degrees(motion.posture_rad)
    bounds = (np.full((motion.time_s.shape[0], 2), np.nan) if motion.cop_bounds_x_m is None
              else motion.cop_bounds_x_m)
    for k in range(motion.time_s.shape[0]):
        row = [motion.time_s[k], *posture_deg[k], *motion.com_m[k], *motion.com_velocity_mps[k],
               *motion.ankle_m[k], motion.normal_force_n[k], motion.force_capacity_n[k],
               motion.cop_x_m[k], *bounds[k], *motion.joint_torque_nm[k]]
        writer.writerow([_cell(v) for v in row])
    write_text_atomic(path, buffer.getvalue())


def write_kinematics_csv(path: str | Path, kinematics: Kinematics) -> None:
    """``kinematics.csv``: the filtered film, one row per frame (OUTPUTS.md)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(KINEMATICS_COLUMNS)
    posture_deg = np.degrees(kinematics.posture_rad)
    for i, frame in enumerate(kinematics.frame):
        writer.writerow([
            int(frame), _cell(kinematics.time_s[i]), *(_cell(v) for v in posture_deg[i]),
            *(_cell(v) for v in kinematics.com_m[i]),
            *(_cell(v) for v in kinematics.com_velocity_mps[i]), _cell(kinematics.force_n[i]),
        ])
    write_text_atomic(path, buffer.getvalue())


def fit_dict(fit: FitResult) -> dict[str, Any]:
    """What ``fit.json`` holds (OUTPUTS.md), JSON-ready."""
    problem, seg, report = fit.problem, fit.segments, fit.force_fit
    return {
        "results_format": RESULTS_FORMAT,
        "takeoff_start_s": _number(fit.takeoff_start_s),
        "takeoff_end_s": _number(fit.takeoff_end_s),
        "takeoff_duration_s": _number(fit.takeoff_duration_s),
        "film_offset_s": _number(fit.film_offset_s),
        "initial_velocity_mps": [_number(v) for v in problem.initial_velocity_mps],
        "initial_posture_deg": {k: _number(v) for k, v in
                                posture_to_degrees_dict(problem.initial_posture_rad).items()},
        "filter_cutoff_hz": _number(fit.filter_cutoff_hz),
        "segments": {
            name: {"mass_kg": _number(seg.mass_kg[i]), "length_m": _number(seg.length_m[i]),
                   "com_fraction": _number(seg.com_fraction[i]),
                   "inertia_kgm2": _number(seg.inertia_kgm2[i])}
            for i, name in enumerate(SEGMENTS)
        },
        "segment_geometry": {"arm_offset_deg": [_number(v) for v in
                                                np.degrees(seg.arm_offset_rad)],
                             "ski_com_m": [_number(v) for v in seg.ski_com_m]},
        "inertia_table": fit.inertia_table,
        "force_coefficients": {k: _number(v) for k, v in report.coefficients.as_dict().items()},
        "force_fit": {"method": report.method, "rms_n": _number(report.rms_n),
                      "loo_rms_n": _number(report.loo_rms_n),
                      "condition_number": _number(report.condition_number),
                      "warnings": list(report.warnings)},
        "events": {e.name: {"chosen_s": _number(e.chosen_s), "decided_by": e.decided_by.value,
                            "reason": e.reason, **{key: None if v is None else _number(v)
                                                   for key, v in (("marked_s", e.marked_s),
                                                                  ("plate_s", e.plate_s),
                                                                  ("film_s", e.film_s),
                                                                  ("plate_loading_s",
                                                                   e.plate_loading_s))}}
                   for e in fit.events},
        "sources": dict(fit.sources),
    }


def write_fit_json(path: str | Path, fit: FitResult) -> None:
    """``fit.json``: what fit found and where each value came from (OUTPUTS.md)."""
    write_text_atomic(path, _json_text(fit_dict(fit)))


def summary_dict(summary: SessionSummary, problem: TakeoffProblem,
                 solution: StagedSolution) -> dict[str, Any]:
    """What ``summary.json`` holds: the headline and the solver's terms.

    The keys of ``skijump optimize``'s summary (the solver settings, the largest
    optimality gap and momentum residual) with the filmed values filled in.
    """
    from skijump.pipeline.results import optimize_summary

    solver = optimize_summary(summary.session_id, problem, solution,
                              input_hash=summary.input_hash)
    return solver | summary.as_dict()


def write_summary_json(path: str | Path, summary: SessionSummary, problem: TakeoffProblem,
                       solution: StagedSolution) -> None:
    """``summary.json``: the headline, with the software version and the input hash."""
    write_text_atomic(path, _json_text(summary_dict(summary, problem, solution)))


# --- the resolved configuration ------------------------------------------------------------

def resolved_config(session: Session, fit: FitResult) -> dict[str, Any]:
    """``session.toml`` with every default and every ``"auto"`` replaced by the value used.

    Keys this module does not know (file names, column names, formats) are kept
    as the session wrote them; the rest come from the records, so what is shown
    is what was solved.
    """
    raw = load_toml(session.root / "session.toml")  # as ingest read it: BOM and all
    problem, settings = fit.problem, session.optimize
    config: dict[str, Any] = {k: v for k, v in raw.items() if not isinstance(v, dict)}
    config["format"] = raw.get("format", 1)
    config["session_id"] = session.session_id

    def section(name: str) -> dict[str, Any]:
        value = raw.get(name, {})
        return dict(value) if isinstance(value, dict) else {}

    athlete = session.athlete
    config["athlete"] = {"name": athlete.name, "stature_m": athlete.stature_m,
                         "body_mass_kg": athlete.body_mass_kg,
                         "ski_mass_kg": athlete.ski_mass_kg, "sex": athlete.sex.value}
    config["hill"] = {"name": session.hill.name,
                      "table_inclination_deg": math.degrees(session.hill.table_inclination_rad)}
    profile = session.hill.profile
    if profile is not None:  # a catalogue hill by its name, else every FIS key explicit
        config["hill"]["profile"] = profile.name if hill_catalogue().get(profile.name) == \
            profile else {**profile.as_fis(), "standard": profile.standard.value,
                          "gates": profile.gates}
    film = section("film") | {"fps": session.film.fps}
    for key in ("takeoff_start_frame", "takeoff_end_frame"):
        value = getattr(session.film, key)
        if value is not None:
            film[key] = int(value)
    config["film"] = film
    config["force_plate"] = section("force_plate") | {"rate_hz": session.force.rate_hz,
                                                      "threshold_n": session.force.threshold_n}
    config["sync"] = {"film_offset_s": fit.film_offset_s}
    config["filter"] = {"cutoff_hz": fit.filter_cutoff_hz,
                        "max_gap_frames": session.filter.max_gap_frames}
    config["aerodynamics"] = {
        "frontal_area_m2": dict(zip(FRONTAL_AREA_KEYS, problem.frontal_area_m2.tolist(),
                                    strict=True)),
        "lift_drag_ratio": problem.lift_drag_ratio.tolist(),
    }
    optimize = settings.to_dict() | {
        "stages": problem.stages,
        "takeoff_duration_s": problem.takeoff_duration_s,
        "initial_velocity_mps": problem.initial_velocity_mps.tolist(),
        "initial_posture_deg": posture_to_degrees_dict(problem.initial_posture_rad),
        "final_posture_deg": posture_to_degrees_dict(problem.final_posture_rad),
        "inertia": dict(zip(INERTIA_KEYS, problem.inertia_kgm2.tolist(), strict=True)),
    }
    config["optimize"] = optimize
    from skijump.uncertainty.sources import resolve_spreads

    config["uncertainty"] = {"draws": session.uncertainty.draws, "seed": session.uncertainty.seed,
                             "consistent_draws": session.uncertainty.consistent_draws,
                             "spread": {source.value: spread for source, spread
                                        in resolve_spreads(session, fit).items()}}
    for name, value in raw.items():  # sections this module does not resolve, kept as written
        if isinstance(value, dict) and name not in config:
            config[name] = value
    return config


def _auto_keys(session: Session, fit: FitResult) -> list[str]:
    """The dotted keys whose value fit found rather than the file gave, with their source."""
    settings = session.optimize
    found = [
        ("optimize.takeoff_duration_s", settings.takeoff_duration_s is None),
        ("optimize.initial_velocity_mps", settings.initial_velocity_mps is None),
        ("optimize.initial_posture_deg", settings.initial_posture_rad is None),
        ("optimize.inertia", settings.inertia_kgm2 is None),
        ("filter.cutoff_hz", session.filter.cutoff_hz is None),
        ("sync.film_offset_s", session.sync.film_offset_s is None),
        ("aerodynamics.lift_drag_ratio", session.aerodynamics.lift_drag_table is not None),
    ]
    labels = []
    for key, is_found in found:
        if is_found:
            source = fit.sources.get(key.split(".", 1)[1])
            labels.append(f"{key} ({source})" if source else key)
    return labels


def write_config_toml(path: str | Path, session: Session, fit: FitResult) -> None:
    """``config.toml``: the resolved configuration, next to the results."""
    autos = _auto_keys(session, fit)
    header = [
        f"# The configuration session {session.session_id!r} was solved with: its session.toml",
        "# with every default and every \"auto\" made explicit. File names are relative to",
        f"# {session.root}. Written by skijump {__version__}.",
    ]
    if autos:
        found = "Found by fit, not given (see fit.json): " + "; ".join(autos) + "."
        header += ["# " + line for line in textwrap.wrap(found, 88)]
    write_text_atomic(path, "\n".join(header) + "\n\n" + to_toml(resolved_config(session, fit)))


# --- a small TOML writer (the standard library reads TOML but does not write it) -----------

def _toml_key(key: str) -> str:
    bare = key.replace("_", "").replace("-", "").isalnum() and key.isascii()
    return key if bare else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        value = float(value)
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(value, dt.datetime | dt.date | dt.time):
        return value.isoformat()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}"
                                for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def to_toml(data: Mapping[str, Any]) -> str:
    """TOML text for ``data``: top-level scalars, then one ``[section]`` per table.

    Tables nested inside a section are written inline, which every TOML reader
    accepts; ``tomllib.loads(to_toml(d)) == d`` for the values this module writes.
    """
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in data.items()
             if not isinstance(v, Mapping)]
    for name, table in data.items():
        if isinstance(table, Mapping):
            lines += ["", f"[{_toml_key(name)}]"]
            lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"
