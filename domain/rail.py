"""Rail modal parameters in the contact direction, Appendix A of Meehan (2020)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from domain.arrays import Array


def rail_at_contact_angle(
    vertical: ArrayLike, lateral: ArrayLike, contact_angle: ArrayLike
) -> Array:
    r"""Rotate a rail modal parameter to the contact direction, equation (A.1).

    Parameters
    ----------
    vertical : array_like
        Vertical modal mass [kg], damping [N·s/m] or stiffness [N/m].
    lateral : array_like
        Lateral modal parameter of the same kind.
    contact_angle : array_like
        Contact angle θ_c [rad].

    Returns
    -------
    numpy.ndarray
        The parameter at the contact angle, in the unit of the inputs.

    Notes
    -----
    .. math:: x_r(θ_c) = x_{rv} \cos^2 θ_c + x_{rl} \sin^2 θ_c   \quad (A.1)

    applied alike to mass, damping and stiffness (rotated impedances, docs/MODEL.md §7).

    Examples
    --------
    The paper's rail mass at 0.16 rad (Table 1, §3.1):

    >>> print(f"{rail_at_contact_angle(57.6, 14.4, 0.16):.2f} kg")
    56.50 kg

    References
    ----------
    .. [1] P. A. Meehan, J. Sound Vib. 465 (2020) 115025, Appendix A, eq. (34)/(A.1).
    """
    cos2 = np.cos(np.asarray(contact_angle, float)) ** 2
    v = np.asarray(vertical, float)
    # v cos² + l sin² written with one trigonometric evaluation.
    result: Array = v + (np.asarray(lateral, float) - v) * (1.0 - cos2)
    return result
