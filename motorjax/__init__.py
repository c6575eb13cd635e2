"""motorjax: differentiable vibration models of small electric motors, in JAX.

The public API is re-exported here explicitly. float64 is switched on at import:
every model quantity is SI and double precision.
"""

import jax

jax.config.update("jax_enable_x64", True)

from motorjax.config import ConfigError, MotorConfig, default_config_path, load_config  # noqa: E402
from motorjax.motor import MotorModel, atlas_example, motor_from_config  # noqa: E402
from motorjax.simulate import (  # noqa: E402
    SteadyState,
    Sweep,
    campbell,
    linearize,
    static_equilibrium,
    steady_state,
)

__all__ = [
    "ConfigError", "MotorConfig", "default_config_path", "load_config",
    "MotorModel", "atlas_example", "motor_from_config",
    "SteadyState", "Sweep", "campbell", "linearize", "static_equilibrium",
    "steady_state",
]
# The RPM sweep is motorjax.simulate.sweep: the name motorjax.sweep is the command-line
# module (python -m motorjax.sweep), a fixed contract.
