"""The thesis' Chapter 5 behaviour at 10000 RPM (1X = 166.5 Hz as measured), model M3.

Sideband spacing: balls pass the loaded zone at BPFO = N f r_i/(r_i + r_o) (contact
circles, Fig. 4.2). The per-ball stiffness variation at BPFO mixes with the shaft
harmonics, so lines appear at BPFO ± n·f; around kX the nearest are
(k − 3)f + BPFO and (k + 3)f − BPFO, i.e. a pair at kX ± (BPFO − 3f). With α = 0.3 rad
and 0.018 mm clearance BPFO = 514.7 Hz·(f/166.7 Hz) and BPFO − 3f = 14.7 Hz; with the
previous model's nominal radii BPFO − 3f = 8.5 Hz.
"""

import numpy as np
import pytest

import motorjax as mj
from motorjax.signal import order_amplitudes, sideband_pair, to_db

EXPECTED_ORDERS_M2 = (1, 6, 8, 12, 16, 18)   # unbalance + the EM forcing orders


@pytest.fixture(scope="module")
def ref(reference):
    return reference["steady_state_10000rpm"]


@pytest.fixture(scope="module")
def rpm(ref):
    return ref["shaft_hz"] * 60.0


def _run(rpm, **changes):
    return mj.steady_state(mj.atlas_example(**changes), rpm)


@pytest.fixture(scope="module")
def m3(rpm):
    return _run(rpm)


def _floor_db(res):
    return float(np.median(np.asarray(res.amplitude_db)))


def _spacing(res, order):
    centre = order * float(res.shaft_hz)
    lo, _, hi, _ = sideband_pair(res.freq_hz, res.amplitude_db, centre)
    return 0.5 * (hi - lo), (centre - lo, hi - centre)


def test_harmonics_stand_out_of_the_floor_up_to_12x(m3, ref):
    n = ref["harmonics_visible_up_to"]
    levels = np.asarray(to_db(order_amplitudes(m3.acceleration, m3.sample_hz, m3.shaft_hz,
                                               np.arange(1, n + 1))))
    assert np.all(levels > _floor_db(m3) + 10.0), levels


@pytest.fixture(scope="module")
def m3_modal(rpm):
    """M3 on the assumed modal housing. With the FE housing (the default) the lower 7X
    sideband falls more than 80 dB under the 7X line, inside its Hann leakage skirt, so
    the pair at 7X is checked on the modal housing (the mechanism is the bearing's)."""
    return _run(rpm, housing={"model": "modes"}, flexbody={"seat_compliance": False})


@pytest.mark.parametrize("order,key,housing", [(2, "sideband_spacing_2x_hz", "fe"),
                                               (2, "sideband_spacing_2x_hz", "modes"),
                                               (7, "sideband_spacing_7x_hz", "modes")])
def test_sideband_spacing_with_contact_angle_and_clearance(m3, m3_modal, ref, order, key,
                                                           housing):
    spacing, (lower, upper) = _spacing(m3 if housing == "fe" else m3_modal, order)
    assert abs(lower - upper) < 1.0, "the pair must sit symmetrically around the order"
    assert spacing == pytest.approx(ref[key], rel=ref["spacing_tolerance_rel"])


def test_previous_model_geometry_misplaces_the_sidebands(rpm, ref):
    res = _run(rpm, bearings={"geometry": "nominal"})
    spacing, _ = _spacing(res, 2)
    error = abs(spacing - ref["sideband_spacing_2x_hz"]) / ref["sideband_spacing_2x_hz"]
    assert error > ref["previous_model_error_min"]


def test_linear_bushing_has_no_sidebands_and_no_extra_harmonics(rpm, m3):
    m2 = _run(rpm, bearings={"model": "bushing"})
    f = float(m2.shaft_hz)
    forced = np.asarray(to_db(order_amplitudes(m2.acceleration, m2.sample_hz, f, EXPECTED_ORDERS_M2)))
    others = [k for k in range(1, 20) if k not in EXPECTED_ORDERS_M2]
    free_m2 = np.asarray(to_db(order_amplitudes(m2.acceleration, m2.sample_hz, f, others)))
    free_m3 = np.asarray(to_db(order_amplitudes(m3.acceleration, m3.sample_hz, f, others)))
    # the linear model answers only at the forcing orders: what shows elsewhere is Hann
    # leakage of the strong forced lines (+36 dB at 12X), > 60 dB below the weakest forced
    # order; the Hertz bearing (M3) raises those orders by more than 40 dB
    assert np.all(free_m2 < forced.min() - 60.0)
    assert np.all(free_m3 - free_m2 > 40.0)
    bpfo_minus_3f = 8 * float(mj.atlas_example().bearings[0].cage_ratio()) * f - 3 * f
    sb = np.asarray(to_db(mj.signal.amplitude_at(m2.acceleration, m2.sample_hz,
                                                 np.array([2 * f - bpfo_minus_3f, 2 * f + bpfo_minus_3f]))))
    assert np.all(sb < forced.min() - 60.0)
