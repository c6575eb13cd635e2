"""The diagnosis on the thesis' own numbers (``python -m motorjax.diagnose CONFIG --thesis``).

What it must do (issue 14): localise the welded assembly's gap against Table 4.5, rank
the structural candidates, refit them on modes 1–2 with modes 3–4 held out, and say
which running candidate brings the sidebands of Fig. 5.4 to about 20 dB under their
carrier. Physics the assertions rest on: a compliance or an added mass can only lower
natural frequencies (Rayleigh's quotient; Courant–Fischer), so when modes 1–2 are too
high and modes 3–4 too low, no such effect fitted to the first two can bring the
others closer: the verdict must be "unexplained".

The run is restricted to the physical suspects, the joint's compliance and the
clearance without preload (``--candidates``), to keep the suite's time; the full
candidate set's numbers are in docs/results/diagnosis.md.
"""

import json
from pathlib import Path

import pytest

from helpers import run_cli
from motorjax.diagnose.__main__ import main as diagnose_main

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
ASSEMBLY_HZ = [1306.0, 1997.0, 2667.0, 3180.0]              # Table 4.5


@pytest.fixture(scope="module")
def thesis(tmp_path_factory):
    out = tmp_path_factory.mktemp("thesis_diagnosis")
    code, stdout, stderr = run_cli(diagnose_main, ROOT / "configs" / "atlas.toml", "--thesis",
                                   "--candidates", "joint_compliance,clearance_without_preload",
                                   "--out", out)
    assert code == 0, stderr
    return out, json.loads((out / "diagnosis.json").read_text()), stdout


def test_outputs_follow_the_contract(thesis):
    out, d, stdout = thesis
    for name in ("diagnosis.json", "report.md", "assembly_modes.png", "ranking.png",
                 "sidebands.png"):
        assert (out / name).stat().st_size > 0
    for f in d["localization"]:
        assert {"feature", "band_hz", "gap", "share"} <= set(f)
    for r in d["ranking"]:
        assert {"effect", "screen_score", "gap_before", "gap_after", "heldout_before",
                "heldout_after", "parameters"} <= set(r)
    assert d["verdict"] in {r["effect"] for r in d["ranking"]} | {"none", "unexplained"}
    assert "screen joint_compliance" in stdout and "verdict" in stdout
    assert sum(f["share"] for f in d["localization"]) == pytest.approx(1.0)


def test_the_assembly_gap_is_localised_with_its_fit_and_heldout_modes(thesis):
    d = thesis[1]
    rows = {f["feature"]: f for f in d["localization"] if f["feature"].startswith("assembly")}
    assert [rows[f"assembly mode {k}"]["band_hz"][0] for k in range(1, 5)] == ASSEMBLY_HZ
    assert [rows[f"assembly mode {k}"]["role"] for k in range(1, 5)] == \
        ["fit", "fit", "heldout", "heldout"]
    for f in rows.values():
        assert f["error_percent"] == pytest.approx(100 * (f["model_hz"] / f["band_hz"][0] - 1))
    # the welded prediction is far outside the thesis' 4.71 % (Table 4.5): the gap is real
    assert d["base"]["fit_noise_ratio"] > 2 and d["base"]["heldout_noise_ratio"] > 2


def test_no_softening_effect_closes_modes_it_was_not_fitted_to(thesis):
    """Modes 1–2 too high and 3–4 too low (the welded covers, docs/theory/flexbody.md): the
    joint's compliance is the physical suspect and screens positive, yet every refit
    that lowers modes 1–2 lowers 3–4 further (module docstring)."""
    d = thesis[1]
    rows = {f["feature"]: f for f in d["localization"]}
    assert rows["assembly mode 1"]["error_percent"] > 0 > rows["assembly mode 3"]["error_percent"]
    ranking = {r["effect"]: r for r in d["ranking"]}
    assert ranking["joint_compliance"]["screen_score"] > 0
    refitted = [r for r in d["ranking"] if r["gap_after"] is not None]
    assert refitted
    for r in refitted:
        assert r["gap_after"] < r["gap_before"]
        assert r["heldout_after"] > r["heldout_before"]
    assert d["verdict"] == "unexplained"


def test_the_sideband_gap_and_its_candidates(thesis):
    """The preloaded model's sidebands sit 50–70 dB under their carrier (issue 14,
    measured at 9990 RPM), far from Fig. 5.4's ≈ 20 dB; each candidate is refitted."""
    run = thesis[1]["running"]
    assert all(x < -40.0 for x in run["model"]["levels_db"])
    (c,) = run["candidates"]
    assert c["candidate"] == "clearance_without_preload" and len(c["levels_db"]) == 4
    # without the preload the balls unload in turn in the gap and modulate the stiffness
    # at BPFO: of the 30–55 dB between the model and Fig. 5.4 this closes more than
    # 20 dB at every sideband (measured +44 to +61 dB at one draw's best, 3 µm; which clearance
    # is best varies between draws: the rattling response is chaotic, docs/results/diagnosis.md)
    assert all(b > a + 20.0 for a, b in zip(run["model"]["levels_db"], c["levels_db"]))
    assert c["cost"] < min(s["cost"] for s in c["scan"] if "cost" in s) + 1e-12
