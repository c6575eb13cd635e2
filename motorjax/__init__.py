"""motorjax: differentiable vibration models of small electric motors, in JAX.

The public API is re-exported here explicitly. The layers import one way only
(a test checks it): schema → config → physics (bearing, flexbody, rotor, excitation,
effects, parameters) → motor → simulate and assemble → fit → diagnose → the loader,
the rig and the command lines.
"""

import jax

# Every model quantity is SI and float64: the Hertz contacts resolve nanometre
# deflections on millimetre geometry and the FE moduli span 1e9-2e11 Pa, beyond
# float32's 7 digits. JAX defaults to float32, so this must be set before any array
# is created.
jax.config.update("jax_enable_x64", True)

from motorjax.assemble import motor_from_config  # noqa: E402
from motorjax.config import MotorConfig, default_config_path  # noqa: E402
from motorjax.effects import with_effect  # noqa: E402
from motorjax.load import atlas_config, atlas_example, load_config  # noqa: E402
from motorjax.motor import MotorModel  # noqa: E402
from motorjax.parameters import PARAMETERS, Parameter  # noqa: E402
from motorjax.schema import ConfigError  # noqa: E402
from motorjax.simulate import (  # noqa: E402
    SteadyState,
    Sweep,
    campbell,
    linearize,
    static_equilibrium,
    steady_state,
)

__all__ = [
    "ConfigError", "MotorConfig", "default_config_path", "load_config", "atlas_config",
    "MotorModel", "atlas_example", "motor_from_config", "with_effect",
    "PARAMETERS", "Parameter",
    "SteadyState", "Sweep", "campbell", "linearize", "static_equilibrium",
    "steady_state",
]
# The RPM sweep is motorjax.simulate.sweep: the name motorjax.sweep is the command-line
# module (python -m motorjax.sweep), a fixed contract.
