"""``binform animate``: an animation of a run directory (its bag, or a reference trajectory)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.files import cannot_write
from binform_sim.analysis.animation import AnimationError, default_name, write_animation
from binform_sim.analysis.runs import AnalysisError, load_run


def cmd_animate(args: argparse.Namespace) -> int:
    run_dir = Path(args.dir)
    out = Path(args.out) if args.out else run_dir / default_name()
    started = time.perf_counter()
    try:
        if out.suffix.lower() not in (".mp4", ".gif"):  # before reading a bag for nothing
            raise AnimationError(f"--out {out}: give a .mp4 or .gif file")
        loaded = load_run(run_dir)
        path = write_animation(
            loaded.trajectory, loaded.scenario, out, frames=args.frames, fps=args.fps
        )
    except (AnalysisError, AnimationError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:  # a full disk: the animation is whole or not written
        print(cannot_write(exc, out, "animate again"), file=sys.stderr)
        return EXIT_FAILED
    frames = min(args.frames, loaded.trajectory.t.size)
    print(
        f"wrote {path}: {frames} frames at {args.fps} fps ({time.perf_counter() - started:.1f} s)"
    )
    return EXIT_OK
