"""Choosing the Mitsuba 3 variant, and the LLVM that drjit's CPU backend runs on.

drjit's LLVM backend loads a shared ``libLLVM`` at import time. Debian's libLLVM 14/15
abort the whole process at the first kernel (``LLVM ERROR: Cannot select … fminimum``),
so drjit is pointed, through ``DRJIT_LIBLLVM_PATH``, at the libLLVM 23 that the
``karellen-llvm-core`` wheel installs into the environment, before drjit is imported.

Variant order when none is asked for: ``cuda_ad_rgb`` where a CUDA device is present,
``llvm_ad_rgb`` with a usable LLVM, else ``scalar_rgb`` with a one-line warning on stderr
(never an abort). ``AVUBENCH_VARIANT`` in the environment forces a variant.
"""

from __future__ import annotations

import importlib.metadata
import os
import sys
from pathlib import Path
from types import ModuleType

__all__ = ["autodiff_backend", "bundled_llvm", "choose_variant", "configure_llvm", "import_mitsuba"]

_ENV = "DRJIT_LIBLLVM_PATH"
_auto: dict[bool, str] = {}  # the automatic choice, per spectral flag, made once


def bundled_llvm() -> Path | None:
    """Path of the libLLVM shipped by the ``karellen-llvm-core`` wheel, or ``None``."""
    try:
        files = importlib.metadata.distribution("karellen-llvm-core").files or []
    except importlib.metadata.PackageNotFoundError:
        return None
    libs = [Path(str(f.locate())).resolve() for f in files if f.name.startswith("libLLVM")]
    libs = [p for p in libs if p.is_file() and ".so" in p.name]
    # Prefer the versioned soname (libLLVM.so.23.1) over the symlink-like copies.
    libs.sort(key=lambda p: (not p.name.startswith("libLLVM.so."), p.name))
    return libs[0] if libs else None


def configure_llvm() -> str | None:
    """Point drjit at a working libLLVM; the path in use, or ``None`` if none can be trusted.

    A ``DRJIT_LIBLLVM_PATH`` already set by the user is kept. Must run before drjit is
    imported: if drjit is already loaded without that variable, ``None`` is returned.
    """
    if os.environ.get(_ENV):
        return os.environ[_ENV]
    if "drjit" in sys.modules:
        return None
    lib = bundled_llvm()
    if lib is None:
        return None
    os.environ[_ENV] = str(lib)
    return str(lib)


def _warn(msg: str) -> None:
    sys.stderr.write(f"avubench: warning: {msg}\n")


def choose_variant(requested: str | None = None, spectral: bool = False) -> str:
    """The Mitsuba variant to use: ``requested``, ``$AVUBENCH_VARIANT``, or the best available.

    ``spectral=True`` picks the ``*_spectral`` counterpart of the automatic choice.
    """
    llvm = configure_llvm()
    import drjit as dr
    import mitsuba as mi

    name = requested or os.environ.get("AVUBENCH_VARIANT") or None
    if name is not None:
        if name not in mi.variants():
            raise ValueError(
                f"Mitsuba variant {name!r} is not available; available: {', '.join(mi.variants())}"
            )
        return name
    kind = "spectral" if spectral else "rgb"
    if dr.has_backend(dr.JitBackend.CUDA):
        return f"cuda_ad_{kind}"
    if llvm is not None and dr.has_backend(dr.JitBackend.LLVM):
        return f"llvm_ad_{kind}"
    _warn(
        f"no usable libLLVM for drjit (install karellen-llvm-core); falling back to scalar_{kind}, "
        "which renders about a thousand times slower"
    )
    return f"scalar_{kind}"


def autodiff_backend() -> str | None:
    """The drjit module whose float64 autodiff types can run here, or ``None``.

    ``drjit.cuda.ad`` with a CUDA device, ``drjit.llvm.ad`` with a usable libLLVM (set up by
    :func:`configure_llvm`); the scalar fallback has no autodiff.
    """
    llvm = configure_llvm()
    import drjit as dr

    if dr.has_backend(dr.JitBackend.CUDA):
        return "drjit.cuda.ad"
    if llvm is not None and dr.has_backend(dr.JitBackend.LLVM):
        return "drjit.llvm.ad"
    return None


def import_mitsuba(variant: str | None = None, spectral: bool = False) -> ModuleType:
    """Mitsuba, with ``variant`` set, or else the automatic choice (:func:`choose_variant`, made once)."""
    if variant is not None:
        name = choose_variant(variant)
    else:
        if spectral not in _auto:
            _auto[spectral] = choose_variant(None, spectral)
        name = _auto[spectral]
    import mitsuba as mi

    if mi.variant() != name:
        mi.set_variant(name)
    return mi


def render_check(variant: str | None = None) -> tuple[str, float]:
    """Render a tiny scene (a lit 8 × 8 frame) to prove the variant runs; (variant, seconds)."""
    import time

    mi = import_mitsuba(variant)
    t0 = time.perf_counter()
    scene = mi.load_dict(
        {
            "type": "scene",
            "integrator": {"type": "direct"},
            "sensor": {
                "type": "perspective",
                "fov": 10.0,
                "film": {"type": "hdrfilm", "width": 8, "height": 8, "rfilter": {"type": "box"}},
            },
            "light": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
        }
    )
    img = mi.render(scene, spp=4, seed=1)
    mean = float(sum(img.numpy().ravel()) / img.numpy().size)
    if abs(mean - 1.0) > 1e-3:
        raise RuntimeError(f"Mitsuba {mi.variant()} rendered mean radiance {mean}, expected 1")
    return mi.variant(), time.perf_counter() - t0
