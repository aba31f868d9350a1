import numpy as np
import pytest

from openev import plant, surrogates
from openev.params import PlantParams

P = PlantParams()
X = np.array([[0.8, 305.0, 303.0, 318.0, 325.0, 900.0], [0.5, 290.0, 290.0, 268.0, 268.0, 700.0]])
U = np.array([[0.9, 0.8, 0.7, 0.3, 0.4], [0.6, 0.5, 0.2, 0.5, 0.2]])
D = np.array([[15e3, 308.15, 800.0, 2.0], [5e3, 263.15, 100.0, 1.0]])


def test_oracle_is_the_plant_over_one_control_step():
    x = X.copy()
    for _ in range(surrogates.SUBSTEPS):
        x = plant.step(x, U, D, P)
    np.testing.assert_array_equal(surrogates.Oracle(P).predict(X, U, D), x)
    assert isinstance(surrogates.Oracle(P), surrogates.PredictionModel)


def test_nominal_keeps_charge_and_co2_but_not_the_hvac_closure():
    o, n = surrogates.Oracle(P).predict(X, U, D), surrogates.Nominal(P).predict(X, U, D)
    np.testing.assert_array_equal(n[:, 5], o[:, 5])  # the CO2 balance does not involve the closures
    # SOC only through R0(T_core): the closures move the pack temperature a little in 10 s
    np.testing.assert_allclose(n[:, 0], o[:, 0], rtol=1e-9, atol=0)
    assert np.abs(n[:, 1:3] - o[:, 1:3]).max() > 0
    assert np.abs(n[:, 3] - o[:, 3]).max() > 1e-3  # the cabin does
    with pytest.raises(ValueError, match="closures"):
        plant.step(X, U, D, P, closures="magic")
