"""Where numba's compiled code is cached, and how it is compiled.

Compiled code is cached on disk (numba's ``cache=True``) under ``$OPENEV_CACHE/numba/<digest>``,
the digest a sha256 of every source file of the package: numba checks only the timestamp of
the file that holds a cached function, not of the kernels it calls from other modules, so any
edit anywhere starts a fresh cache instead of running stale compiled code (``NUMBA_CACHE_DIR``,
when set, wins).  numba keys each cached entry by the CPU it was compiled for as well.

Every module with a cached kernel imports this one first.  No kernel of the package uses
fast-math (which would let LLVM reassociate sums and fuse multiply-adds differently on different
CPUs), and Intel's SVML vector math library, which numba would otherwise use for vectorised
transcendental functions where it is installed, is switched off before numba loads: the
transcendental functions are :mod:`openev.elementary`'s, the same bits on every machine.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")  # before numba is first imported

import numba  # noqa: E402

from . import paths  # noqa: E402


def _source_digest() -> str:
    package = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(package.rglob("*.py")):
        h.update(f.relative_to(package).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(paths.cache() / "numba" / _source_digest())
