"""The run engine: every closed-loop experiment of the paper as cached, parallel runs.

A :class:`Run` is (experiment, scenario, controller, prediction model, parameter variant,
seed).  :func:`execute` runs one and returns its KPIs; :func:`run_all` runs a list with
joblib, skipping every run whose result is already in the cache.  The cache key hashes the
run, every source file of the package, the data manifest, the lock and the trained
weights' manifest (:func:`openev.experiments.cache.code_version`).

=============  ==================================================================
``plan``       runs, variants, seeds and the MPC's design history (:data:`DESIGN_STEPS`)
``cache``      content keys and atomic cache writes
``runner``     executing runs (lock-step batches, joblib), writing ``results/runs/``
``analysis``   paired gains and statistics of committed runs
``cases``      the validation cases that need episodes (battery loads, FMU cross-check)
=============  ==================================================================  Entries are written atomically (a
temporary file renamed into place): an interrupted sweep resumes where it stopped and never
leaves a partial entry.

Parallelism: local worker processes (joblib's loky, ``JOBS=N``, default all cores) or a Dask
cluster (``backend="dask"``, the ``cluster`` extra of the lock); every worker runs with one
BLAS/OpenMP thread and *returns* its results, and this process writes the cache, so a cluster
needs no shared filesystem.  Each run is a pure function of its key, so results are
bit-identical for any number of workers and either backend.  MPC runs of one scenario,
prediction model and design are decided in lock-step batches (:func:`batches`: one batched
rollout per CEM iteration for up to :data:`MAX_BATCH` seeds or variants); a run's result does
not depend on its batch.  On a cluster::

    openev reproduce --backend dask --scheduler tcp://scheduler:8786     # or: make reproduce BACKEND=dask SCHEDULER=...
    experiments.run_all(experiments.plan("main"), backend="dask", scheduler="tcp://scheduler:8786")

(the workers need the same environment: ``pip install --require-hashes -r environment.lock`` and
``pip install -e .`` of the same commit).

Experiments
-----------
``main``         shielded Sci-ML MPC, the tuned rule-based baseline and its production default, six
                 scenario families x 15 seeds, paired by seed
``pareto``       the energy-comfort fronts: the tuned baseline with its comfort target shifted
                 (:data:`PARETO_OFFSETS_K`), the MPC with its comfort weight scaled
                 (:data:`PARETO_COMFORT_SCALES`), evaluation seeds 0-4
``ablation``     the same MPC with each of the five prediction models, six scenarios x 3 seeds, and
                 the information-parity ablation (no preview; a state estimate from noisy sensors),
                 seeds 0-4
``sensitivity``  +-20 % one at a time on the plant parameters that matter and on the shield's
                 guard margins, controllers designed on the nominal set, six families x fresh
                 seeds 300-301 (neither a design step nor the evaluation drew them)
``design``       how the MPC was chosen, on development seeds 100-104 (disjoint from the
                 evaluation seeds): each step of :data:`DESIGN_STEPS` adds one design choice,
                 variant ``design:<step>``; not part of ``make reproduce`` (``make design``)
``design_check`` the last three design steps under every +-20 % variant of ``sensitivity`` on
                 development seed 100 (variant ``design:<step>@<variant>``): the robustness
                 check made before the evaluation runs; also ``make design``
``heldout``      the six held-out families (other TMY3 sites, a humid site, a single US06 and a
                 long trip; :data:`openev.scenarios.HELDOUT`) that no design step saw, 15 seeds,
                 the three controllers, scored once with the frozen designs
``fmu``          both controllers closing the loop on the independent C plant (the FMU,
                 stepped with FMPy), six scenarios x seed 0; its cache key adds the C sources
``baseline_design`` the tuning of the rule-based baseline (:mod:`.baseline`) on the development
                 seeds; ``make design`` runs it first and freezes both designs (:mod:`.freeze`)
``<experiment>.inputs.json`` beside each ``results/runs/<experiment>.csv`` records the sha256 of
every input its runs depend on and of the CSV itself; gate G13 fails when they are not the
current ones (:func:`provenance_problems`).
"""

from .analysis import gains, seed_spread, sensitivity_cells, statistics
from .cache import cache_dir, code_version
from .plan import (
                   ABLATION_SEEDS,
                   CONTROLLERS,
                   DESIGN_CHECK_SEEDS,
                   DESIGN_CHECK_STEPS,
                   DESIGN_SEEDS,
                   DESIGN_STEPS,
                   EVALUATION,
                   EXPERIMENTS,
                   FACTORS,
                   FIRST_WEIGHTS,
                   FMU_EXPERIMENT,
                   FMU_SEEDS,
                   HELDOUT_SEEDS,
                   INFO_SEEDS,
                   INFO_VARIANTS,
                   MAIN_SEEDS,
                   MODELS,
                   PARETO_COMFORT_SCALES,
                   PARETO_OFFSETS_K,
                   PARETO_SEEDS,
                   RULE_BASED,
                   SENSITIVITY_GUARDS,
                   SENSITIVITY_PARAMS,
                   SENSITIVITY_SEEDS,
                   SENSITIVITY_VARIANTS,
                   Run,
                   controller_variant,
                   mpc_variant,
                   offset_variant,
                   parameter_value,
                   plan,
                   split_variant,
                   variant_params,
)
from .runner import (
                   MAX_BATCH,
                   RUNS_DIR,
                   batches,
                   execute,
                   execute_batch,
                   load,
                   make_controller,
                   provenance,
                   provenance_path,
                   provenance_problems,
                   reproduce,
                   run_all,
                   tidy,
                   write,
)

__all__ = ["ABLATION_SEEDS", "CONTROLLERS", "DESIGN_CHECK_SEEDS", "DESIGN_CHECK_STEPS", "DESIGN_SEEDS", "DESIGN_STEPS",
           "EVALUATION", "EXPERIMENTS", "FACTORS", "FIRST_WEIGHTS", "FMU_EXPERIMENT", "FMU_SEEDS", "HELDOUT_SEEDS",
           "INFO_SEEDS", "INFO_VARIANTS", "MAIN_SEEDS", "MAX_BATCH", "MODELS", "PARETO_COMFORT_SCALES",
           "PARETO_OFFSETS_K", "PARETO_SEEDS", "RULE_BASED", "RUNS_DIR", "Run", "controller_variant", "mpc_variant",
           "offset_variant",
           "SENSITIVITY_GUARDS", "SENSITIVITY_PARAMS", "SENSITIVITY_SEEDS", "SENSITIVITY_VARIANTS", "batches",
           "cache_dir", "code_version", "execute", "execute_batch", "gains", "load", "make_controller",
           "parameter_value", "plan", "provenance", "provenance_path", "provenance_problems", "reproduce", "run_all",
           "seed_spread", "sensitivity_cells", "split_variant", "statistics", "tidy", "variant_params", "write"]
