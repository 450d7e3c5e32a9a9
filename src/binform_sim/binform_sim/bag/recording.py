"""What the recorder (binform_sim.bag.recorder) waits for and when it is done: its lockstep
and realtime recordings, one of them chosen once by the node's ``mode``, so that the
recorder does not branch on the mode.

Lockstep (:class:`LockstepRecording`): every step topic holds every step, in order; a
message that is not its topic's next step is not this run's (never recorded); hosted
publishers' messages are appended to per-topic lists at once and written in batches; the
run is recorded when every topic holds every step, and a stop drains only until then.
Realtime (:class:`RealtimeRecording`): topics come at their own rates and nothing is
paced by the recorder; every message that arrives is written as it comes, and the bag is
closed once /clock has reached the run's end time and nothing more arrived for
DRAIN_IDLE_S (the nodes' last diagnostics come after the last /clock).
"""

from __future__ import annotations

from typing import Protocol

from binform_common import topics


class RecorderNode(Protocol):
    """What a recording uses of its recorder (binform_sim.bag.recorder.RecorderNode)."""

    counts: dict[str, int]  # messages recorded per topic
    steps: int
    dt_ns: int
    total: int
    expected_total: int
    clock_ns: int  # the last /clock recorded
    end_ns: int

    def flush(self) -> None: ...

    def short(self) -> dict[str, int]: ...

    def clock_batched(self) -> int: ...


class LockstepRecording:
    """Every topic, every step, in order."""

    batches = True  # in a container: hosted publishers' messages written in batches

    def __init__(self, recorder: RecorderNode) -> None:
        self.recorder = recorder
        self.tolerance_ns = recorder.dt_ns // 2  # a stamp this far from the next step's

    def finished(self) -> bool:
        """Every topic holds every step."""
        rec = self.recorder
        clock = rec.counts.get(topics.CLOCK)
        if clock is not None and clock + rec.clock_batched() <= rec.steps:
            return False  # the last step's clock is not in yet: no need to write anything
        rec.flush()
        return rec.total >= rec.expected_total

    def drains(self) -> bool:
        """Whether the end drains what is in flight first (and keeps draining): until
        every topic holds every step."""
        return not self.finished()

    def incomplete(self) -> dict[str, int]:
        """The topics that do not yet hold every step, with their counts."""
        return self.recorder.short()

    def awaits(self) -> list[str]:
        return list(self.recorder.short())

    def waiting_for(self) -> str:
        rec = self.recorder
        short = list(rec.short())
        return (
            f"{len(short)} topics to reach step {rec.steps} (e.g. {short[0]} at "
            f"{rec.counts[short[0]]})"
            if short
            else "nothing"
        )


class RealtimeRecording:
    """Whatever arrives, until /clock has reached the end and the nodes fell silent."""

    batches = False
    tolerance_ns = float("inf")  # no message is refused for its stamp

    def __init__(self, recorder: RecorderNode) -> None:
        self.recorder = recorder

    def finished(self) -> bool:
        """/clock reached the end time."""
        return self.recorder.clock_ns >= self.recorder.end_ns

    def drains(self) -> bool:
        """Always: the nodes' last diagnostics come after the last /clock."""
        return True

    def incomplete(self) -> dict[str, int]:
        """Nothing: topics have rates of their own."""
        return {}

    def awaits(self) -> list[str]:
        return [topics.CLOCK]

    def waiting_for(self) -> str:
        rec = self.recorder
        return f"/clock to reach {rec.end_ns * 1e-9:g} s (at {rec.clock_ns * 1e-9:.3f} s)"


RECORDINGS: dict[str, type[LockstepRecording | RealtimeRecording]] = {
    "lockstep": LockstepRecording,
    "realtime": RealtimeRecording,
}
