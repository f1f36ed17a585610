"""Regenerate the shipped default SH library ``srmyade/data/vcctl_library.npz``.

Source: the 24 NIST/VCCTL ``.anm`` files of ``../shared/data/vcctl-aggregates/MA118AB-3-coarse/``
(carboniferous limestone coarse aggregate, MIT licence; radii taken as mm, i.e. voxel 1 mm, as
the source notes), truncated from degree 30 to 25, normalised (unit volume, principal axes on
z/y/x) and described at real size. The MIT notice is copied beside the data as
``srmyade/data/VCCTL-SOURCE.md``.

Usage: python benchmarks/build_builtin_library.py [ANM_DIR] [--degree 25]
"""
from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SRC = ROOT.parent / "shared" / "data" / "vcctl-aggregates" / "MA118AB-3-coarse"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("anm_dir", nargs="?", default=str(DEFAULT_SRC))
    ap.add_argument("--degree", type=int, default=25)
    ap.add_argument("--voxel-mm", type=float, default=1.0)
    args = ap.parse_args()

    from srmyade.sh import import_anm

    src = Path(args.anm_dir)
    files = sorted(src.glob("*.dat")) + sorted(src.glob("*.anm"))
    licence = src / "SOURCE.md" if (src / "SOURCE.md").is_file() else src.parent / "SOURCE.md"
    if not files or not licence.is_file():
        raise SystemExit(f"{src}: need the .anm/.dat files and SOURCE.md (licence) beside them")
    t0 = time.perf_counter()
    lib = import_anm(files, voxel_mm=args.voxel_mm, degree=args.degree)
    lib.metadata.update({"source": "NIST/VCCTL MA118AB-3-coarse (jwbullard/VCCTL, MIT); see "
                                   "VCCTL-SOURCE.md", "inputs": [f.name for f in files]})
    data = ROOT / "srmyade" / "data"
    npz = lib.save(data / "vcctl_library.npz")
    shutil.copyfile(licence, data / "VCCTL-SOURCE.md")
    dt = time.perf_counter() - t0
    d = lib.descriptors
    print(f"{len(lib)} entries, degree {lib.degree}, {npz.stat().st_size / 1024:.0f} kB, {dt:.1f} s")
    print(f"D_mm {d.D_mm.min():.1f}-{d.D_mm.max():.1f}, EI {d.EI.min():.2f}-{d.EI.max():.2f}, "
          f"FI {d.FI.min():.2f}-{d.FI.max():.2f}, Sp {d.sphericity.min():.2f}-{d.sphericity.max():.2f}, "
          f"R {d.roundness.min():.2f}-{d.roundness.max():.2f}")
    print(d.form.value_counts().to_string())


if __name__ == "__main__":
    main()
