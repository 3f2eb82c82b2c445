"""Issue 23, group 3: a render's memory, bounded and estimated first.

A full frame kept every traced sample (24 bytes each: 8.9·10⁹ samples, 213 GB, on the default
1024² bench); it now keeps each wavefront's lit samples only and makes its pixels' corners a
wavefront at a time. Jobs estimated beyond the memory limit are refused before any work.
"""

from __future__ import annotations

import dataclasses
import pickle
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

from avubench.bench.cli import main
from avubench.bench.config import load_bench
from avubench.scenes import render
from avubench.scenes.ccd import ROI
from avubench.scenes.memory import MemoryLimitError, check_memory, default_max_memory, machine_memory_bytes
from avubench.scenes.render import RasterCorners, footprint_corners, render_frame, render_memory_bytes
from avubench.scenes.validate import centroid

TINY = ["camera.width_px=40", "camera.height_px=40", "render.spp=121"]


def test_raster_corners_are_the_footprints_corners_in_the_same_order():
    roi = ROI(3, 5, 7, 4)
    for k in (1, 4):
        cx, cy = footprint_corners(roi, None, None, k)
        raster = RasterCorners(roi, k)
        assert len(raster) == len(cx)
        got = [
            np.concatenate(a) for a in zip(*(raster.take(i, 5) for i in range(0, len(cx), 5)), strict=True)
        ]
        assert np.array_equal(got[0][: len(cx)], cx) and np.array_equal(got[1][: len(cy)], cy)


def _all_samples(x, y, L, spp, per_pixel, wl=None):
    """The old way: every sample of a wavefront kept, lit or not (with its wavelength, where drawn)."""
    none = np.zeros(0)
    if per_pixel:
        return none, none, L.reshape(-1, spp).sum(axis=1), none
    return x, y, L, none if wl is None else wl


def _full(inst, s, monkeypatch, keep_all: bool):
    monkeypatch.setattr(render, "_BATCH_SAMPLES", 32768)  # several wavefronts on a tiny frame
    if keep_all:
        monkeypatch.setattr(render, "_reduce", _all_samples)
    tracemalloc.start()
    try:
        frame = render_frame(inst, s, full=True)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    monkeypatch.undo()
    return frame, peak


def test_a_full_frame_keeps_only_its_lit_samples_and_is_byte_identical(monkeypatch):
    # Diffraction off: the lit samples land where they were traced, so keeping the unlit ones
    # (zeros added to their pixels) changes no bit; the old way held all of them.
    inst, s = load_bench(overrides=[*TINY, "sensor_models.diffraction=false"]).render_inputs()
    render_frame(inst, s)  # the first render's imports and kernels, out of the peaks
    new, new_peak = _full(inst, s, monkeypatch, keep_all=False)
    old, old_peak = _full(inst, s, monkeypatch, keep_all=True)
    assert new.irradiance.tobytes() == old.irradiance.tobytes() and new.irradiance.sum() > 0
    assert new_peak < old_peak / 3  # 40² px × 121 samples × 24 B held, against the lit ones


def test_a_full_frame_is_the_roi_frame_statistically():
    # With diffraction (the default), the full frame draws other samples than the ROI's:
    # the same spot within render noise, and nothing lit outside the ROI's footprint.
    inst, s = load_bench(
        overrides=["camera.width_px=48", "camera.height_px=48", "render.spp=256"]
    ).render_inputs()
    full = render_frame(inst, s, full=True)
    roi = render_frame(inst, s)
    a, b = centroid(full.irradiance), centroid(roi.irradiance)
    assert b[2] == pytest.approx(a[2], rel=0.02)
    assert np.hypot(a[0] - b[0], a[1] - b[1]) < 0.05
    outside = np.ones(full.irradiance.shape, dtype=bool)
    outside[roi.roi.slices()] = False
    assert not full.irradiance[outside].any()


def test_the_estimate_grows_with_the_frame_and_refuses_what_the_machine_cannot_hold():
    def need(*overrides, full=False):
        inst, s = load_bench(overrides=list(overrides)).render_inputs()
        return render_memory_bytes(inst, s, full=full)

    small, default = need("camera.width_px=256", "camera.height_px=256"), need()
    assert default - small == pytest.approx(80 * (1024**2 - 256**2), rel=0.05)
    assert need(full=True) < 1 << 30  # the default bench's full frame: below 1 GiB
    assert need("effects.stray_light=true", full=True) > 100 << 30  # the glow lights every sample kept
    huge = need("camera.width_px=65536", "camera.height_px=65536")
    assert huge > 300 << 30
    with pytest.raises(MemoryLimitError, match=r"needs about 3\d\d GiB, more than the") as e:
        check_memory(huge, "a 65536² frame")
    assert "--" not in str(e.value) and "smaller camera" in str(e.value)  # scenes name no CLI flag
    assert str(pickle.loads(pickle.dumps(e.value))) == str(e.value)  # as a worker's task raises it
    assert 0 < default_max_memory() < machine_memory_bytes()


def test_render_frame_refuses_before_tracing():
    inst, s = load_bench(overrides=TINY).render_inputs()
    with pytest.raises(MemoryLimitError, match=r"rendering a 40×40 px frame \(--full\) needs about"):
        render_frame(inst, dataclasses.replace(s, full=True), max_memory=1 << 20)


def test_the_cli_refuses_a_huge_camera_up_front(tmp_path, capsys):
    sets = ["--set", "camera.width_px=65536", "--set", "camera.height_px=65536"]
    for argv in (
        ["render", "--out", str(tmp_path / "r")],
        ["campaign", "--launches", "1", "--out", str(tmp_path / "c")],
    ):
        assert main([*argv, *sets]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "a 65536×65536 px frame needs about" in err and "GiB allowed" in err
    assert main(["render", "--out", str(tmp_path / "r"), "--full", "--max-memory", "0.01"]) == 2
    err = capsys.readouterr().err
    assert "more than the 0.01 GiB allowed (--max-memory)" in err and "fewer samples (--spp N)" in err
    # The CLI names what this command can change: campaign has no --spp, but --workers.
    assert main(["campaign", "--launches", "1", "--out", str(tmp_path / "c"), "--workers", "2", *sets]) == 2
    err = capsys.readouterr().err
    assert "--spp" not in err and "fewer --workers" in err and "raise --max-memory GIB" in err
    assert main(["render", "--out", str(tmp_path / "r"), "--max-memory", "nan"]) == 2
    assert not (tmp_path / "r").exists() and not (tmp_path / "c").exists()


@pytest.mark.slow
def test_the_default_benchs_full_frame_renders_within_a_gib(tmp_path):
    # The whole 1024² frame traced at 64 samples a pixel (the default's 8464 take about an
    # hour on 2 cores; what they add, the spot's lit samples, is the ROI render's, docs/RENDER.md).
    cmd = [sys.executable, "-m", "avubench", "render", "--out", str(tmp_path), "--full", "--spp", "64"]
    # Measured by a fresh process whose one child is the render: this process's RUSAGE_CHILDREN is
    # the largest of every child it has waited for (an earlier test's Dask workers, Chromium).
    probe = (
        "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, capture_output=True); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    out = subprocess.run([sys.executable, "-c", probe, *cmd], check=True, capture_output=True, text=True)
    peak_kib = int(out.stdout.split()[-1])
    assert 100 << 10 < peak_kib < 1 << 20  # a real process (over 100 MiB with Mitsuba) within 1 GiB
