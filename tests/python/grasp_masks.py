"""Where grasps and candidates lie: their centres, rounded to a pixel, on a boolean mask (an
object's, simulated or labelled on a real frame). Shared by the tests; not collected by pytest."""

from __future__ import annotations


def on_mask(mask, found) -> bool:
    """Whether a grasp's or a candidate's centre, rounded to its pixel, lies on the mask."""
    u, v = (int(round(x)) for x in found.center)
    return bool(mask[v, u])


def centres_on(mask, found) -> int:
    """How many of the grasps' or candidates' centres lie on the mask."""
    return sum(on_mask(mask, g) for g in found)
