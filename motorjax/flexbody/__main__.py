"""Housing flexbody for engineers: ``python -m motorjax.flexbody CONFIG --part PART``.

Prints the elastic natural frequencies [Hz] of a part's free-free reduced FE model
(KT, KTA, stator or the welded assembly) at the config's material moduli; ``--json``
prints ``{"part": ..., "frequencies_hz": [...]}``. ``--frf NODE_A:DIR NODE_B:DIR --out
FILE.png`` plots the inertance [m/s²/N] at NODE_A along DIR for a force at NODE_B
(0–3200 Hz). Node names are listed by ``--nodes``. ``--energy`` adds each mode's strain
and kinetic energy shares [%] by material (``ParametricFlexbody.energy_shares``): where a
mode stores its strain energy is what its frequency is sensitive to, where it moves is
where its mass sits; with ``--json`` they are ``"materials"``,
``"strain_energy_share"`` and ``"kinetic_energy_share"`` (per mode, fractions).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from motorjax.cli import UsageError, atomic_write_bytes, run
from motorjax.flexbody.fe import PARTS
from motorjax.flexbody.housing import load_part


def _node_dir(text: str, names) -> tuple[str, str]:
    name, _, direction = text.rpartition(":")
    if direction not in ("x", "y", "z") or not name:
        raise UsageError(f"--frf {text!r}: expected NODE:DIR with DIR in x, y, z")
    if name not in names:
        raise UsageError(f"--frf {text!r}: unknown node {name!r}; known nodes: {list(names)}")
    return name, direction


def frf_png(freq_hz, h, title: str) -> bytes:
    from motorjax.plots import png_bytes, subplots

    fig, (a1, a2) = subplots(2, 1, figsize=(9, 6), sharex=True)
    a1.semilogy(freq_hz, np.abs(h))
    a1.set_ylabel("|inertance| [m/s²/N]")
    a1.set_title(title)
    a2.plot(freq_hz, np.degrees(np.angle(h)))
    a2.set_ylabel("phase [°]")
    a2.set_xlabel("frequency [Hz]")
    return png_bytes(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m motorjax.flexbody", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", help="motor config (TOML) with a [flexbody] section")
    parser.add_argument("--part", required=True, choices=PARTS)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--nodes", action="store_true", help="list the interface nodes")
    parser.add_argument("--energy", action="store_true",
                        help="each mode's strain and kinetic energy shares by material")
    parser.add_argument("--frf", nargs=2, metavar=("NODE_A:DIR", "NODE_B:DIR"))
    parser.add_argument("--out", help="PNG file for --frf")
    args = parser.parse_args(argv)
    if args.frf and not args.out:
        raise UsageError("--frf needs --out FILE.png")

    from motorjax.load import load_config

    cfg = load_config(args.config)
    reduced, body, e, rho = load_part(cfg, args.part)
    if args.nodes:
        print("\n".join(reduced.node_names))
        return 0
    n = cfg.flexbody.n_modes
    freqs = [float(f) for f in body.natural_frequencies_hz(e, rho, n)]
    if args.frf:
        import jax.numpy as jnp

        a, b = (_node_dir(t, reduced.node_names) for t in args.frf)
        modal = body.modal_body(e, rho, jnp.full(n, cfg.flexbody.damping_ratio), n_modes=n)
        f = np.linspace(1.0, 3200.0, 3200)
        h = np.asarray(modal.frf(2 * np.pi * f, a[0], a[1], b[0], b[1], kind="inertance"))
        atomic_write_bytes(Path(args.out), frf_png(
            f, h, f"{args.part}: inertance {a[0]}:{a[1]} / {b[0]}:{b[1]}"))
        print(f"wrote {args.out}")
    out = {"part": args.part, "frequencies_hz": freqs}
    if args.energy:
        strain, kinetic = (np.asarray(a) for a in body.energy_shares(e, rho, n))
        out.update(materials=list(body.materials), strain_energy_share=strain.tolist(),
                   kinetic_energy_share=kinetic.tolist())
    if args.json:
        print(json.dumps(out))
    elif args.energy:
        print(_energy_table(args.part, freqs, body.materials, strain, kinetic))
    elif not args.frf:
        print(f"{args.part}: free-free elastic natural frequencies [Hz]")
        for k, f in enumerate(freqs, 1):
            print(f"  {k:3d}  {f:9.1f}")
    return 0


def _energy_table(part, freqs, materials, strain, kinetic) -> str:
    """Two text tables, modes by materials, of the energy shares in percent."""
    head = "  mode  freq [Hz]" + "".join(f"  {m:>{max(len(m), 5)}}" for m in materials)
    lines = []
    for title, share in (("strain", strain), ("kinetic", kinetic)):
        lines += [f"{part}: {title} energy share [%] by material", head]
        lines += [f"  {k:4d}  {f:9.1f}" + "".join(
            f"  {100 * x:>{max(len(m), 5)}.1f}" for m, x in zip(materials, row))
            for k, (f, row) in enumerate(zip(freqs, share), 1)]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(run(main))
