"""Find and load block meshes (STL/PLY/OBJ/OFF) given files or directories."""
from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from srmyade.errors import InputError

__all__ = ["MESH_SUFFIXES", "mesh_paths", "load_mesh"]

MESH_SUFFIXES = (".stl", ".ply", ".obj", ".off")


def mesh_paths(inputs: Iterable, *, suffixes: tuple[str, ...] = MESH_SUFFIXES) -> list[Path]:
    """Expand files and directories into a sorted, de-duplicated list of mesh files.

    Raises
    ------
    InputError
        A path does not exist, or no file with one of ``suffixes`` was found.
    """
    out: list[Path] = []
    for item in inputs:
        p = Path(item)
        if p.is_dir():
            out.extend(sorted(q for q in p.iterdir() if q.suffix.lower() in suffixes))
        elif p.is_file():
            out.append(p)
        else:
            raise InputError(f"{p}: no such file or directory")
    seen: dict[Path, None] = {}
    for p in out:
        seen.setdefault(p.resolve(), None)
    if not seen:
        raise InputError("no input files found (looked for " + ", ".join(suffixes) + ")")
    return list(seen)


def load_mesh(path, *, scale: float = 1.0):
    """Load one mesh with trimesh (concatenating scenes), multiplied by ``scale``.

    Raises
    ------
    InputError
        Unreadable file or no triangles.
    """
    import trimesh

    p = Path(path)
    try:
        m = trimesh.load(p, force="mesh")
    except Exception as exc:  # noqa: BLE001 - any loader failure is bad input
        raise InputError(f"{p}: cannot read the mesh ({exc})") from None
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
        raise InputError(f"{p}: no triangles found; export a closed triangle mesh")
    if scale != 1.0:
        m.apply_scale(float(scale))
    return m
