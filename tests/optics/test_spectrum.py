"""The source's spectrum (optics/spectrum.py): wavelengths drawn by the inverse CDF, averages over it,
its bands, and the CSV tables read as untrusted input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from avubench.optics.spectrum import (
    GAUSSIAN_SIGMAS,
    MAX_CSV_BYTES,
    Curve,
    Spectrum,
    SpectrumError,
    read_curve,
    shipped_spectrum,
)

#: Stratified uniform numbers: the drawn wavelengths' quantiles.
U = (np.arange(20000) + 0.5) / 20000


def _table(nm, power):
    return Spectrum("table", 650.0, table=Curve(tuple(nm), tuple(power), "test"))


def _table_cdf(nm, power, x):
    """The CDF of the piecewise-linear density, integrated independently on a fine grid."""
    g = np.linspace(nm[0], nm[-1], 400001)
    pdf = np.interp(g, nm, power)
    cdf = np.concatenate(([0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]) * np.diff(g))))
    return np.interp(x, g, cdf / cdf[-1])


@pytest.mark.parametrize(
    "nm, power",
    [
        ((600.0, 650.0, 700.0), (0.0, 1.0, 0.0)),  # a triangle: zero power at both ends
        ((600.0, 620.0, 640.0, 700.0), (1.0, 0.2, 0.2, 3.0)),  # rising and falling segments
        ((600.0, 610.0, 620.0, 630.0), (1.0, 0.0, 0.0, 1.0)),  # a stretch without power
    ],
)
def test_a_tables_wavelengths_follow_its_cdf(nm, power):
    w = _table(nm, power).sample(U)
    # Each drawn wavelength sits at its own quantile of the table's CDF.
    assert np.max(np.abs(_table_cdf(nm, power, w) - U)) < 1e-6
    assert np.all(np.diff(w) >= 0.0) and w.min() >= nm[0] and w.max() <= nm[-1]


def test_a_gaussian_is_the_truncated_normal():
    s = Spectrum("gaussian", 650.0, fwhm_nm=20.0)
    sigma = 20.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))
    want = stats.truncnorm.ppf(U, -GAUSSIAN_SIGMAS, GAUSSIAN_SIGMAS, loc=650.0, scale=sigma)
    np.testing.assert_allclose(s.sample(U), want, rtol=0, atol=1e-9)
    assert s.range_nm == pytest.approx((650.0 - 4 * sigma, 650.0 + 4 * sigma))
    # The average's variance: the truncated normal's.
    var = s.average(lambda nm: (nm - 650.0) ** 2)
    assert var == pytest.approx(stats.truncnorm.var(-4, 4, scale=sigma), rel=1e-4)


def test_mono_is_its_line_exactly():
    s = Spectrum.mono(650.0)
    assert np.all(s.sample(U[:10]) == 650.0)
    assert s.average(lambda nm: nm * 3.0) == 650.0 * 3.0
    nm, w = s.bands(7)
    assert nm.tolist() == [650.0] and w.tolist() == [1.0]


@pytest.mark.parametrize("spectrum", [Spectrum("gaussian", 650.0, fwhm_nm=30.0), "shipped"])
def test_bands_keep_the_spectrums_mean_and_power(spectrum):
    if spectrum == "shipped":
        spectrum = Spectrum("table", 650.0, table=read_curve(shipped_spectrum(), "relative power"))
    nm, w = spectrum.bands(5)
    assert len(nm) == 5 and w.sum() == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.diff(nm) > 0.0)
    assert float(w @ nm) == pytest.approx(spectrum.average(lambda x: x), abs=1e-9)
    # The draws' mean converges on the same average.
    assert float(np.mean(spectrum.sample(U))) == pytest.approx(spectrum.average(lambda x: x), abs=1e-3)


def test_the_table_average_is_exact_for_a_linear_function():
    nm, p = (600.0, 640.0, 700.0), (0.0, 2.0, 1.0)

    # ∫ S λ dλ / ∫ S dλ by hand: segment 1 (0→2 over 600–640), segment 2 (2→1 over 640–700).
    def seg(a, b, pa, pb):
        s = (pb - pa) / (b - a)
        m0 = (pa + pb) / 2 * (b - a)
        m1 = pa * (b * b - a * a) / 2 + s * ((b**3 - a**3) / 3 - a * (b * b - a * a) / 2)
        return m0, m1

    (a0, a1), (b0, b1) = seg(600, 640, 0, 2), seg(640, 700, 2, 1)
    assert _table(nm, p).average(lambda x: x) == pytest.approx((a1 + b1) / (a0 + b0), rel=1e-6)


def test_the_shipped_red_led_is_a_typical_red_led():
    curve = read_curve(shipped_spectrum(), "relative power")
    nm, p = np.asarray(curve.nm), np.asarray(curve.values)
    assert 630.0 <= nm[np.argmax(p)] <= 660.0
    above = nm[p >= 0.5 * p.max()]
    fwhm = above[-1] - above[0] + 2.0  # within one row of the half-maximum crossings
    assert 16.0 <= fwhm <= 24.0
    assert "model" in shipped_spectrum().read_text(encoding="utf-8").splitlines()[0]


def _csv(tmp_path, text, name="s.csv"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_a_csv_with_a_header_and_comments_reads(tmp_path):
    p = _csv(tmp_path, "# a comment\nnm, relative_power\n600, 0\n650, 1  # the peak\n700, 0\n")
    c = read_curve(p, "relative power")
    assert c.nm == (600.0, 650.0, 700.0) and c.values == (0.0, 1.0, 0.0)
    assert c.at(625.0) == pytest.approx(0.5)
    with pytest.raises(SpectrumError, match="599–599 nm asked"):
        c.at(599.0)


@pytest.mark.parametrize(
    "text, message",
    [
        ("600, 1\n650, 1\n640, 1\n", r"row 3: wavelength 640 nm not above the row before's 650 nm"),
        ("600, 1\n600, 1\n", r"row 2: wavelength 600 nm not above"),
        ("100, 1\n650, 1\n", r"row 1: wavelength 100 nm outside 200–2000 nm"),
        ("600, 1\n650, -0.5\n", r"row 2: relative power -0.5 is not allowed"),
        ("600, 1\n650, nan\n", r"row 2: relative power nan is not allowed"),
        ("600, 1\n650, inf\n", r"row 2: relative power inf is not allowed"),
        ("nm, p\n600, 1\n650\n", r"row 3: expected two numbers 'nm, relative power'"),
        ("600, 1\n650, 1, 2\n", r"row 2: expected two numbers"),
        ("600, 1\n650, x\n", r"row 2: expected two numbers"),
        ("nm, p\n6OO, 1\n650, 1\n", r"row 2: expected two numbers"),  # one header row only
        ("nm, p\n600, 1\n", r"1 rows of 'nm, relative power'; a table needs at least 2"),
        ("600, 0\n650, 0\n", r"every relative power is 0"),
    ],
)
def test_a_bad_csv_is_one_line_naming_the_file_and_row(tmp_path, text, message):
    p = _csv(tmp_path, text)
    with pytest.raises(SpectrumError, match=message) as e:
        read_curve(p, "relative power")
    assert "\n" not in str(e.value) and str(p) in str(e.value)


def test_a_qe_above_one_is_refused(tmp_path):
    p = _csv(tmp_path, "600, 0.5\n650, 1.2\n")
    with pytest.raises(SpectrumError, match=r"row 2: quantum efficiency 1.2 is not allowed; allowed: 0 ≤"):
        read_curve(p, "quantum efficiency", at_most=1.0)


def test_a_huge_or_binary_or_missing_csv_is_refused(tmp_path):
    big = tmp_path / "big.csv"
    big.write_bytes(b"600, 1\n" * (MAX_CSV_BYTES // 7 + 1))
    with pytest.raises(SpectrumError, match="more than the"):
        read_curve(big, "relative power")
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00600, 1\n")
    with pytest.raises(SpectrumError, match="is not UTF-8 text"):
        read_curve(binary, "relative power")
    with pytest.raises(SpectrumError, match="cannot read"):
        read_curve(tmp_path / "none.csv", "relative power")


def test_a_spectrum_outside_the_range_is_refused():
    with pytest.raises(SpectrumError, match="outside 200–2000 nm"):
        Spectrum("gaussian", 250.0, fwhm_nm=100.0)
    with pytest.raises(SpectrumError, match="fwhm_nm must be > 0"):
        Spectrum("gaussian", 650.0)
