"""``srmyade`` command line: a thin adaptor over the library functions.

Each stage package owns its verbs in a ``commands`` module exposing
``register(subparsers)``; this file only builds the top-level parser, sets up
logging and turns library errors into a one-line reason and a non-zero exit.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Callable, Sequence

from srmyade import __version__
from srmyade.errors import SrmyadeError
from srmyade.progress import set_quiet

__all__ = ["main", "build_parser", "add_common"]


# verb -> "module" (its ``register``) or "module:function"; order = order in ``--help``
_COMMAND_MODULES = (
    ("ct", "srmyade.ct.commands", "CT scan to labelled blocks, fractures and meshes"),
    ("morph", "srmyade.morphology.commands", "morphology descriptors of meshes"),
    ("sh", "srmyade.sh.commands", "spherical-harmonic fit, .anm import, degree study"),
    ("generate", "srmyade.generate.commands", "stochastic blocks and fractures from a library"),
    ("build", "srmyade.pipeline_commands:register_build", "ball models and the S-RM sample in the shear box"),
    ("run", "srmyade.run.commands", "export and run YADE tests (direct shear, UCS)"),
    ("calibrate", "srmyade.calibrate.commands", "calibrate block and soil micro-parameters"),
    ("analyze", "srmyade.post.commands", "curves, Mohr-Coulomb, cracks, band, report"),
    ("pipeline", "srmyade.pipeline_commands", "every stage of a config, skipping unchanged ones"),
    ("demo", "srmyade.pipeline_commands", "the whole pipeline on the embedded demo"),
)


def _not_built(verb: str, module: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        print(f"srmyade {verb}: this stage is not built yet ({module} is missing)", file=sys.stderr)
        return 2
    return run


def add_common(p: argparse.ArgumentParser, *, out: bool = True, seed: bool = False,
               out_default: str | None = None) -> None:
    """Add the options every command shares (``--out``, ``--seed``)."""
    if out:
        p.add_argument("--out", default=out_default, metavar="DIR",
                       help="output directory" + (f" (default: {out_default})" if out_default else ""))
    if seed:
        p.add_argument("--seed", type=int, default=None, help="random seed (default: from the config)")


def build_parser() -> argparse.ArgumentParser:
    """Build the full ``srmyade`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="srmyade",
        description="CT scans of rock blocks -> 3D DEM soil-rock mixtures -> YADE direct shear tests "
                    "(Zhang, Hu, Boldini et al., Computers and Geotechnics 2021).")
    parser.add_argument("--version", action="version", version=f"srmyade {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv: debug)")
    parser.add_argument("-q", "--quiet", action="store_true", help="only errors; no progress bars")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    registered: set[str] = set()
    for verb, entry, helptext in _COMMAND_MODULES:
        module, _, func = entry.partition(":")
        if entry in registered:
            continue
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name is None or not module.startswith(exc.name):
                raise
            p = sub.add_parser(verb, help=f"{helptext} [not built yet]", description=helptext)
            p.set_defaults(func=_not_built(verb, module))
            continue
        getattr(mod, func or "register")(sub)
        registered.add(entry)
    return parser


def _setup_logging(verbose: int, quiet: bool) -> None:
    level = logging.ERROR if quiet else (logging.DEBUG if verbose > 1 else
                                         logging.INFO if verbose == 1 else logging.WARNING)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
    set_quiet(quiet)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``srmyade`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _setup_logging(args.verbose, args.quiet)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from srmyade.config import ConfigError

    try:
        rc = args.func(args)
    except (ConfigError, SrmyadeError, FileNotFoundError, ValueError) as exc:
        print(f"srmyade {args.command}: error: {exc}", file=sys.stderr)
        if args.verbose > 1:
            raise
        return 1
    except KeyboardInterrupt:
        print(f"srmyade {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(rc or 0)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
