"""Deep-groove ball bearing: Hertz stiffness, contact circles, frequencies, forces."""

from motorjax.bearing.bushing import BushingBearing, linearise_bearing
from motorjax.bearing.contact import HertzBearing, ball_contact_force, smooth_positive
from motorjax.bearing.frequencies import BearingFrequencies, bearing_frequencies
from motorjax.bearing.geometry import ContactCircles, contact_circles
from motorjax.bearing.hertz import ball_stiffness, contact_stiffness, delta_star

__all__ = [
    "BushingBearing", "linearise_bearing", "HertzBearing", "ball_contact_force",
    "smooth_positive", "BearingFrequencies", "bearing_frequencies", "ContactCircles",
    "contact_circles", "ball_stiffness", "contact_stiffness", "delta_star",
]
