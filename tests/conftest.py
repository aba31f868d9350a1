"""Fixtures shared by the unit, integration and gate tests; the compiled-code cache pinned for every test
process and the processes it starts (:func:`openev.cli.pin_numba_cache`)."""

import pytest

from openev.cli import pin_numba_cache

pin_numba_cache()


@pytest.fixture(scope="session")
def energyplus_comparison():
    """The plant's cabin against the stored EnergyPlus outputs, as-is and re-identified on the first day
    (:func:`openev.validation.energyplus.compare`): one least-squares fit (~1 min) that G06 and the
    integration test of the re-identification both read."""
    from openev.validation import energyplus as ep

    return ep.compare()
