"""`adrl reproduce` judges the paper's claims: verdicts follow the tests, on every map, greedy and exploratory."""

from __future__ import annotations

import csv
import math

import pytest

from adrl.experiments.config import paper_navigation
from adrl.experiments.paper_claims import BOX_PUSHING, NAVIGATION, load_results, verdict, write_claims
from adrl.experiments.runner import episodes_csv, run_experiment, run_jobs

LOWER, SAME, GROWS = NAVIGATION[0], NAVIGATION[-2], NAVIGATION[-1]


@pytest.mark.parametrize("claim, test, expected", [
    (LOWER, {"diff": -1.0, "p": 0.001}, "yes"),
    (LOWER, {"diff": 1.0, "p": 0.001}, "no: significantly higher"),
    (LOWER, {"diff": -1.0, "p": 0.2}, "no: not significant"),
    (SAME, {"diff": 1.0, "p": 0.2}, "yes"),
    (SAME, {"diff": -1.0, "p": 0.01}, "no: differs (lower)"),
    (GROWS, {"moving": True, "change": 3.0, "p": 0.01}, "yes"),
    (GROWS, {"moving": True, "change": -3.0, "p": 0.01}, "no: not significantly higher than mid-run"),
    (LOWER, {"diff": math.nan, "p": math.nan}, "no: not significant"),
])
def test_a_verdict_is_yes_only_when_the_test_says_what_the_paper_says(claim, test, expected):
    assert verdict(claim, test) == expected


def test_every_claim_names_variants_of_its_preset():
    from adrl.experiments.config import PAPER_BOX_VARIANTS, PAPER_NAVIGATION_VARIANTS

    for claims, variants in ((NAVIGATION, PAPER_NAVIGATION_VARIANTS), (BOX_PUSHING, PAPER_BOX_VARIANTS)):
        assert all(c.treatment in variants and c.baseline in (*variants, "") for c in claims)


def test_a_reproduction_writes_one_judged_row_per_claim_map_and_measure(tmp_path):
    config = paper_navigation(runs=3, episodes=60, window=20, greedy_every=10, workers=1)
    out = run_experiment(config, tmp_path / "run", show_progress=False, figures=False)
    assert episodes_csv(load_results(out)) == episodes_csv(run_jobs(config)), "the folder reads back as run"
    printed = write_claims(config, out)
    rows = list(csv.DictReader((out / "claims.csv").read_text().splitlines()))
    per_map = sum(len(c.metrics) * (len(c.maps) or 2) for c in NAVIGATION)
    assert len(rows) == per_map and printed.count("\n") == per_map + 1
    assert {r["metric"] for r in rows} >= {"greedy_path_length", "path_length", "sample_complexity"}
    assert all(r["verdict"].startswith(("yes", "no")) for r in rows)
