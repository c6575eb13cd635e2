"""Deep-groove ball bearing: Hertz stiffness, contact circles, frequencies, forces.

================  ====================================================================
module            role
================  ====================================================================
``base``          the contract: AbstractBearing (force, cage ratio)
``hertz``         Hertz contact stiffness of one ball (Eqs. 2.13–2.20, Fig. 2.17)
``geometry``      contact circles with contact angle and clearance (Fig. 4.2)
``frequencies``   BPFO, BPFI, BSF, FTF (Eqs. 2.8–2.12)
``contact``       smooth per-ball Hertz force, race profiles: HertzBearing (M3)
``bushing``       its linearisation at the static load: BushingBearing (M2)
``__main__``      ``python -m motorjax.bearing``: the numbers of a config's bearing
================  ====================================================================
"""

from motorjax.bearing.base import AbstractBearing
from motorjax.bearing.bushing import BushingBearing, linearise_bearing
from motorjax.bearing.contact import HertzBearing, ball_contact_force, smooth_positive
from motorjax.bearing.frequencies import BearingFrequencies, bearing_frequencies
from motorjax.bearing.geometry import ContactCircles, contact_circles
from motorjax.bearing.hertz import ball_stiffness, contact_stiffness, delta_star

__all__ = [
    "AbstractBearing", "BushingBearing", "linearise_bearing", "HertzBearing", "ball_contact_force",
    "smooth_positive", "BearingFrequencies", "bearing_frequencies", "ContactCircles",
    "contact_circles", "ball_stiffness", "contact_stiffness", "delta_star",
]
