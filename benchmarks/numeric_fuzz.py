"""Every numeric field of three scenarios through 14 extreme values (issue 33, item 1-2): how
many files ``binform validate`` refuses cleanly (exit 2), accepts, or ends in a traceback;
and of those it accepts, how many short ``binform reference`` runs end 0, 1 (with one line),
2, in a traceback or past a time bound (a hang).

    .venv/bin/python benchmarks/numeric_fuzz.py [--out /tmp/binform_numeric_fuzz]
                                                [--timeout 20] [--steps 10] [--no-reference]

The three scenarios (binform_sim.fuzzing, shared with tests/unit/test_numeric_extremes.py):
the paper's runs A and D (config/paper/) and a cubic plant with per-agent entries, every
sensing field and every realtime field. Every
number in them (a leaf that is an int, a float or an arithmetic string) is replaced, one at a
time, by each value of :data:`VALUES`. A reference run is shortened to ``--steps`` steps
(``--set time.duration=...``) unless the value replaced is a field of ``time:`` itself; a
run past ``--timeout`` is tried once more with six times as long before it counts as a hang
(on a loaded machine a 10-step run with its figures can take 20 s).
Everything runs in this one process (the command line's ``main``), each command under a
SIGALRM of ``--timeout`` seconds. Run it with another checkout's interpreter to measure that
checkout, e.g. ``OTHER/.venv/bin/python benchmarks/numeric_fuzz.py`` from this one.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import re
import shutil
import signal
import sys
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import yaml

from binform_sim.fuzzing import fuzzed_scenarios, numeric_leaves, replaced

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "config" / "paper"
VALUES: list[Any] = [
    1e300,
    -1e300,
    1e-300,
    -1e-300,
    1e308,
    -1e308,
    0,
    -1,
    float("nan"),
    float("inf"),
    float("-inf"),
    10**30,
    10**399,  # 400 digits
    "not a number",
]


class Timeout(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise Timeout


def command(argv: list[str], seconds: float) -> tuple[str, str]:
    """(outcome, stderr) of ``binform ARGV`` in this process: "0", "1", "2", ...,
    "traceback: <type>" or "hang"."""
    from binform_sim.cli import main

    err, out = io.StringIO(), io.StringIO()
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            code = main(argv)
        outcome = str(code)
    except SystemExit as exc:
        outcome = str(exc.code if isinstance(exc.code, int) else 1)
    except Timeout:
        outcome = "hang"
    except Exception as exc:
        outcome = f"traceback: {type(exc).__name__}"
        err.write(traceback.format_exc())
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    return outcome, err.getvalue()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="/tmp/binform_numeric_fuzz")
    parser.add_argument("--timeout", type=float, default=20.0, help="seconds per command")
    parser.add_argument("--steps", type=int, default=10, help="steps of a reference run")
    parser.add_argument("--no-reference", action="store_true")
    parser.add_argument("--only", default="", help="a regex: only the fields it matches")
    parser.add_argument("--outcomes", help="write every file's outcomes to this JSON file")
    args = parser.parse_args()
    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    validate: Counter[str] = Counter()
    reference: Counter[str] = Counter()
    examples: dict[str, str] = {}
    outcomes: dict[str, list[str]] = {}
    started = time.perf_counter()
    files = 0
    for label, base in fuzzed_scenarios(PAPER).items():
        leaves = [
            path
            for path in numeric_leaves(base)
            if re.search(args.only, f"{label}:{'.'.join(map(str, path))}")
        ]
        print(f"{label}: {len(leaves)} numeric fields", file=sys.stderr)
        for path in leaves:
            for n, value in enumerate(VALUES):
                files += 1
                name = f"{label}_{'.'.join(map(str, path))}_{n}"
                file = out / f"{name}.yaml"
                file.write_text(yaml.safe_dump(replaced(base, path, value), sort_keys=False))
                outcome, err = command(["validate", str(file)], args.timeout)
                kind = "accepted" if outcome == "0" else ("exit 2" if outcome == "2" else outcome)
                validate[kind] += 1
                outcomes[name] = [kind]
                if kind not in ("accepted", "exit 2"):
                    examples.setdefault(f"validate {kind}", f"{name}: {err.strip()[-300:]}")
                if kind != "accepted" or args.no_reference:
                    continue
                argv = ["reference", str(file), "--out", str(out / name), "--quiet"]
                if path[0] != "time":
                    dt = float(base["time"]["dt"])
                    argv += ["--set", f"time.duration={args.steps * dt!r}"]
                outcome, err = command(argv, args.timeout)
                if outcome == "hang":  # or only slow on a loaded machine: once more, 6x longer
                    outcome, err = command(argv, 6 * args.timeout)
                lines = [line for line in err.strip().splitlines() if line.strip()]
                if outcome == "1" and not (
                    lines and lines[-1].startswith("error:") and "Traceback" not in err
                ):
                    outcome = "1 (not one line)"
                reference[outcome] += 1
                outcomes[name].append(outcome)
                if outcome not in ("0", "2"):
                    examples.setdefault(f"reference {outcome}", f"{name}: {err.strip()[-300:]}")
                shutil.rmtree(out / name, ignore_errors=True)
    wall = time.perf_counter() - started
    print(f"{files} files in {wall:.0f} s")
    print("validate:", dict(validate))
    print("reference of the accepted:", dict(reference))
    for key, text in examples.items():
        print(f"--- first {key}: {text}")
    if args.outcomes:
        Path(args.outcomes).write_text(json.dumps(outcomes, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
