"""The bench's spectrum keys: source.spectrum, fwhm_nm, spectrum_csv and sensor.quantum_efficiency_csv,
their checks at the boundary, and the detector's spectrum-weighted electrons per joule."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.bench.config import BenchError, load_bench
from avubench.optics.spectrum import shipped_spectrum
from avubench.scenes.detector import photo_electrons

HC = 6.62607015e-34 * 299792458.0


def _electrons_per_joule_m2(bench) -> float:
    return float(photo_electrons(bench.instrument(), np.ones((1, 1)))[0, 0])


def test_the_default_is_one_line_and_the_instrument_unchanged():
    b = load_bench()
    assert b.source.spectrum == "mono" and b.sensor.quantum_efficiency_csv is None
    inst = b.instrument()
    assert inst.source.spectrum is None and inst.sensor.quantum_efficiency_curve is None
    assert b.origin_of("source.spectrum_csv").startswith("absent: the shipped typical red LED")
    keys = {row[0] for row in b.table().rows}
    assert {
        "source.spectrum",
        "source.fwhm_nm",
        "source.spectrum_csv",
        "sensor.quantum_efficiency_csv",
    } <= keys
    assert "spectrum = " in b.to_toml() and "spectrum_csv" not in b.to_toml()


def test_a_table_without_a_file_is_the_shipped_red_led():
    inst = load_bench(set={"source.spectrum": "table"}).instrument()
    assert inst.source.spectrum.table.name == str(shipped_spectrum())
    assert inst.source.spectrum.reference_nm == 650.0


def test_a_bad_table_is_one_line_naming_the_key_the_file_and_the_row(tmp_path):
    p = tmp_path / "led.csv"
    p.write_text("nm, power\n640, 1\n630, 1\n", encoding="utf-8")
    with pytest.raises(BenchError) as e:
        load_bench(set={"source.spectrum": "table", "source.spectrum_csv": str(p)})
    msg = str(e.value)
    assert "\n" not in msg and "source.spectrum_csv" in msg and str(p) in msg and "row 3" in msg


def test_a_qe_curve_must_cover_the_spectrum(tmp_path):
    p = tmp_path / "qe.csv"
    p.write_text("nm, qe\n640, 0.8\n700, 0.6\n", encoding="utf-8")
    with pytest.raises(BenchError, match=r"holds 640–700 nm; the source's spectrum spans 614–694 nm"):
        load_bench(set={"source.spectrum": "table", "sensor.quantum_efficiency_csv": str(p)})
    p.write_text("nm, qe\n640, 0.8\n700, 1.5\n", encoding="utf-8")
    with pytest.raises(BenchError, match=r"sensor.quantum_efficiency_csv = .*row 3: quantum efficiency 1.5"):
        load_bench(set={"sensor.quantum_efficiency_csv": str(p)})


def test_a_spectrum_outside_a_lens_glass_is_refused():
    with pytest.raises(
        BenchError, match=r"outside glass .*Sellmeier fit .*camera.objective = 'double-gauss-50'"
    ):
        load_bench(set={"camera.objective": "double-gauss-50", "source.wavelength_nm": 380.0,
                        "source.spectrum": "gaussian", "source.fwhm_nm": 100.0})  # fmt: skip


def test_electrons_per_joule_are_the_spectrum_weighted_qe_times_photons(tmp_path):
    # A QE falling linearly from 1 at 600 nm to 0.5 at 700 nm and a flat table 600–700 nm:
    # ∫ QE(λ) λ dλ / ∫ dλ by hand, times A·t/(hc).
    qe, sp = tmp_path / "qe.csv", tmp_path / "flat.csv"
    qe.write_text("600, 1.0\n700, 0.5\n", encoding="utf-8")
    sp.write_text("600, 2.0\n700, 2.0\n", encoding="utf-8")
    b = load_bench(set={"source.spectrum": "table", "source.spectrum_csv": str(sp),
                        "sensor.quantum_efficiency_csv": str(qe)})  # fmt: skip
    a, c = 600e-9, 700e-9
    slope = -0.5 / (c - a)  # QE per metre
    mean = ((1.0 - slope * a) * (c * c - a * a) / 2 + slope * (c**3 - a**3) / 3) / (c - a)
    want = (13e-6) ** 2 * 0.01 * mean / HC
    assert _electrons_per_joule_m2(b) == pytest.approx(want, rel=1e-6)


def test_a_qe_curve_at_one_line_is_its_value_there(tmp_path):
    qe = tmp_path / "qe.csv"
    qe.write_text("600, 0.6\n700, 0.8\n", encoding="utf-8")
    b = load_bench(set={"sensor.quantum_efficiency_csv": str(qe)})
    assert _electrons_per_joule_m2(b) == pytest.approx((13e-6) ** 2 * 0.01 * 0.7 * 650e-9 / HC, rel=1e-12)


def test_a_symmetric_gaussian_with_a_flat_qe_keeps_the_electrons():
    # ∫S·λ / ∫S is the centre for a symmetric line: the mono electrons to rounding.
    mono = _electrons_per_joule_m2(load_bench())
    gauss = _electrons_per_joule_m2(load_bench(set={"source.spectrum": "gaussian", "source.fwhm_nm": 40.0}))
    assert gauss == pytest.approx(mono, rel=1e-12)
    red = _electrons_per_joule_m2(load_bench(set={"source.spectrum": "table"}))  # its red tail: more photons
    assert red > mono * 1.0015


def test_the_bench_offers_the_spectrum_kinds_the_optics_know():
    """bench/sections.py writes ``source.spectrum``'s values out (reading a bench loads no numpy):
    they must stay those of :data:`avubench.optics.spectrum.KINDS`."""
    from avubench.bench.sections import SPECTRUM_KINDS
    from avubench.optics.spectrum import KINDS

    assert SPECTRUM_KINDS == KINDS
