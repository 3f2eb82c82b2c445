"""The lens drawing: one curve per surface, the stop's bars, a fan of rays per field."""

from __future__ import annotations

from matplotlib.colors import to_rgba

from avubench.optics.lens.drawing import draw_lens
from avubench.optics.lens.prescription import load_lens


def test_the_drawing_shows_every_surface_and_the_ray_fans():
    lens = load_lens("cooke-triplet-50")
    fig = draw_lens(lens, 650.0, field_slopes=(0.0, 0.1), n_rays=5)
    (ax,) = fig.axes
    assert "EFL 50.0" in ax.get_title() and "f/5.0" in ax.get_title()
    colours = [to_rgba(line.get_color()) for line in ax.get_lines()]
    assert (
        colours.count(to_rgba("C0")) == 5 and colours.count(to_rgba("C1")) == 5
    )  # one polyline per ray, per field
    assert colours.count(to_rgba("k")) >= len(lens.surfaces)  # the surfaces, the rims
