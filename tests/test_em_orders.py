"""The EM force orders proposed from slot and pole numbers (motorjax.em_orders)."""

import pytest

from motorjax.em_orders import RADIAL, TANGENTIAL, induction_orders, pm_orders
from motorjax.errors import InputError


def _by_source(orders):
    out = {}
    for o in orders:
        out.setdefault(o.source, []).append(o)
    return out


def test_the_atlas_12_slots_8_poles():
    """Thesis Section 4.3.1: cogging at LCM(12, 8) = 24X, radial force at 8X, 16X, 24X;
    the 6 f_e rule puts the three-phase torque ripple at 24X (the thesis: 6X, 12X, 18X,
    module docstring); the radial waves have GCD(12, 8) = 4 lobes."""
    got = _by_source(pm_orders(12, 8, max_shaft_order=24))
    assert [o.shaft_order for o in got["cogging"]] == [24]
    assert [o.shaft_order for o in got["radial force wave"]] == [8, 16, 24]
    assert [o.shaft_order for o in got["torque ripple"]] == [24]
    assert {o.lowest_spatial_order for o in got["radial force wave"]} == {4}
    assert {o.direction for o in got["cogging"] + got["torque ripple"]} == {TANGENTIAL}
    assert {o.direction for o in got["radial force wave"]} == {RADIAL}


def test_a_fractional_slot_machine_has_a_one_lobe_force_and_a_high_cogging_order():
    """9 slots, 8 poles: GCD 1 (an unbalanced magnetic pull), cogging at LCM 72X."""
    got = _by_source(pm_orders(9, 8, max_shaft_order=80))
    assert {o.lowest_spatial_order for o in got["radial force wave"]} == {1}
    assert [o.shaft_order for o in got["cogging"]] == [72]


def test_an_induction_motor_forces_at_twice_the_supply_frequency_with_2p_lobes():
    """A 4-pole induction motor (the CWRU test motor, 1797 rpm on 60 Hz): radial force
    at 2 f_s = 120 Hz with 4 lobes, not at a shaft order."""
    o, = induction_orders(4)
    assert (o.supply_multiple, o.shaft_order, o.lowest_spatial_order, o.direction) == \
        (2, None, 4, RADIAL)


@pytest.mark.parametrize("args, field", [((12, 7), "poles"), ((0, 8), "slots"),
                                         ((12, 8, 0), "phases"), ((12.0, 8), "slots")])
def test_bad_slot_pole_numbers_are_errors_naming_the_field(args, field):
    with pytest.raises(InputError, match=f"field {field} = "):
        pm_orders(*args)


def test_the_command_prints_the_table_and_names_a_missing_slot_count():
    from helpers import run_cli
    from motorjax.em_orders import main

    code, out, _ = run_cli(main, "--slots", "12", "--poles", "8")
    assert code == 0 and "radial force wave  radial      8X" in out
    code, _, err = run_cli(main, "--poles", "8")
    assert code == 2 and "--slots is needed" in err
