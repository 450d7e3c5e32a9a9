"""The Fast DDS XML profile a run's nodes load: reliable-protocol timing for lockstep.

Fast DDS repairs a lost sample only after the writer's next heartbeat, every 3 s by default.
A stream hides that (the next sample reveals the gap), but in lockstep the lost sample is
often the last one a node waits for, and nothing follows it until the heartbeat. Samples get
lost when a receiver falls behind on a busy machine (its shared-memory port or socket buffer
overflows); the recorder, which may lag by up to 200 steps, is the usual victim. Measured on
the 2-core machine, 20 s of paper run A while `binform topic hz` started six times: the run
stood still for 1.2-7.8 s at a time with Fast DDS's defaults; with this profile the longest
gap between two /clock messages was 0.34 s.

Discovery: a participant that misses another's initial announcements (sent before its own
ports were open) learns of it only at the next periodic announcement, every 3 s by default;
in 4 of 5 recorded runs some node matched its peers only after 3.4 s. Announcing every 0.5 s
brought the slowest node's matching to 0.6-1.1 s (7 runs). The lease duration (20 s) stays.

rmw_fastrtps applies these default profiles to its participant and to every publisher and
subscription, and then sets the ROS QoS (history, reliability, durability) and discovery
range on top; nothing else changes.
"""

from __future__ import annotations

from pathlib import Path

from binform_common.fastdds import PROFILES_ENV

__all__ = ["PROFILES_ENV", "lockstep_profiles", "write_profiles"]
HEARTBEAT_PERIOD_NS = 50_000_000
ANNOUNCEMENT_PERIOD_NS = 500_000_000


def _duration(ns: int) -> str:
    return f"<sec>{ns // 1_000_000_000}</sec><nanosec>{ns % 1_000_000_000}</nanosec>"


def lockstep_profiles(
    heartbeat_ns: int = HEARTBEAT_PERIOD_NS, announcement_ns: int = ANNOUNCEMENT_PERIOD_NS
) -> str:
    """The XML text: default participant, data writer and data reader profiles."""
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- Written by binform run: reliable-protocol timing for the lockstep loop
     (see binform_sim/dds_profile.py). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="binform_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>{_duration(announcement_ns)}</leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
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
