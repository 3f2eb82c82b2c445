"""The files a rendered frame can be written as, by key: the one place that knows them.

A frame ``<stem>`` (:class:`avubench.bench.studies.render_job.RenderResult`) is written as some of

- ``irradiance_exr``, ``<stem>.exr``: float32 CCD irradiance, W m⁻² (channel ``Y``), and the
  truth, render and sensor records and the resolved bench in its header;
- ``record_json``, ``<stem>.json``: the truth, render and sensor records and the file names;
- ``preview_png``, ``<stem>.png``: the ROI magnified, analytic spots marked;
- ``dn_png``, ``<stem>_dn.png``: the DN frame, 16-bit PNG;
- ``dn_exr``, ``<stem>_dn.exr``: the DN frame, float32 EXR (``units = DN``), the records as the
  irradiance EXR's;
- ``dn_fits``, ``<stem>_dn.fits``: the DN frame, 16-bit FITS, the truth in its header.

All are ``img[row, col]``. :data:`DEFAULT_FILES` are the five that ``avubench render`` and
``avubench dataset`` write unless told otherwise (``dataset --files``). ``record_json`` is always
among them and always written last: it is what marks a dataset's frame complete for a resumed run,
and the truth a later reader needs beside any image, so a set of files without it is refused
(:func:`check_files`).

The FITS frame (:func:`fits_cards`) is what astronomers' tools take: the DN as unsigned 16-bit
(``BITPIX = 16``, ``BZERO = 32768``, read back by astropy as ``uint16``, equal to the PNG's pixels),
``BUNIT = 'adu'``, and the truth record in its header as astropy reads it: each scalar field a
``HIERARCH`` card of the record's own key (``header["spot_x_px"]``; lists and non-finite numbers
have none; a float card holds 15 significant digits, FITS's 20-character field), the frame's
``seed`` and ``sensor_seed``, and the whole records, exact, as JSON in the long-string cards
``AVUTRUTH``, ``AVURENDR`` and ``AVUSENSR`` (``json.loads(header["AVUTRUTH"])``). Pixel positions
in the cards are avubench's (METHOD.md §7: ``x_px`` the column, ``y_px`` the row, from 0, integer
at pixel centres); FITS and DS9 count pixels from 1, so their pixel is the value + 1. The
resolved bench is not in the FITS header (a card holds no line breaks): it is the set's
``bench.toml`` with the frame's overrides, and in the EXR files' headers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Protocol


class FrameSource(Protocol):
    """What a frame's files are made of: a rendered and detected frame
    (:class:`avubench.bench.studies.render_job.RenderResult`; output knows no study, so it names
    only what it reads): the truth, render and sensor records, the resolved bench (TOML), the
    rendered frame (``irradiance``, ``roi``, ``spots``), the DN frame and the record JSON."""

    truth: dict[str, Any]
    render: dict[str, Any]
    sensor: dict[str, Any]
    bench_toml: str
    frame: Any
    dn: Any

    def record(self) -> dict[str, Any]: ...


__all__ = [
    "DEFAULT_FILES", "FILE_KEYS", "FRAME_FILES", "FrameFile", "check_files", "choose_keys", "fits_cards",
]  # fmt: skip


@dataclass(frozen=True)
class FrameFile:
    """One kind of a frame's file: the suffix after its stem, the bytes a pixel of the CCD takes in
    it (for a disk estimate; 0: a small file, counted apart), whether it is written by default
    (:data:`DEFAULT_FILES`), and what writes it: ``content(result)`` gives the file's
    :data:`avubench.bench.output.files.FileContent`."""

    suffix: str
    bytes_per_px: int
    default: bool
    content: Callable[[FrameSource], Any]


def _attributes(r: FrameSource, units: str) -> dict[str, str]:
    """The EXR header's records: units, the truth, render and sensor records (JSON), the bench (TOML)."""
    from avubench.bench.output.files import json_text

    return {
        "units": units,
        "avubench_truth": json_text(r.truth, indent=None, ascii_only=True),
        "avubench_render": json_text(r.render, indent=None, ascii_only=True),
        "avubench_sensor": json_text(r.sensor, indent=None, ascii_only=True),
        "avubench_bench": r.bench_toml,
    }


def _irradiance_exr(r: FrameSource) -> Any:
    from avubench.bench.output.files import write_exr
    from avubench.scenes.render import IRRADIANCE_UNIT

    return lambda p: write_exr(p, r.frame.irradiance, _attributes(r, IRRADIANCE_UNIT))


def _record_json(r: FrameSource) -> Any:
    from avubench.bench.output.files import json_text

    return json_text(r.record()) + "\n"


def _preview_png(r: FrameSource) -> Any:
    from avubench.bench.output.files import write_png
    from avubench.bench.output.preview import preview_image

    roi = r.frame.roi
    image = preview_image(r.frame.irradiance, (roi.x0, roi.y0, roi.width, roi.height), r.frame.spots)
    return lambda p: write_png(p, image)


def _dn_png(r: FrameSource) -> Any:
    from avubench.bench.output.files import write_png

    return lambda p: write_png(p, r.dn)


def _dn_exr(r: FrameSource) -> Any:
    import numpy as np

    from avubench.bench.output.files import write_exr

    return lambda p: write_exr(p, r.dn.astype(np.float32), _attributes(r, "DN"))


def fits_cards(r: FrameSource) -> dict[str, tuple[Any, str]]:
    """The FITS frame's header cards (module docstring): keyword → (value, comment)."""
    from avubench.bench.output.files import json_text

    cards: dict[str, tuple[Any, str]] = {"BUNIT": ("adu", "data numbers (DN) of the detector's ADC")}
    for key, value in r.truth.items():
        if isinstance(value, (bool, int, str)) or (isinstance(value, float) and math.isfinite(value)):
            cards[key] = (value, "")
    cards["seed"] = (r.render["seed"], "the frame's render seed")
    cards["sensor_seed"] = (r.sensor["sensor_seed"], "the detector's seed")
    for key, record in (("AVUTRUTH", r.truth), ("AVURENDR", r.render), ("AVUSENSR", r.sensor)):
        cards[key] = (json_text(record, indent=None, ascii_only=True), "")
    return cards


#: The comment lines of the FITS frame's header.
FITS_COMMENTS = (
    "avubench DN frame: img[row, col], NAXIS1 = columns.",
    "Truth cards are avubench's truth record (bench/truth.py), one per scalar field.",
    "Pixel positions (*_x_px, *_y_px): column, row from 0, integer at pixel centres;",
    "the FITS pixel (from 1) is the value + 1. AVUTRUTH, AVURENDR, AVUSENSR: the exact",
    "truth, render and sensor records as JSON.",
)


def _dn_fits(r: FrameSource) -> Any:
    from avubench.bench.output.files import write_fits

    return lambda p: write_fits(p, r.dn, fits_cards(r), FITS_COMMENTS)


#: Every kind of a frame's file, by key, in the order a record lists them.
FRAME_FILES: dict[str, FrameFile] = {
    "irradiance_exr": FrameFile(".exr", 4, True, _irradiance_exr),
    "record_json": FrameFile(".json", 0, True, _record_json),
    "preview_png": FrameFile(".png", 0, True, _preview_png),
    "dn_png": FrameFile("_dn.png", 2, True, _dn_png),
    "dn_exr": FrameFile("_dn.exr", 4, True, _dn_exr),
    "dn_fits": FrameFile("_dn.fits", 2, False, _dn_fits),
}
#: The keys of :data:`FRAME_FILES`.
FILE_KEYS = tuple(FRAME_FILES)
#: The files written unless others are asked for: all but the FITS frame.
DEFAULT_FILES = tuple(k for k, f in FRAME_FILES.items() if f.default)


def choose_keys(
    keys: str | Iterable[str], known: tuple[str, ...], required: str, why: str, unknown: str, allowed: str
) -> tuple[str, ...]:
    """``keys`` (a comma-separated text, or the keys) as a tuple in ``known``'s order; a key not in
    ``known`` (``unknown.format(key=…)`` says so), one given twice, none at all, an empty one, or a
    set without ``required`` (``why``) is refused with a :class:`~avubench.bench.config.BenchError`
    (one line) that ends with ``allowed``."""
    from avubench.bench.config import BenchError  # here: the command line's parser reads this module

    given = [k.strip() for k in keys.split(",")] if isinstance(keys, str) else [str(k) for k in keys]
    if not any(given):
        raise BenchError(f"files: none given; {allowed}")
    if "" in given:
        raise BenchError(f"files: an empty key (a stray comma) in {','.join(given)!r}; {allowed}")
    for k in given:
        if k not in known:
            raise BenchError(f"files: {unknown.format(key=repr(k))}; {allowed}")
    twice = sorted({k for k in given if given.count(k) > 1})
    if twice:
        raise BenchError(f"files: {', '.join(twice)} given twice; {allowed}")
    if required not in given:
        raise BenchError(f"files: {required} cannot be left out ({why}); {allowed}")
    return tuple(k for k in known if k in given)


def check_files(keys: str | Iterable[str]) -> tuple[str, ...]:
    """``keys`` (a comma-separated text, or the keys) as a tuple in :data:`FRAME_FILES`' order; an
    unknown key, one given twice, none at all, or a set without ``record_json`` is refused with a
    :class:`~avubench.bench.config.BenchError` (one line) that names the allowed keys
    (:func:`choose_keys`)."""
    return choose_keys(
        keys, FILE_KEYS, "record_json", "it holds the truth and marks a frame complete",
        "unknown file key {key}", f"the keys are {', '.join(FILE_KEYS)}",
    )  # fmt: skip
