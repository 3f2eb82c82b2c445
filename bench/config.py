"""The bench: every instrument and study parameter, loaded from TOML and validated at the boundary.

A bench is the keys' declared defaults (:mod:`avubench.bench.sections`: the instrument's physical
sections; :mod:`avubench.bench.params`: one section per study), overlaid by the user's file, then
by ``--set section.key=value`` overrides, then by typed values (``set={"section.key": value}``),
in that order. Every key carries its unit in its name (``focal_length_mm``); every value is
checked for type and range (:mod:`avubench.bench.schema`), and a bad one raises
:class:`BenchError` with a one-line message naming the key and what is allowed. The resolved
bench converts to the internal SI objects of :mod:`optics` (radians, metres;
:class:`~avubench.bench.sections.InstrumentSections`).

The shipped ``default.toml`` is generated from the declarations (:func:`default_toml`;
``python -m avubench.bench.config --write-default`` rewrites it), and ``avubench bench show``
prints :func:`bench_table`: each key's resolved value, where it came from, unit, allowed range
and meaning.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from avubench.bench.output.table import Column, Table
from avubench.bench.params import (
    STUDY_SECTIONS,
    AcceptanceParams,
    BudgetParams,
    CampaignParams,
    LegacyParams,
    PipelineParams,
    ReplayParams,
    SelfcalParams,
)
from avubench.bench.schema import (
    BenchError,
    Spec,
    build_section,
    check_value,
    format_override,
    keys_of,
    overlay,
    parse_override,
    section_defaults,
    section_toml,
    toml_value,
)
from avubench.bench.sections import (
    ANGLE_DEG,
    PHYSICAL_SECTIONS,
    SMALL_ARCSEC,
    SWITCHED,
    THIN,
    CameraSection,
    Effects,
    Gimbal,
    InstrumentSections,
    Mirror,
    Mounting,
    Render,
    Sensor,
    SensorModels,
    Source,
    objective_lens,
)

__all__ = [
    "ANGLE_DEG",
    "DEFAULT_BENCH",
    "SECTIONS",
    "SHIPPED_BENCHES",
    "SMALL_ARCSEC",
    "Acceptance",
    "AcceptanceParams",
    "Bench",
    "BenchConfig",
    "BenchError",
    "Budget",
    "BudgetParams",
    "CameraSection",
    "Campaign",
    "CampaignParams",
    "Effects",
    "Gimbal",
    "Legacy",
    "LegacyParams",
    "Mirror",
    "Mounting",
    "PipelineParams",
    "Render",
    "Replay",
    "ReplayParams",
    "Selfcal",
    "SelfcalParams",
    "Sensor",
    "SensorModels",
    "Source",
    "Spec",
    "bench_from_toml",
    "bench_path",
    "bench_table",
    "default_toml",
    "format_override",
    "load_bench",
    "parse_override",
    "shipped_benches",
]

DEFAULT_BENCH = Path(__file__).with_name("default.toml")
#: The shipped benches beside the default (``paper-instrument-1`` …), loadable by name.
SHIPPED_BENCHES = Path(__file__).with_name("benches")


def shipped_benches() -> dict[str, Path]:
    """The shipped benches by name (the file name without ``.toml``): what ``avubench bench list``
    prints and what a BENCH argument may name instead of a path."""
    return {p.stem: p for p in sorted(SHIPPED_BENCHES.glob("*.toml"))}


def bench_path(path: str | Path) -> Path:
    """``path`` as a file: itself where it exists (or names a folder, a path, a ``.toml`` file), else
    the shipped bench of that name (:func:`shipped_benches`), or of that file name under
    ``benches/`` (``benches/star-camera-real-objective.toml``, as the shipped benches' comments and
    the docs write them)."""
    p = Path(path)
    shipped = shipped_benches()
    if not p.exists() and p.name == str(path) and str(path) in shipped:
        return shipped[str(path)]
    under_benches = p.suffix == ".toml" and p.parent == Path(SHIPPED_BENCHES.name)
    if not p.exists() and under_benches and p.stem in shipped:
        return shipped[p.stem]
    return p


#: Every section of a bench, in file order: name → section class.
SECTIONS: dict[str, type] = {**PHYSICAL_SECTIONS, **STUDY_SECTIONS}

# The study sections' earlier names (``Campaign``, …); the physical sections are importable from here too.
Campaign = CampaignParams
Budget = BudgetParams
Legacy = LegacyParams
Replay = ReplayParams
Acceptance = AcceptanceParams
Selfcal = SelfcalParams
# The engine's helpers under their earlier private names (other modules' imports of them keep working).
_check_value, _build_section, _toml_value = check_value, build_section, toml_value

#: ``default.toml``'s header comment.
HEADER = """\
# avubench default bench: a CCD star-sighting head (ПО АВУ) on a three-axis
# gyro-stabiliser (ТГС), calibrated by autocollimation off the mirror КЭ.
# Every key carries its unit in its name; `avubench bench show` lists them with
# their meaning and allowed range. Where the numbers come from: docs/BENCH.md.
# A key shown as a comment is absent: the comment says what it then means.
# Generated from the keys' declarations (bench/sections.py, bench/params.py):
# `python -m avubench.bench.config --write-default` rewrites it.
"""

#: Where a value came from (:meth:`Bench.origin_of`): the declaration, a bench file, a ``--set``
#: override, a typed value (``set=`` / :meth:`Bench.with_values`).
FROM_DEFAULT, FROM_FILE, FROM_OVERRIDE, FROM_SET = "default", "file", "--set", "set"
#: Where a key derived from another came from: ``camera.focal_length_mm`` from a lens (:data:`DERIVED`).
FROM_DERIVED = "derived from camera.objective"
#: The keys a lens prescription (``camera.objective``) gives, and how, from its paraxial figures
#: at ``source.wavelength_nm`` (metres → the keys' mm): a bench may not set them beside it.
DERIVED: dict[str, str] = {
    "camera.focal_length_mm": "efl_m",
    "camera.entrance_pupil_mm": "entrance_pupil_diameter_m",
}
#: Keys a lens prescription does not combine with, and the value they must keep: its own distortion
#: is traced (no OpenCV polynomial on top), and the housing's glow is modelled for the thin lens only.
NOT_WITH_LENS: dict[str, Any] = {
    **{f"camera.distortion_{k}": 0.0 for k in ("k1", "k2", "p1", "p2", "k3")},
    "effects.stray_light": False,
}


@dataclass(frozen=True)
class Bench(InstrumentSections):
    """A resolved, validated bench, in the user units of its keys.

    ``origin``: the bench file (or ``"default"``). ``provenance``: ``section.key`` → where its
    value came from, for the keys not at their declared default (:meth:`origin_of`).
    """

    mounting: Mounting
    mirror: Mirror
    gimbal: Gimbal
    camera: CameraSection
    source: Source
    effects: Effects
    render: Render
    sensor: Sensor
    sensor_models: SensorModels
    pipeline: PipelineParams
    campaign: CampaignParams
    budget: BudgetParams
    legacy: LegacyParams
    replay: ReplayParams
    acceptance: AcceptanceParams
    selfcal: SelfcalParams
    origin: str = "default"
    provenance: Mapping[str, str] = field(default_factory=dict, compare=False, repr=False)

    # --- serialisation ---------------------------------------------------------------
    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Section → key → value, in the keys' units (a valid bench file's content; lists as lists,
        as JSON and TOML read them back); an absent optional key, and a key derived from another
        (:data:`DERIVED`: a lens's focal length), are left out."""
        return {
            name: {k: list(v) if isinstance(v, tuple) else v for k, v in table.items() if v is not None}
            for name, table in self._stated().items()
        }

    def to_toml(self) -> str:
        """The resolved bench as a TOML file that :func:`load_bench` reads back unchanged (the keys
        derived from another left out, as absent keys are: loading derives them again)."""
        lines = [f"# avubench resolved bench (from {self.origin})"]
        data = self._stated()
        for name, cls in SECTIONS.items():
            lines += ["", *section_toml(name, cls, data[name], notes=False)]
        return "\n".join(lines) + "\n"

    def _stated(self) -> dict[str, dict[str, Any]]:
        """:func:`_data`, the keys derived from another (:data:`DERIVED`) as ``None`` (left out)."""
        data = _data(self)
        for key in DERIVED:
            if self.provenance.get(key) == FROM_DERIVED:
                section, name = key.split(".")
                data[section][name] = None
        return data

    def resolved_dict(self) -> dict[str, dict[str, Any]]:
        """Section → key → :meth:`resolved` value (``None`` where a key is absent and takes no
        other key's value, e.g. ``acceptance.test_date``: the replay's time); ``bench show --json``."""
        return {
            name: {k.name: _listed(self.resolved(f"{name}.{k.name}")) for k in keys_of(cls)}
            for name, cls in SECTIONS.items()
        }

    @staticmethod
    def specs() -> dict[str, dict[str, Spec]]:
        """Section → key → :class:`Spec` (unit, meaning, allowed range)."""
        return {name: {k.name: k.spec for k in keys_of(cls)} for name, cls in SECTIONS.items()}

    # --- values ------------------------------------------------------------------------
    def value(self, key: str) -> Any:
        """The value of ``section.key`` as set (``None``: an absent optional key)."""
        section, name = _split(key)
        return getattr(getattr(self, section), name)

    def resolved(self, key: str) -> Any:
        """The value ``section.key`` stands for: its own, or where it is absent the value of the key
        it inherits (``campaign.sensor_noise_psi_arcsec`` → ``campaign.sensor_noise_arcsec``),
        or ``None`` where it inherits none (its :attr:`Spec.absent` says what that means)."""
        value = self.value(key)
        while value is None and (inherits := _spec(key).inherits):
            key, value = inherits, self.value(inherits)
        return value

    def origin_of(self, key: str) -> str:
        """Where the value of ``section.key`` came from: ``"default"``, ``"file"``, ``"--set"``,
        ``"set"``, or for an absent optional key ``"as <key>"`` (or what its absence means)."""
        spec = _spec(key)
        if self.value(key) is None:
            return f"as {spec.inherits}" if spec.inherits else f"absent: {spec.absent}"
        return self.provenance.get(key, FROM_DEFAULT)

    def with_values(self, values: Mapping[str, Any]) -> Bench:
        """A new bench with typed values set, ``{"section.key": value}``, validated like a file's
        (``None`` makes an optional key absent)."""
        data, written = _data(self), []
        for dotted, value in values.items():
            section, _, key = dotted.partition(".")
            if not key:
                raise BenchError(f"{dotted!r}: the key must be section.key, e.g. camera.focal_length_mm")
            written += overlay(data, {section: {key: value}}, dotted)
        return _from_dict(data, self.origin, {**self.provenance, **dict.fromkeys(written, FROM_SET)})

    def thin_reference_values(self) -> dict[str, Any]:
        """The values that swap ``camera.objective``'s prescription for its thin reference: the ideal
        thin lens of the same derived focal length and entrance pupil (mm, :data:`DERIVED`, at
        ``source.wavelength_nm``); for a thin-lens bench its own values, which change nothing.
        ``bench.with_values(bench.thin_reference_values())`` is that bench."""
        return {"camera.objective": THIN, **{key: self.value(key) for key in DERIVED}}

    def thin_reference(self) -> Bench:
        """This bench with its objective the thin lens of the same focal length and entrance pupil
        (:meth:`thin_reference_values`); every other key as it is."""
        return self.with_values(self.thin_reference_values())

    def with_overrides(self, overrides: list[str]) -> Bench:
        """A new bench with ``section.key=value`` overrides applied and validated."""
        if not overrides:
            return self
        data, written = _data(self), []
        for text in overrides:
            section, key, value = parse_override(text)
            written += overlay(data, {section: {key: value}}, f"--set {text}")
        return _from_dict(data, self.origin, {**self.provenance, **dict.fromkeys(written, FROM_OVERRIDE)})

    def table(self) -> Table:
        """:func:`bench_table` of this bench."""
        return bench_table(self)


#: The earlier name of :class:`Bench`.
BenchConfig = Bench


#: ``section.key`` → its :class:`Spec`, every key of every section.
_SPECS = {f"{name}.{k.name}": k.spec for name, cls in SECTIONS.items() for k in keys_of(cls)}


def _split(key: str) -> tuple[str, str]:
    if key not in _SPECS:
        raise BenchError(f"unknown key {key!r}")
    section, _, name = key.partition(".")
    return section, name


def _spec(key: str) -> Spec:
    _split(key)
    return _SPECS[key]


def _listed(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _data(bench: Bench) -> dict[str, dict[str, Any]]:
    """Section → key → value of every key (``None``: absent), the form :func:`_from_dict` reads."""
    return {name: _section_values(getattr(bench, name)) for name in SECTIONS}


def _section_values(section: Any) -> dict[str, Any]:
    return {f.name: getattr(section, f.name) for f in dataclasses.fields(section)}  # values are immutable


def _defaults() -> dict[str, dict[str, Any]]:
    return {name: section_defaults(cls) for name, cls in SECTIONS.items()}


def _from_dict(
    data: dict[str, dict[str, Any]], origin: str, provenance: Mapping[str, str] | None = None
) -> Bench:
    provenance = dict(provenance or {})
    _derive(data, provenance)
    sections = {name: build_section(name, cls, data[name]) for name, cls in SECTIONS.items()}
    _check_spectrum(sections["source"], sections["sensor"], sections["camera"])
    return Bench(**sections, origin=origin, provenance=provenance)


def _check_spectrum(source: Source, sensor: Sensor, camera: CameraSection) -> None:
    """:class:`BenchError` in one line where the source's spectrum cannot be used: its table unreadable,
    its range outside the QE curve's (``sensor.quantum_efficiency_csv``) or, with a prescription,
    outside a glass's Sellmeier fit."""
    if source.spectrum == "mono" and sensor.quantum_efficiency_csv is None:
        return
    spectrum = source.spectral_power()
    lo, hi = spectrum.range_nm
    curve = sensor.quantum_efficiency_curve()
    if curve is not None and (lo < curve.range_nm[0] or hi > curve.range_nm[1]):
        raise BenchError(
            f"sensor.quantum_efficiency_csv = {sensor.quantum_efficiency_csv!r} holds "
            f"{curve.range_nm[0]:g}–{curve.range_nm[1]:g} nm; the source's spectrum spans {lo:g}–{hi:g} nm"
        )
    lens = camera.prescription()
    if lens is None or spectrum.is_mono:
        return
    from avubench.optics.lens.glass import AIR, glass

    for g in sorted({s.glass for s in lens.surfaces} - {AIR}):
        fit = glass(g).range_um
        if lo < fit[0] * 1e3 or hi > fit[1] * 1e3:
            raise BenchError(
                f"source.spectrum = {source.spectrum!r} spans {lo:g}–{hi:g} nm, outside glass {g}'s "
                f"Sellmeier fit ({fit[0] * 1e3:g}–{fit[1] * 1e3:g} nm) "
                f"in camera.objective = {camera.objective!r}"
            )


def _derive(data: dict[str, dict[str, Any]], provenance: dict[str, str]) -> None:
    """The :data:`DERIVED` keys written into ``data`` from ``camera.objective``'s lens (marked
    :data:`FROM_DERIVED` in ``provenance``), or given back their defaults for the thin lens; a
    derived key set beside a lens (a file, ``--set``, ``set=``) or a :data:`NOT_WITH_LENS` key off
    its value raises :class:`BenchError`."""
    objective = check_value("camera.objective", str, _SPECS["camera.objective"], data["camera"]["objective"])
    if objective == THIN:
        for key in DERIVED:
            if provenance.get(key) == FROM_DERIVED:
                section, name = key.split(".")
                data[section][name] = section_defaults(SECTIONS[section])[name]
                del provenance[key]
        return
    for key in DERIVED:
        if provenance.get(key, FROM_DERIVED) not in (FROM_DERIVED, FROM_DEFAULT):
            section, name = key.split(".")
            raise BenchError(
                f"{key} = {data[section][name]!r} is derived from camera.objective = {objective!r}: "
                f'leave it out (or set camera.objective = "{THIN}")'
            )
    for key, value in NOT_WITH_LENS.items():
        section, name = key.split(".")
        if data[section][name] != value:
            raise BenchError(
                f"{key} = {toml_value(data[section][name])} does not combine with camera.objective = "
                f"{objective!r}: a prescription's distortion is traced, and the housing's glow is the thin "
                f"lens's only (set it to {toml_value(value)})"
            )
    from avubench.optics.lens.paraxial import paraxial_figures

    wavelength = check_value("source.wavelength_nm", float, _SPECS["source.wavelength_nm"],
                             data["source"]["wavelength_nm"])  # fmt: skip
    figures = paraxial_figures(objective_lens(objective), wavelength)
    for key, figure in DERIVED.items():
        section, name = key.split(".")
        data[section][name] = getattr(figures, figure) * 1e3
        provenance[key] = FROM_DERIVED


def default_toml() -> str:
    """The text of the shipped ``default.toml``: every key's declared default, with its comment."""
    data = _defaults()
    lines = [HEADER.rstrip("\n")]
    for name, cls in SECTIONS.items():
        lines += ["", *section_toml(name, cls, data[name], notes=True)]
    return "\n".join(lines) + "\n"


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise BenchError(f"cannot read bench file '{path}': {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise BenchError(f"bench file '{path}' is not UTF-8 text") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise BenchError(f"bench file '{path}' is not valid TOML: {e}") from None


def bench_from_toml(text: str, origin: str) -> Bench:
    """A bench from TOML text (as written into a frame's metadata), overlaid on the defaults."""
    data = _defaults()
    try:
        written = overlay(data, tomllib.loads(text), origin)
    except tomllib.TOMLDecodeError as e:
        raise BenchError(f"{origin}: the bench is not valid TOML: {e}") from None
    try:
        return _from_dict(data, origin, dict.fromkeys(written, FROM_FILE))
    except BenchError as e:
        raise BenchError(f"{origin}: {e}") from None


def load_bench(
    path: str | Path | None = None,
    overrides: list[str] | None = None,
    *,
    set: Mapping[str, Any] | None = None,
) -> Bench:
    """The declared defaults, overlaid by the file at ``path`` (if any), then by ``overrides``
    (``section.key=value`` text, the CLI's ``--set``), then by ``set`` (``{"section.key": value}``,
    typed values; ``None`` makes an optional key absent).

    A user file may hold any subset of the keys; the rest keep their default values. Files written
    before the per-axis keys were optional load unchanged (their −1, 0 or "" read as absent).
    Raises :class:`BenchError` (one line, naming the key) on any bad input.
    """
    data = _defaults()
    origin, written = "default", []
    if path is not None:
        file = bench_path(path)
        if not file.exists():
            names = ", ".join(shipped_benches())
            raise BenchError(
                f"cannot read bench file '{path}': No such file or directory (nor a shipped bench: {names})"
            )
        origin = str(file)
        written = overlay(data, _read_toml(file), origin)
    try:
        bench = _from_dict(data, origin, dict.fromkeys(written, FROM_FILE))
    except BenchError as e:
        raise BenchError(f"{origin}: {e}") from None
    bench = bench.with_overrides(list(overrides or []))
    return bench.with_values(set) if set else bench


def bench_table(bench: Bench) -> Table:
    """Every key of ``bench``: its resolved value, where it came from (:meth:`Bench.origin_of`), unit,
    allowed range and meaning (``avubench bench show``). In file order, but for the parameters of
    an on/off switch (:data:`~avubench.bench.sections.SWITCHED`), listed right after it."""
    switched = {p for params in SWITCHED.values() for p in params}
    order = [key for key in _SPECS if key not in switched]
    order = [k for key in order for k in (key, *SWITCHED.get(key, ()))]

    def row(key: str) -> tuple[Any, ...]:
        spec = _SPECS[key]
        return key, bench.resolved(key), bench.origin_of(key), spec.unit, spec.allowed(), spec.doc

    rows = [row(key) for key in order]
    columns = ("key", "value", "from", "unit", "allowed", "meaning")
    return Table.of(f"bench: {bench.origin}", tuple(Column(c) for c in columns), rows)


def _main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m avubench.bench.config", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--write-default", action="store_true", help=f"rewrite {DEFAULT_BENCH.name} from the declarations"
    )
    args = ap.parse_args(argv)
    if args.write_default:
        DEFAULT_BENCH.write_text(default_toml(), encoding="utf-8")
        print(f"wrote {DEFAULT_BENCH}")
    else:
        sys.stdout.write(default_toml())
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main())
