"""The position of each field of :class:`domain.batch.CaseBatch` in its
:meth:`~domain.batch.CaseBatch.columns`, the tuple of arrays the compiled batch loops take.

Plain integers, not an enum: numba indexes a tuple of arrays only with an integer constant.
"""

WHEEL_MASS = 0
WHEEL_DAMPING = 1
WHEEL_STIFFNESS = 2
SLIDING_DIRECTION = 3
MODE_ANGLE = 4
RAIL_VERTICAL_MASS = 5
RAIL_VERTICAL_DAMPING = 6
RAIL_VERTICAL_STIFFNESS = 7
RAIL_LATERAL_MASS = 8
RAIL_LATERAL_DAMPING = 9
RAIL_LATERAL_STIFFNESS = 10
CONTACT_STIFFNESS = 11
NORMAL_LOAD = 12
CONTACT_ANGLE = 13
STATIC_FRICTION = 14
CRITICAL_CREEP = 15
CONTACT_PARAMETER = 16
SLIP_SLOPE = 17
SLIDING_SLOPE = 18
ANGLE_OF_ATTACK = 19
ROLLING_SPEED = 20
SPL_OFFSET = 21
