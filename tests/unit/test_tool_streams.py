"""A graph tool's standard output holds its answer only: what native code writes on file
descriptor 1 (Fast DDS's log) goes to standard error (binform_sim.tools.streams)."""

from __future__ import annotations

import io
import subprocess
import sys

import pytest

from binform_sim.tools.streams import native_output_to_stderr

TOOL = """
import os
from binform_sim.tools.streams import native_output_to_stderr
print("before", flush=True)
native_output_to_stderr()
os.write(1, b"[RTPS_TRANSPORT_SHM Error] Failed init_port\\n")  # as Fast DDS writes its log
print("answer: 1")
native_output_to_stderr()  # a second session in the same process
print("answer: 2")
"""


@pytest.mark.parametrize("unbuffered", [False, True])
def test_native_output_goes_to_stderr_and_the_answer_to_stdout(unbuffered: bool) -> None:
    flags = ["-u"] if unbuffered else []
    done = subprocess.run(
        [sys.executable, *flags, "-c", TOOL], capture_output=True, text=True, check=True
    )
    assert done.stdout == "before\nanswer: 1\nanswer: 2\n"
    assert done.stderr == "[RTPS_TRANSPORT_SHM Error] Failed init_port\n"


def test_a_stdout_that_is_not_descriptor_1_is_left_alone(monkeypatch) -> None:
    captured = io.StringIO()  # as a notebook's or a test's capture
    monkeypatch.setattr(sys, "stdout", captured)
    native_output_to_stderr()
    assert sys.stdout is captured
