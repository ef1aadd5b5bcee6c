"""Does the advantage of discovery grow with the number of agents? (the paper's section 6)"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ..json_files import read_json, write_json

METRICS = ("greedy_path_length", "path_length", "sample_complexity", "new_actions")
"""The summary's metrics the report carries (the greedy path's over the rollouts that reached the goal)."""


def joint_table_entries(num_agents: int) -> int:
    """Values per state in one JAL agent's dense joint Q table of box-pushing-n: |A0|^n (A0: 5 pushes)."""
    from ..worlds.task_rules.box_pushing_n import ORIENTED_PUSHES

    return len(ORIENTED_PUSHES) ** num_agents


def peak_memory_mb() -> float:
    """The peak resident memory of this process or of any finished worker, in MB (Linux: ru_maxrss in KiB)."""
    import resource

    return max(resource.getrusage(who).ru_maxrss for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)) / 1024


def write_scaling_report(out: Path, team_sizes: list[int]) -> str:
    """scaling.csv, scaling.json and scaling.png from the n<k>/summary.json of each team size: per team
    and variant the final-window means, the test against the first variant (Welch) and the plateau check
    (the change from the window before, paired t-test)."""
    rows = []
    for n in team_sizes:
        table = read_json(out / f"n{n}" / "summary.json")
        for map_spec, variants in table["maps"].items():
            baseline = next(iter(variants))
            for variant, entry in variants.items():
                row: dict[str, object] = {"agents": n, "map": map_spec, "variant": variant}
                for metric in METRICS:
                    row[metric] = entry[metric]["mean"]
                    row[f"{metric}_ci95"] = entry[metric]["ci95"]
                    test = entry[metric].get(f"vs_{baseline}") or {}
                    row[f"{metric}_diff"], row[f"{metric}_p"], row[f"{metric}_g"] = (
                        test.get("diff", math.nan), test.get("p", math.nan), test.get("hedges_g", math.nan))
                    plateau = entry[metric].get("plateau") or {}
                    row[f"{metric}_last_change"] = plateau.get("relative", math.nan)
                    row[f"{metric}_last_change_p"] = plateau.get("p", math.nan)
                rows.append(row)
    with open(out / "scaling.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    write_json(out / "scaling.json", rows)
    _plot(out, rows, team_sizes)
    lines = ["agents  variant       greedy path    (vs first: p, g)   path length    (vs first: p, g)   "
             "sample complexity (vs first: p, g)   last-window change: greedy, path, sample complexity (p)"]
    for r in rows:
        lines.append(
            f"{r['agents']:>6}  {r['variant']:<12} {r['greedy_path_length']:6.2f} +- {r['greedy_path_length_ci95']:4.2f}"
            f" {_test(r, 'greedy_path_length'):<18} {r['path_length']:6.2f} +- {r['path_length_ci95']:4.2f}"
            f" {_test(r, 'path_length'):<18} {r['sample_complexity']:7.2f} +- {r['sample_complexity_ci95']:5.2f}"
            f" {_test(r, 'sample_complexity'):<18} {_change(r, 'greedy_path_length')}, {_change(r, 'path_length')}, "
            f"{_change(r, 'sample_complexity')}")
    lines.append(f"wrote {out / 'scaling.csv'}, scaling.json and scaling.png")
    return "\n".join(lines)


def _p(p: float) -> str:
    return "n/a" if math.isnan(p) else "<0.001" if p < 0.001 else f"{p:.3f}"


def _test(row: dict[str, Any], metric: str) -> str:
    if math.isnan(row[f"{metric}_p"]):
        return ""
    return f"({_p(row[f'{metric}_p'])}, {row[f'{metric}_g']:+.2f})"


def _change(row: dict[str, Any], metric: str) -> str:
    return f"{row[f'{metric}_last_change']:+.1%} ({_p(row[f'{metric}_last_change_p'])})"


def _plot(out: Path, rows: list[dict[str, Any]], team_sizes: list[int]) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for ax, metric in zip(axes, ("greedy_path_length", "path_length", "sample_complexity"), strict=False):
        for variant in dict.fromkeys(r["variant"] for r in rows):
            sel = [r for r in rows if r["variant"] == variant]
            ax.errorbar([r["agents"] for r in sel], [r[metric] for r in sel],
                        yerr=[r[f"{metric}_ci95"] for r in sel], marker="o", capsize=4, label=variant)
        ax.set_xlabel("agents")
        ax.set_xticks(team_sizes)
        ax.set_title(f"final-window {metric.replace('_', ' ')} (95% CI)")
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out / "scaling.png", dpi=110)
    plt.close(fig)
