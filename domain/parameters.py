"""Published parameter sets.

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025, Table 1 and §3.2.
"""

from __future__ import annotations

from typing import Any

#: Table 1 of Meehan (2020), dry creep curve, leading outer wheel, contact angle 0.
#: Nested as the service's case: rail as vertical + lateral, rotated by (A.1).
MEEHAN2020: dict[str, Any] = {
    "wheel": {
        "mass": 74.5,  # [kg]
        "damping": 103.0,  # [N s/m]
        "stiffness": 3.57e9,  # [N/m]
        "position": "leading_outer",
    },
    "rail": {
        "vertical": {"mass": 57.6, "damping": 2.21e4, "stiffness": 2.754e9},
        "lateral": {"mass": 14.4, "damping": 1.547e4, "stiffness": 6.885e8},
    },
    "contact": {"stiffness": 1.12e9, "normal_load": 1000.0, "angle": 0.0},
    "creep": {
        "static_friction": 0.478,
        "critical_creep": 0.007,
        "contact_parameter": 2.733e5,  # k_z3 [N], simulation model
    },
    "operation": {"angle_of_attack": 0.016, "rolling_speed": 17.8},
    "acoustics": {"spl_offset": 130.0},
}

#: Meehan (2020) §3.2 / Appendix A: rail masses x1.35 and rail dampings x0.05, which gives
#: 76.3 kg and 1097 N s/m at the contact angle 0.16 rad where D < 0 (stiffness coupling).
#: The contact angle is set to that 0.16 rad, the case the set was published for.
MEEHAN2020_STIFFNESS: dict[str, Any] = {
    **MEEHAN2020,
    "rail": {
        "vertical": {"mass": 57.6 * 1.35, "damping": 2.21e4 * 0.05, "stiffness": 2.754e9},
        "lateral": {"mass": 14.4 * 1.35, "damping": 1.547e4 * 0.05, "stiffness": 6.885e8},
    },
    "contact": {**MEEHAN2020["contact"], "angle": 0.16},
}

#: Table 1 at the contact angle 0.16 rad of maximum viscous coupling (§3.1, Fig. 4).
MEEHAN2020_VISCOUS: dict[str, Any] = {
    **MEEHAN2020,
    "contact": {**MEEHAN2020["contact"], "angle": 0.16},
}

PRESETS: dict[str, dict[str, Any]] = {
    "meehan2020": MEEHAN2020,
    "meehan2020-viscous": MEEHAN2020_VISCOUS,
    "meehan2020-stiffness": MEEHAN2020_STIFFNESS,
}

PRESET_DESCRIPTIONS: dict[str, str] = {
    "meehan2020": "Meehan (2020) Table 1, dry, leading outer wheel, contact angle 0 "
    "(no mode coupling).",
    "meehan2020-viscous": "Table 1 at contact angle 0.16 rad: maximum viscous mode coupling "
    "(Fig. 4, c_s1 = -490 N s/m).",
    "meehan2020-stiffness": "Table 1 with rail masses x1.35 and dampings x0.05 at contact angle "
    "0.16 rad: stiffness mode coupling (§3.2, c_s1- = -3.05e4 N s/m).",
}
