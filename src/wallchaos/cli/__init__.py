"""The ``wallchaos`` command line.

Each module listed in ``SUBCOMMANDS`` adds its subcommands with a ``register(subparsers)``
function; every handler returns an exit status, and :func:`main` turns a
:class:`~wallchaos.model.params.ParameterError` into a one-line message and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from wallchaos.model.params import ParameterError

SUBCOMMANDS = (
    "wallchaos.cli.core",
    "wallchaos.cli.sweep",
    "wallchaos.cli.chaos",
    "wallchaos.cli.figures",
    "wallchaos.cli.explore",
    "wallchaos.cli.swarm",
    "wallchaos.cli.hybrid",
    "wallchaos.cli.control",
    "wallchaos.cli.controllers",
    "wallchaos.cli.swarm_study",
)


# Optional dependencies and the extra that installs each (pyproject.toml).
_EXTRAS = {"matplotlib": "plot", "PIL": "plot", "markdown": "plot", "dask": "dask", "distributed": "dask",
          "tornado": "explore", "paho": "hybrid"}


def build_parser() -> argparse.ArgumentParser:
    from wallchaos._version import __version__

    parser = argparse.ArgumentParser(
        prog="wallchaos",
        description="Wall-following robots and their transition to chaos (Bullen & Ranjan; MODEL.md).",
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"wallchaos {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ParameterError as exc:
        print(f"wallchaos {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        package = (exc.name or "").split(".")[0]
        extra = _EXTRAS.get(package)
        if extra is None:
            raise
        print(f"wallchaos {args.command}: error: this command needs {package}, from the '{extra}' extra: "
              f"python3 -m pip install 'wallchaos[{extra}]'", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"wallchaos {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
