"""A weakened rotor magnet: a cause outside the effect library, made in the truth's config.

The Atlas' 8-pole rotor makes its radial force waves from the air-gap field's square,
whose lowest order is twice the 4 pole pairs: the 8X radial order. A magnet weakened by
a share w (demagnetised by heat, or chipped) breaks the 8-fold symmetry: the field gains
a perturbation δB of every mechanical order, bound to the rotor, and its product with
the fundamental (order p = 4) puts radial force waves at orders 4 ± k, strongest next to
the fundamental. Written here as forward waves turning with the shaft (``phases =
"wave"``, k lobes at kX) at radial orders 3X and 5X of w × the 8X order's amplitude and
1X and 7X of half that; this pattern is the rig's declared one, from that product, not
a measured motor's. The library's candidates act at the unbalance's 1X, the
misalignment's 1X–3X and the existing EM orders: 5X and 7X are out of their reach.
"""

from __future__ import annotations

import dataclasses

from motorjax.config import EMOrderConfig
from motorjax.errors import InputError

# the new radial orders and their amplitudes per unit weakness, × the 8X order's
WEAK_MAGNET_ORDERS = {1: 0.5, 3: 1.0, 5: 1.0, 7: 0.5}


def with_weak_magnet(cfg, weakness: float, reference: str = "radial_8x"):
    """``cfg`` with a magnet weakened by ``weakness`` (0–1; module docstring): radial
    force waves at the orders of :data:`WEAK_MAGNET_ORDERS`, each its share × weakness ×
    the amplitude of the config's order ``reference``."""
    if not 0.0 < weakness <= 1.0:
        raise InputError(f"with_weak_magnet: weakness {weakness!r}; expected a share in (0, 1]")
    by_name = {o.name: o for o in cfg.excitation.orders}
    if reference not in by_name:
        raise InputError(f"with_weak_magnet: {cfg.source} has no EM order {reference!r}; its "
                         f"orders: {list(by_name)}")
    taken = [f"weak_magnet_{k}x" for k in WEAK_MAGNET_ORDERS if f"weak_magnet_{k}x" in by_name]
    if taken:
        raise InputError(f"with_weak_magnet: {cfg.source} already has {taken}")
    base = by_name[reference].amplitude_n
    extra = tuple(EMOrderConfig(name=f"weak_magnet_{k}x", direction="radial",
                                amplitude_n=share * weakness * base, shaft_order=float(k),
                                phases="wave", wave_order=k)
                  for k, share in WEAK_MAGNET_ORDERS.items())
    return dataclasses.replace(cfg, excitation=dataclasses.replace(
        cfg.excitation, orders=cfg.excitation.orders + extra))
