"""The EM force orders described by the config (``[[excitation.orders]]``): shaft orders,
supply-frequency lines and force waves; the first schema's fixed keys refused; the
amplitude parameters named from the orders."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from motorjax import ConfigError, load_config
from motorjax.config import EMOrderConfig
from motorjax.em_orders import induction_orders, toml_tables
from motorjax.excitation import em_forcing_from_config
from motorjax.load import atlas_config, atlas_example
from motorjax.parameters import PARAMETERS, config_values

N_ARM = 12
ANGLES = (np.arange(N_ARM) + 0.5) * 2 * np.pi / N_ARM


def _excitation(*orders, supply_hz=0.0):
    return dataclasses.replace(atlas_config().excitation, orders=tuple(orders),
                               supply_hz=supply_hz)


def _line_hz(signal, dt):
    spec = np.abs(np.fft.rfft(signal * np.hanning(signal.size)))
    return np.fft.rfftfreq(signal.size, dt)[np.argmax(spec)]


def test_a_supply_line_keeps_its_frequency_at_every_speed():
    """A radial order at 2 f_s (60 Hz supply: 120 Hz) beside a 6X shaft order: the first
    stays at 120 Hz at 1000 and 1797 RPM, the second moves with the shaft."""
    exc = _excitation(EMOrderConfig("radial_2fs", "radial", 1.0, supply_multiple=2.0),
                      EMOrderConfig("tangential_6x", "tangential", 1.0, shaft_order=6.0),
                      supply_hz=60.0)
    em = em_forcing_from_config(exc, ANGLES)
    dt, n = 1 / 4096, 4096 * 4
    t = jnp.arange(n) * dt
    for rpm in (1000.0, 1797.0):
        omega = 2 * np.pi * rpm / 60
        mag = np.asarray(jax.vmap(lambda ti: em.magnitudes(ti, omega)[:, 0])(t))
        assert _line_hz(mag[:, 0], dt) == pytest.approx(120.0, abs=0.5)
        assert _line_hz(mag[:, 1], dt) == pytest.approx(6 * rpm / 60, abs=0.5)
        w = np.asarray(em.angular_frequencies(omega))
        np.testing.assert_allclose(w, [2 * np.pi * 120.0, 6 * omega], rtol=1e-15)


@pytest.mark.parametrize("lobes,net", [(1, 0.5 * N_ARM), (2, 0.0), (4, 0.0)])
def test_a_force_wave_pulls_the_rotor_only_with_one_lobe(lobes, net):
    """Radial forces A cos(ωt − m θ_k) on 12 evenly spaced armatures: their resultant is
    Σ_k A cos(ωt − m θ_k) e_r(θ_k), of magnitude N A / 2 for m = 1 (a rotating
    unbalanced magnetic pull) and 0 for 2 ≤ m < N − 1 (Gieras, Wang & Lai 2006, Ch. 5)."""
    exc = _excitation(EMOrderConfig("radial_8x", "radial", 1.0, shaft_order=8.0,
                                    phases="wave", wave_order=lobes))
    em = em_forcing_from_config(exc, ANGLES)
    omega = 2 * np.pi * 10000 / 60
    for t in np.linspace(0.0, 1e-3, 7):
        total = np.asarray(em.forces(t, omega)).sum(axis=0)
        assert np.linalg.norm(total) == pytest.approx(net, abs=1e-12)


def test_waves_leave_the_random_phases_of_the_other_orders_alone():
    atlas = atlas_config().excitation
    orders = list(atlas.orders)
    orders[3] = dataclasses.replace(orders[3], phases="wave", wave_order=4)
    base = em_forcing_from_config(atlas, ANGLES)
    waved = em_forcing_from_config(dataclasses.replace(atlas, orders=tuple(orders)), ANGLES)
    keep = [0, 1, 2, 4]
    np.testing.assert_array_equal(np.asarray(waved.phases)[keep], np.asarray(base.phases)[keep])
    np.testing.assert_allclose(np.asarray(waved.phases)[3], -4 * ANGLES)


def test_the_amplitude_parameters_follow_the_orders():
    model = atlas_example()
    p = PARAMETERS["radial_16x_n"]
    assert p.unit == "N" and (p.lo, p.hi) == (1e-3, 1e3)
    assert p.read(atlas_config()) == 1.0
    moved = p.write(model, 2.5)
    np.testing.assert_array_equal(np.asarray(moved.excitation.amplitudes),
                                  [2.0, 1.0, 0.5, 3.0, 2.5])
    names = [n for n in config_values(atlas_config()) if n.endswith("x_n")]
    assert names == ["tangential_6x_n", "tangential_12x_n", "tangential_18x_n", "radial_8x_n",
                     "radial_16x_n"]


def _replace_excitation(config_path, tmp_path, new):
    text = config_path.read_text()
    start, end = text.index("[excitation]"), text.index("[measurement]")
    p = tmp_path / "c.toml"
    p.write_text(text[:start] + new + "\n" + text[end:])
    return p


def test_the_first_schemas_fixed_keys_are_refused_with_what_to_write(config_path, tmp_path):
    p = _replace_excitation(config_path, tmp_path, "[excitation]\ntangential_6x_n = 2.0\n"
                                                   "phase_seed = 0\n")
    with pytest.raises(ConfigError, match=r"c\.toml: key 'excitation\.tangential_6x_n': fixed "
                       r"order keys are gone; write one \[\[excitation\.orders\]\] table per "
                       r'order, e\.g\. name = "tangential_6x", direction = "tangential", '
                       r"shaft_order = 6, amplitude_n = 2\.0"):
        load_config(p)


BAD_ORDERS = {
    "both frequencies": ('shaft_order = 6\nsupply_multiple = 2', "give its frequency as "
                         "shaft_order or as supply_multiple"),
    "no frequency": ("", "give its frequency as shaft_order or as supply_multiple"),
    "supply without its frequency": ("supply_multiple = 2", "needs excitation.supply_hz"),
    "wave without lobes": ('shaft_order = 6\nphases = "wave"', 'phases = "wave" takes a '
                           "wave_order"),
    "bad name": ('shaft_order = 6\nname = "6X"', "expected a lower-case identifier"),
}


@pytest.mark.parametrize("case", list(BAD_ORDERS))
def test_a_malformed_order_is_refused_naming_it(config_path, tmp_path, case):
    body, message = BAD_ORDERS[case]
    name = "" if "name =" in body else 'name = "radial_2x"\n'
    p = _replace_excitation(config_path, tmp_path,
                            f'[excitation]\nphase_seed = 0\n[[excitation.orders]]\n{name}'
                            f'direction = "radial"\namplitude_n = 1.0\n{body}\n')
    with pytest.raises(ConfigError, match=r"key 'excitation\.orders\[0\]"):
        load_config(p)
    with pytest.raises(ConfigError) as err:
        load_config(p)
    assert message in str(err.value)


def test_a_fit_naming_no_order_of_the_config_is_refused(config_path, tmp_path):
    text = config_path.read_text().replace('"radial_16x_n"]', '"radial_24x_n"]', 1)
    p = tmp_path / "c.toml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=r"key 'fit\.free': 'radial_24x_n' is no EM order's "
                       r"amplitude; the config's \[\[excitation\.orders\]\] give"):
        load_config(p)


def test_the_helper_writes_orders_the_config_loads(config_path, tmp_path):
    """python -m motorjax.em_orders --induction --poles 4 --toml: a table that loads."""
    p = _replace_excitation(config_path, tmp_path, "[excitation]\nphase_seed = 0\n"
                            "supply_hz = 60.0\n" + toml_tables(induction_orders(4)))
    text = p.read_text()
    p.write_text(text[:text.index("[fit]")])           # the Atlas' fit names its own orders
    (order,) = load_config(p).excitation.orders
    assert (order.name, order.supply_multiple, order.wave_order) == ("radial_2fs", 2.0, 4)
