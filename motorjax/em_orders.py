"""The electromagnetic force orders a machine's slot and pole numbers propose.

A permanent-magnet machine (BLDC, PMSM) with Q stator slots, 2p poles and m phases,
turning at shaft frequency f_r, has its electrical frequency at f_e = p f_r and

* cogging torque (tangential) at k · LCM(Q, 2p) · f_r, k = 1, 2, …: the rotor's poles
  meet the slot openings LCM(Q, 2p) times a revolution (Zhu & Howe, IEEE Trans. Energy
  Conversion 15(4), 2000; the thesis' Section 2.4.4.3);
* torque ripple (tangential) of the m-phase currents at k · 2m · f_e (6k f_e for three
  phases; Jahns & Soong, IEEE Trans. Industrial Electronics 43(2), 1996);
* radial force waves at k · 2 f_e: the air-gap Maxwell stress goes with B², at twice
  the field's frequency. Their lowest nonzero spatial order (the number of force
  lobes round the stator) is GCD(Q, 2p) (Zhu, Xia, Wu & Howe, IEEE Trans. Industry
  Applications 46(5), 2010). A GCD of 1 is a one-lobe wave, an unbalanced magnetic
  pull on the rotor.

An induction motor on a supply at f_s has its main radial force at 2 f_s with spatial
order 2p, fixed to the supply frequency and not to a shaft order (Gieras, Wang & Lai,
Noise of Polyphase Electric Motors, CRC 2006).

The thesis' Atlas (Q = 12, 2p = 8) gives LCM 24 (cogging at 24X, as the thesis has),
radial waves at 8X, 16X (as the thesis has) with 4 lobes, and torque ripple at
6 f_e = 24X. The thesis applies torque ripple at 6X, 12X and 18X instead (Section 4.3.1,
after its reference [32]), which is the 6k f_e rule with f_e taken as the shaft
frequency; the Atlas configs keep the thesis' orders, since its measured spectrum is
what they were tuned to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from motorjax.errors import InputError

TANGENTIAL, RADIAL = "tangential", "radial"


@dataclass(frozen=True)
class ProposedOrder:
    """One proposed force: its source, direction, frequency as a multiple of the shaft
    frequency (``shaft_order``) or of the supply frequency (``supply_multiple``), and
    the lowest spatial order (lobes round the stator) among its waves (None where the
    source does not fix it)."""

    source: str
    direction: str
    shaft_order: int | None
    supply_multiple: int | None
    lowest_spatial_order: int | None


def _count(value, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise InputError(f"field {name} = {value!r}; expected an integer ≥ {minimum}")
    return value


def _poles(poles) -> int:
    poles = _count(poles, "poles", 2)
    if poles % 2:
        raise InputError(f"field poles = {poles}; expected an even number (north and south)")
    return poles


def pm_orders(slots: int, poles: int, phases: int = 3, max_shaft_order: int = 50
              ) -> list[ProposedOrder]:
    """The orders of a permanent-magnet machine up to ``max_shaft_order`` (module
    docstring), lowest first."""
    q, two_p = _count(slots, "slots", 1), _poles(poles)
    m, top = _count(phases, "phases", 1), _count(max_shaft_order, "max_shaft_order", 1)
    p = two_p // 2
    out = []
    for k in range(1, top + 1):
        for source, step, direction, lobes in (
                ("cogging", math.lcm(q, two_p), TANGENTIAL, None),
                ("torque ripple", 2 * m * p, TANGENTIAL, None),
                ("radial force wave", 2 * p, RADIAL, math.gcd(q, two_p))):
            if k * step <= top:
                out.append(ProposedOrder(source, direction, k * step, None, lobes))
    return sorted(out, key=lambda o: (o.shaft_order, o.source))


def induction_orders(poles: int) -> list[ProposedOrder]:
    """The main radial force of an induction motor: at twice the supply frequency, with
    spatial order 2p (module docstring). The slot harmonics need the rotor's bar count
    and slip, which this helper does not take."""
    return [ProposedOrder("radial force at twice the supply frequency", RADIAL, None, 2,
                          _poles(poles))]


def table(orders: list[ProposedOrder]) -> str:
    """The orders as a text table: source, direction, frequency, lowest lobe count."""
    rows = [("source", "direction", "frequency", "lowest lobes")]
    for o in orders:
        freq = f"{o.shaft_order}X" if o.shaft_order is not None else f"{o.supply_multiple} f_s"
        rows.append((o.source, o.direction, freq, "-" if o.lowest_spatial_order is None
                     else str(o.lowest_spatial_order)))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows)


def toml_tables(orders: list[ProposedOrder], amplitude_n: float = 1.0) -> str:
    """The orders as ``[[excitation.orders]]`` tables (:class:`motorjax.config.
    EMOrderConfig`), each with a placeholder amplitude to fit and its lowest lobe count
    as a force wave where the source fixes one (random phases otherwise)."""
    out, seen = [], set()
    for o in orders:
        freq = (f"shaft_order = {o.shaft_order}" if o.shaft_order is not None
                else f"supply_multiple = {o.supply_multiple}")
        tag = f"{o.shaft_order}x" if o.shaft_order is not None else f"{o.supply_multiple}fs"
        name = f"{o.direction}_{tag}"
        if name in seen:                       # one table per direction and frequency
            continue
        seen.add(name)
        lines = ["[[excitation.orders]]", f'name = "{name}"               # {o.source}',
                 f'direction = "{o.direction}"', freq,
                 f"amplitude_n = {amplitude_n!r}                # a start value: fit it"]
        if o.lowest_spatial_order:
            lines += ['phases = "wave"', f"wave_order = {o.lowest_spatial_order}"]
        out.append("\n".join(lines))
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    """``python -m motorjax.em_orders --slots 12 --poles 8 [--phases 3] [--max-order 24]``
    (permanent magnet), or ``--induction --poles 4``: print the proposed orders (``--toml``:
    as ``[[excitation.orders]]`` tables)."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m motorjax.em_orders",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--slots", type=int, help="stator slots Q (permanent magnet)")
    parser.add_argument("--poles", type=int, required=True, help="poles 2p")
    parser.add_argument("--phases", type=int, default=3)
    parser.add_argument("--max-order", type=int, default=24, help="highest shaft order to list")
    parser.add_argument("--induction", action="store_true",
                        help="an induction motor: forces at multiples of the supply frequency")
    parser.add_argument("--toml", action="store_true",
                        help="print [[excitation.orders]] tables for a config")
    args = parser.parse_args(argv)
    if args.induction:
        orders = induction_orders(args.poles)
    elif args.slots is None:
        raise InputError("--slots is needed for a permanent-magnet machine (or --induction)")
    else:
        orders = pm_orders(args.slots, args.poles, args.phases, args.max_order)
    print(toml_tables(orders) if args.toml else table(orders), end="\n" * (not args.toml))
    return 0


if __name__ == "__main__":
    import sys

    from motorjax.cli import run

    sys.exit(run(main))
