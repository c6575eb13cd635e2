"""Real exports (tests/data/uff_real/, sources in its README): each file reads as pyuff
reads it, or as its ASCII twin where pyuff misreads it, or is refused naming the file,
dataset, line or record, and field, for a reason that is right."""

import contextlib
import io
import shutil
from pathlib import Path

import numpy as np
import pytest

from helpers import run_cli
from motorjax.io import MeasurementError, read_set, uff
from motorjax.io.__main__ import main as io_main
from motorjax.io.frames import global_direction, systems

REAL = Path(__file__).resolve().parent / "data" / "uff_real"
PY, JL = REAL / "pyuff", REAL / "UFFFiles.jl"
HEADER_58 = ("func_type", "rsp_node", "rsp_dir", "ref_node", "ref_dir", "num_pts",
             "abscissa_spacing", "ord_data_type")
SAME_AS_PYUFF = [
    PY / "binary8byte.uff",                         # 58b time, little endian, double
    PY / "non_ascii_header.uff",                    # latin-1 ², "%12.5e " fields
    PY / "time-history-not-all-columns-filled.uff",
    PY / "sample_dataset58_psd.uff",                # function type 9, spacing 0, even x
    PY / "TestLab 161 164 18 15 82.uff",            # 164 without temp mode, 18, 15
    PY / "mesh_Oros-modal_uff15_uff2412.uff",       # 15 in mm without 164, 18
    JL / "dataset58_case1_ascii.unv", JL / "dataset58_case1_binary.unv",
    JL / "dataset58_case3_ascii.unv", JL / "dataset58_case3_binary.unv",
    JL / "dataset58_case7_binary.unv",
    JL / "dataset58_ufb.ufb",                       # two 58b blocks, header fields unpadded
    JL / "dataset18.unv", JL / "dataset164.unv", JL / "dataset15.unv",
]


def _pyuff(path) -> list[dict]:
    import pyuff

    with contextlib.redirect_stdout(io.StringIO()):
        sets = pyuff.UFF(str(path)).read_sets()
    return [sets] if isinstance(sets, dict) else list(sets)


def _quiet_read(path) -> list[dict]:
    with contextlib.redirect_stdout(io.StringIO()):
        return uff.read_uff(path)


@pytest.mark.parametrize("path", SAME_AS_PYUFF, ids=lambda p: p.name)
def test_a_real_export_reads_as_pyuff_reads_it(path):
    ours, theirs = _quiet_read(path), _pyuff(path)
    assert [d["type"] for d in ours] == [d["type"] for d in theirs]
    for a, b in zip(ours, theirs):
        if a["type"] == 58:
            assert all(a[k] == b[k] for k in HEADER_58)
            assert len(a["data"]) == a["num_pts"]
            assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["data"], b["data"])
            if "\ufffd" not in b["ordinate_axis_units_lab"]:     # pyuff's UTF-8 decode
                assert a["ordinate_axis_units_lab"] == b["ordinate_axis_units_lab"].strip()
        elif a["type"] == 15:
            for k in ("node_nums", "def_cs", "disp_cs", "x", "y", "z"):
                assert np.array_equal(a[k], b[k])


@pytest.mark.parametrize("case", [6, 8])
def test_binary_58b_with_an_uneven_abscissa_reads_as_its_ascii_twin_where_pyuff_misreads(case):
    """UFFFiles.jl writes the same FRF as ASCII and as 58b. With an uneven abscissa the
    58b x values are single precision (4 bytes, as E13.5 in ASCII) before each double
    ordinate: pyuff reads them at 8 bytes and gets 1201 of 1602 (or 667 of 801) points.
    Ours equal the twin to the ASCII's digits: E20.12 (5e-13) and E13.5 (5e-6)."""
    binary, = [d for d in _quiet_read(JL / f"dataset58_case{case}_binary.unv") if d["type"] == 58]
    ascii_, = [d for d in _quiet_read(JL / f"dataset58_case{case}_ascii.unv") if d["type"] == 58]
    theirs, = [d for d in _pyuff(JL / f"dataset58_case{case}_binary.unv") if d["type"] == 58]
    assert len(theirs["data"]) < theirs["num_pts"]
    assert binary["num_pts"] == len(binary["data"]) == len(ascii_["data"])
    np.testing.assert_allclose(binary["data"], ascii_["data"], rtol=5e-13, atol=0)
    np.testing.assert_allclose(binary["x"], ascii_["x"], rtol=5e-6, atol=1e-30)


REFUSED = {
    JL / "dataset58_coh.unv": r"dataset58_coh\.unv: dataset 58 #0 \(Coherence\) \(line 280\) "
                              r"field data: .* after the line's 4 values",
    JL / "dataset58_nospacing.uff": r"dataset58_nospacing\.uff: dataset 58 #0 .*\(line 9\) "
                                    r"record 7 field num_pts: '    66    '",
    PY / "mesh_test_uff2412_mixed.uff": r"mesh_test_uff2412_mixed\.uff: dataset 15 #0 \(line 10\) "
                                        r"field x: .* an integer where the E format needs a "
                                        r"decimal point",
    PY / "dataset_milestone_in_header.uff": r"dataset 58 #0 .* field num_pts: 2508876 points "
                                            r"announced, the data lines end 2508834 values short",
}


@pytest.mark.parametrize("path", list(REFUSED), ids=lambda p: p.name)
def test_a_real_export_that_cannot_be_read_right_is_refused_naming_where(path):
    with pytest.raises(uff.UFFError, match=REFUSED[path]):
        _quiet_read(path)


def test_a_zero_padded_last_line_stays_a_refusal_because_pyuff_reads_extra_points():
    d, = _pyuff(JL / "dataset58_coh.unv")
    assert len(d["data"]) == d["num_pts"] + 2


def test_unit_labels_are_read_from_the_files_bytes_latin1_or_utf8():
    """non_ascii_header.uff writes its FRF unit whole, with a latin-1 ² (byte 0xB2),
    which pyuff turns into U+FFFD; the time history writes m/s² in UTF-8."""
    frf, = [d for d in _quiet_read(PY / "non_ascii_header.uff") if d["type"] == 58]
    assert frf["ordinate_axis_units_lab"] == "(1/N)*(m/s²)"
    assert np.array_equal(uff.ordinate_si(frf, "frf", (1.0, 1.0), "f", has_164=False),
                          frf["data"])
    time, = [d for d in _quiet_read(PY / "time-history-not-all-columns-filled.uff")
             if d["type"] == 58]
    assert time["ordinate_axis_units_lab"] == "m/s²"
    g, = [d for d in _quiet_read(PY / "binary8byte.uff") if d["type"] == 58]
    with pytest.raises(uff.UFFError, match=r"field ordinate_axis_units_lab = 'g'.*not converted "
                                           r"unless the manifest's record says convert_g"):
        uff.ordinate_si(g, "time", (1.0, 1.0), "f", has_164=False)
    assert np.array_equal(uff.ordinate_si(g, "time", (1.0, 1.0), "f", has_164=False,
                                          convert_g=True), 9.80665 * g["data"])


@pytest.mark.parametrize("label, den", [("m/s^2", "N"), ("m/s2", "N"), ("m/s²", "N"),
                                        ("(m/s^2)/N", "NONE"), ("m/s²/N", "NONE"),
                                        ("(1/N)*(m/s^2)", ""), ("(m/s²)*(1/N)", "NONE")])
def test_the_common_frf_unit_spellings_read_as_m_s2_per_n(label, den):
    rec = {"data": np.ones(3, complex), "ordinate_axis_units_lab": label,
           "orddenom_axis_units_lab": den}
    assert np.array_equal(uff.ordinate_si(rec, "frf", (1.0, 1.0), "f"), np.ones(3))


@pytest.mark.parametrize("label, den", [("m/s", "N"), ("in/s^2", "N"), ("m/s^2", "lbf"),
                                        ("(1/N)*(m/s^2)", "N"), ("NONE", "N")])
def test_other_frf_unit_labels_are_errors_naming_them(label, den):
    rec = {"data": np.ones(3, complex), "ordinate_axis_units_lab": label,
           "orddenom_axis_units_lab": den}
    with pytest.raises(uff.UFFError, match=r"field (ordinate|orddenom)_axis_units_lab"):
        uff.ordinate_si(rec, "frf", (1.0, 1.0), "f", declared="m/s^2/N")


def test_the_psd_export_names_its_function_type_and_its_even_uneven_abscissa_reads():
    psd, = [d for d in _quiet_read(PY / "sample_dataset58_psd.uff") if d["type"] == 58]
    assert psd["abscissa_spacing"] == 0 and psd["func_type"] == 9
    x = uff.abscissa(psd, "f")
    assert np.array_equal(x, psd["x"]) and np.ptp(np.diff(x)) <= 1e-6 * np.diff(x).max()
    assert uff.FUNCTION_NAMES[9] == "power spectral density"
    uneven = dict(psd, x=psd["x"] ** 1.01)
    with pytest.raises(uff.UFFError, match="abscissa_spacing = 0 .* not evenly spaced"):
        uff.abscissa(uneven, "f")


def test_testlab_displacement_systems_turn_local_axes_into_signed_global_ones():
    """Test.Lab's system 1 (node 1) has local x along −X, y along +Y, z along −Z."""
    sets = _quiet_read(PY / "TestLab 161 164 18 15 82.uff")
    cs = systems(sets, "f")
    assert [global_direction(cs, 1, k, "f") for k in (1, 2, 3)] == \
        [("x", -1.0), ("y", 1.0), ("z", -1.0)]
    coords = uff.coordinates_si(sets, "f")
    assert coords[1] == pytest.approx((-2.4, -0.95, 0.0))      # def_cs 0: global, m (164)


def _set_with_nodes_file(tmp_path, nodes_file: Path, response: str, manifest_extra: str = ""):
    """A set whose nodes file is a real export and whose one FRF (written here) is
    measured at node 1, file direction 1, referenced at node 2 direction 3."""
    folder = tmp_path / "set"
    folder.mkdir(parents=True)
    shutil.copyfile(nodes_file, folder / "nodes.uff")
    f = np.arange(0.0, 10.0)
    frf = uff.dataset_58("frf", "frf", f, (1.0 + 2.0j) * np.ones(f.size), rsp_node=1, rsp_dir=1,
                         ref_node=2, ref_dir=3)
    uff.write_uff(folder / "frf.uff", [uff.dataset_164_si(), frf])
    (folder / "manifest.toml").write_text(
        f'name = "t"\nnodes_file = "nodes.uff"\n{manifest_extra}\n[nodes]\n"n1" = 1\n"n2" = 2\n\n'
        f'[[records]]\nid = "r"\nfile = "frf.uff"\nindex = 0\nkind = "frf"\npart = "KT"\n'
        f'response = "{response}"\nreference = "n2:z"\nrole = "fit"\n')
    return folder


def test_a_record_at_a_node_with_a_flipped_local_axis_reads_with_its_global_sign(tmp_path):
    """Node 1's file direction 1 is global −X, node 2's direction 3 is global −Z: the
    FRF in the global frame is (−1)(−1) = +1 times the file's; the manifest names the
    global directions, and a manifest that names the file's local one is an error."""
    folder = _set_with_nodes_file(tmp_path, PY / "TestLab 161 164 18 15 82.uff", "n1:x")
    rec, = read_set(folder).records
    assert np.array_equal(rec.data, (1.0 + 2.0j) * np.ones(10))
    wrong = _set_with_nodes_file(tmp_path / "b", PY / "TestLab 161 164 18 15 82.uff", "n1:y")
    with pytest.raises(MeasurementError, match=r"field rsp_dir = 1 \(global -X\); the "
                                               r"manifest says n1:y"):
        read_set(wrong)


def test_geometry_without_units_is_refused_or_read_with_the_manifests_length_unit(tmp_path):
    """The OROS export has node coordinates in mm and no dataset 164."""
    oros = PY / "mesh_Oros-modal_uff15_uff2412.uff"
    folder = _set_with_nodes_file(tmp_path, oros, "n1:x")
    with pytest.raises(MeasurementError, match=r"nodes\.uff: dataset 15 #0: node coordinates "
                                               r"without a dataset 164.*length_unit"):
        read_set(folder)
    folder = _set_with_nodes_file(tmp_path / "mm", oros, "n1:x", 'length_unit = "mm"')
    node15 = next(d for d in _pyuff(oros) if d["type"] == 15)
    k = list(node15["node_nums"]).index(1)
    assert read_set(folder).nodes["n1"][1] == pytest.approx(
        (node15["x"][k] / 1000, node15["y"][k] / 1000, node15["z"][k] / 1000))


def test_the_check_command_prints_the_table_of_real_58b_frfs():
    """Two real binary FRFs (complex single and double) with a hand-written manifest
    that states the unit their files leave as NONE."""
    code, out, err = run_cli(io_main, "check", REAL / "58b_frf_set")
    assert code == 0, err
    assert "case3/frf  frf   KT" in out and "801" in out and "m/s^2/N" in out
    a, b = read_set(REAL / "58b_frf_set").records
    theirs = [d for d in _pyuff(REAL / "58b_frf_set" / "dataset58_case3_binary.unv")
              if d["type"] == 58][0]
    assert np.array_equal(a.data, theirs["data"]) and np.iscomplexobj(b.data)


def test_a_58b_delimiter_on_its_own_line_reads_the_same_and_a_wrong_byte_count_is_refused(
        tmp_path):
    """Test.Lab closes a 58b block with CR LF and then ``    -1``; pyuff, UFFFiles.jl and
    binary8byte.uff put the ``-1`` right after the last byte. Both read alike. One byte
    fewer than the ID line announces leaves the delimiter misplaced: an error naming the
    dataset and the field."""
    raw = (PY / "binary8byte.uff").read_bytes()
    end = raw.rindex(b"    -1")
    own_line = tmp_path / "own_line.uff"
    own_line.write_bytes(raw[:end] + b"\r\n" + raw[end:])
    a, = [d for d in _quiet_read(PY / "binary8byte.uff") if d["type"] == 58]
    b, = [d for d in _quiet_read(own_line) if d["type"] == 58]
    assert np.array_equal(a["data"], b["data"]) and np.array_equal(a["x"], b["x"])
    short = tmp_path / "short.uff"
    short.write_bytes(raw[:end - 1] + raw[end:])
    with pytest.raises(uff.UFFError, match=r"short\.uff: dataset 58 #0 \(line \d+\): .* after "
                                           r"the 2000 data bytes; expected the closing '-1' "
                                           r"\(field n_bytes or num_pts is wrong\)"):
        _quiet_read(short)


def test_frame_errors_name_the_node_and_the_system():
    """A rotated displacement system, a node in a system no dataset 18 defines, and a
    system of dataset 2420 (not applied) are errors, each naming node and system."""
    from motorjax.io.frames import FrameError, to_global

    d18 = {"type": 18, "cs_num": [5], "cs_type": [0], "ref_cs_num": [0],
           "ref_o": [[0.0, 0.0, 0.0]], "x_point": [[1.0, 1.0, 0.0]], "xz_point": [[0.0, 0.0, 1.0]]}
    cs = systems([d18], "f")
    with pytest.raises(FrameError, match=r"node 7.*system 5's local x axis is 45° off"):
        global_direction(cs, 5, 1, "f: node 7")
    with pytest.raises(FrameError, match=r"node 3: field def_cs = 9; no dataset 18 defines "
                                         r"coordinate system 9"):
        to_global(cs, 9, (0.0, 0.0, 0.0), "f: node 3")
    with pytest.raises(FrameError, match=r"coordinate system 4 is defined by a dataset 2420"):
        systems([{"type": 18, "cs_num": [6], "cs_type": [0], "ref_cs_num": [4],
                  "ref_o": [[0.0] * 3], "x_point": [[1.0, 0, 0]], "xz_point": [[0, 0, 1.0]]},
                 {"type": 2420, "CS_sys_labels": [4]}], "f")
