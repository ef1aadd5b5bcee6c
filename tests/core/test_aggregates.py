"""The field's aggregates (adrl/experiments/aggregates.py; docs/design.md, "Aggregates: IQM and stratified
bootstrap"): the IQM is the 25% trimmed mean, its interval is rliable's and the same bytes for the same seed
whatever numpy's global RNG went through, NaN runs are left out, every summary carries them, and a performance
profile counts the runs at most each tau."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import trim_mean

from adrl.experiments.aggregates import (
    MIN_RUNS,
    REPS,
    entry_seed,
    iqm_interval,
    performance_profiles,
    profile,
    profiles,
    quarter_trimmed_mean,
)
from adrl.experiments.config import paper_navigation
from adrl.experiments.runner import run_experiment, run_jobs
from adrl.experiments.summary import IQM_METRICS, final_window, greedy_final, summarise
from adrl.json_files import dumps, strict

SKEWED = np.array([10.0, 11.0, 12.0, 12.5, 13.0, 14.0, 15.0, 90.0])
"""Eight runs, one far off: the IQM (the middle four) is not the mean."""
TINY = paper_navigation(maps=("g1",), variants=("sarsa", "sarsa-ad@0"), runs=5, episodes=300, window=100,
                        greedy_every=10, workers=1)
"""Five runs, some of whose greedy rollouts reach the goal in the final window and some not (seed 0)."""


def global_state() -> tuple[object, ...]:
    name, keys, pos, has_gauss, gauss = np.random.get_state()
    return name, keys.tobytes(), pos, has_gauss, gauss


@pytest.fixture(scope="module")
def tiny_results():
    return run_jobs(TINY)


def test_the_iqm_is_the_quarter_trimmed_mean_and_not_the_mean():
    for scores in (SKEWED, np.random.default_rng(3).normal(size=12), np.random.default_rng(4).normal(size=(8, 3))):
        assert iqm_interval(scores, seed=1)["iqm"] == pytest.approx(trim_mean(scores, 0.25, axis=None), abs=1e-12)
    assert iqm_interval(SKEWED, seed=1)["iqm"] == pytest.approx(12.875)
    assert SKEWED.mean() > 20


def test_the_iqm_is_rliables_to_the_bit_and_fewer_than_four_runs_do_not_import_it():
    """The IQM of 1-3 runs skips rliable's ~2-s import (a small run's start: issue #36) and keeps its bytes."""
    from rliable.metrics import aggregate_iqm

    draws = np.random.default_rng(6)
    for runs in range(1, MIN_RUNS + 6):
        for shape in ((runs,), (runs, 3)):
            for _ in range(200):
                scores = draws.normal(50.0, 20.0, size=shape) * draws.choice([1e-3, 1.0, 1e6])
                assert quarter_trimmed_mean(scores).hex() == float(aggregate_iqm(scores)).hex()
    code = ("import sys, numpy as np; from adrl.experiments.aggregates import iqm_interval; "
            "iqm_interval(np.array([1.0, 2.0, 4.0]), seed=1); print('rliable' in sys.modules, 'scipy.stats' in sys.modules)")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split() == [
        "False", "False"]


def test_the_interval_holds_the_iqm_and_narrows_with_more_runs():
    draws = np.random.default_rng(5).normal(30.0, 3.0, size=256)
    widths = []
    for runs in (8, 64, 256):
        out = iqm_interval(draws[:runs], seed=2, reps=500)
        assert out["low"] < out["iqm"] < out["high"]
        widths.append(out["high"] - out["low"])
    assert widths[0] > widths[1] > widths[2]
    assert widths[2] < 0.6 * widths[1]  # ~ 1 / sqrt(4) of it


def test_the_same_seed_gives_the_same_bytes_whatever_the_global_rng_went_through():
    """rliable draws its resamples from numpy's global RNG: without seeding it, the second call differs."""
    first = dumps(iqm_interval(SKEWED, seed=11, reps=300))
    np.random.seed(12345)
    np.random.random(17)
    assert dumps(iqm_interval(SKEWED, seed=11, reps=300)) == first
    np.random.random(3)
    assert dumps(iqm_interval(SKEWED, seed=11, reps=300)) == first
    assert dumps(iqm_interval(SKEWED, seed=12, reps=300)) != first


def test_the_global_rng_state_is_put_back():
    np.random.seed(99)
    np.random.random(5)
    before = global_state()
    iqm_interval(SKEWED, seed=3, reps=100)
    profile(SKEWED, np.linspace(10, 90, 5), seed=3, reps=100)
    assert global_state() == before
    expected = np.random.RandomState(99)
    expected.random_sample(5)
    assert np.random.random() == expected.random_sample()


def test_the_same_numbers_in_another_process():
    """Nothing of a process (Python's salted hash, numpy's global RNG) reaches an entry's seed or interval: a
    Ray worker's summary equals a local one."""
    code = ("from adrl.experiments.aggregates import entry_seed, iqm_interval; from adrl.json_files import dumps, strict; "
            "import numpy as np; x = np.array([10.0, 11.0, 12.0, 12.5, 13.0, 14.0, 15.0, 90.0]); "
            "print(entry_seed(0, 'g1', 'sarsa', 'path_length'), dumps(iqm_interval(x, seed=11, reps=300)))")
    there = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                           env={**os.environ, "PYTHONHASHSEED": "12345"}).stdout.strip()
    here = f"{entry_seed(0, 'g1', 'sarsa', 'path_length')} {dumps(iqm_interval(SKEWED, seed=11, reps=300))}"
    assert there == here
    assert entry_seed(0, "g1", "sarsa", "path_length") == 2421738770  # recorded: a changed seed changes every summary


def test_entry_seeds_differ_by_name_and_root_seed():
    seeds = {entry_seed(root, m, v, metric) for root in (0, 1) for m in ("g1", "g2") for v in ("sarsa", "sarsa-ad@0")
             for metric in IQM_METRICS}
    assert len(seeds) == 2 * 2 * 2 * len(IQM_METRICS)


def test_nan_runs_are_left_out():
    with_nan = np.insert(SKEWED, [2, 5], np.nan)
    assert dumps(iqm_interval(with_nan, seed=4, reps=300)) == dumps(iqm_interval(SKEWED, seed=4, reps=300))
    one = iqm_interval(np.array([np.nan, 7.0, np.nan]), seed=4)
    assert one["iqm"] == 7.0 and math.isnan(one["low"]) and math.isnan(one["high"])
    assert '"low": null, "low_null": "fewer than 4 runs with a value"' in dumps(one)
    none = iqm_interval(np.array([np.nan, np.nan]), seed=4)
    assert all(math.isnan(none[k]) for k in ("iqm", "low", "high"))
    assert '"iqm": null, "iqm_null": "no run with a value"' in dumps(none)


def test_a_summary_has_the_iqm_of_the_claims_metrics(tiny_results):
    summary = summarise(TINY, tiny_results)
    for variant in TINY.variants:
        entry = summary["maps"]["g1"][variant]
        for metric in IQM_METRICS:
            iqm = entry[metric]["iqm"]
            assert {"iqm", "low", "high", "reps"} <= set(iqm) and iqm["reps"] == REPS
            values = (greedy_final(tiny_results, TINY, "g1", variant)[0] if metric == "greedy_path_length"
                      else final_window(tiny_results, TINY, "g1", variant, metric))
            values = values[~np.isnan(values)]
            assert len(values) >= 1
            assert iqm["iqm"] == pytest.approx(trim_mean(values, 0.25))
            assert dumps(iqm) == dumps({**iqm_interval(values, entry_seed(TINY.seed, "g1", variant, metric)),
                                        "reps": REPS})
        assert "iqm" not in entry["new_actions"] and "iqm" not in entry["decisions"]
    greedy = summary["maps"]["g1"]["sarsa"]["greedy_path_length"]
    assert greedy["runs"] == 1 and math.isnan(greedy["iqm"]["low"])  # 4 of the 5 runs never reached the goal
    written = strict(summary)["maps"]["g1"]
    assert set(written["sarsa-ad@0"]["path_length"]["iqm"]) == {"iqm", "low", "high", "reps"}
    assert written["sarsa"]["greedy_path_length"]["iqm"]["low_null"] == "fewer than 4 runs with a value"


def test_a_summary_is_the_same_bytes_twice_and_unchanged_but_for_the_iqms(tiny_results):
    first = dumps(summarise(TINY, tiny_results), sort_keys=True)
    np.random.random(10)
    assert dumps(summarise(TINY, tiny_results), sort_keys=True) == first
    without = summarise(TINY, tiny_results, aggregates=False)
    stripped = summarise(TINY, tiny_results)
    for entry in stripped["maps"]["g1"].values():
        for metric in IQM_METRICS:
            del entry[metric]["iqm"]
    assert dumps(stripped, sort_keys=True) == dumps(without, sort_keys=True)


def test_a_profile_counts_the_runs_at_most_tau():
    values = np.array([1.0, 2.0, 2.0, 3.0, np.nan])
    taus = np.array([0.0, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0])
    fraction, low, high = profile(values, taus, seed=5, reps=300)
    by_hand = [np.mean([v <= tau for v in values]) for tau in taus]  # NaN: never at most tau
    assert fraction.tolist() == by_hand == [0.0, 0.2, 0.2, 0.6, 0.6, 0.8, 0.8]
    assert np.all(low <= fraction) and np.all(fraction <= high)
    assert low[3] < fraction[3] < high[3]
    assert np.array_equal(profile(values, taus, seed=5, reps=300)[1], low)


def test_performance_profiles_draw_one_png_per_metric_with_the_counts_by_hand(tmp_path: Path):
    rng = np.random.default_rng(6)
    finals = {metric: {m: {v: rng.normal(30, 3, size=6) for v in ("sarsa", "sarsa-ad@0")} for m in ("g1", "g2")}
              for metric in ("path_length", "greedy_path_length")}
    finals["greedy_path_length"]["g1"]["sarsa"][0] = np.nan
    table = profiles(finals, root_seed=0, reps=200)
    for metric, per_map in finals.items():
        for map_spec, per_variant in per_map.items():
            for variant, values in per_variant.items():
                drawn = table[metric][map_spec][variant]
                assert drawn.fraction.tolist() == [np.mean(values <= tau) for tau in drawn.taus]
                assert drawn.fraction[0] == 0.0
                assert drawn.fraction[-1] == (5 / 6 if np.isnan(values).any() else 1.0)
    written = performance_profiles(finals, root_seed=0, out_dir=tmp_path / "figures", reps=200)
    assert [p.name for p in written] == ["profile-path_length.png", "profile-greedy_path_length.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written)


def test_reproduce_writes_the_profiles_of_the_claims_metrics(tmp_path: Path):
    from adrl.experiments.paper_claims import write_claims

    out = run_experiment(TINY, tmp_path / "run", show_progress=False, figures=False)
    printed = write_claims(TINY, out)
    names = ("profile-greedy_path_length.png", "profile-path_length.png", "profile-sample_complexity.png")
    assert sorted(p.name for p in (out / "figures").iterdir()) == sorted(names)
    assert f"the performance profiles {', '.join(names)} in {out / 'figures'}" in printed
