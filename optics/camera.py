"""CCD camera geometry: the one place that converts pixels ↔ CCD metres ↔ directions.

Pixel convention (METHOD.md §7): an image is ``img[row, col]``; a pixel position is
``(x_px, y_px) = (column, row)`` with integer values at pixel centres. Columns grow along
``+X_PZS``, rows along ``+Y_PZS``. The CCD (PZS-frame) point of a pixel position is
``(x, y) = ((x_px − c_x)·p, (y_px − c_y)·p)`` in metres, for pitch ``p`` and principal point
``(c_x, c_y)``, by default the array centre ``((W−1)/2, (H−1)/2)``.

The objective images a distant object seen along the unit direction ``u`` (actual ПО
frame) at ``(x, y) = −f·(u_x/u_z, u_y/u_z)``: the image is real and inverted. With the CCD
defocused by δ (behind the focal plane for δ > 0) the blur disk of an ideal thin lens is
centred on its chief ray, at ``−(f + δ)·(u_x/u_z, u_y/u_z)``: the plate scale is the image
distance ``f + δ``, and ``f`` below means it. Lens
distortion, when set, follows OpenCV's model, whose camera frame is therefore
``(−X_PO, −Y_PO, Z_PO)``; with zero coefficients the closed form above is used directly.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from avubench.optics.arrays import NUMPY, namespace

__all__ = ["Camera"]

Array = NDArray[np.float64]

#: Undistortion iterations stop at this change of normalised coordinates (≈1e-11 px).
_UNDISTORT_CRITERIA = (3, 200, 1e-16)  # cv2.TERM_CRITERIA_COUNT | EPS, max count, eps


@dataclass(frozen=True)
class Camera:
    """An ideal (optionally distorted) objective on a CCD.

    focal_length_m
        focal length f of the objective, metres.
    pixel_pitch_m
        pixel pitch p, metres (square pixels).
    width_px, height_px
        resolution W × H.
    cx_px, cy_px
        principal point in pixel positions (column, row); ``None`` means the array centre.
    distortion
        OpenCV coefficients ``(k1, k2, p1, p2, k3)``, dimensionless; all zero = none.
    defocus_m
        CCD defocus δ, metres: its distance from the lens minus f.
    """

    focal_length_m: float
    pixel_pitch_m: float
    width_px: int
    height_px: int
    cx_px: float | None = None
    cy_px: float | None = None
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    defocus_m: float = 0.0

    @property
    def c_px(self) -> tuple[float, float]:
        """Principal point ``(c_x, c_y)`` in pixel positions, defaults resolved."""
        cx = (self.width_px - 1) / 2.0 if self.cx_px is None else float(self.cx_px)
        cy = (self.height_px - 1) / 2.0 if self.cy_px is None else float(self.cy_px)
        return cx, cy

    def split_pixels(self, k: int) -> Camera:
        """The same CCD with each pixel split ``k × k``: fine pixel ``j = k·i … k·i + k − 1`` of
        pixel ``i`` (METHOD.md §7 positions: fine ``x_f = k·x + (k − 1)/2``), pitch ``p/k``; the
        principal point moved with it, so every direction lands on the same spot of the CCD."""
        if k < 1:
            raise ValueError(f"k must be a whole number ≥ 1; got {k}")
        cx, cy = self.c_px
        return dataclasses.replace(
            self,
            pixel_pitch_m=self.pixel_pitch_m / k,
            width_px=self.width_px * k,
            height_px=self.height_px * k,
            cx_px=k * cx + (k - 1) / 2.0,
            cy_px=k * cy + (k - 1) / 2.0,
        )

    @property
    def image_distance_m(self) -> float:
        """Lens-to-CCD distance ``f + δ``, metres: the plate scale."""
        return self.focal_length_m + self.defocus_m

    @property
    def focal_px(self) -> float:
        """Plate scale in pixels, ``(f + δ) / p``."""
        return self.image_distance_m / self.pixel_pitch_m

    @property
    def pixel_angle_rad(self) -> float:
        """The angle one pixel spans seen from the lens near the principal point, ``p / (f + δ)``,
        rad (the inverse of :attr:`focal_px`): a length in px times it is an angle."""
        return 1.0 / self.focal_px

    def at_focus(self) -> Camera:
        """This camera with its CCD in the focal plane (δ = 0): the reticle's conjugate plane."""
        return dataclasses.replace(self, defocus_m=0.0)

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return any(k != 0.0 for k in self.distortion)

    def camera_matrix(self) -> Array:
        """OpenCV camera matrix ``[[f/p, 0, c_x], [0, f/p, c_y], [0, 0, 1]]``."""
        cx, cy = self.c_px
        return np.array([[self.focal_px, 0.0, cx], [0.0, self.focal_px, cy], [0.0, 0.0, 1.0]])

    # --- pixels ↔ CCD metres (linear, METHOD.md §7) ---------------------------------------

    def pixel_to_ccd(self, xy_px: ArrayLike) -> Array:
        """Pixel positions ``(…, 2)`` (column, row) → PZS-frame CCD points ``(…, 2)``, metres."""
        x, y = self.pixel_to_ccd_xy(*np.moveaxis(np.asarray(xy_px, dtype=float), -1, 0))
        return np.stack([x, y], axis=-1)

    def pixel_to_ccd_xy(self, x_px: Any, y_px: Any) -> tuple[Any, Any]:
        """``pixel_to_ccd`` for separate coordinate arrays of any array type (numpy, drjit), metres."""
        cx, cy = self.c_px
        return (x_px - cx) * self.pixel_pitch_m, (y_px - cy) * self.pixel_pitch_m

    def ccd_to_pixel(self, xy_m: ArrayLike) -> Array:
        """PZS-frame CCD points ``(…, 2)``, metres → pixel positions ``(…, 2)`` (column, row)."""
        x, y = self.ccd_to_pixel_xy(*np.moveaxis(np.asarray(xy_m, dtype=float), -1, 0))
        return np.stack([x, y], axis=-1)

    def ccd_to_pixel_xy(self, x_m: Any, y_m: Any) -> tuple[Any, Any]:
        """``ccd_to_pixel`` for separate coordinate arrays of any array type (numpy, drjit), px."""
        cx, cy = self.c_px
        return x_m / self.pixel_pitch_m + cx, y_m / self.pixel_pitch_m + cy

    # --- directions ↔ pixels -----------------------------------------------------------

    def direction_to_pixel(self, u_PO: ArrayLike) -> Array:
        """Directions ``(…, 3)`` of distant objects, actual ПО frame → image pixel positions ``(…, 2)``.

        ``x_px = c_x − (f/p)·u_x/u_z``, ``y_px = c_y − (f/p)·u_y/u_z``, distortion applied
        in OpenCV's camera frame ``(−X_PO, −Y_PO, Z_PO)`` when set. Needs ``u_z > 0``.
        """
        xp = namespace(u_PO)
        if xp is not NUMPY:
            self._closed_form_only("direction_to_pixel")
            return xp.vector(*self.project_xy(u_PO[0], u_PO[1], u_PO[2]))
        u = np.asarray(u_PO, dtype=float)
        if np.any(u[..., 2] <= 0.0):
            raise ValueError("direction_to_pixel: direction points away from the objective (u_z ≤ 0)")
        if not self.has_distortion:
            return np.stack(self.project_xy(u[..., 0], u[..., 1], u[..., 2]), axis=-1)
        import cv2

        obj = np.stack([-u[..., 0], -u[..., 1], u[..., 2]], axis=-1).reshape(-1, 1, 3)
        zero = np.zeros(3)
        px, _ = cv2.projectPoints(
            obj, zero, zero, self.camera_matrix(), np.asarray(self.distortion, dtype=float)
        )
        return px.reshape(u.shape[:-1] + (2,))

    def pixel_to_direction(self, xy_px: ArrayLike) -> Array:
        """Image pixel positions ``(…, 2)`` → unit directions ``(…, 3)`` in the actual ПО frame.

        The inverse of :meth:`direction_to_pixel`: ``u ∝ (−x, −y, f)`` for the undistorted
        CCD point ``(x, y)``; with distortion, OpenCV's iterative undistortion is run to
        convergence (≈1e-11 px), not its default five iterations.
        """
        xp = namespace(xy_px)
        if xp is not NUMPY:
            self._closed_form_only("pixel_to_direction")
            return xp.vector(*self.unproject_xy(xy_px[0], xy_px[1]))
        xy = np.asarray(xy_px, dtype=float)
        if not self.has_distortion:
            return np.stack(self.unproject_xy(xy[..., 0], xy[..., 1]), axis=-1)
        import cv2

        xn = cv2.undistortPoints(
            xy.reshape(-1, 1, 2),
            self.camera_matrix(),
            np.asarray(self.distortion, dtype=float),
            criteria=_UNDISTORT_CRITERIA,
        ).reshape(xy.shape)
        v = np.concatenate([-xn, np.ones(xn.shape[:-1] + (1,))], axis=-1)
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    def project_xy(self, ux: Any, uy: Any, uz: Any) -> tuple[Any, Any]:
        """Undistorted pixel position of direction ``(u_x, u_y, u_z)``, any array type:
        ``(c_x − (f/p)·u_x/u_z, c_y − (f/p)·u_y/u_z)``."""
        cx, cy = self.c_px
        return cx - self.focal_px * ux / uz, cy - self.focal_px * uy / uz

    def unproject_xy(self, x_px: Any, y_px: Any) -> tuple[Any, Any, Any]:
        """Unit direction ``∝ (−x, −y, f)`` of an undistorted pixel position, any array type."""
        cx, cy = self.c_px
        xn, yn = (x_px - cx) / self.focal_px, (y_px - cy) / self.focal_px
        r = namespace(xn, yn).sqrt(xn * xn + yn * yn + 1.0)
        return -xn / r, -yn / r, 1.0 / r

    def ideal_pixel_xy(self, x_px: Any, y_px: Any, iterations: int = 20) -> tuple[Any, Any, Any]:
        """The undistorted pixel position of a distorted one, any array type (numpy, drjit), and
        the area ratio ``|∂ideal/∂distorted|`` there (dimensionless): the render's objective.

        OpenCV's model on the normalised coordinates ``((x − c_x)/(f/p), (y − c_y)/(f/p))``,
        inverted by its own fixed-point iteration (``iterations`` steps: for the coefficients
        of a real objective the 20 default converge to float32 round-off); the area ratio is
        ``1/det`` of the forward model's Jacobian at the undistorted point. No distortion:
        the position itself and 1.
        """
        if not self.has_distortion:
            return x_px, y_px, 1.0
        k1, k2, p1, p2, k3 = (float(k) for k in self.distortion)
        cx, cy = self.c_px
        fp = self.focal_px
        xd, yd = (x_px - cx) / fp, (y_px - cy) / fp
        x, y = xd, yd
        for _ in range(iterations):
            r2 = x * x + y * y
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            x = (xd - (2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x))) / radial
            y = (yd - (p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y)) / radial
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        dradial = k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2)  # d radial / d r²
        a = radial + 2.0 * x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x
        b = 2.0 * x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y
        d = radial + 2.0 * y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x
        return cx + fp * x, cy + fp * y, 1.0 / (a * d - b * b)

    def _closed_form_only(self, what: str) -> None:
        if self.has_distortion:
            raise ValueError(f"{what}: lens distortion is modelled through OpenCV, on numpy arrays only")

    def in_frame(self, xy_px: ArrayLike, margin_px: float = 0.0) -> bool:
        """True when the pixel position lies on the sensor, at least ``margin_px`` from its edge."""
        x, y = np.asarray(xy_px, dtype=float)
        lo = -0.5 + margin_px
        return bool(
            lo <= x <= self.width_px - 0.5 - margin_px and lo <= y <= self.height_px - 0.5 - margin_px
        )
