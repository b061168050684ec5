"""The rates ``GET /jobs/{id}/series`` shows beside the series (``service/reported.py``,
issue 31): at its last row, by hand from a three-row series.

Reference: the rates worked out by hand (the last row's wear volume and penetration over its
cycles, times the density or the cycles per year), not by ``schemas.units``.
"""

from __future__ import annotations

import pytest

from hipwear.service.reported import SERIES_RATES, series_rates

SETTINGS = {"density_g_per_cm3": 0.94, "cycles_per_year": 2.0e6, "inclination_deg": 35.0}
SERIES = {
    "cycles": [250_000.0, 500_000.0, 1_000_000.0],
    "wear_volume_mm3": [2.0, 5.0, 12.0],
    "max_linear_penetration_mm": [0.02, 0.05, 0.1],
    "interval_wear_rate_mm3_per_mc": [8.0, 12.0, 14.0],
}


def test_the_series_rates_are_those_of_its_last_row_by_hand():
    rates = series_rates(SERIES, SETTINGS)
    assert list(rates) == list(SERIES_RATES)
    by_hand = {
        "mean_wear_rate_mm3_per_mc": 12.0,  # 12 mm^3 over 1 Mc
        "mean_wear_rate_mg_per_mc": 12.0 * 0.94,
        "last_interval_wear_rate_mm3_per_mc": 14.0,  # (12 - 5) mm^3 over 0.5 Mc
        "last_interval_wear_rate_mg_per_mc": 14.0 * 0.94,
        "mean_linear_penetration_rate_mm_per_mc": 0.1,  # 0.1 mm over 1 Mc
        "mean_linear_penetration_rate_mm_per_year": 0.2,  # 0.1 mm/Mc x 2 Mc/year
        "density_g_per_cm3": 0.94,
        "cycles_per_year": 2.0e6,
    }
    assert rates == pytest.approx(by_hand, rel=1e-12)


def test_no_rates_before_the_first_row():
    assert series_rates({"cycles": [], "wear_volume_mm3": []}, SETTINGS) == {}
