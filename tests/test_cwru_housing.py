"""The CWRU test motor's housing from its parametric CAD script: gmsh meshes it, the
mesh build reduces it, and the reduced modes are the full FE model's."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motorjax.flexbody.mesh_part import build_mesh_part, mesh_parts
from motorjax.flexbody.mesh import InterfaceSpec, assemble_mesh, bind_interface
from motorjax.flexbody.parametric import ParametricFlexbody
from motorjax.flexbody.reduce import constrained_matrices, natural_frequencies_full

ROOT = Path(__file__).resolve().parents[1]
CAD = ROOT / "configs" / "cwru" / "frame_cad.py"
PARTS = ROOT / "configs" / "cwru" / "housing.toml"
SIZE = "0.03"        # a coarse mesh (12 600 DOFs): the method is under test, not the mesh


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    out = tmp_path_factory.mktemp("cwru")
    run = subprocess.run([sys.executable, str(CAD), str(out / "frame.msh"), "--size", SIZE],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    (part,) = mesh_parts(PARTS)
    reduced, um = build_mesh_part(part, str(PARTS), out / "frame.msh")
    return part, reduced, um


@pytest.mark.slow
def test_the_cad_script_meshes_every_group_the_part_table_names(frame):
    part, reduced, um = frame
    assert um.cell_type == "tetra10"
    assert set(um.blocks) == {"shell", "core", "shields"}
    assert reduced.node_names == tuple(i.name for i in part.interfaces)
    assert {n for n, s in um.node_sets.items() if s.size > 1} == {"DE seat", "FE seat"}


@pytest.mark.slow
def test_the_mass_is_the_cad_volumes_times_the_densities(frame):
    """Rigid translation's mass: Σ ρ_m V_m over the CAD's solids (cylinders: π (r_o² −
    r_i²) h), within 1 % (the tetrahedra chord the curved faces)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("frame_cad", CAD)
    cad = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cad)
    part, reduced, _ = frame
    rho = {m.name: m.density_kg_m3 for m in part.materials}
    ring = lambda ro, ri, h: np.pi * (ro ** 2 - ri ** 2) * h  # noqa: E731
    shields = sum(ring(cad.R_OUT, 0.0, cad.T_SHIELD) - np.pi * r ** 2 * cad.T_SHIELD
                  + ring(r + cad.HUB_WALL, r, cad.HUB) - ring(r + cad.HUB_WALL, r, cad.T_SHIELD)
                  for r in cad.BORE.values())
    expected = (rho["shell"] * ring(cad.R_OUT, cad.R_IN, cad.L)
                + rho["core"] * ring(cad.R_IN, cad.R_BORE, cad.L_CORE) + rho["shields"] * shields)
    k, m = reduced.matrices(reduced.nominal_modulus, reduced.nominal_density)
    mass = reduced.rigid[:, 0] @ m @ reduced.rigid[:, 0]
    assert mass == pytest.approx(expected, rel=0.01)


@pytest.mark.slow
def test_the_reduced_modes_are_the_full_fe_modes_below_6_khz(frame):
    """The same RBE2 seats on the full FE model (scipy eigsh): within 0.5 % (the
    reduction's accuracy target, docs/theory/flexbody.md), at the nominal moduli, to 6 kHz (the
    CWRU drive-end records' 12 kHz sampling; the housing's first mode is near 3 kHz)."""
    part, reduced, um = frame
    from motorjax.flexbody.fe import Material

    materials = {m.name: Material(m.modulus_pa, m.poisson_ratio, m.density_kg_m3)
                 for m in part.materials}
    fe = assemble_mesh(um, "frame", materials, {m.name: m.group or m.name for m in part.materials})
    nodes = bind_interface(fe, um, [InterfaceSpec(i.name, i.kind, i.node_group or i.name)
                                    for i in part.interfaces])
    k, m = constrained_matrices(fe, nodes, materials)
    full = natural_frequencies_full(k, m, 24)[6:]
    pf = ParametricFlexbody.from_reduced(reduced)
    e = np.array([reduced.nominal_modulus[x] for x in pf.materials])
    r = np.array([reduced.nominal_density[x] for x in pf.materials])
    red = np.asarray(pf.natural_frequencies_hz(e, r, full.size))
    band = full < 6000.0
    assert band.sum() >= 3
    np.testing.assert_allclose(red[band], full[band], rtol=0.005)


@pytest.mark.slow
def test_the_build_command_makes_the_shipped_frame(frame, tmp_path):
    """``python -m motorjax.flexbody.build --config configs/cwru/cwru.toml`` on the CAD
    script's mesh gives the shipped data/cwru_housing/frame.npz: the same nodes, and
    free-free modes within 0.5 % (the reduction's accuracy target, docs/theory/flexbody.md; a
    rebuild on another machine differs by up to 4e-5: ARPACK's start vectors and the
    enrichment's SVD)."""
    from motorjax.flexbody.reduce import load_reduced

    mesh = tmp_path / "frame.msh"
    subprocess.run([sys.executable, str(CAD), str(mesh), "--size", SIZE], check=True,
                   capture_output=True)
    run = subprocess.run([sys.executable, "-m", "motorjax.flexbody.build", "--config",
                          str(ROOT / "configs" / "cwru" / "cwru.toml"), "--mesh", str(mesh),
                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    built, shipped = (load_reduced(p / "frame.npz") for p in
                      (tmp_path / "out", ROOT / "data" / "cwru_housing"))
    assert built.node_names == shipped.node_names
    np.testing.assert_allclose(built.node_positions, shipped.node_positions, atol=1e-12)
    modes = []
    for red in (built, shipped):
        pf = ParametricFlexbody.from_reduced(red)
        e = np.array([red.nominal_modulus[x] for x in pf.materials])
        r = np.array([red.nominal_density[x] for x in pf.materials])
        modes.append(np.asarray(pf.natural_frequencies_hz(e, r, 30))[6:])
    np.testing.assert_allclose(modes[0], modes[1], rtol=0.005)
