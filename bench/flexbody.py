"""Benchmark: housing FE build + reduction, FRF and gradient, simulator with the FE housing.

Run:  python bench/flexbody.py   (after python -m motorjax.flexbody.build --config configs/atlas.toml --out data/housing)

Reports: the housing's full-FE factorisation, threshold against diagonal pivoting, side
by side; FE assembly + Craig–Bampton time per part (fresh, in this process); a 3200-line
inertance FRF of the welded assembly and its gradient w.r.t. all material moduli and
modal dampings (target: FRF + gradient < 50 ms after compilation); the steady-state
time of the core simulator with the FE assembly as housing against the config-modal one.
"""

import os

os.environ.setdefault("XLA_FLAGS", f"--xla_force_host_platform_device_count={os.cpu_count()}")

import time  # noqa: E402

import equinox as eqx  # noqa: E402
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import motorjax as mj  # noqa: E402
from motorjax.flexbody.housing import load_part  # noqa: E402
from motorjax.flexbody.build import build_part, nominal_properties  # noqa: E402
from motorjax.flexbody.fe import HousingGeometry, assemble, material_table  # noqa: E402
from motorjax.flexbody.reduce import bind_lattice_dofs, constrained_matrices, interface_nodes, \
    spd_factor  # noqa: E402
from motorjax.simulate import integrate_fixed, record_lengths  # noqa: E402
from timing import best_of  # noqa: E402


def factorisations(g: HousingGeometry, modulus: dict, density: dict) -> None:
    """The motor housing's full K − σM (σ = −(2π·10 Hz)²) factorised side by side: SuperLU
    with threshold pivoting (the previous version) and with diagonal pivots
    (``reduce.spd_factor``), same ordering; time, fill and residual of one solve."""
    import scipy.sparse.linalg as sla

    fe = assemble(g, "housing")
    mats = material_table({m: modulus[m] for m in fe.stiffness}, density)
    k, m = constrained_matrices(fe, bind_lattice_dofs(fe, g, interface_nodes(g, "housing")), mats)
    a = (k + (2 * np.pi * 10.0) ** 2 * m).tocsc()
    rhs = np.ones(a.shape[0])
    times = {}
    for name, factor in (("threshold pivoting", lambda: sla.splu(a, permc_spec="MMD_AT_PLUS_A")),
                         ("diagonal pivots (spd_factor)", lambda: spd_factor(a))):
        t0 = time.perf_counter()
        lu = factor()
        times[name] = time.perf_counter() - t0
        res = np.linalg.norm(a @ lu.solve(rhs) - rhs) / np.linalg.norm(rhs)
        print(f"LU of the housing's K - sigma M ({a.shape[0]} DOFs), {name}: "
              f"{times[name]:.1f} s, fill {lu.L.nnz + lu.U.nnz:.3g}, residual {res:.1e}")
    t_old, t_new = times.values()
    print(f"  ratio threshold / diagonal: {t_old / t_new:.1f}")


def main():
    g = HousingGeometry()
    modulus, density = nominal_properties(g)
    factorisations(g, modulus, density)
    for part in ("KT", "stator"):
        t0 = time.perf_counter()
        red = build_part(part, g, modulus, density)
        print(f"FE build + reduction, {part}: {time.perf_counter() - t0:.1f} s "
              f"({red.stiffness[red.materials[0]].shape[0]} reduced DOFs)")

    cfg = mj.load_config(mj.default_config_path())
    reduced, body, e, rho = load_part(cfg, "assembly")
    n = cfg.flexbody.n_modes
    f = jnp.linspace(1.0, 3200.0, 3200)

    def frf_loss(e_log, zeta):
        modal = body.modal_body(jnp.exp(e_log), rho, zeta, n_modes=n)
        h = modal.frf(2 * jnp.pi * f, "accelerometer", "y", "KT hammer", "z")
        return jnp.sum(jnp.log(jnp.abs(h)))

    args = (jnp.log(e), jnp.full(n, 0.02))
    frf = jax.jit(frf_loss)
    grad = jax.jit(jax.value_and_grad(frf_loss, argnums=(0, 1)))
    frf(*args)
    grad(*args)
    t_f, _ = best_of(lambda: frf(*args), 5)
    t_g, _ = best_of(lambda: grad(*args), 5)
    print(f"assembly as tested ({e.size} materials, {n} elastic modes, "
          f"{reduced.stiffness[reduced.materials[0]].shape[0]} reduced DOFs): 3200-line FRF "
          f"{t_f * 1e3:.1f} ms; FRF + gradient w.r.t. {e.size} moduli and {n} dampings "
          f"{t_g * 1e3:.1f} ms")

    ns, nr = record_lengths(mj.atlas_example())
    for name, m in (("config-modal housing (14 modes)", mj.atlas_example(housing={"model": "modes"}, flexbody={"seat_compliance": False})),
                    (f"FE housing ({6 + n} modes + residual, the default)", mj.atlas_example()),
                    ("FE housing with the seat compliance",
                     mj.atlas_example(flexbody={"seat_compliance": True}))):
        y0 = mj.static_equilibrium(m)
        run = eqx.filter_jit(lambda mm, y: integrate_fixed(mm, y, 10000.0, ns, nr)[0])
        jax.block_until_ready(run(m, y0))
        print(f"steady state at 10000 RPM with the {name}: {best_of(lambda: run(m, y0), 2)[0]:.2f} s")


if __name__ == "__main__":
    main()
