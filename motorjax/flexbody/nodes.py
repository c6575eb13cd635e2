"""Names of the housing's interface nodes, shared by the reduction, the modal body,
the motor, the effects and the rig (a measurement set's ``response``/``reference``
fields use the same names)."""

SEATS = ("KTA seat", "KT seat")
"""The built-in Atlas housing's bearing seats (rear KTA, front KT). A motor's seats are
its ``[[bearings]]``' ``<name> seat`` (:func:`seat_node`)."""

_SEAT = " seat"


def seat_node(bearing: str) -> str:
    """Name of the housing node where bearing ``bearing`` sits."""
    return f"{bearing}{_SEAT}"


def is_seat(name: str) -> bool:
    """True for a bearing-seat node name."""
    return name.endswith(_SEAT)

ACCELEROMETER = "accelerometer"
"""The running accelerometer on the stator's outer surface."""

_ARMATURE = "armature "


def armature_node(k: int) -> str:
    """Name of armature (tooth) centre ``k``, where the EM forces act."""
    return f"{_ARMATURE}{k}"


def is_armature(name: str) -> bool:
    """True for an armature-centre node name."""
    return name.startswith(_ARMATURE)
