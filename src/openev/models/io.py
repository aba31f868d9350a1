"""Saving and loading the learned prediction models (``results/models/*.npz`` + MANIFEST.json)."""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import numpy as np

from .. import paths
from ..params import PlantParams
from .koopman import Dictionary, Koopman
from .learned import BlackBox, SciML
from .mlp import MLP, Scaler
from .physical import Nominal, Oracle

MODELS_DIR = paths.MODELS
ORDER = ("nominal", "blackbox", "koopman", "sciml", "oracle")


def save(model, directory: Path) -> dict[str, str]:
    """Write a learned model's arrays to ``directory/<name>.npz``; return file -> sha256."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    meta: dict = {"name": model.name}
    if isinstance(model, (BlackBox, SciML)):
        arrays["net"] = np.frombuffer(model.net.to_bytes(), dtype=np.uint8)
        for k, s in (("z", model.z_scaler), ("y", model.y_scaler)):
            arrays[f"{k}_mean"], arrays[f"{k}_std"] = s.mean, s.std
        if isinstance(model, SciML):
            meta["nominal_substeps"] = model.nominal.substeps
            meta["cop_coeffs"] = list(model.nominal.cop_coeffs)
    elif isinstance(model, Koopman):
        dct = model.dictionary
        arrays |= {"K": model.K, "x_mean": dct.scaler.mean, "x_std": dct.scaler.std,
                   "d_mean": model.d_scaler.mean, "d_std": model.d_scaler.std}
        if dct.centers is not None:
            arrays["centers"] = dct.centers
        meta |= {"family": dct.family, "size": dct.size, "bilinear": model.bilinear}
    else:
        raise TypeError(f"{model.name!r} has no learned parameters to save")
    arrays["meta"] = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path = directory / f"{model.name}.npz"
    path.write_bytes(buf.getvalue())
    return {path.name: hashlib.sha256(buf.getvalue()).hexdigest()}


def load(path: Path, params: PlantParams | None = None):
    """Inverse of :func:`save`."""
    params = params or PlantParams()
    with np.load(path) as f:
        a = {k: f[k] for k in f.files}
    meta = json.loads(a["meta"].tobytes().decode())
    if meta["name"] in ("blackbox", "sciml"):
        net = MLP.from_bytes(a["net"].tobytes())
        zs, ys = Scaler(a["z_mean"], a["z_std"]), Scaler(a["y_mean"], a["y_std"])
        if meta["name"] == "blackbox":
            return BlackBox(net, zs, ys)
        return SciML(Nominal(params, meta["nominal_substeps"], tuple(meta["cop_coeffs"])), net, zs, ys)
    if meta["name"] == "koopman":
        dct = Dictionary(meta["family"], int(meta["size"]), Scaler(a["x_mean"], a["x_std"]), a.get("centers"))
        return Koopman(dct, Scaler(a["d_mean"], a["d_std"]), bool(meta["bilinear"]), a["K"])
    raise ValueError(f"{path}: unknown model {meta['name']!r}")


def load_all(params: PlantParams | None = None, directory: Path = MODELS_DIR, verify: bool = True) -> dict:
    """All five prediction models, the learned ones from ``directory`` (hash-checked)."""
    directory = Path(directory)
    mf = directory / "MANIFEST.json"
    if not mf.is_file():
        raise FileNotFoundError(f"{mf} is missing: run the surrogate notebook (make reproduce) first")
    manifest = json.loads(mf.read_text())
    out = {"nominal": Nominal(params), "oracle": Oracle(params)}
    for fname, sha in manifest["sha256"].items():
        path = directory / fname
        if verify and hashlib.sha256(path.read_bytes()).hexdigest() != sha:
            raise ValueError(f"{path} does not match its sha256 in {mf}")
        m = load(path, params)
        out[m.name] = m
    return {k: out[k] for k in ORDER}
