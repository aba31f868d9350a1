"""A controller of one's own, scored end to end by ``openev evaluate``.

Two PI loops and a ventilation rule, no preview:

* cabin: PI on the cabin-air error drives the compressor and the blower together;
* pack: a proportional loop on the pack temperature above 30 degC sets the battery share
  and the pump (the pump also runs at 0.4 all the time to keep the cell gradient down);
* air: fresh-air fraction proportional to CO2 above 600 ppm, at least 25 %.

Score it with::

    openev evaluate --controller examples/pi_controller.py:make
"""

import numpy as np

from openev.units import c_to_k


class TwinPI:
    name = "twin_pi"

    def __init__(self, kp=0.3, ti_s=400.0, dt_s=10.0):
        self.kp, self.ti_s, self.dt_s = kp, ti_s, dt_s
        self.integral = 0.0

    def reset(self, scenario, seed):
        self.integral = 0.0

    def act(self, obs, forecast):
        soc, t_batt, t_cab, co2 = obs.y
        cooling = obs.d[1] >= obs.params.heat_pump.t_mode_switch_K
        err = (t_cab - obs.scenario.t_set_K) * (1.0 if cooling else -1.0)
        self.integral = float(np.clip(self.integral + err * self.dt_s, -self.ti_s / self.kp, self.ti_s / self.kp))
        demand = float(np.clip(self.kp * (err + self.integral / self.ti_s), 0.0, 1.0))
        pack = float(np.clip(0.2 * (t_batt - c_to_k(30.0)), 0.0, 1.0)) if cooling else 0.0
        u_comp = max(demand, 0.6 * (pack > 0))
        fresh = float(np.clip(0.25 + (co2 - 600.0) / 1500.0, 0.25, 1.0))
        return np.array([u_comp, 0.3 + 0.7 * demand, max(0.4, pack), fresh, 0.6 * pack])


def make():
    return TwinPI()
