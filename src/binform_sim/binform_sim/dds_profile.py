"""The Fast DDS XML profile a run's nodes load: reliable-protocol timing for lockstep.

Fast DDS repairs a lost sample only after the writer's next heartbeat, which comes every 3 s
by default. A stream hides that (the next sample reveals the gap), but in lockstep the
sample that was lost is often the last one a node waits for, so each loss stalled the whole
run for up to 3 s. A loss happens when a receiver falls behind and its shared-memory port
or socket buffer overflows, e.g. when a tool process starts on a busy 2-core machine, or
before a reader has finished matching a writer at step 0. A 50 ms heartbeat bounds such a
stall at about 50 ms; a heartbeat is sent only while samples are unacknowledged.

rmw_fastrtps applies the default profiles below to every publisher and subscription and then
sets the ROS QoS (history, reliability, durability) on top; nothing else changes.
"""

from __future__ import annotations

from pathlib import Path

PROFILES_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"  # the name Fast DDS 2.x (Jazzy) reads
HEARTBEAT_PERIOD_NS = 50_000_000


def _duration(ns: int) -> str:
    return f"<sec>{ns // 1_000_000_000}</sec><nanosec>{ns % 1_000_000_000}</nanosec>"


def lockstep_profiles(heartbeat_ns: int = HEARTBEAT_PERIOD_NS) -> str:
    """The XML text: default data writer and data reader profiles."""
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- Written by binform run: reliable-protocol timing for the lockstep loop
     (see binform_sim/dds_profile.py). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="binform_writer" is_default_profile="true">
    <times>
      <initialHeartbeatDelay>{_duration(5_000_000)}</initialHeartbeatDelay>
      <heartbeatPeriod>{_duration(heartbeat_ns)}</heartbeatPeriod>
      <nackResponseDelay>{_duration(0)}</nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="binform_reader" is_default_profile="true">
    <times>
      <heartbeatResponseDelay>{_duration(0)}</heartbeatResponseDelay>
    </times>
  </data_reader>
</profiles>
"""


def write_profiles(path: Path) -> Path:
    path.write_text(lockstep_profiles())
    return path
