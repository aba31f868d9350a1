# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Tutorial: score a new controller on a new site
#
# This page is executed when the documentation is built, so what it prints is what the
# code does today. We write a controller of our own, define a trip at a site the paper does
# not use (a summer afternoon in Tampa, from its TMY3 file), and score the controller
# against the production-like rule-based controller on the same seeds.

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from openev import control, episode, metrics, scenarios
from openev.units import k_to_c

# %% [markdown]
# ## A controller
# Anything with `act(observation, forecast) -> u`. This one is a proportional cabin loop
# with a fixed share of the capacity for the pack once it is warm, and more outside air when
# CO2 rises. The observation has named fields (`obs.t_cab_K`, `obs.t_batt_K`, `obs.co2_ppm`).

# %%
class ProportionalCooling:
    def __init__(self, gain_per_K: float = 0.25):
        self.gain = gain_per_K

    def act(self, obs, forecast):
        err = obs.t_cab_K - obs.scenario.t_set_K              # > 0: too warm
        cooling = obs.t_amb_K >= obs.params.heat_pump.t_mode_switch_K
        demand = np.clip(self.gain * (err if cooling else -err), 0.0, 1.0)
        s_batt = 0.4 if obs.t_batt_K > 303.15 else 0.0
        fresh = 0.6 if obs.co2_ppm > 1000.0 else 0.2
        return np.array([demand, 0.3 + 0.7 * demand, 0.6 if s_batt else 0.1, fresh, s_batt])


# %% [markdown]
# ## A new site
# A scenario is data: a small TOML file (see "Scenario files"). Here the paper's ventilation
# trip C moves to Tampa on 15 July, starting at 15:00 local standard time, facing west.

# %%
import tempfile
from pathlib import Path

spec = Path(tempfile.mkdtemp()) / "tampa.toml"
spec.write_text("""
key = "tutorial_tampa"
label = "Tampa, 15 Jul 15:00"
cycles = ["udds", "udds"]
heading_deg = 270.0

[weather]
site = "tampa"
month = 7
day = 15
start_hour = 15.0

[initial]
soc = 0.8
t_batt_C = 30.0
t_air_C = 38.0
t_trim_C = 42.0
co2_ppm = 600.0

[cabin]
n_occ = 4
t_set_C = 22.0
met = 1.2
clo = 0.5
""")
tampa = scenarios.get(str(spec))
d = tampa.disturbances(0)
print(f"{tampa.label}: {len(d) / 60:.0f} min, ambient {k_to_c(d.t_amb_K.min()):.1f}-{k_to_c(d.t_amb_K.max()):.1f} degC, "
      f"peak irradiance {d.i_sol_W_m2.max():.0f} W/m2, sky down to {k_to_c(d.t_sky_K.min()):.1f} degC")

# %% [markdown]
# ## Score it
# Both controllers on the same three seeds (same weather draw, same driver, same start);
# a gain is the relative improvement over the rule-based controller, as in the paper.

# %%
seeds = [0, 1, 2]
rows = []
frames = {}
for seed in seeds:
    for name, ctrl in (("yours", ProportionalCooling()), ("rule-based", control.RuleBased())):
        frame, kpi = episode.run_episode(tampa, ctrl, seed)
        frames[(name, seed)] = frame
        rows.append({"controller": name, "seed": seed, **kpi})

kpis = pd.DataFrame(rows)
means = kpis.groupby("controller")[list(metrics.ALL_METRICS)].mean().T
means

# %%
mean = kpis.groupby("controller")[list(metrics.GAIN_METRICS)].mean()
gains = {m: metrics.gain_pct(mean.loc["rule-based", m], mean.loc["yours", m]) for m in metrics.GAIN_METRICS}
pd.Series(gains, name="gain over rule-based [%]").round(1)

# %%
fig, ax = plt.subplots(figsize=(6.5, 2.6))
for name, style in (("yours", "-"), ("rule-based", "--")):
    f = frames[(name, 0)]
    ax.plot(f.time_s / 60, k_to_c(f.t_air_K), style, label=name)
ax.axhline(k_to_c(tampa.t_set_K), color="0.6", lw=0.8)
ax.set_xlabel("time [min]")
ax.set_ylabel("cabin air [°C]")
ax.legend()
ax.grid(alpha=0.3)
fig.tight_layout()

# %% [markdown]
# Three seeds of one trip are a smoke test of the interface, not evidence for or against a
# controller. To score it like the paper's controllers (six scenarios, the shielded Sci-ML MPC beside it,
# paired Wilcoxon with Holm's correction), put the class in a file with a factory and run
# `openev evaluate --controller my_file.py:make --seeds 6`.
