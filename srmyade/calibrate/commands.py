"""``srmyade calibrate block`` / ``srmyade calibrate soil``."""
from __future__ import annotations

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``calibrate block`` and ``calibrate soil``."""
    p = subparsers.add_parser("calibrate", help="calibrate block and soil micro-parameters",
                              description="Calibrate the micro-parameters against the paper's "
                                          "macro targets (Section 4.3).")
    sub = p.add_subparsers(dest="calibrate_command", metavar="TARGET")
    from srmyade.calibrate.block_commands import register_block

    register_block(sub)
    try:
        from srmyade.calibrate.soil_commands import register_soil
    except ImportError:  # pragma: no cover - while the soil calibration is being built
        register_soil = None
    if register_soil is not None:
        register_soil(sub)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])
