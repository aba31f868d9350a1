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
# # 13 — Claimed vs reproduced
# The overview's headline numbers beside this artifact's value of the same quantity, and where
# the definitions differ. The claimed column is typed from the overview (`paper/claims.csv`,
# with where it says so); the reproduced column is filled from `results/values` as the other
# notebooks wrote it, so this notebook runs last. The same table goes into the paper and,
# as Markdown, into the README (between its claims markers); gate G13 re-derives both.
#
# Outputs: `results/tables/tab00_claims.{csv,tex,md}`, the claims block of `README.md`.

# %%
from openev import derived, paths, report

cl = derived.claims()
report.write_rendered(cl.outputs)
readme = paths.ROOT / "README.md"
md = cl.outputs[paths.TABLES / "tab00_claims.md"]
readme.write_text(derived.readme_with_claims(readme.read_text(encoding="utf-8"), md), encoding="utf-8")
cl.frames["tab00_claims"][["quantity", "claimed", "ours"]]
