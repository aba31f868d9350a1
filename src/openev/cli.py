"""The ``openev`` command line."""

from __future__ import annotations

import argparse
import sys


def _cmd_data(args: argparse.Namespace) -> int:
    from . import data, manifest

    written = data.fetch_registry_inputs()
    print(f"registry inputs: {len(written)} file(s) written" if written else "registry inputs: up to date")
    ok = manifest.verify_all()
    kinds: dict[str, int] = {}
    for name, _ in ok:
        kinds[name.split("/")[0]] = kinds.get(name.split("/")[0], 0) + 1
    print("verified against data/MANIFEST.csv: " + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())))
    return 0


def _cmd_notebook(args: argparse.Namespace) -> int:
    from . import notebook

    for p in args.paths:
        notebook.run(p)
    return 0


def _cmd_params(args: argparse.Namespace) -> int:
    from . import params

    print(params.table().to_string(index=False))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="openev", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("data", help="fetch registry inputs and verify every input against data/MANIFEST.csv")
    p.set_defaults(func=_cmd_data)
    p = sub.add_parser("notebook", help="execute jupytext notebooks headlessly")
    p.add_argument("paths", nargs="+")
    p.set_defaults(func=_cmd_notebook)
    p = sub.add_parser("params", help="print the parameter table")
    p.set_defaults(func=_cmd_params)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except Exception as exc:  # a clear one-line message for users; tracebacks with OPENEV_DEBUG=1
        import os

        if os.environ.get("OPENEV_DEBUG"):
            raise
        print(f"openev {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
