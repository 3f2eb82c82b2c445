"""avubench from Python: a bench, a frame rendered, read out and measured, and the studies.

Every function here is re-exported by :mod:`avubench` (``import avubench as ab; ab.render(...)``),
lazily: ``import avubench`` stays cheap. The studies return frozen results; none writes a file
(but :func:`dataset`, whose product is a folder, and a campaign's ``frames_dir``). Each result
has ``to_json()`` (the keys of its JSON file), ``tables()`` (what the CLI prints), ``save(dir)``
(exactly the files the CLI writes) and an HTML view in Jupyter.

Units follow the bench file: angles in arcsec where a name says so, gimbal angles in rad
(:class:`~avubench.optics.geometry.GimbalAngles`), pixel positions in px with integers at pixel
centres (``x_px`` the column, ``y_px`` the row; METHOD.md §7), irradiance in W m⁻², DN as counts.

>>> import avubench as ab
>>> bench = ab.load_bench(set={"render.spp": 81})
>>> frame = ab.render(bench, seed=5)
>>> m = ab.measure(bench, ab.detect(bench, frame, seed=6).dn)
>>> abs(m.centroid.x - frame.truth["spot_x_px"]) < 0.5, abs(m.centroid.y - frame.truth["spot_y_px"]) < 0.5
(True, True)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from avubench.bench.config import BenchConfig
    from avubench.bench.output.progress import Progress
    from avubench.bench.studies.analysis import MethodErrorStudy, Prediction
    from avubench.bench.studies.budget import BudgetResult
    from avubench.bench.studies.campaign import CampaignResult
    from avubench.bench.studies.compare import CompareResult
    from avubench.bench.studies.dataset import DatasetSummary
    from avubench.bench.studies.dataset_reader import Dataset
    from avubench.bench.studies.fit_table import FitResult
    from avubench.bench.studies.replay import ReplayResult
    from avubench.bench.studies.score import Scorecard
    from avubench.bench.studies.selfcal import SelfcalResult
    from avubench.optics.geometry import GimbalAngles
    from avubench.pipeline.measure import Measurement
    from avubench.pipeline.plugins import Plugin
    from avubench.scenes.detector import DetectorFrame
    from avubench.scenes.render import RenderedFrame

    Bench = BenchConfig

__all__ = [
    "PAPER_TABLE",
    "budget",
    "campaign",
    "compare",
    "dataset",
    "detect",
    "fit_table",
    "load_bench",
    "measure",
    "method_error",
    "open_dataset",
    "predict",
    "render",
    "replay",
    "score",
    "selfcal",
]

#: The paper's own σ table (within and between launches, two instruments), for :func:`fit_table`.
PAPER_TABLE = Path(__file__).resolve().parents[1] / "bench" / "paper_table.toml"


def _method(method: str | Plugin | Callable[..., Any]) -> str | Plugin:
    """A centroid method by name (``mle``, ``MODULE:FUNCTION``, ``exec:COMMAND``), a plug-in, or a
    ``fn(frame, hint) -> (x_px, y_px[, sigma_px])``."""
    from avubench.bench.studies.methods import method_of
    from avubench.pipeline.plugins import Plugin

    if isinstance(method, str):
        return method_of(method)
    if isinstance(method, Plugin):
        return method
    if callable(method):
        return Plugin(getattr(method, "__name__", "method"), method)
    raise ValueError(f"method must be a name, a plug-in or a callable; got {method!r}")


def load_bench(path: str | Path | None = None, *, set: Mapping[str, Any] | None = None) -> Bench:
    """The bench: the shipped default, overlaid by the TOML file at ``path``, then by ``set``.

    Parameters
    ----------
    path
        A bench TOML file holding any subset of the keys (``None``: the shipped default alone).
    set
        Values by ``"section.key"``, in the keys' own units (``{"render.spp": 81}``), checked as a
        file's are.

    Returns
    -------
    BenchConfig
        The resolved bench; :meth:`~avubench.bench.config.BenchConfig.with_values` gives another.

    Raises
    ------
    avubench.bench.config.BenchError
        A bad file, key or value (one line, naming the key).

    Examples
    --------
    >>> import avubench as ab
    >>> bench = ab.load_bench(set={"render.spp": 81, "gimbal.offset_phi_arcsec": 300.0})
    >>> bench.render.spp, bench.gimbal.offset_phi_arcsec
    (81, 300.0)
    >>> bench.with_values({"render.spp": 16}).render.spp
    16
    """
    from avubench.bench.config import load_bench as _load

    bench = _load(path)
    return bench.with_values(dict(set)) if set else bench


def render(bench: Bench, *, seed: int | None = None, gimbal: GimbalAngles | None = None) -> RenderedFrame:
    """One frame of the CCD irradiance rendered with Mitsuba 3, with its truth record.

    Parameters
    ----------
    bench
        The bench (:func:`load_bench`); its ``[render]`` settings say how (ROI, samples per pixel).
    seed
        The sampler's seed (default ``render.seed``).
    gimbal
        The gimbal readings φ, ψ, θ in rad (default the bench's own attitude).

    Returns
    -------
    avubench.scenes.render.RenderedFrame
        ``.irradiance`` (float32 W m⁻², ``img[row, col]``, the whole frame), ``.roi``, ``.spots``
        (the analytic spots, px), and ``.truth``: the frame's truth record
        (:func:`avubench.bench.truth.truth_record`; the chief ray's ``spot_x_px``, ``spot_y_px``, the
        light's centre ``light_x_px``, ``light_y_px``, α, γ, …).

    Examples
    --------
    >>> import avubench as ab
    >>> frame = ab.render(ab.load_bench(set={"render.spp": 16}), seed=1)
    >>> frame.irradiance.dtype, frame.irradiance.shape == (frame.truth["height_px"], frame.truth["width_px"])
    (dtype('float32'), True)
    >>> bool(frame.irradiance.sum() > 0)
    True
    """
    import dataclasses

    from avubench.bench.truth import truth_record
    from avubench.scenes.render import light_centre_px, render_frame

    g = bench.gimbal_angles() if gimbal is None else gimbal
    frame = render_frame(bench.instrument(g), bench.render_settings(), seed=seed)
    x, y = light_centre_px(frame.irradiance)  # the second truth: the centre of the noise-free light
    return dataclasses.replace(frame, truth={**truth_record(bench, g), "light_x_px": x, "light_y_px": y})


def detect(bench: Bench, frame: RenderedFrame, *, seed: int) -> DetectorFrame:
    """The DN frame the bench's detector reads from a rendered frame (``[sensor]``, ``[sensor_models]``).

    Parameters
    ----------
    bench
        The bench whose sensor reads the frame.
    frame
        A frame of :func:`render` (its irradiance in W m⁻²).
    seed
        The frame's noise seed.

    Returns
    -------
    avubench.scenes.detector.DetectorFrame
        ``.dn`` (uint16, ``img[row, col]``), and the electrons before and after the noise.

    Examples
    --------
    >>> import avubench as ab
    >>> bench = ab.load_bench(set={"render.spp": 16})
    >>> dn = ab.detect(bench, ab.render(bench, seed=1), seed=2).dn
    >>> dn.dtype, bool((dn == ab.detect(bench, ab.render(bench, seed=1), seed=2).dn).all())
    (dtype('uint16'), True)
    """
    from avubench.scenes.detector import detect_frame

    return detect_frame(bench.instrument(), frame.irradiance, seed)


def measure(bench: Bench, dn: Any, *, method: str | Plugin | Callable[..., Any] = "mle") -> Measurement:
    """The spot in a DN frame, its centroid and α, γ solved from it at the bench's readings.

    The spot is looked for where the bench expects it from what it knows (the nominal mounting,
    the passport, the readings: :func:`avubench.pipeline.measure.known_spot`), never at the truth.
    With ``[pipeline] flat_field = "sensor"`` the spot's signal is divided by the sensor's master
    flat first (:mod:`avubench.bench.studies.flat`).

    Parameters
    ----------
    bench
        The bench that read the frame (its gain and offset turn DN into electrons).
    dn
        The DN frame, ``img[row, col]`` (e.g. ``detect(...).dn``).
    method
        The centroid method: ``com``, ``tcom``, ``iwcog``, ``gauss``, ``mle``, ``MODULE:FUNCTION``,
        ``exec:COMMAND``, a plug-in, or a ``fn(frame, hint) -> (x_px, y_px[, sigma_px])``.

    Returns
    -------
    avubench.pipeline.measure.Measurement
        ``.centroid.x``, ``.centroid.y`` (px), ``.flags``, and ``.solution`` (α, γ by both solvers,
        their errors against the bench's truth in arcsec).

    Examples
    --------
    >>> import avubench as ab
    >>> bench = ab.load_bench(set={"render.spp": 81})
    >>> m = ab.measure(bench, ab.detect(bench, ab.render(bench, seed=5), seed=6).dn, method="com")
    >>> m.centroid.method, sorted(m.solution.solutions)
    ('com', ['exact', 'paper'])
    """
    import numpy as np

    from avubench.bench.studies.flat import frame_flat
    from avubench.pipeline.measure import known_spot
    from avubench.pipeline.measure import measure as _measure

    inst = bench.instrument()
    shift, flat = bench.pipeline.correct_return_shift, frame_flat(bench, inst, np.shape(dn))
    return _measure(dn, inst, _method(method), known_spot(inst), correct_return_shift=shift, flat=flat)


def campaign(
    bench: Bench,
    launches: int,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    budget: bool = False,
    progress: Progress | None = None,
    method: str | Plugin | Callable[..., Any] = "mle",
    frames_dir: str | Path | None = None,
) -> CampaignResult:
    """Launches of the paper's protocol, every frame rendered and measured: σ within a launch and
    from launch to launch, and the bias, per solver, beside the paper's table.

    Parameters
    ----------
    bench
        The bench; ``[campaign]`` gives the protocol (segments, frames, error sources).
    launches
        How many launches (1 to 10 000).
    workers, scheduler
        Each launch (and budget run) is a task on ``workers`` local processes (1: this one) or at a
        dask.distributed ``scheduler``'s address; the result is the same.
    budget
        Also run the error budget (each source alone and all together: about 20 short runs).
    progress
        ``progress(stage, done, total)``, called per frame.
    method
        The centroid method (:func:`measure`).
    frames_dir
        Also write there every DN frame, ``launch.csv`` and ``bench.toml``: a folder
        :func:`replay` reads.

    Returns
    -------
    avubench.bench.studies.campaign.CampaignResult
        ``.statistics`` (:class:`~avubench.bench.studies.launch.LaunchStatistics`), ``.rows`` (every
        frame), ``.budget``; ``.save(dir)`` writes ``campaign.json``, ``frames.csv``, ``table.toml``,
        ``report.html`` (and the budget's tables).

    Raises
    ------
    ValueError
        ``launches`` or ``workers`` out of range.

    Examples
    --------
    >>> import avubench as ab
    >>> bench = ab.load_bench(set={"render.spp": 81, "campaign.frames_per_segment": 3})
    >>> camp = ab.campaign(bench, launches=2)  # doctest: +SKIP
    >>> camp.statistics["exact"]["alpha"].within_ue  # doctest: +SKIP
    0.21...
    >>> folder = camp.save("out/")  # doctest: +SKIP
    """
    from avubench.bench.studies.campaign import run_campaign

    return run_campaign(
        bench, launches, _method(method), budget, progress, frames_dir=frames_dir, workers=workers,
        scheduler=scheduler,
    )  # fmt: skip


def budget(
    bench: Bench,
    *,
    method: str | Plugin | Callable[..., Any] = "mle",
    workers: int = 1,
    scheduler: str | None = None,
    progress: Progress | None = None,
) -> BudgetResult:
    """The error budget: each error source alone and all together by Monte Carlo (``[budget]``'s
    short protocol, every frame rendered), and ∂(α, γ)/∂p by autodiff beside finite differences.

    Parameters
    ----------
    bench
        The bench; a source it sets to zero is not run.
    method, workers, scheduler, progress
        As for :func:`campaign`.

    Returns
    -------
    avubench.bench.studies.budget.BudgetResult
        ``.sources`` (one entry per source, arcsec), ``.sensitivities``; ``.save(dir)`` writes
        ``budget.json``, ``budget.csv``, ``budget_frames.csv``, ``sensitivities.csv``, ``budget.html``.

    Examples
    --------
    >>> import avubench as ab
    >>> result = ab.budget(ab.load_bench(set={"budget.launches": 2}))  # doctest: +SKIP
    >>> print(result.tables()[0])  # doctest: +SKIP
    error budget, arcsec (…
    """
    from avubench.bench.studies.budget import run_budget

    return run_budget(bench, _method(method), progress, workers, scheduler)


def compare(
    bench: Bench,
    *,
    launches: int = 3,
    draws: int | None = None,
    instruments: int = 1,
    method: str | Plugin | Callable[..., Any] = "mle",
    progress: Progress | None = None,
) -> CompareResult:
    """Autocollimation against the legacy star-simulator stand (Wahba's problem), same ПО and sensor.

    Parameters
    ----------
    bench
        The bench (``[legacy]`` describes the stand).
    launches
        Autocollimation launches per instrument.
    draws
        The stand's draws (default ``legacy.draws``).
    instruments
        Autocollimation instruments, each with its own fixed errors.
    method, progress
        As for :func:`campaign`.

    Returns
    -------
    avubench.bench.studies.compare.CompareResult
        Both methods' errors against truth (RMS, mean, limiting error, у.е.); ``.save(dir)`` writes
        ``compare.json``, the two CSV files and ``compare.html``.

    Examples
    --------
    >>> import avubench as ab
    >>> result = ab.compare(ab.load_bench(), launches=2)  # doctest: +SKIP
    >>> result.to_json()["legacy_stand"]["sees_beta"]  # doctest: +SKIP
    True
    """
    from avubench.bench.studies.compare import run_compare

    return run_compare(bench, launches, draws, _method(method), progress, instruments)


def selfcal(
    bench: Bench, *, method: str | Plugin | Callable[..., Any] = "mle", progress: Progress | None = None
) -> SelfcalResult:
    """Self-calibration: α, γ, β_f (and what ``[selfcal] estimate`` names) fitted to spots at a
    designed set of attitudes, every frame rendered and measured.

    Parameters
    ----------
    bench
        The bench; ``[selfcal]`` designs the plan.
    method, progress
        As for :func:`campaign`.

    Returns
    -------
    avubench.bench.studies.selfcal.SelfcalResult
        ``.fit`` (estimates, σ, covariance), ``.truth``, ``.plan``, ``.uncertainty`` (each
        estimate's whole error, ``{value, u, U, k, dof}``, and its budget:
        :mod:`avubench.bench.studies.selfcal_uncertainty`); ``.save(dir)`` writes ``selfcal.json``,
        ``selfcal_frames.csv``, ``selfcal.html``.

    Examples
    --------
    >>> import avubench as ab
    >>> from avubench.bench.studies.selfcal import plan_selfcal
    >>> plan = plan_selfcal(ab.load_bench())  # the plan alone: nothing rendered
    >>> len(plan.attitudes) > 3
    True
    >>> result = ab.selfcal(ab.load_bench())  # doctest: +SKIP
    """
    from avubench.bench.studies.selfcal import run_selfcal

    return run_selfcal(bench, _method(method), progress)


def fit_table(
    table: str | Path,
    bench: Bench | None = None,
    *,
    sources: Sequence[str] | None = None,
    mc_launches: int = 0,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Progress | None = None,
) -> FitResult:
    """The error-source magnitudes that reproduce a measured σ table (within, between launches).

    Parameters
    ----------
    table
        A σ table (TOML: a campaign's ``table.toml``, or :data:`PAPER_TABLE`, the paper's).
    bench
        The bench whose other sources stay as they are (default the shipped one).
    sources
        The bench keys to fit (default all of :data:`~avubench.bench.studies.fit_table.FIT_SOURCES`).
    mc_launches
        0: the variance model alone; at least 2: refined once by a campaign of that many launches.
    workers, scheduler, progress
        As for :func:`campaign` (the refinement's launches).

    Returns
    -------
    avubench.bench.studies.fit_table.FitResult
        Per instrument, each source's value and σ (arcsec), or the sources it cannot be told from
        and the split of them the fitted bench uses; the measured σ's with their 95 % intervals
        against the predicted, and whether the fit is exactly determined (``.fit``);
        ``.save(dir)`` writes ``fit.json``, a fitted ``bench_<name>.toml`` each, ``fit.html``.

    Examples
    --------
    >>> import avubench as ab
    >>> keys = ["campaign.sensor_noise_arcsec", "campaign.thermal_arcsec"]
    >>> fit = ab.fit_table(ab.PAPER_TABLE, sources=keys)
    >>> [f.name for f in fit.instruments]
    ['1', '2']
    >>> sorted(fit.instruments[0].sources)
    ['campaign.sensor_noise_arcsec', 'campaign.thermal_arcsec']
    """
    from avubench.bench.studies.fit_table import DEFAULT_SOURCES, run_fit_table

    b = load_bench() if bench is None else bench
    keys = DEFAULT_SOURCES if sources is None else tuple(sources)
    return run_fit_table(b, table, keys, mc_launches, progress, workers, scheduler)


def replay(
    folder: str | Path,
    bench: Bench | None = None,
    *,
    method: str | Plugin | Callable[..., Any] = "mle",
    simulate: bool = False,
    progress: Progress | None = None,
) -> ReplayResult:
    """A stand's launch folder (``launch.csv``, frames or spots, ``bench.toml``) through the
    campaign's pipeline: the statistics against ``[acceptance]``'s reference, and the verdict.

    Parameters
    ----------
    folder
        The launch folder (docs/REPLAY.md); e.g. a campaign's ``frames_dir``.
    bench
        What the stand knows (default the folder's ``bench.toml`` without the acceptance criteria
        and Type-B uncertainties, which only the user's side sets: present there, they are ignored
        with a :class:`UserWarning`).
    simulate
        Also run a campaign of the same protocol on the bench, to overlay.
    method, progress
        As for :func:`campaign`.

    Returns
    -------
    avubench.bench.studies.replay.ReplayResult
        ``.statistics``, ``.verdict``, ``.bad_rows``; ``.save(dir)`` writes ``replay.json``, the
        CSV files, ``report.html`` and the printable ``protocol.html``.

    Raises
    ------
    ValueError
        No ``launch.csv``, missing columns, or no usable row.

    Examples
    --------
    >>> import avubench as ab
    >>> bench = ab.load_bench(set={"campaign.frames_per_segment": 2})
    >>> camp = ab.campaign(bench, launches=2, frames_dir="stand/")  # doctest: +SKIP
    >>> ab.replay("stand/").verdict.verdict  # doctest: +SKIP
    'pass'
    """
    import warnings

    from avubench.bench.studies.launch_folder import replay_bench
    from avubench.bench.studies.replay import run_replay

    source = None
    if bench is None:  # the folder's bench.toml, less what only the user's side decides (docs/REPLAY.md)
        rb = replay_bench(folder)
        for w in rb.warnings:
            warnings.warn(w, UserWarning, stacklevel=2)
        bench, source = rb.bench, rb.acceptance_source
    return run_replay(bench, folder, _method(method), simulate, progress, acceptance_source=source)


def predict(bench: Bench) -> Prediction:
    """The design autocollimation attitude, the gimbal angles used, the paper solver's method error
    there and the truth record with the predicted spot.

    Parameters
    ----------
    bench
        The bench.

    Returns
    -------
    avubench.bench.studies.analysis.Prediction
        ``.design_attitude``, ``.gimbal`` (deg), ``.paper_method_error_arcsec``, ``.truth``.

    Examples
    --------
    >>> import avubench as ab
    >>> p = ab.predict(ab.load_bench())
    >>> abs(p.paper_method_error_arcsec["alpha_arcsec"]) < 1e-6  # exact at the design attitude
    True
    >>> p.to_json()["truth"]["spot_x_px"] == p.truth["spot_x_px"]
    True
    """
    from avubench.bench.studies.analysis import predict as _predict

    return _predict(bench)


def method_error(bench: Bench, *, draws: int = 200, seed: int = 20261213) -> MethodErrorStudy:
    """The paper solver's method error over ``draws`` random nominal geometries (METHOD.md §6).

    Parameters
    ----------
    bench
        The bench (every angle but the nominal mounting's).
    draws
        Nominal geometries (1 to 10⁶).
    seed
        The draws' random seed.

    Returns
    -------
    avubench.bench.studies.analysis.MethodErrorStudy
        Per gimbal offset from the design attitude, the quantiles of max(|Δα|, |Δγ|), arcsec.

    Examples
    --------
    >>> import avubench as ab
    >>> study = ab.method_error(ab.load_bench(), draws=20)
    >>> study.cases["design"]["max"] < 1e-6 < study.cases["1000″ on φ, ψ, θ"]["max"]
    True
    """
    from avubench.bench.studies.analysis import method_error_study

    return method_error_study(bench, draws, seed)


def dataset(
    bench: Bench,
    out: str | Path,
    *,
    frames: int,
    seed: int | None = None,
    sampling: str = "grid",
    sweeps: Sequence[str] = (),
    dark_frames: bool = False,
    workers: int = 2,
    scheduler: str | None = None,
    overwrite: bool = False,
    progress: Progress | None = None,
    files: str | Sequence[str] | None = None,
    store: str = "folder",
) -> DatasetSummary:
    """A synthetic dataset in the folder ``out``: every frame's files (or one Zarr store of them), a
    Parquet manifest with the truth and hashes, the resolved bench, the plan; byte-identical per
    seed, resumable.

    Parameters
    ----------
    bench
        The bench of every frame.
    out
        The dataset's folder (created if needed; one plan per folder).
    frames
        Spot positions per sweep combination.
    seed
        The plan's seed and every frame's (default 1); not with ``sampling="campaign"``, whose frames'
        seeds are the launches' (``campaign.seed``).
    sampling
        ``grid``, ``random``, ``lhs``, ``edge`` or ``campaign`` (the frames of the paper's launches).
    sweeps
        ``"KEY=START:STOP:N"`` bench sweeps.
    dark_frames
        Spots anywhere, also where the returned beam misses the pupil.
    workers, scheduler
        Local Dask worker processes, or a dask.distributed scheduler's address.
    overwrite
        The folder holds another plan: render this one anew.
    progress
        As for :func:`campaign`.
    files
        Each frame's files (``"dn_png,record_json"``; default the five of ``avubench render``), or
        with ``store="zarr"`` the store's arrays (``"dn_zarr"``, the default, and ``"irradiance_zarr"``).
    store
        ``"folder"``: files in the folder; ``"zarr"``: one Zarr array ``[frame, row, col]`` in
        ``out/frames.zarr``, a chunk a frame (docs/DATASET.md).

    Returns
    -------
    avubench.bench.studies.dataset.DatasetSummary
        The folder, frames in the set, rendered now and resumed; :func:`open_dataset` reads it.

    Examples
    --------
    >>> import avubench as ab
    >>> small = {"camera.width_px": 64, "camera.height_px": 64, "render.spp": 16}
    >>> summary = ab.dataset(ab.load_bench(set=small), "set/", frames=2, workers=1)
    >>> summary.frames, len(ab.open_dataset("set/"))
    (2, 2)
    """
    from avubench.bench.studies.dataset import plan_frames, run_dataset

    specs = plan_frames(bench, frames, sampling, seed, list(sweeps), dark_frames)
    return run_dataset(
        bench, out, specs, workers=workers, scheduler=scheduler, progress=progress, overwrite=overwrite,
        files=files, store=store,
    )  # fmt: skip


def open_dataset(path: str | Path) -> Dataset:
    """The dataset in the folder ``path`` (written by :func:`dataset` or ``avubench dataset``).

    Returns
    -------
    avubench.bench.studies.dataset_reader.Dataset
        ``len(ds)`` frames; ``ds.image(i, "dn")`` (float64 DN, ``img[row, col]``), ``ds.truth(i)``.

    Raises
    ------
    avubench.pipeline.images.ImageError
        Not a dataset's folder.

    Examples
    --------
    >>> import avubench as ab
    >>> ab.open_dataset("nowhere/")
    Traceback (most recent call last):
    ...
    avubench.pipeline.images.ImageError: nowhere: not an avubench dataset (no manifest.parquet)
    """
    from avubench.bench.studies.dataset_reader import load_dataset

    return load_dataset(path)


def score(
    dataset: str | Path | Dataset,
    results: Any,
    *,
    name: str | None = None,
) -> Scorecard:
    """Centroids scored against a dataset's two truths: against the centre of each frame's light,
    bias with its interval, RMS, the Cramér–Rao bound of each frame's light and the efficiency
    against it; against the chief ray, bias, RMS and the α, γ each centroid costs; failures, and
    every two methods compared frame by frame (docs/PIPELINE.md).

    Parameters
    ----------
    dataset
        A dataset's folder, or :func:`open_dataset`'s result.
    results
        A results CSV path (``stem,x_px,y_px[,sigma_px]``), a mapping ``stem → (x_px, y_px[,
        sigma_px])`` (a frame missing is a failure), or a centroid method (a name, a callable
        ``fn(frame, hint)``, a plug-in), run on every DN frame; or a list of them, scored side by
        side (``.pairs``).
    name
        The method's name in the scorecard (default the file's stem, ``"results"``, or the method's).

    Returns
    -------
    avubench.bench.studies.score.Scorecard
        ``.methods[name]`` (:class:`~avubench.bench.studies.score.MethodScore`); ``.save(dir)``
        writes ``score.json``, ``score_frames.csv``, two plots and ``score.html``.

    Examples
    --------
    >>> import avubench as ab
    >>> ds = ab.open_dataset("set/")  # the two frames of dataset()'s example
    >>> card = ab.score(ds, {"frame_000000": (32.1, 31.7)}, name="mine")
    >>> card.methods["mine"].frames, card.methods["mine"].failures
    (2, 1)
    >>> ab.score("set/", "com").methods["com"].failures  # a method, run on every frame
    0
    """
    from avubench.bench.studies.score import score_results

    return score_results(dataset, results, name)
