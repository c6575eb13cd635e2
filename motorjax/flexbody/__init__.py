"""Housing flexbody: covers + stator from FE to a differentiable modal body.

==================  ==================================================================
module              role
==================  ==================================================================
``fe``              the simplified housing geometry, its hexahedral FE lattice (offline)
``reduce``          parametric Craig–Bampton reduction, reduced-model files, full-FE checks
``mesh``            a user's mesh (Gmsh, Abaqus, Nastran via meshio): materials, interface
``mesh_part``       a config's ``[[housing.parts]]``: read, assemble and reduce a mesh part
``lattice_export``  the built-in covers written as a Gmsh mesh and its part table
``parametric``      ParametricFlexbody: the reduced eigenproblem in JAX, energy shares
``modal``           ModalBody: modes at named nodes, FRFs, point masses; the assumed housing
``nodes``           the interface node names shared across the package
``housing``         a config's reduced parts and the motor's housing (FEHousing)
``calibration``     moduli from measured natural frequencies (LM, explicit pairing)
``build``           ``python -m motorjax.flexbody.build``: mesh, reduce, write the files
``calibrate``       ``python -m motorjax.flexbody.calibrate``: the calibration command
``__main__``        ``python -m motorjax.flexbody``: a part's modes, FRFs, energies
==================  ==================================================================
"""

from motorjax.flexbody.modal import ModalBody, housing_from_config

__all__ = ["ModalBody", "housing_from_config"]
