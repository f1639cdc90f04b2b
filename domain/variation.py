"""A case whose inputs vary: its fields over rows of input values, for a risk analysis's
samples (:mod:`domain.risk`) and a sweep's grid points (:mod:`domain.sweep`) alike.

An input is a field of :class:`domain.batch.CaseBatch`, or one of :data:`CURVING_INPUTS`, the
curve geometry from which the angle of attack is estimated (:mod:`domain.curving`); its
values replace the case's own, or multiply it (``relative``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from domain.arrays import Array
from domain.curving import kinematic_angle_of_attack

#: Inputs that are no field of a batch but the curve geometry the angle of attack is
#: estimated from (domain.curving).
CURVING_INPUTS = ("curve_radius", "wheelbase")


class Varied(Protocol):
    """One varied input: a field of :class:`domain.batch.CaseBatch` or one of
    :data:`CURVING_INPUTS`, and whether its values are factors of the case's own."""

    @property
    def field(self) -> str: ...

    @property
    def relative(self) -> bool: ...


@dataclass(frozen=True)
class VariedInput:
    """A :class:`Varied` input and nothing more (a sweep's axis)."""

    field: str
    relative: bool = False


@dataclass(frozen=True)
class VariedCase:
    """A case whose ``inputs`` vary.

    ``base`` holds every field of the case as an array over its wheel modes (one entry for
    a wheel of one mode; NaN where a defaulted field is absent, so that an absent mode angle
    follows a varied contact angle); ``curving`` is its (curve radius [m], wheelbase [m])
    where its angle of attack is estimated from them.

    Examples
    --------
    >>> from domain.batch import CaseBatch
    >>> from domain.parameters import MEEHAN2020
    >>> base = {k: np.atleast_1d(v) for k, v in vars(CaseBatch.from_case(MEEHAN2020)).items()
    ...         if not k.startswith("_")}
    >>> case = VariedCase(base, [VariedInput("contact_angle")])
    >>> case.fields(np.array([[0.0], [0.16]]))["contact_angle"]
    array([0.  , 0.16])
    """

    base: Mapping[str, Array]
    inputs: Sequence[Varied]
    curving: tuple[float, float] | None = None

    @property
    def modes(self) -> int:
        """Wheel modes of the case (rows of each field of ``base``)."""
        return int(next(iter(self.base.values())).shape[0])

    def fields(self, x: Array) -> dict[str, Array]:
        """The case's fields for each row of input values ``x`` (rows × inputs), flat over
        rows × modes, the modes of each row consecutive (the compiled loops'
        one-dimensional signature)."""
        values: dict[str, Any] = {name: np.asarray(v)[None, :] for name, v in self.base.items()}
        radius: Any = None if self.curving is None else self.curving[0]
        wheelbase: Any = None if self.curving is None else self.curving[1]
        for k, given in enumerate(self.inputs):
            column = x[:, k][:, None]
            if given.field == "curve_radius":
                radius = radius * column if given.relative else column
            elif given.field == "wheelbase":
                wheelbase = wheelbase * column if given.relative else column
            else:
                own = values[given.field]
                values[given.field] = own * column if given.relative else column
        if any(i.field in CURVING_INPUTS for i in self.inputs):
            values["angle_of_attack"] = kinematic_angle_of_attack(wheelbase, radius)
        shape = (x.shape[0], self.modes)
        return {k: np.broadcast_to(v, shape).ravel() for k, v in values.items()}
