"""Fast DDS profiles that a binform process loads (ROS-free: text and environment only).

Fast DDS 2.x reads the profiles file named by ``FASTRTPS_DEFAULT_PROFILES_FILE`` once, when
the process's first participant is made (with its first node). A process whose nodes
exchange messages in-process (binform_common.ros.transport) needs a participant that does
not match its own endpoints, which only a profile can ask for.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager

PROFILES_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"  # the name Fast DDS 2.x (Jazzy) reads
IGNORE_LOCAL = "fastdds.ignore_local_endpoints"
_NS = "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"


def ignoring_local_endpoints(profiles_xml: str | None) -> str:
    """A Fast DDS profiles document whose default participant profile ignores its own
    endpoints: ``profiles_xml`` (the run's profiles, or none) with the property added."""
    ET.register_namespace("", _NS)
    root = ET.fromstring(profiles_xml) if profiles_xml else ET.Element(f"{{{_NS}}}profiles")
    participants = root.iter(f"{{{_NS}}}participant")
    default = next((p for p in participants if p.get("is_default_profile") == "true"), None)
    if default is None:
        default = ET.SubElement(
            root,
            f"{{{_NS}}}participant",
            profile_name="binform_in_process",
            is_default_profile="true",
        )
    parent = default
    for tag in ("rtps", "propertiesPolicy", "properties"):
        child = parent.find(f"{{{_NS}}}{tag}")
        parent = ET.SubElement(parent, f"{{{_NS}}}{tag}") if child is None else child
    prop = ET.SubElement(parent, f"{{{_NS}}}property")
    ET.SubElement(prop, f"{{{_NS}}}name").text = IGNORE_LOCAL
    ET.SubElement(prop, f"{{{_NS}}}value").text = "true"
    return ET.tostring(root, encoding="unicode", xml_declaration=True)


@contextmanager
def participant_ignoring_local_endpoints() -> Iterator[None]:
    """Within: a participant created by this process ignores its own endpoints (the
    profiles file named by the environment, if any, with the property added; removed on
    exit, once the participant has read it)."""
    original = os.environ.get(PROFILES_ENV)
    text = None
    if original:
        with open(original, encoding="utf-8") as file:
            text = file.read()
    handle, path = tempfile.mkstemp(prefix="binform_in_process_", suffix=".xml")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as file:
            file.write(ignoring_local_endpoints(text))
        os.environ[PROFILES_ENV] = path
        yield
    finally:
        os.unlink(path)
        if original is None:
            os.environ.pop(PROFILES_ENV, None)
        else:
            os.environ[PROFILES_ENV] = original
