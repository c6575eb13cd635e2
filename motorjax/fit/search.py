"""Start points for the FRF stages: a vmapped grid search over the parameters that move
the modes, part by part.

Least squares on log-FRFs has a basin only a few half-power bandwidths wide around
each pairing of model and measured modes: started with the modes further off than
that, Levenberg–Marquardt pairs a model mode with the wrong measured peak and
inflates the damping to smear the misfit. So before the local fit, each part's cost
½‖r_part(u)‖² is evaluated on a grid of its mode-setting parameters (moduli, joint
compliances), log-spaced over [p₀/``span``, p₀·``span``] about the start p₀ with the
other parameters held, at the damping the measured modes show (:mod:`.modal`). The
grid is fine enough that its best point lies inside the global basin: 17 points over
a factor 4 are ln(4)/16 = 0.087 apart, a 9 % modulus step that moves a mode by 4.4 %
(f ∝ √E), so the nearest grid point is within 2.2 % of any truth, inside the basin's
±(3–5) ζ = ±(6–10) % at ζ = 0.02.
The ``starts`` best distinct grid points of every part, combined rank by rank, are
the starts of the local fits; the lowest final cost wins, and whether the starts agree
tells a wrong minimum from a model class that cannot fit (:mod:`.job`).
"""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np

from motorjax.parameters import PARAMETERS

GRID_POINTS = 17               # per parameter, for one or two parameters of a part
GRID_POINTS_3D = 9             # per parameter, for three
GRID_SPAN = 2.0                # the grid spans [p0 / span, p0 * span]
CHUNK = 64                     # grid points per vmapped evaluation, at most
GRID_MEMORY_BYTES = 1.2e9      # a chunk whose vmapped XLA temporaries pass this runs as a
                               # sequential lax.map instead. Vmapped, the CWRU frame's FRFs
                               # with the sensor mass (an eigh per record and point, 60 MB a
                               # point) wedged XLA's CPU thread pool from 19 points on, idle
                               # and never returning: a known XLA CPU hang on large vmap
                               # graphs, its cause not known. The criterion is empirical: it
                               # keeps every Atlas grid vmapped (at most 1.14 GB at 64
                               # points) and sends the CWRU frame's (3.9 GB) to lax.map,
                               # which runs its 64 points in 4.8 s


def grid_values(name: str, p0: float, points: int, span: float = GRID_SPAN) -> np.ndarray:
    """Log-spaced values about p0 within the parameter's bounds (internal variable u)."""
    p = PARAMETERS[name]
    lo, hi = max(p0 / span, p.lo * (1 + 1e-6)), min(p0 * span, p.hi * (1 - 1e-6))
    return np.asarray([p.to_internal(v) for v in np.geomspace(lo, hi, points)])


def part_grid(names, indices, u0, values: dict) -> np.ndarray:
    """(n_points, n_free) starts: u0 with the coordinates ``indices`` on a full grid."""
    points = GRID_POINTS if len(indices) <= 2 else GRID_POINTS_3D
    axes = [grid_values(names[i], values[names[i]], points) for i in indices]
    grid = np.repeat(np.asarray(u0, dtype=float)[None], points ** len(indices), axis=0)
    for row, combo in enumerate(itertools.product(*axes)):
        grid[row, list(indices)] = combo
    return grid


def grid_cost_function(residual, n_params: int):
    """The compiled cost ½‖r(u)‖² of :data:`CHUNK` grid rows: vmapped, or a sequential
    ``lax.map`` where the vmapped program's XLA temporaries (its memory analysis;
    nothing runs) would pass :data:`GRID_MEMORY_BYTES`."""
    one = lambda u: 0.5 * jnp.sum(residual(u) ** 2)  # noqa: E731
    rows = jnp.zeros((CHUNK, n_params))
    batched = jax.jit(jax.vmap(one)).lower(rows).compile()
    stats = batched.memory_analysis()
    if stats is None or stats.temp_size_in_bytes <= GRID_MEMORY_BYTES:
        return batched
    return jax.jit(lambda us: jax.lax.map(one, us)).lower(rows).compile()


def grid_costs(residual, grid: np.ndarray) -> np.ndarray:
    """½‖r(u)‖² at every grid row (in chunks of :data:`CHUNK`,
    :func:`grid_cost_function`; +inf where the model fails, so that a failed point is
    never picked)."""
    cost = grid_cost_function(residual, grid.shape[1])
    out = []
    for k in range(0, grid.shape[0], CHUNK):
        chunk = grid[k:k + CHUNK]
        pad = CHUNK - chunk.shape[0]
        full = np.concatenate([chunk, np.repeat(chunk[-1:], pad, axis=0)]) if pad else chunk
        out.append(np.asarray(cost(jnp.asarray(full)))[:chunk.shape[0]])
    c = np.concatenate(out)
    return np.where(np.isfinite(c), c, np.inf)


def best_distinct(grid: np.ndarray, costs: np.ndarray, indices, k: int) -> list[np.ndarray]:
    """The ``k`` lowest-cost grid rows that are local minima of the grid (no lower
    neighbour one step away along any axis), lowest first: distinct basins."""
    order = np.argsort(costs)
    sub = grid[:, list(indices)]
    steps = np.asarray([np.min(np.diff(np.unique(sub[:, j]))) if np.unique(sub[:, j]).size > 1
                        else 1.0 for j in range(sub.shape[1])])
    picked: list[int] = []
    for i in order:
        if not np.isfinite(costs[i]):
            break
        near = np.all(np.abs(sub - sub[i]) <= 1.01 * steps, axis=1)
        if np.any(costs[near] < costs[i]):
            continue
        picked.append(int(i))
        if len(picked) == k:
            break
    return [grid[i] for i in (picked or [int(order[0])])]


def multi_starts(part_residuals: dict, names, u0, values: dict, grid_names, k: int,
                 progress=None) -> tuple[list[np.ndarray], dict]:
    """Starts for a stage (module docstring): ``part_residuals`` part → u ↦ r_part(u).

    Returns (starts, summary): each part's grid parameters, its grid size and best cost."""
    per_part, summary = [], {}
    for part, residual in part_residuals.items():
        # compiled: eagerly, op by op, this Jacobian took 4× as long (9 s for KT's)
        jac = np.asarray(jax.jit(jax.jacfwd(residual))(jnp.asarray(u0)))
        indices = [i for i, n in enumerate(names) if n in grid_names and np.any(jac[:, i])]
        if not indices:
            continue
        grid = part_grid(names, indices, u0, values)
        *costs, start_cost = grid_costs(residual, np.vstack([grid, u0]))   # the start: last row
        costs = np.asarray(costs)
        best = best_distinct(grid, costs, indices, k)
        per_part.append((indices, best))
        summary[part] = {"parameters": [names[i] for i in indices], "grid_points": len(grid),
                         "best_cost": float(np.min(costs)), "start_cost": float(start_cost)}
        if progress is not None:
            progress(f"grid search {part}: {len(grid)} points over "
                     f"{[names[i] for i in indices]}, best cost {np.min(costs):.6g}")
    starts = []
    for rank in range(max((len(b) for _, b in per_part), default=1)):
        u = np.asarray(u0, dtype=float).copy()
        for indices, best in per_part:
            u[indices] = best[min(rank, len(best) - 1)][indices]
        if not any(np.array_equal(u, s) for s in starts):
            starts.append(u)
    return starts, summary
