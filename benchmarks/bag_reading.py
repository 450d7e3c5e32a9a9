"""Benchmark: reading a bag from its MCAP indexes against rosbags' message-by-message reader.

Writes (with rosbags' writer, as the recorder does) a synthetic bag of a paper scenario at
dt = 1e-4: every recorded topic of the scenario once a step, with the real serialized layouts
and sizes (binform_common.wire), so the bag is a readable binform run. Then times, in the same
invocation, read_raw from the indexes (the fast path), read_raw with rosbags (the baseline)
and read_trajectory on each, checks the two give identical arrays, and prints the speedup.

    .venv/bin/python benchmarks/bag_reading.py [--steps 100000] [--scenario d_sec5_observer]
                                               [--keep DIR]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from binform_common import topics, wire
from binform_sim.bag import reader as bag_reader
from binform_sim.run.plan import bag_topics
from binform_sim.scenario import parse_scenario

ROOT = Path(__file__).resolve().parent.parent


def write_bag(bag: Path, scenario_doc: dict, steps: int) -> int:
    """A bag of ``steps`` + 1 steps of every recorded topic; returns the message count."""
    s = parse_scenario(scenario_doc, "benchmark")
    dt_ns = round(s.dt * 1e9)
    clock = wire.ClockCodec()
    vector, six = wire.vector3_stamped(topics.WORLD_FRAME), wire.twist_stamped(topics.WORLD_FRAME)
    odom = {i: wire.OdometryCodec(topics.WORLD_FRAME, f"agent_{i}") for i in range(1, s.n + 1)}
    states = {}
    for i in range(1, s.n + 1):
        layout = s.agent_config(i).state_layout()
        if layout:
            labels, sizes = zip(*layout)
            states[i] = (wire.Float64ArrayCodec([*labels, "stamp"], [*sizes, 1]), sum(sizes) + 1)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    rng = np.random.default_rng(0)
    count = 0
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {
            t: writer.add_connection(t, msgtype, typestore=typestore)
            for t, msgtype in bag_topics(s)
        }
        writer.write(conns[topics.SCENARIO], 0, wire.string_message(yaml.safe_dump(scenario_doc)))
        count += 1
        encoders = [(conns[topics.CLOCK], lambda sec, ns, v: clock.encode(sec, ns))]
        for i in range(1, s.n + 1):
            encoders += [
                (
                    conns[topics.odom(i)],
                    lambda sec, ns, v, c=odom[i]: c.encode(sec, ns, v[:3], v[3:6]),
                ),
                (conns[topics.velocity_error(i)], lambda sec, ns, v: vector.encode(sec, ns, v[:3])),
                (conns[topics.cmd_vel(i)], lambda sec, ns, v: six.encode(sec, ns, v[:6])),
                (conns[topics.force(i)], lambda sec, ns, v: six.encode(sec, ns, v[:6])),
            ]
            if i in states:
                codec, size = states[i]
                encoders.append(
                    (
                        conns[topics.controller_state(i)],
                        lambda sec, ns, v, c=codec, n=size: c.encode(
                            [*v[: n - 1], sec + ns * 1e-9]
                        ),
                    )
                )
        for k in range(1, s.m + 1):
            encoders.append(
                (
                    conns[topics.edge_sign(k)],
                    lambda sec, ns, v: vector.encode(sec, ns, np.sign(v[:3])),
                )
            )
        width = max(8, max((size for _, size in states.values()), default=0))
        for step in range(steps + 1):
            stamp = step * dt_ns
            sec, ns = divmod(stamp, 1_000_000_000)
            values = rng.standard_normal((len(encoders), width)).tolist()
            for (conn, encode), v in zip(encoders, values):
                writer.write(conn, stamp, encode(sec, ns, v))
            count += len(encoders)
    return count


def timed(fn, repeat: int = 1):
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--scenario", default="d_sec5_observer")
    parser.add_argument("--keep", type=Path, help="write the bag here and keep it")
    args = parser.parse_args(argv)

    doc = yaml.safe_load((ROOT / "config" / "paper" / f"{args.scenario}.yaml").read_text())
    doc["time"] = {"dt": 1e-4, "duration": args.steps * 1e-4}
    tmp = None if args.keep else Path(tempfile.mkdtemp(prefix="binform_bag_bench_"))
    bag = (args.keep or tmp) / "bag"
    try:
        if bag.exists():
            shutil.rmtree(bag)
        bag.parent.mkdir(parents=True, exist_ok=True)
        write_s, messages = timed(lambda: write_bag(bag, doc, args.steps))
        size = sum(f.stat().st_size for f in bag.iterdir())
        print(
            f"bag: {args.scenario}, {args.steps + 1} steps, {messages} messages, "
            f"{size / 2**20:.0f} MiB (written in {write_s:.1f} s)"
        )

        fast_s, fast = timed(lambda: bag_reader.read_raw_indexed(bag), repeat=3)
        slow_s, slow = timed(lambda: bag_reader.read_raw_rosbags(bag))
        assert list(fast) == list(slow)
        assert all(np.array_equal(fast[t], slow[t]) for t in slow), "payloads differ"
        del slow
        print(
            f"read_raw  indexed (fast): {fast_s:8.3f} s  "
            f"({messages / fast_s / 1e6:.1f} M messages/s)"
        )
        print(
            f"read_raw  rosbags (base): {slow_s:8.3f} s  "
            f"({messages / slow_s / 1e6:.2f} M messages/s)"
        )
        print(f"speedup read_raw: {slow_s / fast_s:.0f}x")

        decode_s, (_, traj) = timed(lambda: bag_reader.trajectory_from_raw(fast, bag))
        print(f"trajectory_from_raw (decode + recomputed signals): {decode_s:.3f} s")
        total_fast = fast_s + decode_s
        total_slow = slow_s + decode_s
        print(
            f"read_trajectory: fast {total_fast:.2f} s, baseline {total_slow:.2f} s "
            f"(speedup {total_slow / total_fast:.1f}x)"
        )
        rosbags_raw = bag_reader.read_raw_rosbags(bag)
        _, traj_slow = bag_reader.trajectory_from_raw(rosbags_raw, bag)
        same = all(
            np.array_equal(getattr(traj, f), getattr(traj_slow, f), equal_nan=True)
            for f in vars(traj)
        )
        print(f"trajectories identical: {same}")
        return 0 if same else 1
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
