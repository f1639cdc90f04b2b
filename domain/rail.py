"""Rail modal parameters in the contact direction, Appendix A of Meehan (2020)."""

from __future__ import annotations

import math

from domain.compiled import equation


@equation
def rail_at_contact_angle(vertical: float, lateral: float, contact_angle: float) -> float:
    r"""Rotate a rail modal parameter to the contact direction, equation (A.1).

    Parameters
    ----------
    vertical : float
        Vertical modal mass [kg], damping [N·s/m] or stiffness [N/m].
    lateral : float
        Lateral modal parameter of the same kind.
    contact_angle : float
        Contact angle θ_c [rad].

    Returns
    -------
    float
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
    sin2 = math.sin(contact_angle) ** 2
    # v cos² + l sin² written with one trigonometric evaluation.
    return vertical + (lateral - vertical) * sin2
