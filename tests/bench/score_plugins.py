"""Centroid plug-ins for the scorecard's tests (issue 24), as a user would write them: ``fn(frame, hint)``."""

from __future__ import annotations

from avubench.pipeline.measure import measure

#: The offset (px) :func:`offset_com` adds to a plain centre of mass.
OFFSET_PX = (0.5, -0.4)


def offset_com(frame, hint):
    """The pipeline's plain centre of mass of the frame (DN, no instrument), moved by :data:`OFFSET_PX`."""
    c = measure(frame, None, "com", expected_px=hint, solve=False).centroid
    return c.x + OFFSET_PX[0], c.y + OFFSET_PX[1]


def plain_com(frame, hint):
    """The same centre of mass, not moved."""
    c = measure(frame, None, "com", expected_px=hint, solve=False).centroid
    return c.x, c.y
