"""The report's words about accuracy come from the run's numbers (sampling/report/describe.py)."""

import re

from sampling.report.describe import FAMILY_TEXT, accuracy_sentences

# A run where, against the box truth, SAT and aniso16 beat EWA; against the Gaussian truth EWA wins.
RESULTS = [
    {"name": "trilinear", "family": "gl", "rmse": 0.050, "rmse_gaussian": 0.040},
    {"name": "nearest", "family": "gl", "rmse": 0.090, "rmse_gaussian": 0.085},
    {"name": "aniso16-gl", "family": "aniso", "rmse": 0.030, "rmse_gaussian": 0.020},
    {"name": "sat", "family": "sat", "rmse": 0.028, "rmse_gaussian": 0.025},
    {"name": "ewa", "family": "ewa", "rmse": 0.031, "rmse_gaussian": 0.012},
    {"name": "broken", "family": "profile", "rmse": float("nan"), "rmse_gaussian": float("nan")},
]


def test_no_family_text_claims_an_accuracy_in_advance():
    for fam, text in FAMILY_TEXT.items():
        assert not re.search(r"most accurate|the best|least error|lowest error", text, re.I), fam


def test_ewa_is_not_called_the_most_accurate_where_sat_and_aniso_beat_it():
    ewa = accuracy_sentences(RESULTS)["ewa"]
    assert "3rd of 5 against the box truth" in ewa, ewa
    assert "sat 0.028" in ewa and "aniso16-gl 0.03" in ewa
    assert "the lowest error against the Gaussian truth of the 5 configurations (0.012)" in ewa


def test_the_winner_is_named_as_such_and_each_family_by_its_best_member():
    said = accuracy_sentences(RESULTS)
    assert said["sat"].startswith("In this run, sat: the lowest error against the box truth of the 5")
    assert said["gl"].startswith("In this run, trilinear: 4th of 5")
    assert "profile" not in said  # no finite error, no claim


def test_sentences_follow_the_numbers_when_they_change():
    flipped = [dict(r, rmse=0.001) if r["name"] == "ewa" else r for r in RESULTS]
    assert "the lowest error against the box truth" in accuracy_sentences(flipped)["ewa"]
