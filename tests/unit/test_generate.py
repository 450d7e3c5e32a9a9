"""binform scenario generate: valid scenarios for any team size, reproducible by seed."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml

from binform_sim.scenario import load_scenario, parse_scenario
from binform_sim.scenario.generate import GRAPHS, GeneratorOptions, generate, to_yaml
from binform_sim.scenario.graph import components, is_tree
from binform_sim.scenario.paper_results import covering


@pytest.mark.parametrize("graph", GRAPHS)
@pytest.mark.parametrize(("n", "p"), [(2, 1), (7, 2), (50, 3)])
def test_every_graph_gives_a_valid_connected_scenario(graph: str, n: int, p: int) -> None:
    s = parse_scenario(generate(GeneratorOptions(agents=n, dim=p, graph=graph, seed=3)))
    assert (s.n, s.p) == (n, p) and len(components(n, s.edges)) == 1
    if graph == "complete":
        assert s.m == n * (n - 1) // 2
    if graph == "ring" and n > 2:
        assert s.m == n
    # the start is near the formation, not on it
    offsets = s.x0 - s.x0[0]
    z0 = np.array([offsets[h - 1] - offsets[t - 1] for h, t in s.edges])
    assert 0 < np.abs(z0 - s.z_star).max() < 2.0 + 1e-9


@pytest.mark.parametrize(
    ("disturbance", "key"),
    [("none", "leader_only"), ("constant", "case_i"), ("harmonic", "observer")],
)
def test_the_controller_is_one_a_result_covers(disturbance: str, key: str) -> None:
    doc = generate(GeneratorOptions(agents=9, dim=2, graph="random", disturbance=disturbance))
    assert covering(parse_scenario(doc)).key == key
    known = parse_scenario(generate(GeneratorOptions(agents=9, dim=2, leader_only=False)))
    assert covering(known).key == "known_velocity"


def test_options_no_result_covers_are_refused() -> None:
    with pytest.raises(ValueError, match="--leader-only"):
        generate(GeneratorOptions(agents=5, dim=2, leader_only=False, disturbance="constant"))
    with pytest.raises(ValueError, match="--agents 1"):
        generate(GeneratorOptions(agents=1, dim=2))


def test_the_seed_decides_and_the_file_says_how_it_was_made(tmp_path) -> None:
    opts = GeneratorOptions(agents=20, dim=3, graph="random", seed=5)
    assert generate(opts) == generate(opts)
    assert generate(opts) != generate(GeneratorOptions(agents=20, dim=3, graph="random", seed=6))
    path = tmp_path / "g.yaml"
    path.write_text(to_yaml(generate(opts), opts))
    text = path.read_text()
    assert text.startswith("# Generated") and "--agents 20 --dim 3 --graph random --seed 5" in text
    assert yaml.safe_load(text) == generate(opts)
    assert load_scenario(path).n == 20


def test_cli_writes_a_file_that_validates(tmp_path) -> None:
    out = tmp_path / "big.yaml"
    cli = [sys.executable, "-m", "binform_sim.cli"]
    made = subprocess.run(
        [
            *cli,
            "scenario",
            "generate",
            "--agents",
            "50",
            "--dim",
            "3",
            "--graph",
            "grid",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert made.returncode == 0, made.stderr
    checked = subprocess.run([*cli, "validate", str(out)], capture_output=True, text=True)
    assert checked.returncode == 0 and "N=50 agents in R^3" in checked.stdout
    bad = subprocess.run(
        [*cli, "scenario", "generate", "--agents", "5", "--all", "--disturbance", "constant"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "--leader-only" in bad.stderr
    assert not is_tree(50, load_scenario(out).edges)
