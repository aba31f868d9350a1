"""Training data, training and evaluation of the learned prediction models.

Data (deterministic from a seed, generated batched on the true plant at the control step):

``id``   in distribution: ambient -25-32 degC (winter to summer: the heating COP's roll-off
         towards the resistive floor below -10 degC is inside the training range),
         sun 0-900 W/m^2, UDDS or HWFET traction power
``ood``  out of distribution: ambient 36-45 degC, sun 700-1000 W/m^2, US06 traction power

Each trajectory starts from a random but physical state (soaked cabin, warm or cool pack,
stale or fresh air) and is excited either open loop (random commands held for a random
number of control steps, an APRBS) or closed loop (a randomised proportional
thermostat on cabin and pack with dithered commands), half and half.  Disturbances are
held over each control step at their 10 s means, as a controller's forecast would give them.

:func:`train_all` fits black-box, Sci-ML and the Koopman search (dictionary family, size and
input form chosen on in-distribution validation rollouts) and writes them to
``results/models/`` with their sha256 in ``results/models/MANIFEST.json``;
:func:`evaluate` scores every model on 40-step open-loop rollouts.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .. import data, draws, plant
from .. import elementary as em
from ..params import PlantParams
from ..physics import heatpump, psychro, roadload
from ..units import c_to_k
from ..vocabulary import CONTROL_DT_S, N_D, N_U, N_X, OBSERVED, TEMPS
from .base import rollout
from .checks import physics_penalties
from .io import MODELS_DIR, save
from .koopman import Dictionary, Koopman
from .learned import I_AIR, I_SURF, NT, BlackBox, SciML, features
from .mlp import MLP, Scaler, train
from .physical import Nominal, Oracle

SEED = 20241105
HIDDEN = (64, 64)  # hidden widths of both networks (same capacity)
LAMBDA_RES = 1e-3  # lambda_3: L2 on the standardised residual
HORIZON = 40  # control steps of the evaluation rollouts
N_TRAIN_TRAJ = 512  # training trajectories of N_STEPS control steps each
N_STEPS = 120
KOOPMAN_GRID = ([("poly", 2), ("poly", 3)] + [("rbf", k) for k in (10, 25, 50, 100)])

DISTRIBUTIONS = {
    "id": dict(t_amb_C=(-25.0, 32.0), sun=(0.0, 900.0), cycles=("udds", "hwfet")),
    "ood": dict(t_amb_C=(36.0, 45.0), sun=(700.0, 1000.0), cycles=("us06",)),
}


@dataclass
class Dataset:
    """``x[N, K+1, 7]``, ``u[N, K, 5]``, ``d[N, K, 8]`` of ``N`` trajectories of ``K`` control steps."""

    x: np.ndarray
    u: np.ndarray
    d: np.ndarray
    closed_loop: np.ndarray

    def pairs(self):
        """One-step samples ``(x, u, d, x_next)`` flattened over trajectories and time."""
        n, k = self.u.shape[:2]
        return (self.x[:, :-1].reshape(-1, N_X), self.u.reshape(-1, N_U),
                self.d.reshape(-1, N_D), self.x[:, 1:].reshape(-1, N_X))

    def windows(self, horizon: int = HORIZON):
        """Non-overlapping ``horizon``-step windows ``(x0, u, d, x_true)``."""
        n, k = self.u.shape[:2]
        starts = range(0, k - horizon + 1, horizon)
        x0 = np.concatenate([self.x[:, s] for s in starts])
        u = np.concatenate([self.u[:, s:s + horizon] for s in starts])
        d = np.concatenate([self.d[:, s:s + horizon] for s in starts])
        xt = np.concatenate([self.x[:, s:s + horizon + 1] for s in starts])
        return x0, u, d, xt


def _traction_blocks(cycle: str, params: PlantParams) -> tuple[np.ndarray, np.ndarray]:
    """10 s means of the cycle's traction power and speed (one lap, wrapped)."""
    v = data.load_cycle(cycle)["speed_m_s"].to_numpy()
    p = roadload.trace_traction_power(v, 0.0, params.vehicle)
    k = int(CONTROL_DT_S)
    n = len(p) // k
    return p[:n * k].reshape(n, k).mean(axis=1), v[:n * k].reshape(n, k).mean(axis=1)


# the exterior a trajectory sees: sky below ambient (overcast .. clear), the solar sums as multiples of the
# global irradiance (the scenarios' headings and sun heights span these), wind over the vehicle's own speed
SKY_DEPRESSION_K = (3.0, 30.0)
GLAZ_PER_GHI_M2 = (0.2, 0.6)
BODY_PER_GHI_M2 = (1.2, 3.5)
WIND_M_S = (0.0, 6.0)
RH_PCT = (10.0, 90.0)  # outside relative humidity (dry winter air to a humid coast)
PRESSURE_PA = (8.0e4, 1.02e5)  # barometric pressure: the bundled sites from sea level to Golden's 1.8 km


def generate(dist: str, n_traj: int, n_steps: int, seed: int, params: PlantParams | None = None) -> Dataset:
    """Excite the true plant; see the module docstring."""
    if dist not in DISTRIBUTIONS:
        raise ValueError(f"dist must be one of {list(DISTRIBUTIONS)}, got {dist!r}")
    params = params or PlantParams()
    cfg = DISTRIBUTIONS[dist]
    rng = np.random.default_rng([seed, list(DISTRIBUTIONS).index(dist)])
    n, k = n_traj, n_steps
    blocks = [_traction_blocks(c, params) for c in cfg["cycles"]]

    # disturbances: traction power of a cycle from a random offset; ambient with a slow drift
    d = np.empty((n, k, N_D))
    cyc = rng.integers(0, len(blocks), n)
    speed = np.empty((n, k))
    for j in range(n):
        b, vb = blocks[cyc[j]]
        idx = rng.integers(0, len(b)) + np.arange(k)
        d[j, :, 0] = np.take(b, idx, mode="wrap")
        speed[j] = np.take(vb, idx, mode="wrap")
    t_amb = c_to_k(rng.uniform(*cfg["t_amb_C"], n))
    d[:, :, 1] = t_amb[:, None] + rng.uniform(-1.0, 1.0, n)[:, None] * np.linspace(0.0, 1.0, k)[None]
    sun = rng.uniform(*cfg["sun"], n)
    d[:, :, 2] = np.maximum(sun[:, None] * (1.0 + 0.1 * em.sin(np.linspace(0, rng.uniform(1, 6), k))[None]), 0.0)
    d[:, :, 3] = rng.integers(1, 5, n)[:, None].astype(float)
    d[:, :, 4] = d[:, :, 1] - rng.uniform(*SKY_DEPRESSION_K, n)[:, None]
    d[:, :, 5] = rng.uniform(*GLAZ_PER_GHI_M2, n)[:, None] * d[:, :, 2]
    d[:, :, 6] = rng.uniform(*BODY_PER_GHI_M2, n)[:, None] * d[:, :, 2]
    d[:, :, 7] = em.hypot(speed, rng.uniform(*WIND_M_S, n)[:, None])
    d[:, :, 9] = rng.uniform(*PRESSURE_PA, n)[:, None]
    rh = rng.uniform(*RH_PCT, n)[:, None]  # the outside air's humidity at the trip's mean ambient
    d[:, :, 8] = psychro.humidity_ratio(rh / 100.0 * psychro.saturation_pressure_Pa(t_amb[:, None]), d[:, :, 9])
    d[:, :, 8] = np.minimum(d[:, :, 8], psychro.saturation_humidity_ratio(d[:, :, 1], d[:, :, 9])[0])

    # initial states
    x = np.empty((n, k + 1, N_X))
    t_batt = t_amb + rng.uniform(-5.0, 12.0, n)
    x[:, 0, 0] = rng.uniform(0.3, 0.95, n)
    x[:, 0, 2] = t_batt
    x[:, 0, 1] = t_batt + rng.uniform(0.0, 1.0, n)
    x[:, 0, 3] = t_amb + rng.uniform(-8.0, 25.0, n)
    x[:, 0, 4] = x[:, 0, 3] + rng.uniform(-3.0, 10.0, n)
    x[:, 0, 5] = rng.uniform(420.0, 2500.0, n)
    x[:, 0, 6] = t_amb + rng.uniform(-5.0, 25.0, n)
    x[:, 0, 7] = d[:, 0, 8] + rng.uniform(0.0, 1.0, n) * np.maximum(
        psychro.saturation_humidity_ratio(x[:, 0, 3], d[:, 0, 9])[0] - d[:, 0, 8], 0.0) * 0.6

    # commands: first half open loop (APRBS), second half closed loop (randomised P control)
    closed = np.arange(n) >= n // 2
    t_set = c_to_k(rng.uniform(18.0, 26.0, n))
    t_bset = c_to_k(rng.uniform(20.0, 35.0, n))
    gain = rng.uniform(0.1, 0.6, n)
    u = np.empty((n, k, N_U))
    u_ol = rng.uniform(0.0, 1.0, (n, N_U))
    oracle = Oracle(params)
    cooling = heatpump.is_cooling(d[:, 0, 1], params.heat_pump)
    for s in range(k):
        hold = rng.uniform(size=(n, 1)) < 0.7
        u_ol = np.where(hold, u_ol, rng.uniform(0.0, 1.0, (n, N_U)))
        xs = x[:, s]
        err = np.where(cooling, xs[:, 3] - t_set, t_set - xs[:, 3])
        berr = np.where(cooling, xs[:, 2] - t_bset, t_bset - xs[:, 2])
        u_cl = np.column_stack([gain * np.maximum(err, 0.0) + 0.2 * np.maximum(berr, 0.0),
                                0.3 + 0.1 * np.abs(err), 0.2 + 0.2 * np.maximum(berr, 0.0),
                                0.1 + (xs[:, 5] - 800.0) / 1500.0,
                                np.maximum(berr, 0.0) / (np.maximum(berr, 0.0) + np.maximum(err, 0.0) + 1.0)])
        u_cl = u_cl + 0.1 * draws.normal(rng, u_cl.shape)
        u[:, s] = np.clip(np.where(closed[:, None], u_cl, u_ol), 0.0, 1.0)
        x[:, s + 1] = oracle.predict(xs, u[:, s], d[:, s])
    return Dataset(x, u, d, closed)


def datasets(seed: int = SEED, params: PlantParams | None = None) -> dict[str, Dataset]:
    """The four data sets: training, validation (model selection), ID test and OOD test."""
    return {"train": generate("id", N_TRAIN_TRAJ, N_STEPS, seed, params),
            "val": generate("id", 64, N_STEPS, seed + 1, params),
            "test_id": generate("id", 64, N_STEPS, seed + 2, params),
            "test_ood": generate("ood", 64, N_STEPS, seed + 3, params)}


# --------------------------------------------------------------------------- training
def fit_blackbox(ds: Dataset, seed: int = SEED, progress=None) -> tuple[BlackBox, dict]:
    """Fit the black-box MLP on the standardised increments of ``ds``; returns the model and its training history."""
    x, u, d, xn = ds.pairs()
    z = features(x, u, d)
    zs, ys = Scaler.fit(z), Scaler.fit(xn - x)
    net = MLP((z.shape[1], *HIDDEN, N_X), seed=seed, skip=True)
    hist = train(net, zs(z), ys(xn - x), seed=seed, progress=progress)
    return BlackBox(net, zs, ys), hist


def fit_cop(x, u, d, xn, params: PlantParams | None = None, seed: int = SEED, n: int = 8000):
    """Least-squares effective-COP coefficients ``(a_cool, b_cool, a_heat, b_heat)`` of the prior.

    Fitted on the one-step cabin-air and pack-surface temperatures of ``n`` training pairs
    with the compressor running, each channel scaled by its step-change spread.
    """
    from scipy.optimize import least_squares

    params = params or PlantParams()
    rng = np.random.default_rng(seed)
    on = np.flatnonzero(u[:, 0] > 0.05)
    j = rng.choice(on, min(n, len(on)), replace=False)
    x, u, d, xn = x[j], u[j], d[j], xn[j]
    scale = np.maximum((xn - x)[:, [2, 3]].std(axis=0), 1e-9)

    def resid(c):
        pred = Nominal(params, cop_coeffs=tuple(c)).predict(x, u, d)
        return ((pred - xn)[:, [2, 3]] / scale).ravel()

    hp = params.heat_pump
    sol = least_squares(resid, [hp.cop_cool_ref, 0.0, hp.cop_heat_ref, 0.0],
                        bounds=([0.5, -0.5, 1.0, -0.5], [8.0, 0.5, 8.0, 0.5]))
    return tuple(float(c) for c in sol.x)


def sciml_head(target: np.ndarray, e: np.ndarray, lam: float):
    """Structured loss of the Sci-ML network outputs ``y = [r(NT), g_cab, g_bat]`` (``NT`` temperatures).

    ``loss = mean_rows ||pred - target||^2 + lam ||pred||^2`` with ``pred`` of
    :meth:`openev.models.learned.SciML.combine`; returns ``head(y, rows) -> (loss, dloss/dy)``.
    """
    def head(y, rows):
        pred = SciML.combine(y, e[rows])
        err = pred - target[rows]
        n = len(rows)
        loss = ((err ** 2).sum() + lam * (pred ** 2).sum()) / n
        g_pred = 2.0 * (err + lam * pred) / n
        g = np.zeros_like(y)
        g[:, :NT] = g_pred
        g[:, NT] = g_pred[:, I_AIR] * e[rows, I_AIR]
        g[:, NT + 1] = g_pred[:, I_SURF] * e[rows, I_SURF]
        return loss, g

    return head


def fit_sciml(ds: Dataset, params: PlantParams | None = None, seed: int = SEED, progress=None):
    """Fit the Sci-ML correction; loss = data fit + lambda_1/2 physics terms + lambda_3 ||res||^2.

    The data term is the squared error of the standardised temperature residual; the
    lambda_3 term penalises the standardised correction itself (keeping the learned part
    small where the nominal model is right).  The lambda_1 (CO2 below ambient) and lambda_2
    (SOC rising on discharge) terms act on SOC and CO2, which the correction cannot change:
    they are zero for every weight vector and contribute no gradient (checked in the tests).
    """
    x, u, d, xn = ds.pairs()
    nominal = Nominal(params, cop_coeffs=fit_cop(x, u, d, xn, params, seed))
    z = features(x, u, d)
    res = (xn - nominal.predict(x, u, d))[:, TEMPS]
    zs = Scaler.fit(z)
    ys = Scaler(np.zeros(len(TEMPS)), res.std(axis=0))  # zero-mean: no learned offset
    target = ys(res)
    e = nominal.closure_directions(x, u, d) / ys.std
    n_out = len(TEMPS) + 2

    head = sciml_head(target, e, LAMBDA_RES)
    net = MLP((z.shape[1], *HIDDEN, n_out), seed=seed, skip=True)
    hist = train(net, zs(z), target, seed=seed, progress=progress, head=head)
    return SciML(nominal, net, zs, ys), hist


def fit_koopman(ds: Dataset, val: Dataset, seed: int = SEED) -> tuple[Koopman, pd.DataFrame]:
    """Best of the dictionary search, by normalised rollout RMSE on the validation set."""
    x, u, d, xn = ds.pairs()
    xs, dsc = Scaler.fit(x), Scaler.fit(d)
    norm = observed_scale(ds)
    rng = np.random.default_rng(seed)
    rows, best = [], None
    for family, size in KOOPMAN_GRID:
        centers = xs(x[rng.choice(len(x), size, replace=False)]) if family == "rbf" else None
        dct = Dictionary(family, size, xs, centers)
        for bilinear in (False, True):
            m = Koopman.fit(dct, dsc, bilinear, x, u, d, xn)
            score = rollout_scores(m, val, norm)["overall"]
            rows.append({"family": family, "size": size, "bilinear": bilinear, "n_lift": dct.n_lift,
                         "val_rmse_norm": score})
            if np.isfinite(score) and (best is None or score < best[0]):
                best = (score, m)
    return best[1], pd.DataFrame(rows)


def train_all(seed: int = SEED, params: PlantParams | None = None, out: Path = MODELS_DIR,
              verbose: bool = True) -> dict:
    """Generate data, train the three learned models, save them; returns models and a log."""
    t0 = time.perf_counter()
    sets = datasets(seed, params)
    t_data = time.perf_counter() - t0
    log = {"seed": seed, "n_train_pairs": int(np.prod(sets["train"].u.shape[:2]))}
    say = print if verbose else (lambda *a, **k: None)
    say(f"data: {log['n_train_pairs']} training pairs in {t_data:.1f} s")
    models, hists, timing = {}, {}, {"data_s": t_data}
    for name, fit in (("blackbox", lambda: fit_blackbox(sets["train"], seed)),
                      ("sciml", lambda: fit_sciml(sets["train"], params, seed))):
        t = time.perf_counter()
        models[name], hists[name] = fit()
        timing[f"{name}_s"] = time.perf_counter() - t
        say(f"{name}: {hists[name]['epochs']} epochs, best validation loss {hists[name]['best_val']:.4g}, "
            f"{timing[f'{name}_s']:.1f} s")
    t = time.perf_counter()
    models["koopman"], search = fit_koopman(sets["train"], sets["val"], seed)
    timing["koopman_s"] = time.perf_counter() - t
    say(f"koopman: best {models['koopman'].label} of {len(search)} candidates, {timing['koopman_s']:.1f} s")
    timing["total_s"] = time.perf_counter() - t0
    hashes = {}
    for m in models.values():
        hashes |= save(m, out)
    manifest = {"seed": seed, "sha256": hashes, "koopman": models["koopman"].label,
                "epochs": {k: h["epochs"] for k, h in hists.items()}}
    (Path(out) / "MANIFEST.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    record = {"n_train_pairs": log["n_train_pairs"], "timing_s": {k: round(v, 1) for k, v in timing.items()},
              "best_val": {k: h["best_val"] for k, h in hists.items()},
              "koopman_search": search.to_dict(orient="records")}
    (Path(out) / TRAINING_RECORD).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n")
    return {"models": models, "sets": sets, "history": hists, "koopman_search": search,
            "timing": timing, "manifest": manifest}


TRAINING_RECORD = "training.json"  # what the training did (timing, Koopman search), beside the frozen weights


def training_record(directory: Path = MODELS_DIR) -> dict:
    """The record :func:`train_all` wrote beside the weights (``make design`` trains; ``make reproduce`` reads)."""
    path = Path(directory) / TRAINING_RECORD
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: the surrogates are trained by `make design` (openev train)")
    rec = json.loads(path.read_text())
    rec["koopman_search"] = pd.DataFrame(rec["koopman_search"])
    return rec


CHECK_RTOL = 1e-3  # a re-training must reproduce every score of the frozen models to this relative tolerance


def check_retraining(seed: int = SEED, params: PlantParams | None = None, directory: Path = MODELS_DIR,
                     verbose: bool = True) -> tuple[bool, pd.DataFrame]:
    """Re-train into a temporary folder and compare the scores (:func:`evaluate`) with the frozen models'.

    The trained weights are a design output (``make design``), because training sums through BLAS,
    whose kernels, and so the last bits of every product, depend on the CPU: on another machine a
    re-training lands on other weights in their last digits.  What must agree is what the weights do:
    every score of :func:`evaluate` within :data:`CHECK_RTOL` (relative).  Returns whether it does and
    the frozen and re-trained scores side by side."""
    import tempfile

    from .io import load_all

    params = params or PlantParams()
    sets = datasets(seed, params)
    frozen = evaluate(load_all(params, directory), sets, params)
    with tempfile.TemporaryDirectory() as tmp:
        train_all(seed, params, Path(tmp), verbose)
        fresh = evaluate(load_all(params, Path(tmp)), sets, params)
    cols = [c for c in frozen.columns if c.startswith("rmse_") or c == "overall"]
    both = frozen[["split", "model"] + cols].merge(fresh[["split", "model"] + cols], on=["split", "model"],
                                                   suffixes=("_frozen", "_retrained"))
    rel = np.max([np.abs(both[f"{c}_retrained"] / both[f"{c}_frozen"].where(both[f"{c}_frozen"] != 0, 1.0)
                         - np.where(both[f"{c}_frozen"] != 0, 1.0, 0.0)) for c in cols], axis=0)
    both["max_rel_diff"] = rel
    return bool((rel <= CHECK_RTOL).all()), both


# --------------------------------------------------------------------------- evaluation
def observed_scale(ds: Dataset, params: PlantParams | None = None) -> np.ndarray:
    """Standard deviation of each observed state over a (training) data set, for normalising."""
    params = params or PlantParams()
    return plant.observe(ds.x.reshape(-1, N_X), params).std(axis=0)


def rollout_scores(model, ds: Dataset, norm: np.ndarray, params: PlantParams | None = None,
                   horizon: int = HORIZON) -> dict[str, float]:
    """Per-observed-state RMSE (physical units) and overall RMSE of the normalised states."""
    params = params or PlantParams()
    x0, u, d, xt = ds.windows(horizon)
    with np.errstate(all="ignore"):
        xm = rollout(model, x0, u, d)
        ym, yt = plant.observe(xm[:, 1:], params), plant.observe(xt[:, 1:], params)
        err = ym - yt
        rmse = np.sqrt(np.mean(err ** 2, axis=(0, 1)))
        overall = float(np.sqrt(np.mean((err / norm) ** 2)))
    out = {f"rmse_{n}": float(v) for n, v in zip(OBSERVED, rmse)}
    out["overall"] = overall if np.isfinite(overall) else float("inf")
    return out


def evaluate(models: dict, sets: dict[str, Dataset], params: PlantParams | None = None) -> pd.DataFrame:
    """Rollout scores and physics checks of every model in and out of distribution (tidy)."""
    params = params or PlantParams()
    norm = observed_scale(sets["train"], params)
    rows = []
    for split in ("test_id", "test_ood"):
        ds = sets[split]
        x0, u, d, xt = ds.windows()
        for name, m in models.items():
            row = {"split": split.removeprefix("test_"), "model": name} | rollout_scores(m, ds, norm, params)
            with np.errstate(all="ignore"):
                xm = rollout(m, x0, u, d)
                if np.isfinite(xm).all():
                    row |= physics_penalties_row(xm, u, d, xt, params, prior=getattr(m, "nominal", None))
            rows.append(row)
    return pd.DataFrame(rows)


def physics_penalties_row(xm, u, d, xt, params, prior=None) -> dict[str, float]:
    """Physics penalties and conservation errors (against the nominal laws and the plant) of rollouts ``xm``.

    The laws are those of the model's own physics prior (Sci-ML's nominal model with its fitted COP,
    which the evaporator's condensate depends on), else of :class:`Nominal`; SOC and CO2 do not
    depend on the COP, the water does wherever the coil is wet.
    """
    pen = physics_penalties(xm, u, d, params)
    nominal = prior if prior is not None else Nominal(params)
    # conservation: each step's SOC, CO2 and water against the nominal charge/CO2/water law applied to the
    # model's own previous state, and against the true plant trajectory
    prev = xm[:, :-1].reshape(-1, N_X)
    law = nominal.predict(prev, u.reshape(-1, N_U), d.reshape(-1, N_D))
    nxt = xm[:, 1:].reshape(-1, N_X)
    truth = xt[:, 1:].reshape(-1, N_X)
    rel = lambda a, b: float(np.max(np.abs(a - b) / np.abs(b)))  # noqa: E731
    return pen | {"soc_vs_law_rel": rel(nxt[:, 0], law[:, 0]), "co2_vs_law_rel": rel(nxt[:, 5], law[:, 5]),
                  "water_vs_law_rel": rel(nxt[:, 7], law[:, 7]),
                  "soc_vs_plant_rel": rel(nxt[:, 0], truth[:, 0]), "co2_vs_plant_rel": rel(nxt[:, 5], truth[:, 5]),
                  "water_vs_plant_rel": rel(nxt[:, 7], truth[:, 7])}
