"""Validation of the reduced models against references, real data and EnergyPlus.

=======================  ==================================================================
``battery_reference``    N-layer conduction reference of the pack; the two-state reduction (G03)
``cabin_reference``      8-node reference cabin; the three-node reduction and a one-node baseline (G04)
``bmw``                  the battery and cabin anchored to 70 real BMW i3 trips (G05)
``energyplus``           the generated cabin IDF, EnergyPlus 25.2.0 runs, the comparison (G06)
=======================  ==================================================================

These modules sit above the plant and the physics (whose functions they call) and below
control: the validation cases that need closed-loop episodes are built in
:mod:`openev.experiments.cases`.
"""
