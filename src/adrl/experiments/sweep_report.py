"""A sweep's report (``adrl sweep --report DIR``): each metric against each swept key, with 95% intervals, and
the interquartile means with stratified bootstrap intervals (aggregates.py) of every trial, map and variant.

Reads only the sweep folder's sweep.json and results.json (sweep.py), so a report can be drawn again, or on
another machine, without running anything.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import AdrlError
from ..json_files import read_json, write_json
from .aggregates import iqm_of
from .summary import FINAL_METRICS, Z95
from .sweep import RESULTS, SWEEP_FILE, SweepConfig
from .tables import write_table

REPORT = "report"
"""The report's folder inside the sweep's."""


def read_sweep(out: Path) -> tuple[SweepConfig, list[dict[str, Any]]]:
    """A finished sweep folder's sweep and rows, or a one-line error saying what is missing."""
    if not (out / SWEEP_FILE).is_file() or not (out / f"{RESULTS}.json").is_file():
        raise AdrlError(f"{out} is not a finished sweep folder (no {SWEEP_FILE} and {RESULTS}.json); pass the "
                        "folder `adrl sweep FILE --out DIR` wrote")
    return SweepConfig.load(out / SWEEP_FILE), read_json(out / f"{RESULTS}.json")


def groups(rows: list[dict[str, Any]]) -> dict[tuple[int, str, str], list[dict[str, Any]]]:
    """The rows of each (trial, map, variant), in trial order."""
    out: dict[tuple[int, str, str], list[dict[str, Any]]] = {}
    for row in rows:
        out.setdefault((row["trial"], row["map"], row["variant"]), []).append(row)
    return dict(sorted(out.items()))


def values(runs: list[dict[str, Any]], metric: str) -> np.ndarray:
    return np.array([math.nan if r[metric] is None else r[metric] for r in runs], dtype=float)


def mean_ci(x: np.ndarray) -> tuple[float, float, int]:
    """Mean over the runs with a value, 1.96 sd / sqrt(n) (summary.band's interval), and n."""
    kept = x[np.isfinite(x)]
    if not len(kept):
        return math.nan, math.nan, 0
    half = Z95 * kept.std(ddof=1) / math.sqrt(len(kept)) if len(kept) > 1 else math.nan
    return float(kept.mean()), float(half), len(kept)


def iqm_rows(sweep: SweepConfig, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per trial, map and variant: its settings, then per metric the mean +- 95% CI and the IQM [low, high]."""
    seed = sweep.base_config().seed
    out = []
    for (trial, map_spec, variant), runs in groups(rows).items():
        row: dict[str, Any] = {"trial": trial, **{k: runs[0][k] for k in sweep.swept}, "map": map_spec,
                               "variant": variant, "runs": len(runs)}
        for metric in FINAL_METRICS:
            x = values(runs, metric)
            mean, half, _ = mean_ci(x)
            iqm = iqm_of(x, seed, "sweep", str(trial), map_spec, variant, metric)
            row.update({f"{metric}_mean": mean, f"{metric}_ci95": half, f"{metric}_iqm": iqm["iqm"],
                        f"{metric}_iqm_low": iqm["low"], f"{metric}_iqm_high": iqm["high"]})
        out.append(row)
    return out


def plot_metric(sweep: SweepConfig, table: list[dict[str, Any]], metric: str, key: str, path: Path) -> Path:
    """``metric`` against swept ``key``: a line (a grid) or points (a search) per map and variant, each with
    its 95% interval over runs; a key of names gets a category axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    numeric = all(isinstance(r[key], (int, float)) and not isinstance(r[key], bool) for r in table)
    categories = sorted({str(r[key]) for r in table}) if not numeric else []
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for map_spec, variant in sorted({(r["map"], r["variant"]) for r in table}):
        mine = sorted((r for r in table if (r["map"], r["variant"]) == (map_spec, variant)),
                      key=lambda r: r[key] if numeric else categories.index(str(r[key])))
        x = [r[key] if numeric else categories.index(str(r[key])) for r in mine]
        y = [r[f"{metric}_mean"] for r in mine]
        err = [0.0 if math.isnan(r[f"{metric}_ci95"]) else r[f"{metric}_ci95"] for r in mine]
        ax.errorbar(x, y, yerr=err, capsize=3, marker="o", markersize=4, linewidth=1.2 if sweep.grid else 0,
                    elinewidth=1, label=f"{map_spec} {variant}")
    if not numeric:
        ax.set_xticks(range(len(categories)), categories, rotation=20)
    ax.set_xlabel(key)
    ax.set_ylabel(f"{metric.replace('_', ' ')} (final window, mean over runs)")
    ax.set_title(f"{metric} against {key}: 95% intervals over runs", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(out: Path) -> str:
    """The report of a finished sweep folder into ``out/report``; returns what it wrote, and the IQM table."""
    sweep, rows = read_sweep(out)
    folder = out / REPORT
    folder.mkdir(exist_ok=True)
    table = iqm_rows(sweep, rows)
    write_table(folder / "iqm.csv", table)
    write_json(folder / "iqm.json", table)
    figures = [plot_metric(sweep, table, metric, key, folder / f"{metric}-vs-{key.replace('.', '-')}.png")
               for metric in FINAL_METRICS for key in sweep.swept
               if any(math.isfinite(r[f"{metric}_mean"]) for r in table)]
    return f"{iqm_text(sweep, table)}\nwrote {folder / 'iqm.csv'}, iqm.json and {len(figures)} figures in {folder}"


def iqm_text(sweep: SweepConfig, table: list[dict[str, Any]],
             metrics: tuple[str, ...] = ("greedy_path_length", "path_length", "sample_complexity")) -> str:
    """The IQM table as text: a line per trial, map and variant."""
    from ..text_table import text_table

    def cell(row: dict[str, Any], m: str) -> str:
        if math.isnan(row[f"{m}_iqm"]):
            return "n/a"
        if math.isnan(row[f"{m}_iqm_low"]):
            return f"{row[f'{m}_iqm']:.2f}"
        return f"{row[f'{m}_iqm']:.2f} [{row[f'{m}_iqm_low']:.2f}, {row[f'{m}_iqm_high']:.2f}]"

    head = ("trial", *sweep.swept, "map", "variant", *(f"{m} IQM [95%]" for m in metrics))
    lines = [[r["trial"], *(r[k] for k in sweep.swept), r["map"], r["variant"], *(cell(r, m) for m in metrics)]
             for r in table]
    return "interquartile means over runs, 95% stratified bootstrap intervals (rliable):\n" + text_table(head, lines)
