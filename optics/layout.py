"""Where every part of the bench sits in the world frame O (the render's world).

Pure numpy, float64: the Mitsuba scene and the tracer take their placements from here.
Frame O is METHOD.md §3's support-azimuth frame of the outer axis: ``Z_o`` along the outer
axis, towards the mirror. Lengths in metres; directions are unit vectors in O.

- The ПО's entrance pupil (the thin lens) is centred on the origin of O; the ПО's axes are the
  rows of ``C_PO_O = C_FAK·C_NOM·C_TGS`` (O → ПО actual) at the gimbal angles.
- The mirror КЭ is centred at ``(offset_x, offset_y, distance)``; its axes are the rows of
  ``C_KE`` (O → КЭ), and its reflecting face looks back at the ПО, along ``−n_O``.
- A second-surface mirror is a glass plate whose coated back face is that reflecting face
  (placed at the mirror centre), and whose front face, ``glass_thickness`` nearer the ПО, is
  tilted by the wedge. The pair is turned so that the *main* return, refracted in and out of
  the front face, comes back along the passport normal: the passport angles are measured by
  autocollimation on that return. The front face's own reflection is the ghost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from avubench.optics.geometry import GimbalAngles
from avubench.optics.instrument import Instrument

__all__ = ["Figure", "Layout", "MirrorFace", "layout", "refract_out"]

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class MirrorFace:
    """A flat face of the КЭ: centre (m, in O), unit normal towards the ПО, in-plane axes."""

    centre_O: Vec
    normal_O: Vec
    x_O: Vec
    y_O: Vec


@dataclass(frozen=True)
class Figure:
    """Surface-figure error of the reflecting face: sag along its normal (towards the ПО), m.

    ``z(ρ, φ) = power·ρ² + astig·ρ²·cos 2(φ − astig_azimuth)`` with ``ρ = r / radius``, φ from
    the face's x axis towards its y axis. Positive power brings the edge nearer the ПО: concave.
    """

    power_m: float
    astig_m: float
    astig_azimuth_rad: float
    radius_m: float

    def slope(self, x: Vec, y: Vec) -> tuple[Vec, Vec]:
        """``(∂z/∂x, ∂z/∂y)`` at face coordinates ``x, y`` (m); works on numpy or drjit arrays."""
        r2 = self.radius_m * self.radius_m
        c, s = math.cos(2 * self.astig_azimuth_rad), math.sin(2 * self.astig_azimuth_rad)
        # astig: A·((x² − y²)·cos 2φa + 2xy·sin 2φa) / R²
        gx = (2 * self.power_m * x + 2 * self.astig_m * (x * c + y * s)) / r2
        gy = (2 * self.power_m * y + 2 * self.astig_m * (x * s - y * c)) / r2
        return gx, gy


@dataclass(frozen=True)
class Layout:
    """Placements in frame O for one bench state (see the module docstring)."""

    C_PO_O: Vec
    pupil_O: Vec
    pupil_radius_m: float
    mirror_shape: str
    mirror_half_size_m: float
    reflector: MirrorFace
    front: MirrorFace | None
    glass_ior: float
    figure: Figure | None
    passport_normal_O: Vec

    def return_normals_O(self, s_O: Vec) -> dict[str, Vec]:
        """Effective mirror normals (unit, frame O) of each return of a beam leaving along ``s_O``.

        ``"main"`` is the coated face's return (the passport normal, for a first-surface mirror);
        a second-surface mirror adds ``"ghost"`` (the front face's reflection) and ``"ghost2"``
        (one more round trip inside the glass). The effective normal ``normalize(s − v)`` of a
        return travelling along ``v`` is the flat mirror that would send it back the same way,
        so :func:`optics.forward.predict_spot` places its spot.
        """
        s_O = _unit(np.asarray(s_O, dtype=float))
        if self.front is None:
            return {"main": self.passport_normal_O.copy()}
        nf, nb, ng = self.front.normal_O, self.reflector.normal_O, self.glass_ior
        inside = _refract(s_O, nf, 1.0, ng)
        paths = {"ghost": _reflect(s_O, nf)}
        v = _reflect(inside, nb)
        paths["main"] = _refract(v, -nf, ng, 1.0)
        paths["ghost2"] = _refract(_reflect(_reflect(v, -nf), nb), -nf, ng, 1.0)
        return {k: _unit(s_O - v) for k, v in paths.items()}

    def chief_return(self, s_O: Vec) -> tuple[float, float, float]:
        """``(path_m, x_m, y_m)``: the ray leaving the pupil's centre along ``s_O`` (unit, frame O),
        reflected by the coated face's plane back to the lens plane: its path (m) and the point
        where it re-enters (m, pupil axes X_PO, Y_PO, from the pupil's centre)."""
        s_O = _unit(np.asarray(s_O, dtype=float))
        n, axis = self.reflector.normal_O, self.C_PO_O[2]
        t1 = float(np.dot(self.reflector.centre_O - self.pupil_O, n) / np.dot(s_O, n))
        back = _reflect(s_O, n)
        t2 = float(-t1 * np.dot(s_O, axis) / np.dot(back, axis))
        h = self.C_PO_O @ (t1 * s_O + t2 * back)
        return t1 + t2, float(h[0]), float(h[1])


def _unit(v: Vec) -> Vec:
    return v / np.linalg.norm(v)


def refract_out(inside: Vec, normal: Vec, ior: float) -> Vec:
    """Direction after leaving glass of index ``ior`` through a face of unit ``normal``.

    ``inside`` is the unit direction in the glass, with a positive component along ``normal``
    (which points out of the glass). Snell's law in vector form.
    """
    cos_i = float(np.dot(inside, normal))
    tangential = ior * (inside - cos_i * normal)
    sin2 = float(np.dot(tangential, tangential))
    if sin2 >= 1.0:
        raise ValueError("total internal reflection at the front face of the second-surface mirror")
    return tangential + np.sqrt(1.0 - sin2) * normal


def _reflect(v: Vec, n: Vec) -> Vec:
    return v - 2.0 * np.dot(v, n) * n


def _refract(v: Vec, n: Vec, n1: float, n2: float) -> Vec:
    """Unit direction ``v`` refracted from index ``n1`` into ``n2`` at a face whose normal ``n`` faces it."""
    cos_i = -float(np.dot(v, n))
    eta = n1 / n2
    k = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    if k < 0.0:
        raise ValueError("total internal reflection in the second-surface mirror")
    return eta * v + (eta * cos_i - np.sqrt(k)) * n


def _face(centre: Vec, normal: Vec, C_KE: Vec) -> MirrorFace:
    """A face with the КЭ frame's X axis projected into it as its x axis, ``y = normal × x``."""
    x = _unit(C_KE[0] - np.dot(C_KE[0], normal) * normal)
    return MirrorFace(centre, normal, x, np.cross(normal, x))


def _rotate_in_plane(v: Vec, axis: Vec, angle: float) -> Vec:
    """Rodrigues rotation of ``v`` by ``angle`` (rad, right-handed) about unit ``axis``."""
    c, s = np.cos(angle), np.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * np.dot(axis, v) * (1 - c)


def layout(inst: Instrument, gimbal: GimbalAngles | None = None) -> Layout:
    """The placements of ``inst`` at gimbal readings ``gimbal`` (rad; default the instrument's own)."""
    g = inst.gimbal if gimbal is None else gimbal
    geom = inst.geometry
    m, fx = inst.mirror, inst.effects
    C_KE = geom.C_KE()
    n_O = C_KE[2]
    toward_po = -n_O
    centre = np.array([m.offset_x_m, m.offset_y_m, m.distance_m])
    reflector = _face(centre, toward_po, C_KE)
    # Without vignetting the mirror is made so large that it clips nothing.
    half = m.diameter_m / 2.0 if fx.vignetting else 10.0 * max(1.0, m.distance_m)
    front = None
    if fx.second_surface:
        e_w = np.cos(m.wedge_azimuth_rad) * C_KE[0] + np.sin(m.wedge_azimuth_rad) * C_KE[1]
        w = m.wedge_rad
        # Front normal tilted by w so the plate thickens towards +e_w; then the pair is turned
        # in the (normal, e_w) plane until the main return leaves along the passport normal.
        nb = toward_po
        nf = _unit(nb - np.tan(w) * e_w)
        eff = refract_out(nb, nf, m.glass_ior)
        axis = np.cross(nb, e_w)
        axis = axis / np.linalg.norm(axis) if np.linalg.norm(axis) > 0 else C_KE[1]
        turn = -np.arctan2(np.dot(np.cross(nb, eff), axis), np.dot(nb, eff))
        nb, nf = _rotate_in_plane(nb, axis, turn), _rotate_in_plane(nf, axis, turn)
        reflector = _face(centre, nb, C_KE)
        front = _face(centre + m.glass_thickness_m * nb, nf, C_KE)
    figure = None
    if fx.figure_error:
        figure = Figure(m.figure_power_m, m.figure_astig_m, m.figure_astig_azimuth_rad, m.diameter_m / 2.0)
    return Layout(
        C_PO_O=geom.C_PO_O(g),
        pupil_O=np.zeros(3),
        pupil_radius_m=inst.pupil_radius_m,
        mirror_shape=m.shape,
        mirror_half_size_m=half,
        reflector=reflector,
        front=front,
        glass_ior=m.glass_ior,
        figure=figure,
        passport_normal_O=n_O,
    )
