"""The figures of a large team: bounded whatever N (percentile bands, a sample of agents),
real images, and the report's per-edge lines summarised; the bands' math against numpy.

Two generated teams (harmonic disturbance, observer: every figure, the disturbance one
included) of 40 and 200 agents run 50 steps; every figure is drawn for both.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib.image as mpimg
import numpy as np
import pytest
import yaml
from matplotlib.figure import Figure

from binform_sim.analysis.bands import (
    PERCENTILES,
    SAMPLE,
    is_large,
    percentile_bands,
    sample_indices,
    tree_positions,
)
from binform_sim.analysis.figures import applicable_figures
from binform_sim.cli import main
from binform_sim.scenario import load_scenario, parse_scenario
from binform_sim.scenario.generate import GeneratorOptions, generate
from binform_sim.scenario.graph import desired_positions

SIZES = (40, 200)
FIGURES = {"trajectories", "switching", "velocities", "disturbance", "formation_error"}
MAX_ARTISTS = 120  # per figure: what a figure of any team size draws stays below this


def _team(agents: int) -> dict[str, Any]:
    return generate(
        GeneratorOptions(
            agents=agents, dim=2, graph="random", seed=3, disturbance="harmonic", duration=0.05
        )
    )


def _artists(fig: Figure) -> int:
    """What the figure draws: lines, collections (bands, points), patches, texts and legend
    entries, over every axes."""
    total = 0
    for ax in fig.axes:
        total += len(ax.lines) + len(ax.collections) + len(ax.patches) + len(ax.texts)
        legend = ax.get_legend()
        if legend is not None:
            total += len(legend.get_texts())
    return total


@pytest.fixture(scope="module")
def drawn(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[int, Any]]:
    """size -> (run directory, {figure name: artists drawn}) of a `binform reference` run
    (figures and report) of each team, the figures counted as they are saved."""
    base = tmp_path_factory.mktemp("team")
    original = Figure.savefig
    counts: dict[str, int] = {}

    def counting(fig: Figure, fname: Any, *args: Any, **kwargs: Any) -> None:
        counts[Path(str(fname)).name.lstrip(".").split(".")[0]] = _artists(fig)  # .NAME.tmp.png
        original(fig, fname, *args, **kwargs)

    out: dict[int, Any] = {}
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Figure, "savefig", counting)
        for n in SIZES:
            scenario = base / f"n{n}.yaml"
            scenario.write_text(yaml.safe_dump(_team(n), sort_keys=False))
            run = base / f"n{n}"
            counts.clear()
            assert main(["reference", str(scenario), "--out", str(run), "--quiet"]) == 0
            out[n] = (run, dict(counts))
    yield out


def test_the_teams_are_large_and_get_every_figure(drawn: dict[int, Any]) -> None:
    for n in SIZES:
        run, counts = drawn[n]
        s = load_scenario(run / "scenario.yaml")
        assert is_large(s) and s.n == n
        assert set(counts) == set(applicable_figures(s)) == FIGURES


def test_figures_draw_as_much_for_200_agents_as_for_40(drawn: dict[int, Any]) -> None:
    """Nothing per agent or per edge: each figure's artists are the same in number for 40
    and 200 agents (80 and 400 edges), and below a bound that does not grow with N."""
    small, large = drawn[SIZES[0]][1], drawn[SIZES[-1]][1]
    assert small == large
    assert max(large.values()) < MAX_ARTISTS, large


def test_the_figures_are_real_images(drawn: dict[int, Any]) -> None:
    run, counts = drawn[SIZES[-1]]
    for name in counts:
        png = run / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000, f"{png} is only {png.stat().st_size} bytes"
        rgb = mpimg.imread(png)[..., :3]
        assert rgb.shape[0] > 300 and rgb.shape[1] > 500
        assert float(rgb.var()) > 1e-3, f"{png} is (nearly) blank"


def test_the_report_summarises_the_edges(drawn: dict[int, Any]) -> None:
    run, _ = drawn[SIZES[-1]]
    report = (run / "report.md").read_text()
    m = load_scenario(run / "scenario.yaml").m
    line = next(li for li in report.splitlines() if li.startswith("| per-edge tail max"))
    assert f"over {m} edges" in line and len(line) < 200
    switches = next(li for li in report.splitlines() if li.startswith("Sign switches"))
    assert f"over {m} edges" in switches and len(switches) < 200
    assert f"{SAMPLE} sampled agents' paths" in report  # the large team's caption


def test_percentile_bands_are_numpy_percentiles_per_bucket() -> None:
    rng = np.random.default_rng(1)
    t = np.arange(7) * 0.1
    y = rng.normal(size=(7, 30))
    y[:, 4] = np.nan  # an entity without the signal is left out
    tb, bands = percentile_bands(t, y, buckets=100)  # one bucket per sample
    kept = np.delete(y, 4, axis=1)
    assert np.array_equal(tb, t)
    assert np.array_equal(bands, np.percentile(kept, PERCENTILES, axis=1))
    tb, bands = percentile_bands(t, y, buckets=3)  # buckets of 3 samples, the last padded
    assert tb.size == 3 and tb[0] == pytest.approx(0.1)
    assert np.array_equal(bands[:, 0], np.percentile(kept[:3].ravel(), PERCENTILES))
    assert np.array_equal(bands[:, 2], np.percentile(kept[6:].ravel(), PERCENTILES))
    assert bands[0].min() == kept.min() and bands[-1].max() == kept.max()
    _, none = percentile_bands(t, np.full((7, 3), np.nan))
    assert np.all(np.isnan(none))


def test_sample_indices_are_spread_and_keep_the_leader() -> None:
    assert sample_indices(5) == [0, 1, 2, 3, 4]
    picked = sample_indices(1000)
    assert len(picked) == SAMPLE and picked[0] == 0 and picked[-1] == 999
    assert np.all(np.diff(picked) > 90)
    with_leader = sample_indices(1000, include=500)
    assert 500 in with_leader and len(with_leader) == SAMPLE
    assert sample_indices(1000) == picked  # deterministic


def test_tree_positions_solve_the_formation_as_least_squares_does() -> None:
    s = parse_scenario(_team(60))
    x = tree_positions(s.n, s.edges, s.z_star)
    assert np.allclose(x, desired_positions(s.n, s.edges, s.z_star), atol=1e-9)
    heads, tails = np.array(s.heads), np.array(s.tails)
    assert np.allclose(x[heads] - x[tails], s.z_star, atol=1e-9)
    assert np.allclose(x.mean(axis=0), 0.0, atol=1e-12)
