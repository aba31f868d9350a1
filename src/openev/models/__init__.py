"""Prediction models: ``(x, u, d) -> x`` one control step ahead, batched.

Every model maps the full plant state ``x[B, 6]`` (``soc, t_core, t_surf, t_air, t_trim,
co2``), commands ``u[B, 5]`` and disturbances ``d[B, 4]`` held over one control step of
:data:`openev.vocabulary.CONTROL_DT_S` seconds to the state at its end
(:class:`openev.vocabulary.PredictionModel`).  The observed ``[SOC, T_batt, T_cab, CO2]``
follow by :func:`openev.plant.observe`; the core/surface split of the pack and the cabin
trim temperature are internal states every model carries (a vehicle estimates them from
the BMS and a cabin observer).

=========== ===================  ================================================================
name        module               what it is
=========== ===================  ================================================================
``oracle``  :mod:`.physical`     the true plant, ten 1 s steps (upper bound of any model-based controller)
``nominal`` :mod:`.physical`     the plant's balances with nominal closures, one 10 s Euler step
``blackbox``:mod:`.learned`      an MLP predicting the whole increment ``x' - x`` from ``[x, u, d]``
``koopman`` :mod:`.koopman`      EDMD: a lifted dictionary propagated linearly with linear or bilinear inputs
``sciml``   :mod:`.learned`      ``nominal + NN(x, u, d)``, the network correcting only the four temperatures
=========== ===================  ================================================================

:func:`rollout` runs any model open loop over a horizon; :mod:`.training` generates the
data and fits the learned models, :mod:`.io` saves and loads them, :mod:`.checks` holds
the physics penalties, :mod:`.mlp` the dependency-free NumPy network.
"""

from .base import broadcast, rollout
from .io import load, load_all, save
from .koopman import Dictionary, Koopman
from .learned import BlackBox, SciML, features
from .physical import Nominal, Oracle, PhysicsModel, charge_weights

__all__ = ["BlackBox", "Dictionary", "Koopman", "Nominal", "Oracle", "PhysicsModel", "SciML", "broadcast",
           "charge_weights", "features", "load", "load_all", "rollout", "save"]
