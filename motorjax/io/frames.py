"""Coordinate systems of a universal file (dataset 18) and what they mean for nodes
(dataset 15) and measurement directions.

A dataset 15 node gives its coordinates in its definition system ``def_cs`` and its
displacements (the directions its records are measured in) in ``disp_cs``; 0 is the
global system. Dataset 18 defines system k by its origin o, a point on its x axis and
a point in its xz plane, in its reference system ``ref_cs_num``:

    e1 = (p_x − o)/|p_x − o|,  e3 ∝ v − (v·e1) e1 with v = p_xz − o,  e2 = e3 × e1,

so that a point with local coordinates ξ is at o + [e1 e2 e3] ξ in the reference
system (I-DEAS Universal File Datasets, dataset 18). Test.Lab writes one such system
per node where a sensor's axes differ from the global ones (local x = −X, z = −Z).

motorjax models measure along the global axes. A record whose node's displacement
system has its axes along ±global axes is turned into the global direction with the
sign it implies; a rotated system, or a cylindrical or spherical one, is an error:
nothing is projected. Dataset 2420 systems (rows of a 4 × 3 matrix, whose reading as
rows or columns the I-DEAS text leaves open) are not applied: a node that refers to one
is an error naming the node and the system.
"""

from __future__ import annotations

import numpy as np

from motorjax.errors import InputError

CARTESIAN = 0
AXIS_TOLERANCE = 1e-6     # direction cosines of a ±global axis: single precision writes
                          # cos 90° as −4.4e−8
AXES = "xyz"


class FrameError(InputError):
    """A coordinate system motorjax cannot take its nodes or directions through."""


def systems(datasets: list[dict], where: str) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Coordinate system number → (origin (3,), rotation (3, 3) whose columns are
    e1, e2, e3), both in the global system, from the file's datasets 18."""
    local = {}
    for d in datasets:
        if d.get("type") != 18:
            continue
        for k in range(len(d["cs_num"])):
            num, kind = int(d["cs_num"][k]), int(d["cs_type"][k])
            at = f"{where}: dataset 18 coordinate system {num}"
            if kind != CARTESIAN:
                raise FrameError(f"{at}: field cs_type = {kind}; motorjax takes Cartesian "
                                 "systems (0) only")
            o = np.asarray(d["ref_o"][k], float)
            e1 = np.asarray(d["x_point"][k], float) - o
            v = np.asarray(d["xz_point"][k], float) - o
            if np.linalg.norm(e1) == 0.0:
                raise FrameError(f"{at}: field x_point equals the origin; no x axis")
            e1 = e1 / np.linalg.norm(e1)
            e3 = v - (v @ e1) * e1
            if np.linalg.norm(e3) <= 1e-9 * max(np.linalg.norm(v), 1.0):
                raise FrameError(f"{at}: field xz_point lies on the x axis; no xz plane")
            e3 = e3 / np.linalg.norm(e3)
            local[num] = (int(d["ref_cs_num"][k]), o, np.column_stack([e1, np.cross(e3, e1), e3]))
    by_2420 = {int(n) for d in datasets if d.get("type") == 2420
               for n in d.get("CS_sys_labels", [])}
    out: dict = {}

    def resolve(num: int, chain: tuple = ()):
        if num == 0:
            return np.zeros(3), np.eye(3)
        if num in out:
            return out[num]
        if num in by_2420:
            raise FrameError(f"{where}: coordinate system {num} is defined by a dataset 2420, "
                             "whose matrix convention motorjax does not apply; export the "
                             "systems as dataset 18")
        if num not in local:
            raise FrameError(f"{where}: coordinate system {num} is referred to but no "
                             "dataset 18 defines it")
        if num in chain:
            raise FrameError(f"{where}: dataset 18 coordinate systems {chain + (num,)} refer "
                             "to each other in a loop (field ref_cs_num)")
        ref, o, r = local[num]
        o_ref, r_ref = resolve(ref, chain + (num,))
        out[num] = (o_ref + r_ref @ o, r_ref @ r)
        return out[num]

    for num in local:
        resolve(num)
    return out


def to_global(cs: dict, num: int, xyz, where: str) -> np.ndarray:
    """A point given in system ``num`` (0: global), in the global system."""
    if num == 0:
        return np.asarray(xyz, float)
    if num not in cs:
        raise FrameError(f"{where}: field def_cs = {num}; no dataset 18 defines coordinate "
                         f"system {num} (a dataset 2420 is not applied)")
    o, r = cs[num]
    return o + r @ np.asarray(xyz, float)


def global_direction(cs: dict, num: int, local_dir: int, where: str) -> tuple[str, float]:
    """(global axis 'x' | 'y' | 'z', sign ±1) of local direction 1–3 of displacement
    system ``num``; an error unless that local axis lies along a global one."""
    if num == 0:
        return AXES[local_dir - 1], 1.0
    if num not in cs:
        raise FrameError(f"{where}: field disp_cs = {num}; no dataset 18 defines coordinate "
                         f"system {num} (a dataset 2420 is not applied)")
    axis = cs[num][1][:, local_dir - 1]
    j = int(np.argmax(np.abs(axis)))
    if np.max(np.abs(np.delete(axis, j))) > AXIS_TOLERANCE:
        angle = np.degrees(np.arccos(min(1.0, abs(axis[j]))))
        raise FrameError(f"{where}: displacement system {num}'s local {AXES[local_dir - 1]} axis "
                         f"is {angle:.3g}° off the global {AXES[j].upper()} axis; motorjax "
                         "measures along global axes and does not project records")
    return AXES[j], float(np.sign(axis[j]))
