"""What both paths from a request body to the domain's batch share: the case's leaves, the
built-in presets, the batch limit and the one builder of the domain batch."""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np
from pydantic import TypeAdapter

from domain.parameters import PRESETS
from domain.prediction import SquealCase
from service.problems import ProblemError
from service.schemas import Case

FloatArray = np.ndarray[Any, np.dtype[np.float64]]
CASE_ADAPTER: TypeAdapter[Case] = TypeAdapter(Case)

#: (object, field, required) of every scalar leaf but the rail's.
LEAVES: tuple[tuple[str, str, bool], ...] = (
    ("wheel", "mass", True),
    ("wheel", "damping", True),
    ("wheel", "stiffness", True),
    ("wheel", "position", True),
    ("wheel", "mode_angle", False),
    ("contact", "stiffness", True),
    ("contact", "normal_load", True),
    ("contact", "angle", True),
    ("creep", "static_friction", True),
    ("creep", "critical_creep", True),
    ("creep", "contact_parameter", True),
    ("creep", "slip_slope", False),
    ("creep", "sliding_slope", False),
    ("operation", "angle_of_attack", True),
    ("operation", "rolling_speed", True),
    ("acoustics", "spl_offset", True),
)
RAIL_FIELDS = ("mass", "damping", "stiffness")


@cache
def preset_cases() -> dict[str, Case]:
    """The built-in parameter sets, validated through the same schema as requests."""
    return {name: CASE_ADAPTER.validate_python(values) for name, values in PRESETS.items()}


def preset(name: str) -> Case:
    try:
        return preset_cases()[name]
    except KeyError:
        known = ", ".join(sorted(preset_cases()))
        raise ProblemError(404, f"Unknown preset {name!r}; known presets: {known}.") from None


def check_count(n: int, limit: int) -> None:
    if n > limit:
        raise ProblemError(413, f"cases: {n} cases exceed the limit of {limit} per request.")
    if n == 0:
        raise ProblemError(
            422,
            "cases: at least one case is required.",
            [{"field": "cases", "message": "empty", "type": "too_short"}],
        )


def squeal_case(columns: dict[str, FloatArray], rail: FloatArray) -> SquealCase:
    """The domain batch from resolved columns named ``object.field`` (``wheel.position`` as
    d_w) and the rail rows (vertical m, c, k, lateral m, c, k); both parse paths end here."""
    contact_angle = columns["contact.angle"]
    mode_angle = columns["wheel.mode_angle"]
    return SquealCase.from_arrays(
        wheel_mass=columns["wheel.mass"],
        wheel_damping=columns["wheel.damping"],
        wheel_stiffness=columns["wheel.stiffness"],
        sliding_direction=columns["wheel.position"],
        mode_angle=np.where(np.isnan(mode_angle), contact_angle, mode_angle),
        rail_vertical_mass=rail[:, 0],
        rail_vertical_damping=rail[:, 1],
        rail_vertical_stiffness=rail[:, 2],
        rail_lateral_mass=rail[:, 3],
        rail_lateral_damping=rail[:, 4],
        rail_lateral_stiffness=rail[:, 5],
        contact_stiffness=columns["contact.stiffness"],
        normal_load=columns["contact.normal_load"],
        contact_angle=contact_angle,
        static_friction=columns["creep.static_friction"],
        critical_creep=columns["creep.critical_creep"],
        contact_parameter=columns["creep.contact_parameter"],
        slip_slope=columns["creep.slip_slope"],
        sliding_slope=columns["creep.sliding_slope"],
        angle_of_attack=columns["operation.angle_of_attack"],
        rolling_speed=columns["operation.rolling_speed"],
        spl_offset=columns["acoustics.spl_offset"],
    )
