"""Each fault of "What happens when" (docs/reference/faults.md), once per placement (and in
realtime mode), with its measured time to exit and what was left behind: the exit code,
seconds from the fault to the launcher's exit (or, for a pause, to the run's end), complete
steps in the bag, processes and Fast DDS files left, and the first line the launcher
printed.

    .venv/bin/python benchmarks/faults.py [--placements per-node single 2] [--no-realtime]
                                          [--out /tmp/binform_faults]

A paper run A of 30 s is started per fault (4 s for the pause, which the run survives: its
time is from the pause to the run's end), with --timeout 3; the fault is injected once 1500
steps are done (realtime: config/realtime/a_leader_only.yaml, at t = 2 s). A node's fault
goes to the process that hosts it: in a container, the whole container (``auto`` places
more than 10 agents in one container, as ``single``).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from binform_sim.testing import cli, pid_of, steps_done

ROOT = Path(__file__).resolve().parent.parent
RUN_A = ROOT / "config" / "paper" / "a_leader_only.yaml"
RUN_RT = ROOT / "config" / "realtime" / "a_leader_only.yaml"


def scenario(tmp: Path, duration: float) -> Path:
    doc = yaml.safe_load(RUN_A.read_text())
    doc["time"]["duration"] = duration
    path = tmp / f"a_{duration:g}s.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def leftovers(out: Path) -> int:
    """Live processes whose command line names ``out``."""
    count = 0
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            count += str(out).encode() in Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
    return count


def shm() -> set[str]:
    return {f for f in os.listdir("/dev/shm") if "fastrtps" in f or "fastdds" in f}


def steps_in_bag(out: Path) -> str:
    """Complete steps of the bag, or why it cannot be read."""
    from rosbags.rosbag2 import Reader

    if not (out / "bag" / "metadata.yaml").is_file():
        return "not closed"
    with Reader(out / "bag") as reader:
        counts = [c.msgcount for c in reader.connections if c.topic != "/binform/scenario"]
    return str(min(counts))


def wait_steps(out: Path, steps: int, run: subprocess.Popen) -> None:
    """Until the plant sim's progress lines (in the log of the process hosting it) reach
    ``steps``."""
    while run.poll() is None:
        done = steps_done(out)
        if done is not None and done >= steps:
            return
        time.sleep(0.05)
    raise RuntimeError("the run ended before the fault")


def one(name: str, tmp: Path, fault: str, options: list[str], realtime: bool) -> str:
    out = tmp / name
    shutil.rmtree(out, ignore_errors=True)  # an earlier invocation's (its logs would be read)
    before = shm()
    paused = fault.startswith("SIGSTOP")
    if realtime:
        doc = yaml.safe_load(RUN_RT.read_text())
        doc["time"]["duration"] = 6.0 if paused else 30.0
        source = tmp / f"rt_{doc['time']['duration']:g}s.yaml"
        source.write_text(yaml.safe_dump(doc, sort_keys=False))
        options = [*options, "--mode", "realtime"]
    else:
        source = scenario(tmp, 4.0 if paused else 30.0)  # a pause: the run goes on
    command = cli("run", str(source), "--out", str(out), "--quiet", "--timeout", "3", *options)
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_steps(out, 1000 if realtime else 1500, run)
    node = fault.split()[-1]
    started = time.monotonic()
    if paused:
        pid = pid_of(out, node)
        os.kill(pid, signal.SIGSTOP)
        time.sleep(3.0)
        os.kill(pid, signal.SIGCONT)
    elif node == "launcher":
        os.kill(run.pid, getattr(signal, fault.split()[0]))
    else:
        os.kill(pid_of(out, node), signal.SIGKILL)
    _, stderr = run.communicate(timeout=300)
    seconds = time.monotonic() - started
    deadline = time.monotonic() + 20
    while leftovers(out) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = leftovers(out)
    files = len(shm() - before)
    first = next((line for line in stderr.splitlines() if line.startswith(("error", "note"))), "")
    mode = "realtime" if realtime else "lockstep"
    placement = options[options.index("--placement") + 1] if "--placement" in options else "auto"
    return (
        f"| {placement} | {mode} | {fault} | {run.returncode} | {seconds:.1f} | "
        f"{steps_in_bag(out)} | {left} | {files} | {first[:100]} |"
    )


FAULTS = ["SIGINT launcher", "SIGTERM launcher", "SIGKILL agent_3", "SIGKILL plant_sim",
          "SIGKILL recorder", "SIGSTOP 3 s agent_3"]  # fmt: skip
PER_NODE_ONLY = ["SIGKILL coarse_sensor", "SIGKILL launcher"]
REALTIME_FAULTS = ["SIGINT launcher", "SIGKILL plant_sim", "SIGSTOP 3 s agent_3"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="a directory for the runs (default: temp)")
    parser.add_argument("--placements", nargs="+", default=["per-node", "single", "2"])
    parser.add_argument("--no-realtime", action="store_true", help="skip the realtime cases")
    args = parser.parse_args()
    tmp = Path(args.out or tempfile.mkdtemp(prefix="binform_faults_"))
    tmp.mkdir(parents=True, exist_ok=True)
    print(
        "| placement | mode | fault | exit | s to exit | steps in bag | processes left "
        "| shm files left | first line |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    cases = [
        (placement, fault, False)
        for placement in args.placements
        for fault in FAULTS + (PER_NODE_ONLY if placement == "per-node" else [])
    ]
    if not args.no_realtime:
        cases += [("single+r", fault, True) for fault in REALTIME_FAULTS]
    for k, (placement, fault, realtime) in enumerate(cases):
        print(one(f"fault_{k}", tmp, fault, ["--placement", placement], realtime), flush=True)
    if args.out is None:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
