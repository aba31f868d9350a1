"""The physics of the plant: the only copy of each balance and closure of the paper.

=============  =============================================================================
``battery``    two-state pack: OCV, Arrhenius R0, BMS limit, Thevenin current, heat balances, aging
``heatpump``   mode switch, COP laws, electrical powers, the capacity split, approach limits
``cabin``      three-node air/interior/envelope heat balances, the envelope's exterior, gains, outside air
``air``        CO2 mass balance, Rudnick–Milton rebreathed fraction, Wells–Riley proxy
``comfort``    PMV/PPD (ISO 7730, Annex D's iteration compiled) and the occupant's radiant/air-speed inputs
``roadload``   drive-cycle speed to traction power at the battery
=============  =============================================================================

Everything here is a pure function of arrays and parameter dataclasses, and the functions the
hot paths call are also compiled by numba for scalars (:mod:`openev.physics.kernel`); the plant
(:mod:`openev.plant`), the prediction models, the references, the real-data fits and the
EnergyPlus comparison call these functions.  The C FMU (``fmu/src/model.c``) is the one
deliberate second implementation.
"""

from . import kernel  # noqa: F401  (first: it places the compiled-code cache before any kernel is cached)
