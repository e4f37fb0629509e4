"""Gap bridging and zero-lag low-pass filtering of digitised trajectories.

kineticstoolkit style: data first and positional, options keyword-only, time
on axis 0, the signal processing handed to scipy. Landmark trajectories are
filtered (then angles and the centre of mass are computed from them), so that
every derived quantity sees the same filter.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline, make_smoothing_spline
from scipy.signal import butter, sosfilt_zi, sosfiltfilt

__all__ = [
    "Gap",
    "find_gaps",
    "bridge_gaps",
    "butter_lowpass",
    "butter_lowpass_bank",
    "min_filter_length",
    "residual_analysis",
    "ResidualAnalysis",
]


@dataclass(frozen=True)
class Gap:
    """A run of missing samples, ``start`` to ``stop`` inclusive (indices)."""

    start: int
    stop: int

    @property
    def length(self) -> int:
        return self.stop - self.start + 1


def find_gaps(missing: ArrayLike, /) -> list[Gap]:
    """Runs of True in a 1-D boolean mask, in order.

    Parameters
    ----------
    missing
        True where a sample is missing, shape ``(n,)``.

    Returns
    -------
    list of Gap
        Each maximal run of missing samples.
    """
    mask = np.asarray(missing, dtype=bool)
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1) - 1
    return [Gap(int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


#: Fewest valid samples for the smoothing spline (fewer: the interpolating one).
_SMOOTHING_MIN_SAMPLES = 5
#: Valid samples on each side of a gap that its smoothing spline is fitted to.
_SMOOTHING_REACH = 20


def bridge_gaps(data: ArrayLike, /, *, max_gap: int) -> tuple[NDArray[np.float64], list[Gap]]:
    """Fill short runs of NaN by a cubic smoothing spline through the valid samples.

    Each column's spline is the cubic smoothing spline whose smoothing is
    chosen by generalised cross-validation (Craven & Wahba 1979; Woltring's
    GCVSPL, the biomechanics standard), ``scipy.interpolate.
    make_smoothing_spline``. An interpolating spline passes through the
    noisy neighbours of a gap and carries their noise, with its curvature,
    into it: on the sample session li-baoquan-k45-hip-first the knee's
    2-frame gap came out 2–4° off and lifted the knee's RMS error over the
    take-off from 0.99° to 1.10° after the low-pass. Noise-free data get
    no smoothing from the cross-validation (a cubic comes back to 1e-9).
    Each gap's spline is fitted to the valid samples within 20 of it (all of
    them when fewer than five lie there); only the gaps are filled, valid
    samples stay as measured. With fewer than five valid samples in all the
    interpolating cubic spline is used.

    A sample counts as missing when any of its columns is NaN. Runs at the
    start or end are filled by the spline's extrapolation, under the same
    length limit.

    Parameters
    ----------
    data
        Samples, shape ``(n,)`` or ``(n, k)``, time on axis 0 (uniform steps).
    max_gap
        Longest run [samples] that may be bridged.

    Returns
    -------
    filled : numpy.ndarray
        Same shape as ``data``; unchanged where it was valid.
    too_long : list of Gap
        Runs longer than ``max_gap`` (left NaN). Empty when all were bridged.

    Raises
    ------
    ValueError
        If fewer than two samples are valid (no spline through them).
    """
    x = np.array(data, dtype=np.float64)
    flat = x.reshape(x.shape[0], -1)
    missing = np.any(np.isnan(flat), axis=1)
    gaps = find_gaps(missing)
    if not gaps:
        return x, []
    valid = np.flatnonzero(~missing)
    if valid.size < 2:
        raise ValueError(f"expected at least 2 valid samples, found {valid.size}")
    short = [g for g in gaps if g.length <= max_gap]
    too_long = [g for g in gaps if g.length > max_gap]
    measured = flat.copy()
    for g in short:
        index = np.arange(g.start, g.stop + 1)
        near = valid[(valid >= g.start - _SMOOTHING_REACH) & (valid <= g.stop + _SMOOTHING_REACH)]
        if near.size < _SMOOTHING_MIN_SAMPLES:
            near = valid
        if near.size < _SMOOTHING_MIN_SAMPLES:
            flat[index] = CubicSpline(near, measured[near], axis=0, extrapolate=True)(index)
            continue
        for column in range(flat.shape[1]):
            spline = make_smoothing_spline(near.astype(np.float64), measured[near, column])
            flat[index, column] = spline(index.astype(np.float64))
    return flat.reshape(x.shape), too_long


def min_filter_length(*, order: int = 2) -> int:
    """Fewest samples :func:`butter_lowpass` accepts (scipy's default padding + 1)."""
    sections = (order + 1) // 2
    return 3 * (2 * sections + 1) + 1


def butter_lowpass(
    data: ArrayLike, /, fs_hz: float, *, cutoff_hz: float, order: int = 2
) -> NDArray[np.float64]:
    """Zero-lag Butterworth low-pass filter (forward and backward pass).

    Parameters
    ----------
    data
        Samples, shape ``(n, ...)``, time on axis 0, no NaN.
    fs_hz
        Sampling rate [Hz].
    cutoff_hz
        Cut-off of each pass [Hz], ``0 < cutoff_hz < fs_hz / 2``.
    order
        Order of each pass; the double pass doubles it and has no phase lag.

    Returns
    -------
    numpy.ndarray
        Filtered samples, same shape.

    Notes
    -----
    The cut-off is that of one pass (the double pass is −6 dB there); Winter's
    correction for the double pass is not applied, because the cut-off itself
    comes from :func:`residual_analysis` run with this same filter.
    """
    # A copy: scipy's sosfilt takes its sections as a writable buffer.
    return sosfiltfilt(_butter_sos(order, float(cutoff_hz), float(fs_hz)).copy(),
                       np.asarray(data, dtype=np.float64), axis=0)


@lru_cache(maxsize=1024)
def _butter_sos(order: int, cutoff_hz: float, fs_hz: float) -> NDArray[np.float64]:
    """The low-pass's second-order sections (``scipy.signal.butter``), read-only.

    Kept: residual analysis designs the same ~180 filters for every fit of a film
    rate, which was a quarter of a fit (the uncertainty's brute force refits
    thousands). Read-only, so that no caller changes the kept one.
    """
    sos = butter(order, cutoff_hz, btype="low", output="sos", fs=fs_hz)
    sos.setflags(write=False)
    return sos


@lru_cache(maxsize=64)
def _butter_bank(order: int, cutoffs_hz: tuple[float, ...], fs_hz: float
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Every cut-off's sections (T, S, 6) and their steady-state initial conditions (T, S, 2)
    (``scipy.signal.sosfilt_zi``), read-only (kept like :func:`_butter_sos`)."""
    sos = np.stack([_butter_sos(order, fc, fs_hz) for fc in cutoffs_hz])
    zi = np.stack([sosfilt_zi(section) for section in sos])
    sos.setflags(write=False)
    zi.setflags(write=False)
    return sos, zi


def _sections_pass(sos: NDArray[np.float64], zi: NDArray[np.float64],
                   x: NDArray[np.float64]) -> NDArray[np.float64]:
    """One forward pass of every bank's cascade over ``x`` (T, m, c), as ``sosfilt`` with
    ``zi`` times the first sample: direct form II transposed, the state (T, c) per section."""
    first = x[:, 0, :]
    y = x
    for k in range(sos.shape[1]):
        b0, b1, b2, _, a1, a2 = (sos[:, k, j, None] for j in range(6))
        z0 = zi[:, k, 0, None] * first
        z1 = zi[:, k, 1, None] * first
        out = np.empty_like(y)
        for t in range(y.shape[1]):
            xt = y[:, t, :]
            yt = b0 * xt + z0
            z0 = b1 * xt - a1 * yt + z1
            z1 = b2 * xt - a2 * yt
            out[:, t, :] = yt
        y = out
    return y


def butter_lowpass_bank(data: ArrayLike, /, fs_hz: float, *, cutoffs_hz: ArrayLike,
                        order: int = 2) -> NDArray[np.float64]:
    """:func:`butter_lowpass` at every cut-off at once, shape ``(T, n, ...)``.

    The same zero-lag filter as scipy's ``sosfiltfilt`` (its odd extension of
    3 × (2 S + 1) samples at each end, its steady-state initial conditions, direct
    form II transposed sections, forward then backward; Gustafsson's method is not
    used there either), with the T filters' states side by side in one array:
    the same numbers to rounding (bit for bit with scipy 1.17), one Python loop
    over the samples instead of T calls. :func:`residual_analysis` filters the
    same film at some 180 cut-offs, and the uncertainty's refits do it for every
    draw (docs/uncertainty.md).

    Parameters
    ----------
    data
        Samples, shape ``(n, ...)``, time on axis 0, no NaN.
    fs_hz
        Sampling rate [Hz].
    cutoffs_hz
        Cut-offs [Hz] (T,), each ``0 < fc < fs_hz / 2``.
    order
        Order of each pass.
    """
    x = np.asarray(data, dtype=np.float64)
    flat = x.reshape(x.shape[0], -1)
    sos, zi = _butter_bank(order, tuple(float(f) for f in np.atleast_1d(cutoffs_hz)),
                           float(fs_hz))
    taps = 2 * sos.shape[1] + 1 - min(int((sos[0, :, 2] == 0).sum()),
                                      int((sos[0, :, 5] == 0).sum()))
    edge = 3 * taps
    if flat.shape[0] <= edge:
        raise ValueError(f"The length of the input vector x must be greater than padlen, "
                         f"which is {edge}.")
    # The odd extension, as scipy.signal's odd_ext.
    before = 2.0 * flat[:1] - flat[edge:0:-1]
    after = 2.0 * flat[-1:] - flat[-2:-edge - 2:-1]
    extended = np.concatenate([before, flat, after])
    bank = np.repeat(extended[None], sos.shape[0], axis=0)
    forward = _sections_pass(sos, zi, bank)
    backward = _sections_pass(sos, zi, np.ascontiguousarray(forward[:, ::-1]))[:, ::-1]
    return backward[:, edge:-edge].reshape((sos.shape[0],) + x.shape)


#: Most numbers (T n²) the kept filter operators of one residual analysis may hold (16 MB).
_OPERATOR_LIMIT = 2**21


@lru_cache(maxsize=4)
def _lowpass_operators(order: int, cutoffs_hz: tuple[float, ...], fs_hz: float, n: int
                       ) -> NDArray[np.float64]:
    """Each cut-off's zero-lag filter of ``n`` samples as a matrix (T, n, n), read-only.

    The filter is linear in the data (the odd extension and the initial conditions
    included), so column j of the matrix is the filtered unit sample j
    (:func:`butter_lowpass_bank` of the identity): filtering a film of ``n`` frames at
    T cut-offs is then one matrix product, for every refit of a film of that length.
    """
    operators = np.ascontiguousarray(butter_lowpass_bank(np.eye(n), fs_hz,
                                                         cutoffs_hz=np.array(cutoffs_hz),
                                                         order=order))
    operators.setflags(write=False)
    return operators


def _lowpass_trials(flat: NDArray[np.float64], fs_hz: float, trial: NDArray[np.float64],
                    order: int) -> NDArray[np.float64]:
    """``flat`` (n, c) filtered at every trial cut-off (T, n, c): by the kept operators where
    they fit in :data:`_OPERATOR_LIMIT`, else by :func:`butter_lowpass_bank`."""
    n = flat.shape[0]
    if trial.size * n * n > _OPERATOR_LIMIT:
        return butter_lowpass_bank(flat, fs_hz, cutoffs_hz=trial, order=order)
    operators = _lowpass_operators(order, tuple(float(f) for f in trial), float(fs_hz), n)
    return np.matmul(operators, flat)


@dataclass(frozen=True)
class ResidualAnalysis:
    """Winter's residual analysis: the residual curve and the cut-off chosen from it.

    Attributes
    ----------
    cutoff_hz
        The chosen cut-off [Hz].
    cutoffs_hz, residual
        The trial cut-offs [Hz] and the RMS residual at each [data units].
    noise_intercept
        Intercept at 0 Hz of the line fitted to the residual's noise region
        [data units]: the estimated RMS of the noise.
    """

    cutoff_hz: float
    cutoffs_hz: NDArray[np.float64]
    residual: NDArray[np.float64]
    noise_intercept: float


def residual_analysis(
    data: ArrayLike,
    /,
    fs_hz: float,
    *,
    order: int = 2,
    cutoffs_hz: ArrayLike | None = None,
    noise_band_hz: tuple[float, float] | None = None,
) -> ResidualAnalysis:
    """Choose a low-pass cut-off by Winter's residual analysis.

    The RMS residual between the data and the filtered data, pooled over all
    columns, is computed for a range of cut-offs. Above the signal's band the
    residual is noise alone and falls on a straight line; its intercept at
    0 Hz estimates the noise, and the cut-off is where the residual curve
    comes down to that level (Winter, *Biomechanics and Motor Control of
    Human Movement*, 4th ed. 2009, §3.4.4.3).

    Parameters
    ----------
    data
        Samples, shape ``(n, ...)``, time on axis 0, no NaN. All columns share
        one cut-off, so that angles between landmarks are filtered alike.
    fs_hz
        Sampling rate [Hz].
    order
        Order of each pass of :func:`butter_lowpass`.
    cutoffs_hz
        Trial cut-offs [Hz]; default 0.5 Hz steps from 1 Hz to 0.45 fs.
    noise_band_hz
        Cut-offs [Hz] over which the line is fitted; default 0.2 fs to 0.45 fs
        (a take-off's motion lies well below 0.2 fs at ≥ 100 frames/s).

    Returns
    -------
    ResidualAnalysis
    """
    x = np.asarray(data, dtype=np.float64)
    flat = x.reshape(x.shape[0], -1)
    nyquist = 0.5 * fs_hz
    trial = (np.arange(1.0, 0.9 * nyquist, 0.5) if cutoffs_hz is None
             else np.asarray(cutoffs_hz, dtype=np.float64))
    filtered = _lowpass_trials(flat, fs_hz, trial, order)
    residual = np.sqrt(np.mean((flat[None] - filtered) ** 2, axis=(1, 2)))
    low, high = (0.4 * nyquist, 0.9 * nyquist) if noise_band_hz is None else noise_band_hz
    band = (trial >= low) & (trial <= high)
    if band.sum() < 2:
        band = trial >= trial[len(trial) // 2]
    slope, intercept = np.polyfit(trial[band], residual[band], 1)
    # Noise-free data have an intercept of ~0: stop where the residual is
    # negligible instead of at the highest trial cut-off.
    target = max(float(intercept), 1e-3 * float(residual.max()))
    below = np.flatnonzero(residual <= target)
    if below.size == 0:
        cutoff = float(trial[-1])
    elif below[0] == 0:
        cutoff = float(trial[0])
    else:
        k = below[0]
        # Linear interpolation between the trial cut-offs bracketing the crossing.
        r0, r1 = residual[k - 1], residual[k]
        cutoff = float(trial[k - 1] + (r0 - target) / (r0 - r1) * (trial[k] - trial[k - 1]))
    return ResidualAnalysis(cutoff, trial, residual, float(intercept))
