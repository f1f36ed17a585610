"""``srmyade calibrate block``."""
from __future__ import annotations

import argparse

__all__ = ["register_block"]


def register_block(sub) -> None:
    """Add ``calibrate block`` to the ``calibrate`` sub-commands."""
    b = sub.add_parser("block", help="bond strength from the paper's 64 mm block crushing test",
                       description="Crush a 64 mm block between two platens (Section 4.3.2), "
                                   "read its peak as an ISRM point-load UCS and root-find the "
                                   "bond strength matching the shale's UCS. Writes "
                                   "block_calibration.yaml, evaluations.csv, summary.json, "
                                   "calibration.png; an interrupted run resumes.")
    b.add_argument("--config", default=None, metavar="CFG", help="config YAML or preset (default paper)")
    b.add_argument("--mesh", default=None, metavar="MESH",
                   help="closed block mesh to crush (default: calibrate_block.library entry)")
    b.add_argument("--quick", action="store_true",
                   help="one seed at calibrate_block.quick_rmax_over_D, few evaluations (CI)")
    b.add_argument("--threads", type=int, default=1, metavar="N", help="yade -j per test")
    b.add_argument("--out", required=True, metavar="DIR", help="output directory (resumes if it exists)")
    b.set_defaults(func=_block)


def _block(args: argparse.Namespace) -> int:
    from srmyade.calibrate.block import calibrate_block
    from srmyade.config import load_config

    cfg = load_config(args.config)
    s = calibrate_block(cfg, args.out, mesh=args.mesh, quick=args.quick, threads=args.threads)
    print(f"bond strength {s['bond_tensile_mpa']:.4g} MPa (tensile) / {s['bond_shear_mpa']:.4g} MPa "
          f"(shear): UCS_eq {s['achieved_ucs_mpa']:.2f} MPa against {s['target_ucs_mpa']} MPa; "
          f"{args.out}/block_calibration.yaml")
    return 0
