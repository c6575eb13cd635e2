"""Literature tier: the shipped flexbody against the thesis' measured free-free tables.

KT (Table 4.2) and the welded covers + stator assembly (Table 4.5) do not meet the
thesis' tolerances with the simplified geometry (docs/theory/flexbody.md: KT's first pair is
split 7 % where the measured one splits 54 %; the welded covers stiffen the stator
ring's ovalling 3.2 times more than the real ones). These are recorded as strict
expected failures that assert the tolerance, so that they flip to passing, and fail
loudly as unexpected passes, the day the geometry is fixed.
"""

import numpy as np
import pytest

from motorjax import load_config
from motorjax.flexbody.calibration import in_plane_modes, pair_first_modes
from motorjax.flexbody.housing import load_part


def _errors(config_path, part, measured):
    """Errors [-] of the shipped part at the config's moduli, paired as the thesis'
    tables are (the first distinct modes in order, motorjax.flexbody.calibration)."""
    _, body, e, rho = load_part(load_config(config_path), part)
    model_hz = np.asarray(body.natural_frequencies_hz(e, rho, 16))
    pairing = pair_first_modes(model_hz, measured)
    return model_hz[pairing] / np.asarray(measured) - 1


@pytest.mark.parametrize("part,table,tolerance", [
    ("KTA", "kta", "component_tolerance_rel"),                          # Table 4.3
    pytest.param("KT", "kt", "component_tolerance_rel", marks=pytest.mark.xfail(  # Table 4.2
        strict=True, reason="KT's simplified geometry: +8.6/-24.5/+6.8/+4.7/-3.1 % "
                            "(docs/theory/flexbody.md)")),
    pytest.param("assembly", "assembly", "assembly_tolerance_rel", marks=pytest.mark.xfail(
        strict=True, reason="the welded assembly as tested is predicted +38/+14/-14/-16 % "
                            "(docs/theory/flexbody.md)")),                     # Table 4.5
])
def test_part_meets_its_thesis_table(config_path, reference, part, table, tolerance):
    modal = reference["modal"]
    err = _errors(config_path, part, modal[f"{table}_measured_hz"])
    assert np.max(np.abs(err)) <= modal[tolerance], err


def test_stator_meets_table_4_4(config_path, reference):
    modal = reference["modal"]
    cfg = load_config(config_path)
    _, body, e, rho = load_part(cfg, "stator")
    model_hz = np.asarray(body.natural_frequencies_hz(e, rho, 16))
    pairing = pair_first_modes(model_hz, modal["stator_measured_hz"],
                               in_plane_modes(body, e, rho, 16))
    err = model_hz[pairing] / np.asarray(modal["stator_measured_hz"]) - 1
    assert np.max(np.abs(err)) <= modal["component_tolerance_rel"], err
