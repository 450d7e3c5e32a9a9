"""Benchmark: MCAP chunk compression of the bags, measured in one invocation.

For each paper run and each compression (none, zstd, lz4; the order rotated every
repetition), `binform run` records the run; printed per case: bag bytes per step, the
recorder's CPU per step (run.json cpu_s), the run's steps/s, and the time to read the bag
back into a trajectory (what `binform analyze` does first). `--chunk-study` also recompresses
one uncompressed bag's records in blocks of several sizes (the chunk size's effect on ratio
and CPU). Medians over `--repeat` runs; JSON with `--json FILE`.

    .venv/bin/python benchmarks/compression.py [--duration 10] [--repeat 2] [--runs a b c d]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import yaml

from binform_sim.testing import binform_run

ROOT = Path(__file__).resolve().parent.parent

PAPER = {
    "a": "a_leader_only",
    "b": "b_case1_constant_disturbance",
    "c": "c_case2_harmonic_tree",
    "d": "d_sec5_observer",
}
KINDS = ("none", "zstd", "lz4")


def shortened(name: str, duration: float, tmp: Path) -> Path:
    doc = yaml.safe_load((ROOT / "config" / "paper" / f"{name}.yaml").read_text())
    doc["time"]["duration"] = duration
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def one_run(scenario: Path, out: Path, kind: str) -> dict[str, float]:
    from binform_sim.bag.reader import read_trajectory

    info = binform_run(scenario, out, "--compression", kind)
    steps = info.steps + 1
    (mcap,) = (out / "bag").glob("*.mcap")
    started = time.perf_counter()
    read_trajectory(out / "bag")
    read_s = time.perf_counter() - started
    return {
        "bytes_per_step": mcap.stat().st_size / steps,
        "bag_bytes": mcap.stat().st_size,
        "recorder_cpu_ms_per_step": 1e3 * info.cpu_s["recorder"] / steps,
        "steps_per_s": info.steps_per_s,
        "read_s": read_s,
    }


def chunk_study(bag: Path) -> list[dict[str, float]]:
    """Recompress the records of an uncompressed bag in blocks of several sizes."""
    from backports import zstd

    from binform_sim.bag import mcap_index

    (path,) = bag.glob("*.mcap")
    mm = mcap_index.memmap(path)
    summary = mcap_index.read_summary(mm)
    records = b"".join(
        bytes(mm[c.offset + 9 + 40 : c.offset + 9 + 40 + c.uncompressed_size])
        for c in summary.chunks
    )  # the chunk header before the records: 40 B
    rows = []
    for size in (2**18, 2**20, 2**22):
        for level in (1, 3):
            started = time.process_time()
            stored = sum(
                len(zstd.compress(records[i : i + size], level=level))
                for i in range(0, len(records), size)
            )
            rows.append(
                {
                    "chunk_bytes": size,
                    "zstd_level": level,
                    "ratio": len(records) / stored,
                    "cpu_ms_per_mib": 1e3
                    * (time.process_time() - started)
                    / (len(records) / 2**20),
                }
            )
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--runs", nargs="+", default=list(PAPER), choices=list(PAPER))
    parser.add_argument("--chunk-study", action="store_true")
    parser.add_argument("--json", default=None, help="write the figures here")
    args = parser.parse_args()
    results: dict[str, dict[str, dict[str, float]]] = {}
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        for key in args.runs:
            scenario = shortened(PAPER[key], args.duration, tmp)
            samples: dict[str, list[dict[str, float]]] = {k: [] for k in KINDS}
            for rep in range(args.repeat):
                order = KINDS[rep % 3 :] + KINDS[: rep % 3]
                for kind in order:
                    samples[kind].append(one_run(scenario, tmp / f"{key}_{kind}", kind))
            results[key] = {
                kind: {field: statistics.median(s[field] for s in runs) for field in runs[0]}
                for kind, runs in samples.items()
            }
            for kind, m in results[key].items():
                print(
                    f"run {key.upper()} {kind:>4}: {m['bytes_per_step']:8.0f} B/step "
                    f"({results[key]['none']['bag_bytes'] / m['bag_bytes']:5.1f}x), recorder "
                    f"{m['recorder_cpu_ms_per_step']:.3f} ms CPU/step, "
                    f"{m['steps_per_s']:5.0f} steps/s, read {m['read_s']:.2f} s",
                    flush=True,
                )
        if args.chunk_study:
            study = chunk_study(tmp / f"{args.runs[0]}_none" / "bag")
            for row in study:
                print(
                    f"chunk {row['chunk_bytes'] // 1024:5d} KiB zstd -{row['zstd_level']}: "
                    f"{row['ratio']:5.1f}x, {row['cpu_ms_per_mib']:.2f} ms CPU per MiB"
                )
            results["chunk_study"] = study  # type: ignore[assignment]
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
