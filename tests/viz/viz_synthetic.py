"""A synthetic jump for the viz tests: geometry from core/body.py, a tiny generated film.

The filmed jumper extends from a crouch to nearly straight over the take-off
while gliding along the table at 25 m/s; the "optimum" ends straighter. Film
points are exact (no noise), in metres and in pixels through a known homography,
so the tests know every number the recording must hold.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from skijump.core.body import LANDMARKS, SegmentParameters, joint_positions
from skijump.core.records import (
    FilmPoints,
    FitResult,
    ForceCoefficients,
    ForceFitReport,
    ForceLog,
    Kinematics,
    Session,
    StagedSolution,
    TakeoffProblem,
    VideoSource,
)
from skijump.core.settings import Aerodynamics, Athlete, Hill, OptimizeSettings, SolverMethod

FPS = 100.0
FRAMES = 40  # film frames 0..39
TAKEOFF_START_FRAME = 10
TAKEOFF_END_FRAME = 30
STAGES = 4
#: table metres -> image pixels: 200 px/m, y down, table origin at (60, 400) px.
TABLE_TO_IMAGE = np.array([[200.0, 0.0, 60.0], [0.0, -200.0, 400.0], [0.0, 0.0, 1.0]])
IMAGE_SIZE = (640, 480)
GLIDE_MPS = 0.5  # slow, so the jumper stays in the small frame
BACKGROUND_BGR = (40, 40, 40)

INITIAL_POSTURE_DEG = np.array([70.0, 90.0, 40.0, 150.0])
FILMED_FINAL_DEG = np.array([75.0, 132.0, 100.0, 160.0])
OPTIMAL_FINAL_DEG = np.array([80.0, 179.0, 150.0, 170.0])


def segments() -> SegmentParameters:
    return SegmentParameters(
        mass_kg=np.array([6.0, 7.0, 17.0, 30.0, 5.0, 4.0, 3.0]),
        length_m=np.array([2.4, 0.45, 0.45, 0.55, 0.25, 0.3, 0.35]),
        com_fraction=np.array([0.5, 0.43, 0.43, 0.5, 0.5, 0.45, 0.6]),
        inertia_kgm2=np.array([0.0, 0.1, 0.2, 1.0, 0.03, 0.02, 0.02]),
    )


def filmed_points_m(frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Landmarks (n, 9, 2) in the table frame and the posture (n, 4) [rad]."""
    u = np.clip((frame - TAKEOFF_START_FRAME) / (TAKEOFF_END_FRAME - TAKEOFF_START_FRAME), 0, 1)
    posture = np.radians(INITIAL_POSTURE_DEG + np.outer(u, FILMED_FINAL_DEG - INITIAL_POSTURE_DEG))
    ankle = np.stack([0.5 + GLIDE_MPS * frame / FPS, np.full(frame.shape, 0.1)], axis=1)
    joints = joint_positions(posture, segments(), ankle_m=ankle)
    points = np.zeros((frame.shape[0], len(LANDMARKS), 2))
    for name, value in joints.items():
        points[:, LANDMARKS.index(name)] = value
    points[:, LANDMARKS.index("ski_tip")] = ankle + [0.8, 0.0]
    points[:, LANDMARKS.index("ski_tail")] = ankle - [0.4, 0.0]
    return points, posture


def image_of(points_m: np.ndarray) -> np.ndarray:
    q = points_m @ TABLE_TO_IMAGE[:2, :2].T + TABLE_TO_IMAGE[:2, 2]
    return q


def write_video(path: Path, frames: int, size: tuple[int, int] = IMAGE_SIZE) -> VideoSource:
    """A grey mp4 with the frame number in the corner."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), FPS, size)
    for k in range(frames):
        image = np.full((size[1], size[0], 3), BACKGROUND_BGR, dtype=np.uint8)
        cv2.putText(image, f"{k}", (10, size[1] - 10), cv2.FONT_HERSHEY_SIMPLEX, 1.0,
                    (200, 200, 200), 2)
        writer.write(image)
    writer.release()
    return VideoSource(path=path, frame_count=frames, fps=FPS, width_px=size[0],
                       height_px=size[1])


def make_records(root: Path, *, video: bool = True, pixels: bool = True, frames: int = FRAMES,
                 image_size: tuple[int, int] = IMAGE_SIZE,
                 ) -> tuple[Session, FitResult, StagedSolution]:
    frame = np.arange(frames)
    time_s = frame / FPS
    points, posture = filmed_points_m(frame)
    film = FilmPoints(
        source=root / "points.csv", frame=frame, time_s=time_s, fps=FPS, position_m=points,
        image_px=image_of(points) if pixels else None,
        table_to_image=TABLE_TO_IMAGE if pixels else None,
    )
    plate_t = np.arange(0.0, frames / FPS, 0.001)
    start_s, end_s = TAKEOFF_START_FRAME / FPS, TAKEOFF_END_FRAME / FPS
    loaded = (plate_t >= start_s) & (plate_t <= end_s)
    force = ForceLog(source=root / "force.csv", time_s=plate_t,
                     normal_n=np.where(loaded, 1500.0, 0.0), tangential_n=np.zeros_like(plate_t),
                     valid=np.ones_like(plate_t, dtype=bool), rate_hz=1000.0)
    video_source = write_video(root / "film.mp4", frames, image_size) if video else None
    session = Session(
        session_id="synthetic", root=root,
        athlete=Athlete("Test", stature_m=1.75, body_mass_kg=66.0, ski_mass_kg=6.0),
        hill=Hill("test"), film=film, force=force,
        aerodynamics=Aerodynamics(frontal_area_m2=np.full(4, 0.1), lift_drag_ratio=(0.1,) * 4),
        optimize=OptimizeSettings(), video=video_source,
    )
    velocity = np.column_stack([np.full(frames, 25.0), np.where(
        (frame >= TAKEOFF_START_FRAME) & (frame <= TAKEOFF_END_FRAME), 1.0, 0.0)])
    kinematics = Kinematics(frame=frame, time_s=time_s, posture_rad=posture,
                            com_m=points[:, LANDMARKS.index("hip")], com_velocity_mps=velocity,
                            force_n=np.zeros(frames), position_m=points)
    coefficients = ForceCoefficients(a=0.0, b=100.0, c=0.0, e=200.0, f=0.0, h=1000.0)
    problem = TakeoffProblem(
        total_mass_kg=72.0, inertia_kgm2=segments().inertia_kgm2[1:],
        frontal_area_m2=np.full(4, 0.1), force=coefficients,
        takeoff_duration_s=end_s - start_s, lift_drag_ratio=np.full(STAGES, 0.1),
        initial_velocity_mps=np.array([25.0, 0.0]),
        initial_posture_rad=posture[TAKEOFF_START_FRAME],
        final_posture_rad=np.radians(OPTIMAL_FINAL_DEG))
    fit = FitResult(kinematics=kinematics, takeoff_start_s=start_s, takeoff_end_s=end_s,
                    film_offset_s=0.0, filter_cutoff_hz=10.0, segments=segments(),
                    inertia_table="test",
                    force_fit=ForceFitReport(coefficients, "six-point", 1.0, 2.0, 10.0),
                    problem=problem)
    stage_t = np.linspace(0.0, end_s - start_s, STAGES + 1)
    fraction = np.linspace(0.0, 1.0, STAGES + 1)[:, None]
    stage_posture = np.radians(INITIAL_POSTURE_DEG + fraction * (OPTIMAL_FINAL_DEG
                                                                 - INITIAL_POSTURE_DEG))
    solution = StagedSolution(
        time_s=stage_t, lift_drag_ratio=np.r_[np.nan, np.full(STAGES, 0.1)],
        posture_rad=stage_posture,
        velocity_mps=np.column_stack([np.full(STAGES + 1, 25.0), np.linspace(0, 2.0, STAGES + 1)]),
        force_n=np.linspace(1400, 1600, STAGES + 1), momentum_residual=np.zeros(STAGES + 1),
        optimality_gap_mps=np.zeros(STAGES + 1), method=SolverMethod.CERTIFIED)
    return session, fit, solution
