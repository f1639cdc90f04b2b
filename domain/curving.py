"""Curving kinematics: the angle of attack that a curve's geometry implies.

The squeal model takes the angle of attack θ_A of the squealing wheelset; a track-asset
system holds the curve's radius and the bogie's wheelbase instead. This module estimates one
from the other (docs/MODEL.md §9). A measured or simulated angle of attack replaces the
estimate whenever there is one.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, §2 (θ_A as the model's input).
.. [2] A. H. Wickens, *Fundamentals of Rail Vehicle Dynamics*, Swets & Zeitlinger, 2003,
   §5 (the curving of a rigid bogie).
"""

from __future__ import annotations

from typing import TypeVar

from domain.arrays import Array

_Number = TypeVar("_Number", float, Array)


def kinematic_angle_of_attack(wheelbase: _Number, curve_radius: _Number) -> _Number:
    r"""Angle of attack of a rigid bogie's leading wheelset in a curve [rad].

    .. math::

        \theta_A \approx \frac{b}{2 R}   \qquad \text{(docs/MODEL.md (37))}

    The first-order kinematic estimate: a rigid bogie of wheelbase b whose frame runs at
    mid-chord, its leading axle in flange contact with the outer rail and its axles held
    parallel to the frame, so that each axle is yawed from the radial direction by the angle
    that the half wheelbase subtends at the curve's centre. It assumes small angles
    (b ≪ R), no wheelset steering (a steered or radial bogie runs at a smaller angle), no
    play in the primary suspension and no cant deficiency effect; real leading wheelsets
    run at this angle or somewhat above it.

    Parameters
    ----------
    wheelbase : float or array
        Bogie wheelbase b, the distance between its axles [m].
    curve_radius : float or array
        Curve radius R [m].

    Returns
    -------
    float or array
        θ_A [rad].

    Examples
    --------
    A 2.5 m bogie in a 250 m curve runs at 5 mrad; in a tight 50 m curve at 25 mrad:

    >>> kinematic_angle_of_attack(2.5, 250.0), kinematic_angle_of_attack(2.5, 50.0)
    (0.005, 0.025)
    """
    return wheelbase / (2.0 * curve_radius)
