"""The glass catalogue: Sellmeier indices against the catalogue's own nd and Abbe numbers."""

from __future__ import annotations

import numpy as np
import pytest

from avubench.optics.lens.glass import AIR, D_LINE_NM, catalog, glass, refractive_index

#: The F and C hydrogen lines, nm (Abbe number vd = (nd − 1)/(nF − nC)).
F_NM, C_NM = 486.1327, 656.2725
BRIEF = ["N-BK7", "N-SK16", "N-SF2", "F2", "SF5", "N-LAK9", "N-SF5", "N-BAF10", "N-SK4", "SF2", "N-F2",
         "N-LASF9", "S-BSL7", "S-LAH66"]  # fmt: skip


def test_the_catalogue_holds_the_common_schott_and_ohara_glasses():
    assert set(BRIEF) <= set(catalog())
    assert {g.maker for g in catalog().values()} == {"Schott", "Ohara"}


@pytest.mark.parametrize("name", sorted(catalog()))
def test_sellmeier_gives_the_catalogue_nd_and_abbe_number(name):
    g = glass(name)
    nd = g.index(D_LINE_NM)
    assert nd == pytest.approx(g.nd, abs=1e-5)
    vd = (nd - 1.0) / (g.index(F_NM) - g.index(C_NM))
    assert vd == pytest.approx(g.vd, abs=0.05)


def test_n_bk7_at_the_d_line_is_the_datasheet_value():
    assert refractive_index("N-BK7", D_LINE_NM) == pytest.approx(1.51680, abs=1e-5)


def test_index_takes_arrays_and_falls_with_wavelength():
    w = np.array([450.0, 550.0, 650.0, 850.0])
    n = glass("N-SF5").index(w)
    assert n.shape == (4,)
    assert np.all(np.diff(n) < 0.0)
    assert n[2] == pytest.approx(glass("N-SF5").index(650.0), abs=1e-15)


def test_air_is_one_and_unknown_names_and_wavelengths_are_refused():
    assert refractive_index(AIR, 650.0) == 1.0
    with pytest.raises(ValueError, match=r"unknown glass 'BK7': the catalog has .*N-BK7"):
        glass("BK7")
    with pytest.raises(ValueError, match=r"glass N-BK7: wavelength 5000.0 nm outside its Sellmeier fit"):
        glass("N-BK7").index(5000.0)
