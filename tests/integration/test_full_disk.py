"""A full disk, verb by verb: every command that writes, on a 5 MiB tmpfs filled up to a few
hundred KiB, ends with exit 1 and one line naming the file and the way back, and leaves no
file cut short (docs/reference/faults.md, "A full disk"). The verbs that read a run read one
small recorded run (in a normal directory) and write into the full disk; the tmpfs needs
root (`mount`), as on the project's CI: without it these tests fail, they do not skip."""

from __future__ import annotations

import os
import shutil
import subprocess
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from binform_sim.run.summary import read_summary
from conftest import RecordedRun, record_run
from support import (
    ShmWatch,
    SpinningNode,
    assert_prefix_of_reference,
    bag_counts,
    binform,
    processes_of,
    shortened,
)

pytestmark = pytest.mark.integration

NO_SPACE = "No space left on device"


@pytest.fixture(scope="module")
def disk(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A 5 MiB tmpfs the module's tests share (each removes what it wrote)."""
    mount = tmp_path_factory.mktemp("full_disk")
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=5m", "tmpfs", str(mount)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.fail(f"these tests need a tmpfs (root: mount): {done.stderr.strip()}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def free_bytes(path: Path) -> int:
    stat = os.statvfs(path)
    return stat.f_bavail * stat.f_frsize


def top_up(disk: Path, leave: int, fillers: list[Path]) -> None:
    """Another file of zeros, so that at most ``leave`` bytes stay free."""
    extra = free_bytes(disk) - leave
    if fillers and extra < 4096:
        return
    filler = disk / f".filler{len(fillers)}"
    with open(filler, "wb") as f:
        os.posix_fallocate(f.fileno(), 0, max(extra, 4096))
    fillers.append(filler)


@contextmanager
def filled(disk: Path, leave: int, hold: bool = False) -> Iterator[Path]:
    """The disk filled up to ``leave`` bytes free (files of zeros, removed after; the first,
    the large one, is yielded). Topped up while what an earlier test removed is still being
    given back (pages of a file another process held open), so the room is ``leave`` when
    the command starts; with ``hold``, for as long as the block runs (a room that grows
    under a command would let it succeed)."""
    fillers: list[Path] = []
    stop = threading.Event()

    def keep_filled() -> None:
        while not stop.wait(0.02):
            top_up(disk, leave, fillers)

    keeper = threading.Thread(target=keep_filled, daemon=True)
    try:
        for _ in range(20):
            top_up(disk, leave, fillers)
            time.sleep(0.05)
        if hold:
            keeper.start()
        yield fillers[0]
    finally:
        stop.set()
        if keeper.is_alive():
            keeper.join(timeout=5)
        for filler in fillers:
            filler.unlink(missing_ok=True)


def error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("error:")]


def half_written(root: Path) -> list[Path]:
    """Temporary files and reserves that a write left behind under ``root``."""
    return [p for p in root.rglob(".*") if ".tmp" in p.name or p.name.endswith(".reserve")]


def clear(disk: Path) -> None:
    for path in disk.iterdir():
        shutil.rmtree(path) if path.is_dir() else path.unlink()


def in_process(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    """A ROS-free command run in this process (no interpreter to start): its exit code and
    standard error; an exception out of it fails the test."""
    from binform_sim.cli import main

    capsys.readouterr()
    code = main(list(args))
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> RecordedRun:
    """Paper run A for 0.3 s in one container, recorded, not analysed, in a normal
    directory: what analyze, export and animate read."""
    tmp = tmp_path_factory.mktemp("small_run")
    scenario = shortened("a_leader_only", tmp, 0.3)
    return record_run(scenario, tmp / "run", "--placement", "single", "--no-analysis")


def test_run_on_a_full_disk_names_the_bag_first_and_writes_run_json(
    tmp_path, ros_domain, disk, capsys
):
    scenario = shortened("a_leader_only", tmp_path, duration=3.0)
    out = disk / "run"
    try:
        with filled(disk, 2560 * 1024) as filler, ShmWatch() as shm:
            result = binform(
                "run", str(scenario), "--out", str(out), "--domain-id", str(ros_domain),
                "--quiet", "--timeout", "3", "--compression", "none", "--placement", "single",
                check=False, timeout=120,
            )  # fmt: skip
            assert result.returncode == 1, result.stderr
            assert "Traceback" not in result.stderr + result.stdout
            first = error_lines(result.stderr)[0]
            bag = out / "bag"
            assert first == (
                f"error: cannot write the bag {bag}: {NO_SPACE}; free space, then run "
                f"`binform bag recover {bag}` (it holds the steps recorded before)"
            ), result.stderr
            # run.json whole (from the room kept for it), saying why; nothing half-written
            summary = read_summary(out)
            assert summary.failed and summary.unwritable["error"] == NO_SPACE
            assert not (bag / "metadata.yaml").exists()
            assert half_written(out) == []
            assert processes_of(out) == []
            assert shm.left_behind() == []
            # bag recover on the still full disk: one line, nothing changed
            code, err = in_process(capsys, "bag", "recover", str(bag))
            assert code == 1
            assert error_lines(err) == [err.strip()], err
            assert f"binform bag recover {bag}` again (nothing was changed)" in err
            assert sorted(p.name for p in out.iterdir()) == sorted(
                ["bag", "logs", "params", "run.json", "scenario.yaml", "foxglove_layout.json"]
            )
            filler.unlink()
            assert in_process(capsys, "bag", "recover", str(bag))[0] == 0  # with room again
        assert assert_prefix_of_reference(bag, scenario) > 50
    finally:
        clear(disk)


def test_bag_record_on_a_full_disk_says_one_line_and_stays_recoverable(ros_domain, disk, capsys):
    from std_msgs.msg import String

    out = disk / "recorded"
    publisher = SpinningNode("filler_talker")
    talk = publisher.node.create_publisher(String, "/chatter", 10)
    stop = threading.Event()

    def publish() -> None:  # 64 KiB messages, about 6 MB/s: the disk fills in a second
        msg = String(data="x" * 65536)
        while not stop.wait(0.01):
            talk.publish(msg)

    sender = threading.Thread(target=publish, daemon=True)
    publisher.start()
    sender.start()
    try:
        with filled(disk, 2560 * 1024) as filler:
            result = binform(
                "bag", "record", "-a", "-o", str(out), "--compression", "none",
                "--duration", "20", "--domain-id", str(ros_domain), check=False, timeout=60,
            )  # fmt: skip
            assert result.returncode == 1, result.stderr
            assert "Traceback" not in result.stderr
            assert error_lines(result.stderr) == [
                f"error: cannot write the bag {out}: {NO_SPACE}; free space, then "
                f"run `binform bag recover {out}` (it keeps what was recorded before)"
            ], result.stderr
            filler.unlink()
            assert in_process(capsys, "bag", "recover", str(out))[0] == 0
        assert bag_counts(out)["/chatter"] > 0
    finally:
        stop.set()
        sender.join(timeout=5)
        publisher.close()
        clear(disk)


def test_export_analyze_animate_and_reference_on_a_full_disk(small_run, disk, capsys):
    run = small_run.out
    try:
        with filled(disk, 64 * 1024):  # the first tables fit, the rest does not
            code, err = in_process(capsys, "export", str(run), "--out", str(disk / "export"))
            assert code == 1
            assert err.startswith(f"error: cannot write {disk / 'export'}/")
            assert error_lines(err) == [err.strip()], err
            assert f"{NO_SPACE}; free space, then export again" in err
            assert not (disk / "export").exists()  # no table left that looks like an export
        shutil.copytree(run / "bag", disk / "run" / "bag")
        shutil.copy(run / "scenario.yaml", disk / "run")
        with filled(disk, 16 * 1024):
            done = [
                in_process(capsys, "analyze", str(disk / "run")),
                in_process(
                    capsys, "animate", str(run), "--out", str(disk / "run.gif"), "--frames", "20"
                ),
            ]
        with filled(disk, 4 * 1024):  # less than the trajectory (12-16 KiB: it fit in 16 once)
            done.append(
                in_process(
                    capsys,
                    "reference",
                    str(small_run.scenario_file),
                    "--out",
                    str(disk / "ref"),
                    "--quiet",
                )  # fmt: skip
            )
        for (code, err), then in zip(
            done,
            [
                f"run `binform analyze {disk / 'run'}` again",
                "animate again",
                "run the reference again",
            ],
        ):
            assert code == 1, err
            lines = error_lines(err)
            assert len(lines) == 1 and f"{NO_SPACE}; free space, then {then}" in lines[0], err
        assert not (disk / "run" / "metrics.json").exists()
        assert not (disk / "run.gif").exists()
        assert not (disk / "ref" / "trajectory.npz").exists()
        assert half_written(disk) == []
    finally:
        clear(disk)


def test_sweep_on_a_full_disk_ends_with_one_line_and_the_way_to_resume(small_run, disk, capsys):
    out = disk / "sweep"
    args = ["sweep", str(small_run.scenario_file), "--set", "time.dt=0.01", "--jobs", "1"]
    try:
        with filled(disk, 8 * 1024, hold=True):
            code, err = in_process(capsys, *args, "--out", str(out))
        assert code == 1, err
        lines = error_lines(err)
        assert len(lines) == 1, err
        assert lines[0].startswith(f"error: cannot write {out}/"), err
        again = f"binform sweep {small_run.scenario_file} --set time.dt=0.01 --out {out}"
        assert f"{NO_SPACE}; free space, then run `{again}" in lines[0], err
        assert lines[0].endswith(
            "--resume` (it runs only the points sweep.json does not hold as ok)"
        )
        assert half_written(disk) == []
    finally:
        clear(disk)
