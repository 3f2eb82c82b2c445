"""Where every part of the bench sits in frame O: :mod:`avubench.optics.layout`, under the name the
scene's modules import it by (pure geometry, it lives in optics so that the pipeline's return-shift
prediction can use it)."""

from __future__ import annotations

from avubench.optics.layout import Figure, Layout, MirrorFace, layout, refract_out

__all__ = ["Figure", "Layout", "MirrorFace", "layout", "refract_out"]
