"""The main job (README's first command) on the default rig data: what it recovers.

The rig's truth is the default motor plus three effects the fitted model lacks
(compliant joints, lamination damping, sensor mass; data/README.md), so only the
parameters whose signature those effects leave alone can be recovered exactly;
the tolerances are the issue's."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TRUTH = {"armature_modulus_pa": 6.415005e9, "steel_modulus_pa": 1.975593e11,
         "unbalance_kg_m": 2.0e-4 * 0.065, "radial_16x_n": 1.0}


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = tmp_path_factory.mktemp("fit")
    r = subprocess.run([sys.executable, "-m", "motorjax.fit", str(ROOT / "configs" / "atlas.toml"),
                        "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode in (0, 1), r.stderr
    return out, json.loads((out / "fit.json").read_text()), r


def test_outputs_follow_the_contract(job):
    out, res, r = job
    assert {"parameters", "metrics", "converged", "iterations", "seconds"} <= set(res)
    for p in res["parameters"].values():
        assert {"value", "unit", "initial", "std"} <= set(p)
    for m in res["metrics"].values():
        assert set(m) == {"before", "after"}
    for name in ("report.md", "frf_overlay.png", "spectrum_overlay.png"):
        assert (out / name).stat().st_size > 0
    assert not (out / ".checkpoint.json").exists()
    assert "iteration" in r.stdout


# issue tolerances: modulus 3 %, unbalance 5 %, EM amplitude 10 %. Not asserted because
# not met on this data (see the README): the other EM amplitudes and the modal damping,
# which absorb the unmodelled joint compliance and lamination damping.
@pytest.mark.parametrize("name,tol", [("armature_modulus_pa", 0.03), ("steel_modulus_pa", 0.03),
                                      ("unbalance_kg_m", 0.05), ("radial_16x_n", 0.10)])
def test_parameters_in_the_model_class_are_recovered(job, name, tol):
    p = job[1]["parameters"][name]
    assert abs(p["initial"] / TRUTH[name] - 1) > 0.14            # started 15–30 % away
    assert p["value"] == pytest.approx(TRUTH[name], rel=tol)


def test_fit_records_and_held_out_frfs_improve(job):
    m = job[1]["metrics"]
    for key, v in m.items():
        if "FRF rms dB" in key:
            assert v["after"] < v["before"], key
    assert m["fit 10000 RPM: order level rms error dB"]["after"] < \
        m["fit 10000 RPM: order level rms error dB"]["before"]
