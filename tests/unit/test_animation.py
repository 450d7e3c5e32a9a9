"""``binform animate`` of a reference run: a GIF (no ffmpeg here) with the frames asked for."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from binform_sim.analysis.animation import (
    CLOSE,
    FAR,
    MIXED,
    ffmpeg_available,
    frame_indices,
    sign_colour,
)
from binform_sim.cli import main
from binform_sim.run.reference import run_reference
from binform_sim.scenario import parse_scenario
from support import PAPER


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Paper run A, 2 s at dt = 10 ms (201 samples), as `binform reference` leaves it."""
    out = tmp_path_factory.mktemp("animate")
    doc = yaml.safe_load((PAPER / "a_leader_only.yaml").read_text())
    doc["time"] = {"dt": 0.01, "duration": 2}
    (out / "scenario.yaml").write_text(yaml.safe_dump(doc))
    run_reference(parse_scenario(doc)).save(out / "trajectory.npz")
    return out


def test_animate_writes_a_file_with_the_frames_asked_for(run_dir, capsys):
    target = run_dir / "a.gif"
    assert main(["animate", str(run_dir), "--out", str(target), "--frames", "12"]) == 0
    with Image.open(target) as gif:
        assert gif.n_frames == 12
        assert gif.size == (560, 560)
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
    assert set(durations) == {50}  # 20 fps
    assert f"wrote {target}: 12 frames" in capsys.readouterr().out


def test_the_default_file_is_mp4_with_ffmpeg_else_gif(run_dir):
    assert main(["animate", str(run_dir), "--frames", "3", "--fps", "5"]) == 0
    name = "animation.mp4" if ffmpeg_available() else "animation.gif"
    if name.endswith(".mp4"):  # an MP4 container: its first box is ftyp
        assert (run_dir / name).read_bytes()[4:8] == b"ftyp"
    else:
        with Image.open(run_dir / name) as gif:
            assert gif.format == "GIF" and gif.n_frames == 3
            assert gif.info["duration"] == 200  # 5 fps


def test_bad_requests_exit_2_with_the_fix(run_dir, capsys, tmp_path):
    assert main(["animate", str(run_dir), "--out", str(tmp_path / "a.avi")]) == 2
    assert "give a .mp4 or .gif file" in capsys.readouterr().err
    assert main(["animate", str(tmp_path)]) == 2
    assert "has neither bag/" in capsys.readouterr().err
    assert main(["animate", str(run_dir), "--out", str(tmp_path / "b.gif"), "--frames", "0"]) == 2
    assert "--frames 0: give at least 1" in capsys.readouterr().err
    assert not (tmp_path / "b.gif").exists()


def test_frames_are_evenly_spaced_samples_from_first_to_last():
    assert frame_indices(201, 5).tolist() == [0, 50, 100, 150, 200]
    assert frame_indices(4, 10).tolist() == [0, 1, 2, 3]


def test_edge_colour_follows_the_signs():
    assert sign_colour(np.array([1.0, 1.0])) == FAR
    assert sign_colour(np.array([-1.0, -1.0, np.nan])) == CLOSE
    assert sign_colour(np.array([1.0, -1.0])) == MIXED
