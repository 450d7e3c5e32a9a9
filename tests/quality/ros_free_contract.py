"""The import contract of the ROS-free core, on the one list of its modules: mypy.ini's
strict section (strict to the calls it makes: the ROS side's hot path is strict too, but
calls into rclpy's partly untyped API). lint-imports loads it (.importlinter:
contract_types); the modules mypy checks strictly, untyped calls included, are exactly those
that may import no ROS package."""

from __future__ import annotations

import configparser
from pathlib import Path
from typing import Any

from importlinter.contracts.forbidden import ForbiddenContract

MYPY_INI = Path(__file__).resolve().parents[2] / "mypy.ini"


def ros_free_modules(mypy_ini: Path = MYPY_INI) -> list[str]:
    """The module patterns of mypy.ini's strict section (the one with disallow_untyped_defs
    and disallow_untyped_calls)."""
    config = configparser.ConfigParser()
    config.read(mypy_ini)
    strict = [
        name.removeprefix("mypy-")
        for name in config.sections()
        if name.startswith("mypy-")
        and config.getboolean(name, "disallow_untyped_defs", fallback=False)
        and config.getboolean(name, "disallow_untyped_calls", fallback=False)
    ]
    if len(strict) != 1:
        raise ValueError(
            f"{mypy_ini} must have one section with disallow_untyped_defs = True and "
            f"disallow_untyped_calls = True"
        )
    return [pattern.strip() for pattern in strict[0].split(",")]


class RosFreeContract(ForbiddenContract):
    """A forbidden contract whose source modules are :func:`ros_free_modules`."""

    type_name = "ros_free"

    def __init__(
        self, name: str, session_options: dict[str, Any], contract_options: dict[str, Any]
    ) -> None:
        options = {**contract_options, "source_modules": ros_free_modules()}
        super().__init__(name, session_options, options)
