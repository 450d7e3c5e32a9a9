"""``binform scenario generate``: a valid, commented scenario for a large team."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from binform_common import files
from binform_common.exit_codes import EXIT_INVALID, EXIT_OK
from binform_sim.scenario import ScenarioError, parse_scenario
from binform_sim.scenario.generate import GeneratorOptions, generate, to_yaml


def cmd_generate(args: argparse.Namespace) -> int:
    opts = GeneratorOptions(
        agents=args.agents,
        dim=args.dim,
        graph=args.graph,
        seed=args.seed,
        leader_only=not args.all,
        disturbance=args.disturbance,
        dt=args.dt,
        duration=args.duration,
    )
    try:
        doc = generate(opts)
        parse_scenario(doc, "generated scenario")  # what binform validate checks
    except (ValueError, ScenarioError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    text = to_yaml(doc, opts)
    if args.out in (None, "-"):
        sys.stdout.write(text)
    else:
        files.write_text(Path(args.out), text)  # a full disk: the command line's one line
        print(f"wrote {args.out}: {doc['description']}", file=sys.stderr)
    return EXIT_OK
