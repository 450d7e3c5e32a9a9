"""A sweep's results: one row per point (sweep.csv), the table and fitted slopes (sweep.md).

A slope is fitted for every swept field whose values are positive numbers: the tail band
against that field on log-log axes (:func:`binform_sim.analysis.powerlaw.fit_power_law`),
once per combination of the other swept fields' values, over the points that ran. The seed
of the sensing models (``sensing.seed``, swept by ``--seeds K``) is no such field: the points
that differ only in their seed are repeats, summarised by their mean band and its 95 %
interval (:func:`seed_groups`), and every seed's point goes into the same fit.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from typing import Any

from binform_sim.analysis.powerlaw import PowerLawFit, fit_power_law, student_t_quantile
from binform_sim.sweep.grid import Point

SEED_PATH = "sensing.seed"

RESULT_COLUMNS: list[tuple[str, str]] = [
    ("status", "status"),
    ("band", "tail band max |z~| (m)"),
    ("band_rms", "tail rms |z~| (m)"),
    ("settling_time", "settles (s)"),
    ("steps", "steps"),
    ("steps_per_s", "steps/s"),
    ("wall_s", "wall (s)"),
    ("messages_per_edge_per_s", "sensor msgs/edge/s"),
    ("on_change_per_edge_per_s", "on-change msgs/edge/s"),
    ("run_dir", "run dir"),
    ("host", "host"),
    ("error", "error"),
]
CONFIDENCE = 0.95


@dataclass(frozen=True)
class SlopeFit:
    """The band against one swept field with the other swept fields held at ``fixed``."""

    axis: str
    fixed: tuple[tuple[str, Any], ...]
    x: tuple[float, ...]
    band: tuple[float, ...]
    fit: PowerLawFit

    def warning(self) -> str | None:
        """Why this slope may not be a law: its interval holds 0, so the band does not
        measurably change with the field over these points, as when the runs have not
        settled into their band before the tail (paper run A at T = 8 s: slope 0.10,
        -0.69 .. 0.88) or the points lie too close together."""
        if math.isnan(self.fit.ci_low) or not self.fit.ci_low <= 0 <= self.fit.ci_high:
            return None
        return (
            f"the band against {self.axis} has a slope indistinguishable from 0 "
            f"({self.fit.ci_low:.2f} .. {self.fit.ci_high:.2f}): no law is shown. If the runs "
            "had not settled before their tail (the error still shrinking there), their band "
            "is the transient: give them a longer time.duration"
        )


NOT_RUN = {"status": "interrupted", "error": "not run"}


def fixed_text(fixed: tuple[tuple[str, Any], ...]) -> str:
    """``time.dt = 0.002, sensing.seed = 3``: the values the other swept fields hold."""
    return ", ".join(f"{a} = {v}" for a, v in fixed)


def rows_of(
    points: list[Point], results: dict[int, dict[str, Any]], missing: dict[str, Any] = NOT_RUN
) -> list[dict[str, Any]]:
    """One row per point in grid order: its name, its values, then RESULT_COLUMNS (a point
    without a result yet: ``missing``)."""
    rows = []
    for point in points:
        result = results.get(point.index, missing)
        row: dict[str, Any] = {"point": point.name, **dict(point.values)}
        row.update({key: result.get(key) for key, _ in RESULT_COLUMNS})
        rows.append(row)
    return rows


def is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def is_positive_number(value: Any) -> bool:
    return is_number(value) and value > 0


def varied_axes(axes: list[str], rows: list[dict[str, Any]]) -> list[str]:
    """The swept fields that take at least two values (a field given one value is a
    setting of the whole sweep, not an axis of it)."""
    return [a for a in axes if len({repr(r[a]) for r in rows}) > 1]


def design_axes(axes: list[str], rows: list[dict[str, Any]]) -> list[str]:
    """The varied fields but the seed: what tells the points of a sweep apart beyond their
    repeats."""
    return [a for a in varied_axes(axes, rows) if a != SEED_PATH]


def numeric_axes(axes: list[str], rows: list[dict[str, Any]]) -> list[str]:
    """The varied fields whose every value is a number (the ones a slope is fitted for)."""
    return [a for a in design_axes(axes, rows) if all(is_number(r[a]) for r in rows)]


def fit_slopes(axes: list[str], rows: list[dict[str, Any]]) -> list[SlopeFit]:
    """For each numeric axis and each combination of the other varied fields' values: the
    power-law fit of band against the axis over the points that ran with a positive value
    and band (at least 2 distinct values)."""
    fits = []
    for axis in numeric_axes(axes, rows):
        others = [a for a in design_axes(axes, rows) if a != axis]
        groups: dict[str, list[dict[str, Any]]] = {}
        for row in rows:
            usable = is_positive_number(row[axis]) and is_positive_number(row["band"])
            if row["status"] == "ok" and usable:
                groups.setdefault(repr([row[a] for a in others]), []).append(row)
        for group in groups.values():
            group.sort(key=lambda r: r[axis])
            x, band = [float(r[axis]) for r in group], [float(r["band"]) for r in group]
            if len(set(x)) < 2:
                continue
            fixed = tuple((a, group[0][a]) for a in others)
            fit = fit_power_law(x, band, CONFIDENCE)
            fits.append(SlopeFit(axis, fixed, tuple(x), tuple(band), fit))
    return fits


@dataclass(frozen=True)
class SeedGroup:
    """The points that differ only in their seed: the other fields' values, the seeds that
    ran, and their bands' mean with its two-sided CONFIDENCE t interval (NaN with fewer
    than 2 seeds)."""

    fixed: tuple[tuple[str, Any], ...]
    seeds: tuple[Any, ...]
    bands: tuple[float, ...]
    mean: float
    low: float
    high: float

    def text(self) -> str:
        fixed = fixed_text(self.fixed)
        where = f" at {fixed}" if fixed else ""
        interval = (
            "no interval (fewer than 2 seeds ran)"
            if math.isnan(self.low)
            else f"{100 * CONFIDENCE:g} % interval {self.low:.4g} .. {self.high:.4g}"
        )
        return f"band over {len(self.seeds)} seeds{where}: mean {self.mean:.4g} m, {interval}"


def mean_interval(
    values: list[float], confidence: float = CONFIDENCE
) -> tuple[float, float, float]:
    """The mean and its two-sided t interval, mean -+ t_{n-1} s / sqrt(n)."""
    n = len(values)
    mean = math.fsum(values) / n
    if n < 2:
        return mean, math.nan, math.nan
    sd = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1))
    half = student_t_quantile(0.5 + confidence / 2, n - 1) * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def seed_groups(axes: list[str], rows: list[dict[str, Any]]) -> list[SeedGroup]:
    """Per combination of the other fields' values, the band over the seeds that ran
    (none unless the seed takes at least two values)."""
    if SEED_PATH not in varied_axes(axes, rows):
        return []
    others = design_axes(axes, rows)
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(repr([row[a] for a in others]), []).append(row)
    found = []
    for group in groups.values():
        ran = [r for r in group if r["status"] == "ok" and is_number(r["band"])]
        if not ran:
            continue
        mean, low, high = mean_interval([float(r["band"]) for r in ran])
        found.append(
            SeedGroup(
                tuple((a, group[0][a]) for a in others),
                tuple(r[SEED_PATH] for r in ran),
                tuple(float(r["band"]) for r in ran),
                mean,
                low,
                high,
            )
        )
    return found


def seeds_table(groups: list[SeedGroup]) -> str:
    """The markdown table of the bands across seeds."""
    level = f"{100 * CONFIDENCE:g} %"
    lines = [
        f"| other fields | seeds | mean band (m) | {level} interval | bands |",
        "| --- | --- | --- | --- | --- |",
    ]
    for g in groups:
        fixed = fixed_text(g.fixed) or "-"
        ci = "-" if math.isnan(g.low) else f"{g.low:.4g} .. {g.high:.4g}"
        bands = ", ".join(f"{s}: {b:.4g}" for s, b in zip(g.seeds, g.bands))
        lines.append(f"| {fixed} | {len(g.seeds)} | {g.mean:.4g} | {ci} | {bands} |")
    return "\n".join(lines) + "\n"


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value).replace("|", "\\|")


def to_csv(axes: list[str], rows: list[dict[str, Any]]) -> str:
    """sweep.csv: point, the swept fields, then the results (empty where none)."""
    keys = ["point", *axes, *(key for key, _ in RESULT_COLUMNS)]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(keys)
    writer.writerows([["" if r[k] is None else r[k] for k in keys] for r in rows])
    return buf.getvalue()


def points_table(axes: list[str], rows: list[dict[str, Any]]) -> str:
    """The markdown table of every point."""
    columns = [("point", "point"), *((a, a) for a in axes), *RESULT_COLUMNS]
    head = "| " + " | ".join(title.replace("|", "\\|") for _, title in columns) + " |"
    rule = "| " + " | ".join("---" for _ in columns) + " |"
    body = ["| " + " | ".join(_cell(r[k]) for k, _ in columns) + " |" for r in rows]
    return "\n".join([head, rule, *body]) + "\n"


def slopes_table(fits: list[SlopeFit]) -> str:
    """The markdown table of the fitted slopes."""
    level = f"{100 * CONFIDENCE:g} %"
    lines = [
        f"| band against | other fields | points | slope | {level} CI | R^2 | values |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for f in fits:
        fixed = fixed_text(f.fixed) or "-"
        ci = "-" if math.isnan(f.fit.ci_low) else f"{f.fit.ci_low:.3f} .. {f.fit.ci_high:.3f}"
        pairs = ", ".join(f"{x:g}: {b:.4g}" for x, b in zip(f.x, f.band))
        lines.append(
            f"| {f.axis} | {fixed} | {f.fit.points} | {f.fit.slope:.3f} | {ci} | "
            f"{f.fit.r_squared:.4f} | {pairs} |"
        )
    warnings = [w for f in fits if (w := f.warning()) is not None]
    return "\n".join(lines) + "\n" + "".join(f"\n**Warning:** {w}.\n" for w in warnings)


def to_markdown(
    title: str,
    preamble: list[str],
    axes: list[str],
    rows: list[dict[str, Any]],
    fits: list[SlopeFit],
    plots: list[str],
) -> str:
    """sweep.md: what ran and how to rerun it, the fitted slopes, the bands across seeds
    (a sweep over seeds), every point, the plots."""
    parts = [f"# {title}", "", *preamble, ""]
    if groups := seed_groups(axes, rows):
        parts += [
            "## Across seeds",
            "",
            f"The tail band of the points that differ only in {SEED_PATH}: its mean and the "
            f"two-sided {100 * CONFIDENCE:g} % t interval of the mean (n - 1 degrees of "
            "freedom). The fitted slopes below take every seed's point.",
            "",
            seeds_table(groups),
        ]
    parts += ["## Fitted slopes", ""]
    if fits:
        parts += [
            "tail band = c value^slope, least squares on log(band) against log(value); the "
            f"interval is the slope's two-sided {100 * CONFIDENCE:g} % t confidence interval "
            "(n - 2 degrees of freedom; none with 2 points). Slope 1: the band is "
            "proportional to the value (first order).",
            "",
            slopes_table(fits),
        ]
    else:
        parts += ["No slope: no swept field with positive numbers and two points that ran.", ""]
    parts += ["## Points", "", points_table(axes, rows)]
    if plots:
        parts += ["## Plots", "", *(f"![{p}]({p})" for p in plots), ""]
    return "\n".join(parts).rstrip() + "\n"
