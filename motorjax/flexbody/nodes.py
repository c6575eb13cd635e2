"""Names of the housing's interface nodes, shared by the reduction, the modal body,
the motor, the effects and the rig (a measurement set's ``response``/``reference``
fields use the same names)."""

SEATS = ("KTA seat", "KT seat")
"""The bearing seats, in the order of ``MotorModel.bearings`` (rear KTA, front KT)."""

ACCELEROMETER = "accelerometer"
"""The running accelerometer on the stator's outer surface."""

_ARMATURE = "armature "


def armature_node(k: int) -> str:
    """Name of armature (tooth) centre ``k``, where the EM forces act."""
    return f"{_ARMATURE}{k}"


def is_armature(name: str) -> bool:
    """True for an armature-centre node name."""
    return name.startswith(_ARMATURE)
