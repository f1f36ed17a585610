"""Reading CT scans and writing label images.

Supported inputs (all returned as a ``(Z, Y, X)`` array, slices along axis 0):

* a multi-page TIFF (``.tif``/``.tiff``), pages in z order;
* a folder of 2D TIFF slices, sorted by the numbers in their names;
* a NumPy ``.npy`` file holding a 3D array;
* a raw binary file (``.raw``/``.bin``/``.vol``) with a JSON header beside it
  (``scan.raw.json`` or ``scan.json``): ``{"shape": [Z, Y, X], "dtype": "uint16",
  "voxel_size_mm": [z, y, x], "byte_order": "little"}``.

The voxel size (mm, Z Y X) comes from, in order: the scan's metadata (ImageJ
``spacing`` and X/Y resolution tags of a TIFF, the raw header) or a sidecar
JSON ``<scan>.json`` with ``voxel_size_mm``; else the ``voxel_size_mm``
argument; else :class:`~srmyade.errors.InputError` asks for ``--voxel-size``.
An explicit argument overrides the metadata.
"""
from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from srmyade.errors import InputError

__all__ = ["read_scan", "write_scan", "write_labels", "read_labels", "check_spacing"]

_TIFF = (".tif", ".tiff")
_RAW = (".raw", ".bin", ".vol", ".img")
_UNIT_TO_MM = {"mm": 1.0, "millimeter": 1.0, "millimetre": 1.0, "um": 1e-3, "µm": 1e-3,
               "micron": 1e-3, "microns": 1e-3, "\\u00b5m": 1e-3, "cm": 10.0, "m": 1e3,
               "nm": 1e-6}


def check_spacing(spacing: Sequence[float] | None, *, name: str = "voxel_size_mm") -> tuple[float, float, float]:
    """Return ``spacing`` as a tuple of three positive floats (Z, Y, X in mm).

    Raises
    ------
    InputError
        If it is not three finite positive numbers.
    """
    try:
        sp = tuple(float(s) for s in spacing)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError(f"{name} = {spacing!r}: must be three numbers Z Y X in mm") from None
    if len(sp) != 3 or not all(np.isfinite(sp)) or min(sp) <= 0:
        raise InputError(f"{name} = {spacing!r}: must be three sizes Z Y X in mm, each > 0 "
                         "(e.g. --voxel-size 0.6 0.45 0.45)")
    return sp  # type: ignore[return-value]


def _sidecar_spacing(path: Path) -> tuple[float, float, float] | None:
    for cand in (path.with_name(path.name + ".json"), path.with_suffix(".json"), path / "scan.json"):
        if cand.is_file() and cand != path:
            try:
                meta = json.loads(cand.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise InputError(f"{cand}: not valid JSON ({exc}); fix or remove the sidecar") from None
            if isinstance(meta, dict) and meta.get("voxel_size_mm") is not None:
                return check_spacing(meta["voxel_size_mm"], name=f"{cand}: voxel_size_mm")
    return None


def _tiff_spacing(tif) -> tuple[float, float, float] | None:
    """Voxel size (mm) from ImageJ metadata and the resolution tags, or None."""
    ij = tif.imagej_metadata or {}
    page = tif.pages[0]
    unit = str(ij.get("unit", "")).strip().lower()
    scale = _UNIT_TO_MM.get(unit)
    if scale is None:
        return None  # pixel units or unknown: the resolution tags say nothing in mm
    xr, yr = page.tags.get("XResolution"), page.tags.get("YResolution")
    if xr is None or yr is None or "spacing" not in ij:
        return None
    try:
        px = xr.value[1] / xr.value[0]
        py = yr.value[1] / yr.value[0]
        pz = float(ij["spacing"])
    except (ZeroDivisionError, TypeError, ValueError, IndexError):
        return None
    sp = (pz * scale, py * scale, px * scale)
    return sp if all(np.isfinite(sp)) and min(sp) > 0 else None


def _natural_key(p: Path):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", p.name)]


def _read_tiff(path: Path):
    import tifffile

    try:
        with tifffile.TiffFile(path) as tif:
            vol = tif.asarray()
            sp = _tiff_spacing(tif)
    except Exception as exc:  # tifffile raises several types on truncated/corrupt files
        raise InputError(f"{path}: not a readable TIFF ({exc}); check the file is complete") from None
    return vol, sp


def _read_folder(path: Path):
    import tifffile

    files = sorted((p for p in path.iterdir() if p.suffix.lower() in _TIFF), key=_natural_key)
    if not files:
        raise InputError(f"{path}: folder holds no .tif/.tiff slices")
    slices = []
    for p in files:
        try:
            a = tifffile.imread(p)
        except Exception as exc:  # tifffile raises several types on corrupt files
            raise InputError(f"{p}: not a readable TIFF slice ({exc})") from None
        if a.ndim != 2:
            raise InputError(f"{p}: a slice folder needs 2D images, this one has shape {a.shape}")
        if slices and a.shape != slices[0].shape:
            raise InputError(f"{p}: slice shape {a.shape} differs from the first slice {slices[0].shape}")
        slices.append(a)
    try:
        with tifffile.TiffFile(files[0]) as tif:
            sp = _tiff_spacing(tif)
    except Exception:
        sp = None
    return np.stack(slices, axis=0), sp


def _read_raw(path: Path):
    header = None
    for cand in (path.with_name(path.name + ".json"), path.with_suffix(".json")):
        if cand.is_file():
            header = cand
            break
    if header is None:
        raise InputError(f"{path}: a raw scan needs a JSON header {path.name}.json with "
                         '{"shape": [Z, Y, X], "dtype": "uint16", "voxel_size_mm": [z, y, x], '
                         '"byte_order": "little"}')
    try:
        meta = json.loads(header.read_text())
        shape = tuple(int(s) for s in meta["shape"])
        dtype = np.dtype(meta.get("dtype", "uint16"))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{header}: bad raw header ({exc}); needs shape [Z, Y, X] and dtype") from None
    order = str(meta.get("byte_order", "little")).lower()
    if order not in ("little", "big"):
        raise InputError(f"{header}: byte_order = {order!r}: must be 'little' or 'big'")
    dtype = dtype.newbyteorder("<" if order == "little" else ">")
    expected = int(np.prod(shape)) * dtype.itemsize
    size = path.stat().st_size
    offset = int(meta.get("offset_bytes", 0))
    if size - offset != expected:
        raise InputError(f"{path}: {size - offset} bytes of data but shape {list(shape)} of {dtype.name} "
                         f"needs {expected}; fix the header or the file")
    vol = np.fromfile(path, dtype=dtype, offset=offset).reshape(shape)
    vol = vol.astype(dtype.newbyteorder("="), copy=False)
    sp = check_spacing(meta["voxel_size_mm"], name=f"{header}: voxel_size_mm") \
        if meta.get("voxel_size_mm") is not None else None
    return vol, sp


def _read_npy(path: Path):
    try:
        vol = np.load(path, mmap_mode="r", allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InputError(f"{path}: not a readable .npy file ({exc})") from None
    return np.asarray(vol), None


def read_scan(path: str | Path, *, voxel_size_mm: Sequence[float] | None = None
              ) -> tuple[np.ndarray, tuple[float, float, float]]:
    """Read a 3D CT scan and its voxel size.

    Parameters
    ----------
    path : str or Path
        Multi-page TIFF (z-major), folder of 2D TIFF slices, ``.npy`` file or
        raw binary with a JSON header (see the module docstring).
    voxel_size_mm : sequence of 3 floats, optional
        Voxel size Z Y X in mm; overrides the metadata. Needed when the scan
        carries none.

    Returns
    -------
    volume : ndarray, shape (Z, Y, X)
        Grey levels (integer or float; booleans are turned into uint8).
    spacing_mm : tuple of 3 floats
        Voxel size Z, Y, X in mm.

    Raises
    ------
    InputError
        Missing or unreadable file, not 3D, not numeric, or no voxel size.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "s.npy"); np.save(p, np.zeros((4, 5, 6), np.uint16))
    >>> vol, sp = read_scan(p, voxel_size_mm=(0.6, 0.45, 0.45)); vol.shape, sp
    ((4, 5, 6), (0.6, 0.45, 0.45))
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such scan file or folder")
    if path.is_dir():
        vol, meta_sp = _read_folder(path)
    else:
        ext = path.suffix.lower()
        if ext in _TIFF:
            vol, meta_sp = _read_tiff(path)
        elif ext == ".npy":
            vol, meta_sp = _read_npy(path)
        elif ext in _RAW:
            vol, meta_sp = _read_raw(path)
        else:
            raise InputError(f"{path}: unknown scan format {ext!r}; use a multi-page TIFF, a folder of "
                             "TIFF slices, a .npy file or a .raw file with a JSON header")
    vol = np.asarray(vol)
    if vol.ndim == 4 and vol.shape[-1] in (1,):
        vol = vol[..., 0]
    if vol.ndim != 3:
        raise InputError(f"{path}: a CT scan must be a 3D volume (Z, Y, X); this one has shape {vol.shape}"
                         + (" (a single 2D image: pass a multi-page TIFF or a folder of slices)"
                            if vol.ndim == 2 else ""))
    if vol.dtype == bool:
        vol = vol.astype(np.uint8)
    if not (np.issubdtype(vol.dtype, np.integer) or np.issubdtype(vol.dtype, np.floating)):
        raise InputError(f"{path}: grey levels of dtype {vol.dtype} are not numbers")
    if voxel_size_mm is not None:
        spacing = check_spacing(voxel_size_mm)
    else:
        spacing = meta_sp if meta_sp is not None else (_sidecar_spacing(path) if not path.is_dir()
                                                       else _sidecar_spacing(path))
        if spacing is None:
            raise InputError(f"{path}: the scan carries no voxel size; pass --voxel-size Z Y X (mm), "
                             "e.g. --voxel-size 0.6 0.45 0.45, or set ct.voxel_size_mm in the config")
    return vol, spacing


def write_scan(path: str | Path, volume: np.ndarray, spacing_mm: Sequence[float]) -> Path:
    """Write a 3D volume as an ImageJ multi-page TIFF (zlib) carrying the voxel size in mm.

    ImageJ stores ``spacing`` (z) and X/Y resolution in pixels per mm; :func:`read_scan`
    reads them back. Types ImageJ cannot hold (uint32, int64...) are written as a
    plain TIFF with a ``<name>.json`` sidecar holding ``voxel_size_mm``.
    """
    import tifffile

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sz, sy, sx = check_spacing(spacing_mm)
    volume = np.asarray(volume)
    if volume.dtype not in (np.uint8, np.uint16, np.float32):
        tifffile.imwrite(path, volume, compression="zlib")
        path.with_name(path.name + ".json").write_text(json.dumps({"voxel_size_mm": [sz, sy, sx]}))
        return path
    tifffile.imwrite(path, volume, imagej=True, resolution=(1.0 / sx, 1.0 / sy),
                     metadata={"spacing": sz, "unit": "mm", "axes": "ZYX"}, compression="zlib")
    return path


def write_labels(path: str | Path, labels: np.ndarray, spacing_mm: Sequence[float]) -> Path:
    """Write a label image (smallest unsigned type holding its largest label) with its voxel size."""
    top = int(labels.max()) if labels.size else 0
    dtype = np.uint8 if top < 256 else np.uint16 if top < 65536 else np.uint32
    return write_scan(path, labels.astype(dtype, copy=False), spacing_mm)


def read_labels(path: str | Path) -> tuple[np.ndarray, tuple[float, float, float]]:
    """Read a ``labels.tif`` written by :func:`write_labels` (labels, spacing in mm)."""
    vol, sp = read_scan(path)
    return vol, sp
