"""A housing part from the user's own mesh: the built-in lattice written as a Gmsh mesh
and built back gives the same reduced modes; malformed meshes and part tables are
refused with one line naming what is wrong."""

import numpy as np
import pytest

from motorjax.flexbody.fe import HousingGeometry, build_lattice
from motorjax.flexbody.lattice_export import part_table, write_lattice_msh
from motorjax.flexbody.mesh_part import build_mesh_part, mesh_parts
from motorjax.flexbody.parametric import ParametricFlexbody
from motorjax.flexbody.reduce import InterfaceNode, interface_nodes

COARSE = HousingGeometry(theta_cells_per_pitch=4, tooth_cells=2)


def _hz(reduced, n=12):
    pf = ParametricFlexbody.from_reduced(reduced)
    e = np.array([reduced.nominal_modulus[m] for m in pf.materials])
    rho = np.array([reduced.nominal_density[m] for m in pf.materials])
    return np.asarray(pf.natural_frequencies_hz(e, rho, n))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The KT cover with its hammer and rim points and a seat ring on its bore."""
    out = tmp_path_factory.mktemp("kt")
    g = COARSE
    seat = InterfaceNode("KT seat", (0.0, 0.0, build_lattice(g).z_marks["kt_seat_z"]), True)
    nodes = interface_nodes(g, "KT") + [seat]
    modulus = {"KT": 5.0e10, "KT skirt": 4.0e9}        # the Atlas' calibrated KT, rounded
    density = {"KT": 2430.0, "KT skirt": 2430.0}       # 0.350 kg over the cover's volume
    ranges = {"KT": (2e9, 105e9)}
    bound = write_lattice_msh(g, "KT", out / "KT.msh", nodes)
    (out / "part.toml").write_text(part_table("KT", "KT.msh", modulus, density, ranges, nodes,
                                              n_modes=20, max_enrichment=None))
    return out, g, bound, modulus, density, ranges


def test_the_exported_mesh_reduces_to_the_lattice_modes(exported):
    out, g, bound, modulus, density, ranges = exported
    from motorjax.flexbody.fe import assemble
    from motorjax.flexbody.reduce import craig_bampton

    fe = assemble(g, "KT")
    lattice = craig_bampton(fe, bound, {m: modulus[m] for m in fe.stiffness},
                            {m: density[m] for m in fe.mass}, ranges, n_modes=20)
    (part,) = mesh_parts(out / "part.toml")
    reduced, um = build_mesh_part(part, str(out / "part.toml"))
    assert um.cell_type == "hexahedron27"
    assert reduced.node_names == lattice.node_names
    f_lat, f_mesh = _hz(lattice), _hz(reduced)
    assert f_lat[0] > 500.0                       # elastic modes, not rigid ones
    np.testing.assert_allclose(f_mesh, f_lat, rtol=0.005)   # issue 41: within 0.5 %


BAR = (0.200, 0.010, 0.010)           # steel bar [m]: length, width, height
STEEL = {"modulus_pa": 210e9, "poisson_ratio": 0.30, "density_kg_m3": 7850.0}


def _gmsh_bar(path, order=2, size=0.005):
    """A bar meshed by gmsh (10-node tetrahedra), physical volume "bar", a physical
    point "tip" at a corner, a physical surface "end" on the x = 0 face."""
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("bar")
        vol = gmsh.model.occ.addBox(0, 0, 0, *BAR)
        gmsh.model.occ.synchronize()
        faces = gmsh.model.getEntities(2)
        end = [t for d, t in faces
               if abs(gmsh.model.occ.getCenterOfMass(d, t)[0]) < 1e-9]
        corner = [t for d, t in gmsh.model.getEntities(0)
                  if np.allclose(gmsh.model.getValue(0, t, []), (BAR[0], BAR[1], BAR[2]))]
        gmsh.model.addPhysicalGroup(3, [vol], name="bar")
        gmsh.model.addPhysicalGroup(2, end, name="end")
        gmsh.model.addPhysicalGroup(0, corner, name="tip")
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


def _bar_toml(mesh_file, materials=None, interfaces=None, extra=""):
    materials = materials or [{"name": "steel", "group": "bar", **STEEL}]
    interfaces = interfaces or [{"name": "tip", "kind": "point"},
                                {"name": "end", "kind": "ring"}]

    def tables(key, items):
        out = []
        for it in items:
            out.append(f"[[housing.parts.{key}]]")
            out += [f"{k} = {v!r}".replace("'", '"') for k, v in it.items()]
        return out
    return "\n".join([f'[[housing.parts]]\nname = "bar"\nmesh_file = "{mesh_file}"\n'
                      f"n_modes = 12\n{extra}", *tables("materials", materials),
                      *tables("interfaces", interfaces)]) + "\n"


@pytest.fixture(scope="module")
def bar(tmp_path_factory):
    out = tmp_path_factory.mktemp("bar")
    _gmsh_bar(out / "bar.msh")
    (out / "bar.toml").write_text(_bar_toml("bar.msh"))
    return out


def test_a_gmsh_tetra10_bar_has_the_beam_theory_bending_frequency(bar):
    """Free-free bending, Euler–Bernoulli: f1 = 4.730² / (2π L²) · √(E I / (ρ A)). Shear
    and rotary inertia lower it by ~0.4 % at L/h = 20 (Timoshenko; Han, Benaroya & Wei,
    J. Sound Vib. 225, 1999), and a P2 mesh of two elements across the section is stiff
    by about as much: within 1.5 %. The end face is an RBE2 ring (plane sections stay
    plane in beam theory too)."""
    (part,) = mesh_parts(bar / "bar.toml")
    reduced, um = build_mesh_part(part, str(bar / "bar.toml"))
    assert um.cell_type == "tetra10"
    length, h = BAR[0], BAR[2]
    e, rho = STEEL["modulus_pa"], STEEL["density_kg_m3"]
    f1 = 4.730 ** 2 / (2 * np.pi * length ** 2) * np.sqrt(e * h ** 2 / (12 * rho))
    f = _hz(reduced, 4)
    assert f[0] == pytest.approx(f1, rel=0.015)
    assert f[1] == pytest.approx(f1, rel=0.015)            # the other plane (square bar)


@pytest.mark.parametrize("fmt,suffix", [("abaqus", ".inp"), ("nastran", ".bdf")])
def test_abaqus_and_nastran_files_of_the_same_mesh_give_the_same_modes(bar, tmp_path, fmt,
                                                                       suffix):
    """The gmsh bar written by meshio as Abaqus (ELSET, NSET) and Nastran (PSOLID 1, the
    interface by GRID ids) reduces to the same modes as the .msh."""
    import meshio

    m = meshio.read(bar / "bar.msh")
    tets = np.concatenate([c.data for c in m.cells if c.type == "tetra10"])

    def group(name):
        return np.unique(np.concatenate([c.data.ravel() for c, s in
                                         zip(m.cells, m.cell_sets[name])
                                         if s is not None and len(s)]))
    tip, end = group("tip"), group("end")
    if fmt == "abaqus":
        out = meshio.Mesh(m.points, [("tetra10", tets)],
                          cell_sets={"bar": [np.arange(len(tets))]},
                          point_sets={"tip": tip, "end": end})
        toml = _bar_toml(f"bar{suffix}")
    else:       # meshio numbers the GRIDs 1, 2, ... in point order
        out = meshio.Mesh(m.points, [("tetra10", tets)],
                          cell_data={"nastran:ref": [np.ones(len(tets), dtype=int)]})
        toml = _bar_toml(f"bar{suffix}",
                         materials=[{"name": "steel", "group": "PSOLID 1", **STEEL}],
                         interfaces=[{"name": "tip", "kind": "point",
                                      "node_ids": [int(tip[0]) + 1]},
                                     {"name": "end", "kind": "ring",
                                      "node_ids": [int(i) + 1 for i in end]}])
    meshio.write(tmp_path / f"bar{suffix}", out, file_format=fmt)
    (tmp_path / "bar.toml").write_text(toml)
    (part,) = mesh_parts(tmp_path / "bar.toml")
    reduced, um = build_mesh_part(part, "bar.toml")
    (ref_part,) = mesh_parts(bar / "bar.toml")
    ref, _ = build_mesh_part(ref_part, "bar.toml")
    np.testing.assert_allclose(_hz(reduced), _hz(ref), rtol=1e-9)


BAD_CASES = {
    "missing node group": ({"interfaces": [{"name": "DE seat", "kind": "ring"}]},
                           "interface 'DE seat' names node group 'DE seat', which the mesh lacks"),
    "unknown material group": ({"materials": [{"name": "steel", "group": "frame", **STEEL}]},
                               "material 'steel' names element group 'frame', which the mesh lacks"),
    "sensor on no node": ({"interfaces": [{"name": "accel", "kind": "point",
                                           "node_ids": [999999]}]},
                          "interface 'accel': node ids [999999] are not in the mesh"),
    "point with many nodes": ({"interfaces": [{"name": "end", "kind": "point"}]},
                              "interface 'end' is a point but its node group has"),
    "overlapping materials": ({"materials": [{"name": "steel", "group": "bar", **STEEL},
                                             {"name": "iron", "group": "bar", **STEEL}]},
                              "element groups of materials 'steel' and 'iron' overlap"),
    "no density": ({"materials": [{"name": "steel", "group": "bar", "modulus_pa": 2e11,
                                   "poisson_ratio": 0.3}]},
                   "materials ['steel'] have no density_kg_m3 and the part no mass_kg"),
    "interface free to rotate": ({"interfaces": [{"name": "tip", "kind": "point"}]},
                                 "leave the part free to rotate about them"),
    "unknown key": ({"materials": [{"name": "steel", "group": "bar", "youngs": 1, **STEEL}]},
                    "unknown key 'housing.parts[0].materials[0].youngs'"),
}


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_a_malformed_part_is_refused_in_one_line_naming_it(bar, tmp_path, case):
    from motorjax.errors import InputError

    kwargs, message = BAD_CASES[case]
    (tmp_path / "bad.toml").write_text(_bar_toml(str(bar / "bar.msh"), **kwargs))
    with pytest.raises(InputError) as err:
        (part,) = mesh_parts(tmp_path / "bad.toml")
        build_mesh_part(part, str(tmp_path / "bad.toml"))
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_two_parts_of_one_name_and_first_order_meshes_are_refused(bar, tmp_path):
    from motorjax.errors import InputError

    (tmp_path / "twice.toml").write_text(_bar_toml("bar.msh") + _bar_toml("bar.msh"))
    with pytest.raises(InputError, match=r"names \['bar'\] appear more than once"):
        mesh_parts(tmp_path / "twice.toml")
    _gmsh_bar(tmp_path / "linear.msh", order=1)
    (tmp_path / "linear.toml").write_text(_bar_toml("linear.msh"))
    (part,) = mesh_parts(tmp_path / "linear.toml")
    with pytest.raises(InputError, match=r"linear.msh: expected solid cells of one second-order"
                                         r" type .* too stiff in bending"):
        build_mesh_part(part, "linear.toml")
