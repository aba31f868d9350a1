"""One answer per run on any x86-64 CPU: closed-loop runs re-run under settings that make numpy, the C
library, numba and OpenBLAS pick other kernels give the same bits as here.

The settings (these libraries choose their kernels when they load, so each applies to a new process):

- numpy's baseline loops instead of its AVX2 / AVX-512 ones (``NPY_DISABLE_CPU_FEATURES``);
- glibc's builds of ``exp``, ``log``, ``sin``... for a CPU without FMA, AVX2 or AVX-512 (``GLIBC_TUNABLES``);
- numba compiling for the generic x86-64 CPU (``NUMBA_CPU_NAME=generic``);
- OpenBLAS's kernels for an SSE3 CPU (``OPENBLAS_CORETYPE=Prescott``; only where the environment does not
  set a core type of its own).

Two processes with all of them at once: one computes the fingerprints (:mod:`same_bits_runs`: Sci-ML in
lock-step and alone, the four other prediction models, the state-estimated MPC, the rule-based controller,
the FMU plant and the disturbances of every scenario family), one re-runs a sample of the committed runs
with ``openev verify`` (gate G13's re-run under forced kernels).  A fingerprint that differs is traced to
its setting, one process per setting.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FORCED = {
    "numpy baseline loops": {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
    "glibc without FMA, AVX2, AVX-512": {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX512F,-AVX2,-FMA,-AVX"},
    "numba for generic x86-64": {"NUMBA_CPU_NAME": "generic"},
}
if "OPENBLAS_CORETYPE" not in os.environ:  # the machine's own OpenBLAS settings stay as they are
    FORCED["OpenBLAS Prescott kernels"] = {"OPENBLAS_CORETYPE": "Prescott"}
ALL_AT_ONCE = {k: v for env in FORCED.values() for k, v in env.items()}


def _run(cmd, env_extra, timeout):
    env = {**os.environ, **env_extra}
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def forced():
    """The fingerprints and a G13 re-run (``openev verify``), each in a process with every setting forced at once,
    side by side."""
    script = [sys.executable, str(HERE / "same_bits_runs.py")]
    verify = [sys.executable, "-m", "openev.cli", "verify", "--budget", "30"]
    with ThreadPoolExecutor(max_workers=2) as pool:
        jobs = {"fingerprints": pool.submit(_run, script, ALL_AT_ONCE, 900),
                "verify": pool.submit(_run, verify, ALL_AT_ONCE, 900)}
        return {name: job.result() for name, job in jobs.items()}


@pytest.fixture(scope="module")
def here():
    sys.path.insert(0, str(HERE))
    try:
        import same_bits_runs

        return same_bits_runs.fingerprints()
    finally:
        sys.path.remove(str(HERE))


def test_a_lock_step_member_is_its_own_run(here):
    assert here["mpc/sciml/lock-step seed 1"] == here["mpc/sciml/alone seed 1"]
    assert here["mpc/sciml/lock-step seed 0"] != here["mpc/sciml/lock-step seed 1"]  # the seeds do differ


def test_the_same_bits_under_forced_kernels(forced, here):
    """Every fingerprint with every setting forced at once equals this process's; when one differs, each
    setting is tried on its own to name the one that moves it."""
    res = forced["fingerprints"]
    assert res.returncode == 0, f"the runs failed under {ALL_AT_ONCE}\n{res.stderr[-3000:]}"
    there = json.loads(res.stdout)
    assert there.keys() == here.keys()
    differ = sorted(k for k in here if here[k] != there[k])
    if differ:  # which setting does it (only on failure: one process per setting)
        script = [sys.executable, str(HERE / "same_bits_runs.py")]
        culprits = {}
        for name, env in FORCED.items():
            one = json.loads(_run(script, env, 900).stdout)
            culprits[name] = sorted(k for k in here if here[k] != one[k])
        pytest.fail(f"{len(differ)} of {len(here)} fingerprints differ with every setting forced: {differ}; "
                    f"by setting: {culprits}")


def test_committed_runs_reproduce_under_all_forced_kernels_at_once(forced):
    res = forced["verify"]
    assert res.returncode == 0, f"openev verify under {ALL_AT_ONCE}:\n{res.stdout[-3000:]}\n{res.stderr[-2000:]}"
    assert "every KPI as committed" in res.stdout
