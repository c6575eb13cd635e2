"""Measurement sets: UFF 58/15/164 round trip, plain-pyuff compatibility, and every
real-world quirk giving a clear error that names file, record and field."""

import re

import numpy as np
import pyuff
import pytest

from motorjax.io import MeasurementError, MeasurementSet, Record, read_set, write_set
from motorjax.io.__main__ import main as io_main

NODES = {"KT hammer": (1, (0.047, 0.0, 0.08)), "accelerometer": (2, (0.0, 0.053, 0.045))}


def _set():
    f = np.arange(0.0, 3200.5, 0.5)
    rng = np.random.default_rng(0)
    h = (rng.normal(size=f.size) + 1j * rng.normal(size=f.size)) * 1e-2
    recs = (
        Record("KT/frf", "frf", "KT", ("KT hammer", "z"), ("KT hammer", "z"), None, "fit", f, h),
        Record("KT/coh", "coherence", "KT", ("KT hammer", "z"), ("KT hammer", "z"), None, "fit",
               f, rng.uniform(0.5, 1.0, f.size)),
        Record("S1", "spectrum", "motor", ("accelerometer", "y"), None, 10000.0, "fit",
               f, np.abs(rng.normal(size=f.size))),
        Record("S2", "spectrum", "motor", ("accelerometer", "y"), None, 8000.0, "heldout",
               f, np.abs(rng.normal(size=f.size))),
        Record("T1", "time", "motor", ("accelerometer", "y"), None, 10000.0, "fit",
               np.arange(1024) / 16384.0, rng.normal(size=1024)),
    )
    return MeasurementSet("test", recs, dict(NODES), True, "unit test set")


@pytest.fixture()
def written(tmp_path):
    write_set(tmp_path, _set())
    return tmp_path


def test_round_trip_is_identical_within_file_precision(written):
    back = read_set(written)
    for a, b in zip(_set().records, back.records):
        assert (a.id, a.kind, a.part, a.response, a.reference, a.rpm, a.role) == \
            (b.id, b.kind, b.part, b.response, b.reference, b.rpm, b.role)
        np.testing.assert_allclose(b.x, a.x, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(b.data, a.data, rtol=1e-11, atol=1e-13 * np.abs(a.data).max())
    assert back.nodes["accelerometer"][1] == pytest.approx(NODES["accelerometer"][1])


def test_a_written_file_reads_in_plain_pyuff(written):
    sets = pyuff.UFF(str(written / "frf.uff")).read_sets()
    sets = [sets] if isinstance(sets, dict) else sets
    d58 = [s for s in sets if s["type"] == 58][0]
    assert d58["func_type"] == 4 and d58["ordinate_axis_units_lab"] == "m/s^2"
    assert np.iscomplexobj(d58["data"]) and d58["data"].size == 6401


def test_the_check_command_prints_the_table(written, capsys):
    assert io_main(["check", str(written)]) == 0
    out = capsys.readouterr().out
    assert "KT/frf" in out and "heldout" in out and out.strip().endswith("ok")


def _rewrite(folder, name, edit):
    path = folder / name
    path.write_text(edit(path.read_text()))


def _expect(folder, *patterns):
    with pytest.raises(MeasurementError) as err:
        read_set(folder)
    for p in patterns:
        assert re.search(p, str(err.value)), str(err.value)


def test_truncated_file(written):
    text = (written / "frf.uff").read_text()
    (written / "frf.uff").write_text(text[: len(text) // 2])
    _expect(written, r"frf\.uff")


def test_nan_in_data(written):
    _rewrite(written, "spectrum.uff", _nan_first_value)
    _expect(written, r"spectrum\.uff", r"S1", r"NaN")


def _nan_first_value(text):
    lines = text.split("\n")
    # the data block of the first dataset 58 starts 12 lines after its "58" header
    start = next(i for i, ln in enumerate(lines) if ln.strip() == "58")
    row = lines[start + 12]
    lines[start + 12] = f"{'NaN':>20}" + row[20:]      # same fixed-width field
    return "\n".join(lines)


def test_unknown_function_type(written):
    _rewrite(written, "frf.uff", lambda t: t.replace("\n    4         0", "\n   99         0", 1))
    _expect(written, r"frf\.uff", r"KT/frf", r"func_type")


def test_function_type_disagreeing_with_the_manifest(written):
    _rewrite(written, "manifest.toml", lambda t: t.replace('kind = "frf"', 'kind = "coherence"', 1))
    _expect(written, r"func_type", r"manifest says coherence")


@pytest.mark.parametrize("label", ["g", "mm/s^2"])
def test_unit_mismatch(written, label):
    _rewrite(written, "spectrum.uff", lambda t: t.replace("m/s^2               ",
                                                          f"{label:<20}", 1))
    _expect(written, r"spectrum\.uff", r"ordinate_axis_units_lab", re.escape(repr(label)))


def test_millimetre_file_with_dataset_164_is_converted(written):
    # a real export in mm: dataset 164 length factor 1000 and mm/s^2 labels → SI
    def to_mm(t):
        t = t.replace("1.0000000000000000D+00   1.0000000000000000D+00",
                      "1.0000000000000000D+03   1.0000000000000000D+00", 1)
        return t.replace("m/s^2               ", "mm/s^2              ")
    before = read_set(written).get("S1").data
    _rewrite(written, "spectrum.uff", to_mm)
    after = read_set(written).get("S1").data
    np.testing.assert_allclose(after, before / 1000.0, rtol=1e-12)


def test_wrong_frequency_grid(written):
    _rewrite(written, "frf.uff", lambda t: t.replace("  5.00000e-01  0.00000e+00", " -5.00000e-01  0.00000e+00", 1))
    _expect(written, r"frf\.uff", r"KT/frf", r"abscissa")


def test_coherence_on_a_different_grid_than_its_frf(written):
    _rewrite(written, "coherence.uff", lambda t: t.replace("  5.00000e-01  0.00000e+00", "  2.50000e-01  0.00000e+00", 1))
    _expect(written, r"KT/coh", r"grid")


def test_unknown_node_or_direction(written):
    _rewrite(written, "manifest.toml", lambda t: t.replace('response = "KT hammer:z"',
                                                          'response = "KT seat:z"', 1))
    _expect(written, r"records\[0\]", r"unknown node 'KT seat'")
    write_set(written, _set())
    _rewrite(written, "manifest.toml", lambda t: t.replace('response = "KT hammer:z"',
                                                          'response = "KT hammer:r"', 1))
    _expect(written, r"records\[0\]", r"unknown direction 'r'")


def test_node_number_disagreeing_with_the_record(written):
    _rewrite(written, "manifest.toml", lambda t: t.replace('"KT hammer" = 1', '"KT hammer" = 2')
             .replace('"accelerometer" = 2', '"accelerometer" = 1'))
    _expect(written, r"frf\.uff", r"rsp_node")


def test_duplicate_records(written):
    text = (written / "manifest.toml").read_text()
    block = text[text.index("[[records]]"):text.index("[[records]]", text.index("[[records]]") + 1)]
    (written / "manifest.toml").write_text(text + "\n" + block.replace('id = "KT/frf"', 'id = "KT/frf2"'))
    _expect(written, r"duplicates record 'KT/frf'")
    (written / "manifest.toml").write_text(text + "\n" + block)
    _expect(written, r"duplicate id 'KT/frf'")


def test_check_command_fails_with_one_line(written, capsys):
    _rewrite(written, "manifest.toml", lambda t: t.replace('role = "fit"', 'role = "train"', 1))
    from motorjax.cli import run
    assert run(io_main, ["check", str(written)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "role" in err and "\n" not in err


def test_a_coherence_outside_0_1_is_an_error_not_clipped(tmp_path):
    """γ² is a ratio of spectra in [0, 1]; a value of 1.2 means a broken estimator or a
    mislabelled record. It is refused, naming the record and field (never clipped)."""
    mset = _set()
    recs = list(mset.records)
    coh = recs[1]
    recs[1] = Record(coh.id, coh.kind, coh.part, coh.response, coh.reference, coh.rpm,
                     coh.role, coh.x, np.where(coh.x == 100.0, 1.2, coh.data))
    write_set(tmp_path, MeasurementSet(mset.name, tuple(recs), mset.nodes, True, "bad"))
    _expect(tmp_path, r"coherence\.uff", r"KT/coh", r"field data", r"within \[0, 1\]", r"1\.2")


def test_the_window_time_constant_and_a_multiline_description_round_trip(tmp_path):
    """exponential_window_s (optional) survives the manifest; a description with line
    breaks and quotes is escaped, not written as broken TOML."""
    import dataclasses
    mset = dataclasses.replace(_set(), description='line 1\nline "2"\t\\ end',
                               exponential_window_s=0.217)
    write_set(tmp_path, mset)
    back = read_set(tmp_path)
    assert back.exponential_window_s == 0.217
    assert back.description == mset.description
    text = (tmp_path / "manifest.toml").read_text()
    (tmp_path / "manifest.toml").write_text(text.replace("exponential_window_s = 0.217",
                                                         "exponential_window_s = -1.0"))
    with pytest.raises(MeasurementError, match="exponential_window_s must be"):
        read_set(tmp_path)
