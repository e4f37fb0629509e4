"""Gap bridging, the zero-lag filter and Winter's residual analysis."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skijump.fit.filtering import (
    Gap,
    bridge_gaps,
    butter_lowpass,
    butter_lowpass_bank,
    find_gaps,
    min_filter_length,
    residual_analysis,
)


@given(value=st.floats(-1e3, 1e3), n=st.integers(min_filter_length(), 200),
       cutoff=st.floats(1.0, 40.0))
@settings(max_examples=30, deadline=None)
def test_a_constant_passes_the_filter_unchanged(value, n, cutoff):
    x = np.full((n, 3), value)
    np.testing.assert_allclose(butter_lowpass(x, 200.0, cutoff_hz=cutoff), x, rtol=1e-12,
                               atol=1e-9 * max(1.0, abs(value)))


def test_a_slow_sine_passes_and_fast_noise_is_removed():
    t = np.arange(400) / 200.0
    slow = np.sin(2 * np.pi * 2.0 * t)
    fast = 0.2 * np.sin(2 * np.pi * 60.0 * t)
    out = butter_lowpass(slow + fast, 200.0, cutoff_hz=10.0)
    # Zero lag: the 2 Hz wave comes back in phase, amplitude within 0.1 %.
    np.testing.assert_allclose(out[50:-50], slow[50:-50], atol=2e-3)


def test_min_filter_length_is_what_scipy_needs():
    n = min_filter_length(order=2)
    butter_lowpass(np.zeros(n), 100.0, cutoff_hz=10.0)
    with pytest.raises(ValueError, match="padlen"):
        butter_lowpass(np.zeros(n - 1), 100.0, cutoff_hz=10.0)


def test_find_gaps_reports_runs_inclusive():
    mask = np.array([1, 0, 0, 1, 1, 1, 0, 1], dtype=bool)
    assert find_gaps(mask) == [Gap(0, 0), Gap(3, 5), Gap(7, 7)]
    assert [g.length for g in find_gaps(mask)] == [1, 3, 1]


def test_bridge_gaps_recovers_a_cubic_exactly():
    t = np.arange(30, dtype=float)
    x = np.stack([0.01 * t**3 - t, 2.0 + 0.5 * t], axis=-1)
    holed = x.copy()
    holed[10:14] = np.nan
    holed[20, 1] = np.nan  # one coordinate missing counts as the point missing
    filled, too_long = bridge_gaps(holed, max_gap=4)
    assert too_long == []
    # Cross-validation smooths noise-free data not at all; the natural spline's end
    # conditions differ from the cubic's by ~1e-9.
    np.testing.assert_allclose(filled, x, atol=1e-8)


def test_bridge_gaps_leaves_long_gaps_and_reports_them():
    x = np.arange(20, dtype=float)
    x[5:11] = np.nan
    filled, too_long = bridge_gaps(x, max_gap=5)
    assert too_long == [Gap(5, 10)]
    assert np.isnan(filled[5:11]).all()


def test_bridge_gaps_needs_two_valid_samples():
    x = np.full(10, np.nan)
    x[3] = 1.0
    with pytest.raises(ValueError, match="at least 2 valid samples, found 1"):
        bridge_gaps(x, max_gap=20)


@given(n=st.integers(min_filter_length(order=4), 90), columns=st.integers(1, 4),
       order=st.integers(1, 4), seed=st.integers(0, 2**16))
@settings(max_examples=25, deadline=None)
def test_the_filter_bank_is_the_filter_at_every_cutoff(n, columns, order, seed):
    x = np.cumsum(np.random.default_rng(seed).standard_normal((n, columns)), axis=0)
    cutoffs = np.array([1.0, 7.5, 33.0, 89.0])
    bank = butter_lowpass_bank(x, 200.0, cutoffs_hz=cutoffs, order=order)
    assert bank.shape == (4, n, columns)
    for filtered, cutoff in zip(bank, cutoffs, strict=True):
        np.testing.assert_allclose(filtered, butter_lowpass(x, 200.0, cutoff_hz=cutoff,
                                                            order=order), rtol=0, atol=1e-12)


def test_the_filter_bank_refuses_what_the_filter_refuses():
    n = min_filter_length(order=2)
    with pytest.raises(ValueError, match="padlen"):
        butter_lowpass_bank(np.zeros((n - 1, 2)), 100.0, cutoffs_hz=[5.0, 10.0])


def test_residual_analysis_by_kept_operators_is_the_filtered_one(monkeypatch):
    # The operators (a film of n frames filtered at every trial cut-off as a matrix
    # product) against the bank itself: the same residual curve and cut-off.
    from skijump.fit import filtering

    rng = np.random.default_rng(4)
    t = np.arange(73) / 200.0
    x = np.stack([np.sin(2 * np.pi * f * t) for f in (1.0, 2.5, 4.0)], axis=-1) + \
        rng.normal(0.0, 0.01, (73, 3))
    kept = residual_analysis(x, 200.0)
    monkeypatch.setattr(filtering, "_OPERATOR_LIMIT", 0)
    filtered = residual_analysis(x, 200.0)
    np.testing.assert_allclose(kept.residual, filtered.residual, rtol=1e-10)
    assert kept.cutoff_hz == pytest.approx(filtered.cutoff_hz, abs=1e-9)
    assert 4.0 < kept.cutoff_hz < 30.0


def test_residual_analysis_finds_a_cutoff_between_signal_and_noise():
    rng = np.random.default_rng(1)
    fs = 200.0
    t = np.arange(200) / fs
    signal = np.stack([np.sin(2 * np.pi * f * t) for f in (1.0, 3.0, 5.0)], axis=-1)
    noisy = signal + rng.normal(0.0, 0.01, signal.shape)
    analysis = residual_analysis(noisy, fs)
    # Content up to 5 Hz, white noise above: the cut-off lands just above the signal.
    assert 5.0 < analysis.cutoff_hz < 20.0
    # The intercept estimates the noise (σ = 0.01) to within 30 %.
    assert analysis.noise_intercept == pytest.approx(0.01, rel=0.3)
    filtered = butter_lowpass(noisy, fs, cutoff_hz=analysis.cutoff_hz)
    # Better than the raw data (RMS error 0.01): 0.0063 here.
    assert np.sqrt(np.mean((filtered - signal)[20:-20] ** 2)) < 0.0075


def test_residual_analysis_of_noise_free_data_keeps_the_signal():
    fs = 100.0
    t = np.arange(100) / fs
    x = np.sin(2 * np.pi * 4.0 * t)
    analysis = residual_analysis(x, fs)
    assert analysis.cutoff_hz > 4.0


def test_a_gap_in_noisy_data_is_bridged_by_the_trend_not_by_the_noise():
    # 20 noisy trajectories with a 2-sample gap: the interpolating spline passes through
    # the neighbours' noise and carries it into the gap; the GCV smoothing spline does not.
    from scipy.interpolate import CubicSpline

    t = np.arange(60, dtype=float)
    truth = 0.5 * np.sin(2 * np.pi * t / 60.0)
    ours, interpolating = [], []
    for seed in range(20):
        x = truth + np.random.default_rng(seed).normal(0.0, 0.01, t.size)
        x[30:32] = np.nan
        filled, _ = bridge_gaps(x, max_gap=3)
        valid = ~np.isnan(x)
        ours.append(filled[30:32] - truth[30:32])
        interpolating.append(CubicSpline(t[valid], x[valid])(t[30:32]) - truth[30:32])
        np.testing.assert_array_equal(filled[valid], x[valid])  # measured samples untouched
    rms = np.sqrt(np.mean(np.square(ours)))
    assert rms < 0.7 * np.sqrt(np.mean(np.square(interpolating)))
    assert rms < 0.01  # below the noise itself
