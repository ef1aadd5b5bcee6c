"""`adrl reproduce noise` (adrl/experiments/noise.py): one experiment per world and p, every variant against
the baseline of the same world, the claims per p, a figure per map, and a stopped study that goes on."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from adrl.experiments.noise import OPTIONS, run_noise_study, studies


def test_the_study_runs_each_world_once_at_p_zero_and_every_model_and_option_above_it():
    plan = studies(levels=(0.0, 0.2))
    labels = [s.label for s in plan]
    assert labels == ["navigation-p0", *(f"navigation-{m}-p0.2-{o}" for m in ("drift", "stall") for o in OPTIONS),
                      "box-pushing-p0", "box-pushing-push-p0.2-as-written"]
    drift = next(s for s in plan if s.label == "navigation-drift-p0.2-as-written").config
    assert (drift.maps, drift.runs, drift.episodes, drift.slip.p, drift.slip.model) == (
        ("g1", "g2", "four-rooms"), 20, 10000, 0.2, "drift")


def test_a_small_study_writes_its_tables_and_figures_and_goes_on_where_it_stopped(tmp_path: Path):
    report = run_noise_study(tmp_path, runs=2, episodes=120, workers=1, levels=(0.0, 0.2), show_progress=False)
    rows = list(csv.DictReader((tmp_path / "noise.csv").read_text().splitlines()))
    assert {(r["task"], r["slip"]) for r in rows} == {("navigation", "0.0"), ("navigation", "0.2"),
                                                      ("box-pushing", "0.0"), ("box-pushing", "0.2")}
    for r in rows:
        against_itself = r["variant"] == r["baseline"]
        assert (r["sample_complexity_p"] == "nan") == against_itself, r
    claims = list(csv.DictReader((tmp_path / "claims.csv").read_text().splitlines()))
    assert {c["slip"] for c in claims} == {"0.0", "0.2"} and all(c["verdict"] for c in claims)
    assert sorted(p.name for p in tmp_path.glob("advantage-*.png")) == [
        "advantage-box9.png", "advantage-four-rooms.png", "advantage-g1.png", "advantage-g2.png"]
    assert "sarsa-ad@0" in report and "jal-ad@0.1" in report
    table = (tmp_path / "noise.csv").read_bytes()
    finals = tmp_path / "navigation-stall-p0.2-as-written" / "finals.json"
    record = json.loads(finals.read_text())
    finals.unlink()  # as if stopped before that experiment ended: it alone runs again
    again = run_noise_study(tmp_path, runs=2, episodes=120, workers=1, levels=(0.0, 0.2), show_progress=False)
    assert json.loads(finals.read_text()) == record and (tmp_path / "noise.csv").read_bytes() == table
    assert again == report
