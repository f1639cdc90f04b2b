"""A batch of squeal cases: the parameters of (1)–(9) as arrays of one shape.

Every function of the model takes a :class:`CaseBatch`, so that one call evaluates a whole
batch. The batch also knows where each of its fields sits in a *case*, the nested layout
(``wheel``, ``rail``, ``contact``, ``creep``, ``operation``, ``acoustics``) in which the
published parameter sets of :mod:`domain.parameters` are written and in which the service's
case bodies arrive.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, Table 1; docs/MODEL.md §1.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from domain import columns, creep
from domain.arrays import Array
from domain.compiled import kernel
from domain.rail import rail_at_contact_angle


class WheelPosition(IntEnum):
    """Wheel position in the curve; the value is the sliding direction d_w [-]."""

    LEADING_OUTER = -1  #: d_w = −1: the wheel whose squeal mode coupling can amplify
    LEADING_INNER = 1  #: d_w = +1

    @property
    def label(self) -> str:
        """The position's name in a case (``leading_outer``)."""
        return self.name.lower()


def sliding_direction(positions: ArrayLike) -> Array:
    """d_w of each wheel position label (``leading_outer`` → −1, ``leading_inner`` → +1).

    Examples
    --------
    >>> sliding_direction(["leading_outer", "leading_inner"])
    array([-1.,  1.])
    """
    if isinstance(positions, list):  # the service's columns: no object array needed
        return np.array([_SLIDING_DIRECTION[x] for x in positions], dtype=float)
    labels = np.asarray(positions, dtype=object)
    result: Array = np.array(
        [_SLIDING_DIRECTION[str(x)] for x in labels.ravel()], dtype=float
    ).reshape(labels.shape)
    return result


_SLIDING_DIRECTION = {p.label: float(p) for p in WheelPosition}


#: Where each field of :class:`CaseBatch` sits in a case (dotted path). ``wheel.position`` is
#: a :class:`WheelPosition` label, turned into d_w.
CASE_LAYOUT: dict[str, str] = {
    "wheel_mass": "wheel.mass",
    "wheel_damping": "wheel.damping",
    "wheel_stiffness": "wheel.stiffness",
    "sliding_direction": "wheel.position",
    "mode_angle": "wheel.mode_angle",
    "rail_vertical_mass": "rail.vertical.mass",
    "rail_vertical_damping": "rail.vertical.damping",
    "rail_vertical_stiffness": "rail.vertical.stiffness",
    "rail_lateral_mass": "rail.lateral.mass",
    "rail_lateral_damping": "rail.lateral.damping",
    "rail_lateral_stiffness": "rail.lateral.stiffness",
    "contact_stiffness": "contact.stiffness",
    "normal_load": "contact.normal_load",
    "contact_angle": "contact.angle",
    "static_friction": "creep.static_friction",
    "critical_creep": "creep.critical_creep",
    "contact_parameter": "creep.contact_parameter",
    "slip_slope": "creep.slip_slope",
    "sliding_slope": "creep.sliding_slope",
    "angle_of_attack": "operation.angle_of_attack",
    "rolling_speed": "operation.rolling_speed",
    "spl_offset": "acoustics.spl_offset",
}

#: Fields the model can do without (NaN or absent): q defaults to θ_c (an axial wheel mode),
#: and the bilinear slopes are tuned to the de Beer curve by (35).
DEFAULTED_FIELDS = frozenset({"mode_angle", "slip_slope", "sliding_slope"})


@dataclass(frozen=True)
class CaseBatch:
    """A batch of squeal cases as arrays of one shape (scalars broadcast).

    Attributes
    ----------
    wheel_mass, wheel_damping, wheel_stiffness : numpy.ndarray
        Wheel modal mass [kg], damping [N·s/m], stiffness [N/m].
    sliding_direction : numpy.ndarray
        d_w: +1 leading inner wheel, −1 leading outer wheel [-].
    mode_angle : numpy.ndarray
        q, wheel mode direction to the contact plane [rad]; θ_c for an axial mode.
    rail_vertical_mass, rail_vertical_damping, rail_vertical_stiffness : numpy.ndarray
        Rail vertical modal parameters [kg], [N·s/m], [N/m].
    rail_lateral_mass, rail_lateral_damping, rail_lateral_stiffness : numpy.ndarray
        Rail lateral modal parameters; equal to the vertical ones for a rail given directly in
        the contact direction.
    contact_stiffness, normal_load, contact_angle : numpy.ndarray
        k_H [N/m], N [N], θ_c [rad].
    static_friction, critical_creep, contact_parameter : numpy.ndarray
        μ_s [-], ξ_c [-], k_z3 [N].
    slip_slope, sliding_slope : numpy.ndarray
        k_z1, k_z2 [-]; NaN entries are tuned to the de Beer curve by (35).
    angle_of_attack, rolling_speed : numpy.ndarray
        θ_A [rad], V_0 [m/s].
    spl_offset : numpy.ndarray
        SPL_const [dB].

    Examples
    --------
    >>> from domain.parameters import MEEHAN2020
    >>> batch = CaseBatch.from_case(MEEHAN2020, contact_angle=[0.0, 0.16])
    >>> batch.shape
    (2,)
    >>> batch.rail_mass.round(1)  # (A.1) at 0 and 0.16 rad
    array([57.6, 56.5])
    """

    wheel_mass: Array
    wheel_damping: Array
    wheel_stiffness: Array
    sliding_direction: Array
    mode_angle: Array
    rail_vertical_mass: Array
    rail_vertical_damping: Array
    rail_vertical_stiffness: Array
    rail_lateral_mass: Array
    rail_lateral_damping: Array
    rail_lateral_stiffness: Array
    contact_stiffness: Array
    normal_load: Array
    contact_angle: Array
    static_friction: Array
    critical_creep: Array
    contact_parameter: Array
    slip_slope: Array
    sliding_slope: Array
    angle_of_attack: Array
    rolling_speed: Array
    spl_offset: Array

    @classmethod
    def from_arrays(cls, **values: ArrayLike) -> CaseBatch:
        """Broadcast the given arrays to one shape (scalars alone: a batch of one).

        Absent or NaN slopes stay NaN (tuned by (35) where used); an absent or NaN mode angle
        is the contact angle (an axial wheel mode).
        """
        values.setdefault("slip_slope", np.nan)
        values.setdefault("sliding_slope", np.nan)
        values.setdefault("mode_angle", np.nan)
        names = _FIELD_NAMES
        if values.keys() != set(names):
            missing, unknown = set(names) - set(values), set(values) - set(names)
            raise TypeError(f"missing case arrays {sorted(missing)}, unknown {sorted(unknown)}")
        given = [np.asarray(values[n], dtype=float) for n in names]
        if len({a.shape for a in given}) > 1:  # broadcasting costs; most batches need none
            given = list(np.broadcast_arrays(*given))
        arrays = dict(zip(names, given, strict=True))
        q = arrays["mode_angle"]
        if np.isnan(q).any():
            arrays["mode_angle"] = np.where(np.isnan(q), arrays["contact_angle"], q)
        # One block, a row per field (at least one-dimensional: scalars make a batch of one):
        # the fields are its rows, and :meth:`columns` hands the block to the compiled loops
        # without a copy.
        shape = np.shape(given[0]) or (1,)
        block = np.empty((len(names), *shape))
        for k, name in enumerate(names):
            block[k] = arrays[name]
        batch = cls(**{name: block[k] for k, name in enumerate(names)})
        object.__setattr__(batch, "_block", block)
        return batch

    @classmethod
    def from_columns(cls, columns: Mapping[str, ArrayLike]) -> CaseBatch:
        """The batch from columns keyed by the case paths of :data:`CASE_LAYOUT`.

        ``wheel.position`` holds d_w values (see :func:`sliding_direction`); NaN marks an
        absent defaulted field.
        """
        return cls.from_arrays(
            **{name: columns[path] for name, path in CASE_LAYOUT.items() if path in columns}
        )

    @classmethod
    def from_case(cls, case: Mapping[str, Any], **overrides: ArrayLike) -> CaseBatch:
        """One nested case (as :data:`domain.parameters.MEEHAN2020`), fields overridden by
        keyword (field names of this class), broadcast to the overrides' shape."""
        columns: dict[str, Any] = {}
        for name, path in CASE_LAYOUT.items():
            node: Any = case
            for key in path.split("."):
                node = node.get(key) if isinstance(node, Mapping) else None
            if node is not None:
                columns[name] = node
        if "sliding_direction" in columns:
            columns["sliding_direction"] = sliding_direction(columns["sliding_direction"])
        columns.update(overrides)
        return cls.from_arrays(**columns)

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape."""
        return self.wheel_mass.shape

    def columns(self) -> Columns:
        """The fields as the rows of one array, shape (fields, cases), in the order of
        :mod:`domain.columns`: what the compiled batch loops take.

        A batch made by :meth:`from_arrays` holds its fields in such a block already (no
        copy); one made otherwise (``dataclasses.replace``, the constructor) is stacked.
        One array rather than a tuple of arrays: the compiled loops index it without the
        reference counting that taking an array out of a tuple costs in every iteration (half
        the loop's time).
        """
        # Only from_arrays sets the block, and a frozen batch keeps its fields: they are its rows.
        block: Array | None = getattr(self, "_block", None)
        if block is not None:
            return block.reshape(len(_FIELD_NAMES), self.wheel_mass.size)
        return np.stack([np.ravel(getattr(self, name)) for name in _FIELD_NAMES])

    def _at_contact_angle(self, vertical: Array, lateral: Array) -> Array:
        out = np.empty(self.shape)
        _rotate_rows(vertical.ravel(), lateral.ravel(), self.contact_angle.ravel(), out.ravel())
        return out

    @property
    def rail_mass(self) -> Array:
        """m_r at the contact angle (A.1) [kg]."""
        return self._at_contact_angle(self.rail_vertical_mass, self.rail_lateral_mass)

    @property
    def rail_damping(self) -> Array:
        """c_r at the contact angle (A.1) [N·s/m]."""
        return self._at_contact_angle(self.rail_vertical_damping, self.rail_lateral_damping)

    @property
    def rail_stiffness(self) -> Array:
        """k_r at the contact angle (A.1) [N/m]."""
        return self._at_contact_angle(self.rail_vertical_stiffness, self.rail_lateral_stiffness)

    @property
    def nominal_creepage(self) -> Array:
        """ξ_o (7) of every case [-]."""
        out = np.empty(self.shape)
        _creepage_rows(self.angle_of_attack.ravel(), self.contact_angle.ravel(), out.ravel())
        return out


@kernel
def _rotate_rows(vertical: Array, lateral: Array, contact_angle: Array, out: Array) -> None:
    for i in range(out.size):
        out[i] = rail_at_contact_angle(vertical[i], lateral[i], contact_angle[i])


@kernel
def _creepage_rows(angle_of_attack: Array, contact_angle: Array, out: Array) -> None:
    for i in range(out.size):
        out[i] = creep.nominal_creepage(angle_of_attack[i], contact_angle[i])


_FIELD_NAMES = tuple(f.name for f in fields(CaseBatch))


if tuple(getattr(columns, n.upper()) for n in _FIELD_NAMES) != tuple(range(len(_FIELD_NAMES))):
    raise ImportError("domain.columns must number the fields of CaseBatch in their order")

#: A batch's fields as the compiled loops take them: a float array of shape (fields, cases).
Columns = Array
