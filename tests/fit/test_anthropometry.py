"""Segment tables: the regression against Zatsiorsky's mean subject, the paper comparison."""

import csv
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from skijump.core.settings import Athlete, InertiaSource, Sex
from skijump.fit.anthropometry import (
    combine_parts,
    segment_parameters,
    table_segments,
    zatsiorsky_regression,
)

DATA = Path(__file__).parent / "data"
PAPER_ATHLETE = Athlete("Li Baoquan", stature_m=1.70, body_mass_kg=62.0, ski_mass_kg=10.0)


def _rows(name):
    with open(DATA / name, encoding="utf-8") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


MEAN_MALE = [r for r in _rows("zatsiorsky_mean_table.csv") if r["sex"] == "male"]
TABLE_NAME = {"head_neck": "head"}


@pytest.mark.parametrize("row", MEAN_MALE, ids=lambda r: r["segment"])
def test_regression_reproduces_zatsiorskys_mean_subject(row):
    # Zatsiorsky's sample: 100 men, 73.0 kg, 174.1 cm. The bar is 1.5 %.
    segment = TABLE_NAME.get(row["segment"], row["segment"])
    mass, inertia = zatsiorsky_regression(segment, body_mass_kg=73.0, stature_m=1.741)
    assert mass == pytest.approx(float(row["mass_kg"]), rel=0.015)
    assert inertia == pytest.approx(float(row["I_trans_kgcm2"]) * 1e-4, rel=0.015)


@given(st.lists(st.tuples(st.floats(0.1, 10.0), st.floats(-1.0, 1.0), st.floats(0.0, 0.5)),
                min_size=1, max_size=5), st.floats(-2.0, 2.0))
def test_combined_inertia_does_not_depend_on_where_the_axis_starts(parts, shift):
    mass, com, inertia = (np.array(c) for c in zip(*parts, strict=True))
    m0, c0, i0 = combine_parts(mass, com, inertia)
    m1, c1, i1 = combine_parts(mass, com + shift, inertia)
    assert (m1, c1 - shift, i1) == pytest.approx((m0, c0, i0), rel=1e-9, abs=1e-9)
    assert i0 >= inertia.sum() - 1e-12  # the parallel-axis terms only add


def test_parallel_axis_of_two_point_masses():
    # 1 kg at 0 and 3 kg at 1 m: centre at 0.75 m, I = 1·0.75² + 3·0.25² = 0.75.
    mass, com, inertia = combine_parts([1.0, 3.0], [0.0, 1.0], [0.0, 0.0])
    assert (mass, com, inertia) == pytest.approx((4.0, 0.75, 0.75))
    assert combine_parts([2.0], [0.3], [0.1]) == pytest.approx((2.0, 0.3, 0.1))


COMPARISON = {r["method"][:2].strip(): r for r in _rows("comparison_I2_I7.csv")}


@pytest.mark.parametrize(("source", "row", "tolerance"), [
    # Row A: Zatsiorsky-Seluyanov, ML axis. Limbs and head are the same formulas; the
    # trunk's parts are placed by de Leva's landmarks here, 0.7 % below row A's I4.
    (InertiaSource.REGRESSION, "A", [1e-4, 1e-4, 0.008, 1e-4, 1e-4, 1e-4]),
    # Row C: de Leva, r_trans. Row C used the shank to the lateral malleolus (+0.5 %) and
    # the whole-trunk row (+0.2 %); here the shank to the ankle centre, the trunk's parts.
    (InertiaSource.DE_LEVA, "C", [0.005, 1e-4, 0.003, 1e-4, 1e-4, 1e-4]),
])
def test_tables_reproduce_the_shared_comparison(source, row, tolerance):
    table = table_segments(PAPER_ATHLETE, source=source)
    expected = [float(COMPARISON[row][f"I{i}"]) for i in range(2, 8)]
    for got, want, tol in zip(table.inertia_kgm2[1:], expected, tolerance, strict=True):
        assert got == pytest.approx(want, rel=tol)


@pytest.mark.parametrize("source", [InertiaSource.REGRESSION, InertiaSource.DE_LEVA])
def test_body_masses_add_up_and_centres_lie_on_the_segments(source):
    table = table_segments(PAPER_ATHLETE, source=source)
    assert table.mass_kg.sum() == pytest.approx(62.0)
    assert np.all(table.com_fraction[1:] > 0.3)
    # Only the forearm (carrying the hand) may have its centre near its end.
    assert np.all(table.com_fraction[1:6] < 0.7)
    # Mean proportions at 1.70 m: shank ≈ 0.43 m, thigh ≈ 0.41 m, trunk ≈ 0.50 m.
    assert table.length_m[1:4] == pytest.approx([0.430, 0.412, 0.503], abs=0.002)


def test_women_get_de_leva_when_the_regression_is_asked_for(caplog):
    woman = Athlete("W", stature_m=1.65, body_mass_kg=55.0, ski_mass_kg=9.0, sex=Sex.FEMALE)
    table = table_segments(woman, source=InertiaSource.REGRESSION)
    assert table.name == "de Leva (1996), female"
    assert "for men here" in caplog.text
    assert table.mass_kg.sum() == pytest.approx(55.0)


def test_film_lengths_and_explicit_inertias_win():
    film = np.array([2.0, 0.45, np.nan, 0.52, np.nan, np.nan, np.nan])
    paper = [0.075, 0.229, 0.997, 0.016, 0.027, 0.042]
    table = table_segments(PAPER_ATHLETE)
    segments = segment_parameters(PAPER_ATHLETE, table, film_length_m=film, inertia_kgm2=paper,
                                  arm_offset_rad=[3.0, 3.1], ski_com_m=[0.1, -0.05])
    assert segments.length_m[[0, 1, 3]] == pytest.approx([2.0, 0.45, 0.52])
    assert segments.length_m[2] == pytest.approx(table.length_m[2])
    assert segments.inertia_kgm2[1:] == pytest.approx(paper)
    # B1 = skis + both feet; the whole system weighs body + skis.
    assert segments.mass_kg[0] == pytest.approx(10.0 + table.mass_kg[0])
    assert segments.total_mass_kg == pytest.approx(72.0)
    assert segments.arm_offset_rad == pytest.approx([3.0, 3.1])
