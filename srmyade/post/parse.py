"""Read a YADE run directory (and a user's lab CSV) into plain data.

A run directory holds ``spec.json`` (what was asked), ``timeseries.csv`` (the records),
``cracks.csv`` (every bond break), ``summary.json`` (written at the end; absent if the run was
killed), ``yade.log`` and, for the localisation band, ``rotations/rot_<δ:07.2f>mm.csv`` snapshots.
Runs that stopped early are read as they are and marked (``RunData.complete`` is False with the
reason in ``RunData.notes``); only a missing or empty ``timeseries.csv`` is an error.

Units: mm, kPa, radians, seconds, as in the column names. Vertical displacement: contraction
negative, dilation positive.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from srmyade.errors import InputError

__all__ = ["RunData", "read_run", "read_lab_csv", "read_rotation_snapshot", "TIMESERIES_COLUMNS",
           "CRACK_COLUMNS", "ROTATION_COLUMNS", "LAB_COLUMNS"]

TIMESERIES_COLUMNS = ("time_s", "shear_disp_mm", "vertical_disp_mm", "shear_stress_kpa",
                      "normal_stress_kpa", "cracks_tensile", "cracks_shear")
CRACK_COLUMNS = ("time_s", "x_mm", "y_mm", "z_mm", "type")
ROTATION_COLUMNS = ("x_mm", "y_mm", "z_mm", "radius_mm", "owner", "rot_y_rad")
LAB_COLUMNS = ("normal_stress_kpa", "shear_disp_mm", "shear_stress_kpa")

_ROT_NAME = re.compile(r"^rot_(-?\d+(?:\.\d+)?)mm\.csv$")
_DIR_NAME = re.compile(r"^(?P<variant>[A-Za-z]+)_(?P<stress>\d+(?:\.\d+)?)kpa$", re.IGNORECASE)
# spec.json keys (searched at any depth) giving the target shear displacement, and their factor
# to mm (``numerics.shear_displacement`` in metres is what ``srmyade run dst`` writes)
# a run that reached this fraction of its target displacement is complete
_COMPLETE_FRACTION = 0.98


@dataclass
class RunData:
    """Everything read from one run directory.

    Attributes
    ----------
    run_dir : Path
    name : str
        Directory name (``<variant>_<stress>kpa`` by the pipeline convention).
    variant : str
    normal_stress_kpa : float
        The applied (target) normal stress.
    status : str
        ``summary.json`` status (``ok``, ``diverged``, ``stopped``) or ``incomplete`` when there is
        no summary (killed or still running).
    complete : bool
        True when the status is ``ok`` and the run reached its target displacement (when known).
    notes : list of str
        Why a run is marked incomplete, and anything odd found while reading.
    timeseries : pandas.DataFrame
        The records, sorted by time, rows with missing values dropped.
    cracks : pandas.DataFrame
        Bond breaks (possibly empty) with ``shear_disp_mm`` (filled from the time series when the
        file lacks it).
    summary, spec : dict
        The JSON files (empty dict when absent).
    rotation_files : dict
        Shear displacement in mm -> path of its rotation snapshot.
    target_shear_disp_mm : float or None
    shear_plane_z_mm : float or None
        Height of the ring split in the frame of the snapshot ``z_mm`` (None if unknown).
    """

    run_dir: Path
    name: str
    variant: str
    normal_stress_kpa: float
    status: str
    complete: bool
    timeseries: pd.DataFrame
    cracks: pd.DataFrame
    summary: dict = field(default_factory=dict)
    spec: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    rotation_files: dict[float, Path] = field(default_factory=dict)
    target_shear_disp_mm: float | None = None
    shear_plane_z_mm: float | None = None
    log_tail: str = ""

    @property
    def label(self) -> str:
        """Short label for legends: ``fractured 300 kPa``."""
        return f"{self.variant} {self.normal_stress_kpa:g} kPa"

    @property
    def provenance(self) -> dict:
        """Config hash, versions and creation time recorded by the run (what is there)."""
        prov = {}
        for src in (self.spec.get("provenance", {}), self.summary.get("provenance", {}),
                    self.spec, self.summary):
            if not isinstance(src, dict):
                continue
            for key in ("config_hash", "created_utc", "versions", "seed", "yade_version"):
                if key in src and key not in prov:
                    prov[key] = src[key]
        if "seed" not in prov:
            # the sample's own seed (sample.json, copied at export: `build --seed` may override
            # the config's), else the seed of the config the run was exported with
            stats = self.spec.get("sample_stats")
            cfg = self.spec.get("provenance", {}).get("config")
            if isinstance(stats, dict) and stats.get("sample_seed") is not None:
                prov["seed"] = stats["sample_seed"]
            elif isinstance(cfg, dict) and cfg.get("seed") is not None:
                prov["seed"] = cfg["seed"]
        return prov


def _read_json(path: Path, notes: list[str]) -> dict:
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        notes.append(f"{path.name} is not valid JSON ({exc}); ignored")
        return {}
    if not isinstance(data, dict):
        notes.append(f"{path.name} is not a JSON object; ignored")
        return {}
    return data


def _spec_value(spec: dict, *path: str) -> Any:
    """``spec[path[0]][path[1]]...`` at the contract's place (``srm_contract.DST_SPEC``), or
    None when a hand-made or older spec lacks it."""
    cur: Any = spec
    for key in path:
        if not isinstance(cur, dict) or key not in cur:
            return None
        cur = cur[key]
    return cur


def _read_csv(path: Path, required: tuple[str, ...], what: str) -> pd.DataFrame:
    try:
        df = pd.read_csv(path, on_bad_lines="skip", skipinitialspace=True)
    except pd.errors.EmptyDataError:
        return pd.DataFrame(columns=list(required))
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise InputError(f"{path}: {what} lacks column(s) {', '.join(missing)}; expected at least "
                         f"{', '.join(required)}")
    return df


def _read_timeseries(path: Path, notes: list[str]) -> pd.DataFrame:
    if not path.is_file():
        raise InputError(f"{path.parent}: no timeseries.csv; is this a run directory that has run? "
                         "Run it with `srmyade run dst` first")
    df = _read_csv(path, TIMESERIES_COLUMNS, "timeseries.csv")
    for c in TIMESERIES_COLUMNS:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    n0 = len(df)
    df = df.dropna(subset=list(TIMESERIES_COLUMNS))
    df = df[np.isfinite(df[list(TIMESERIES_COLUMNS)].to_numpy(float)).all(axis=1)]
    if len(df) < n0:
        notes.append(f"timeseries.csv: dropped {n0 - len(df)} incomplete or non-finite row(s)")
    if len(df) < 2:
        raise InputError(f"{path}: fewer than 2 complete records; the run stopped before shearing "
                         "started. Re-run it (`srmyade run dst --resume` if it has a checkpoint)")
    return df.sort_values("time_s", kind="stable").reset_index(drop=True)


def _read_cracks(path: Path, ts: pd.DataFrame, notes: list[str]) -> pd.DataFrame:
    cols = list(CRACK_COLUMNS) + ["shear_disp_mm"]
    if not path.is_file():
        notes.append("no cracks.csv (crack positions unavailable)")
        return pd.DataFrame(columns=cols)
    df = _read_csv(path, CRACK_COLUMNS, "cracks.csv")
    for c in ("time_s", "x_mm", "y_mm", "z_mm"):
        df[c] = pd.to_numeric(df[c], errors="coerce")
    df["type"] = df["type"].astype(str).str.strip().str.lower()
    bad = ~df["type"].isin(("tensile", "shear"))
    if bad.any():
        notes.append(f"cracks.csv: {int(bad.sum())} row(s) with a type other than tensile|shear dropped")
        df = df[~bad]
    df = df.dropna(subset=["time_s", "x_mm", "y_mm", "z_mm"])
    if "shear_disp_mm" in df.columns:
        df["shear_disp_mm"] = pd.to_numeric(df["shear_disp_mm"], errors="coerce")
    else:
        df["shear_disp_mm"] = np.nan
    fill = df["shear_disp_mm"].isna()
    if fill.any():
        df.loc[fill, "shear_disp_mm"] = np.interp(df.loc[fill, "time_s"], ts["time_s"],
                                                  ts["shear_disp_mm"])
    return df.reset_index(drop=True)


def _rotation_files(run_dir: Path) -> dict[float, Path]:
    rot_dir = run_dir / "rotations"
    out: dict[float, Path] = {}
    if rot_dir.is_dir():
        for p in sorted(rot_dir.iterdir()):
            m = _ROT_NAME.match(p.name)
            if m:
                out[float(m.group(1))] = p
    return dict(sorted(out.items()))


def _shear_plane_z_mm(run_dir: Path, spec: dict) -> float | None:
    """Ring-split height in the world frame (mm): the rotation index, then sample.npz."""
    index = run_dir / "rotations" / "rotations.json"
    if index.is_file():
        try:
            z = json.loads(index.read_text()).get("shear_plane_z_mm")
            if z is not None:
                return float(z)
        except (json.JSONDecodeError, TypeError, ValueError, AttributeError):
            pass
    npz = run_dir / "sample.npz"
    if npz.exists():
        try:
            with np.load(npz) as d:
                if "box_floor_z" in d and "box_split_z" in d:
                    return 1000.0 * (float(d["box_floor_z"]) + float(d["box_split_z"]))
        except (OSError, ValueError):
            pass
    return None


def _identity(run_dir: Path, spec: dict, summary: dict, ts: pd.DataFrame,
              notes: list[str]) -> tuple[str, float]:
    m = _DIR_NAME.match(run_dir.name)
    variant = summary.get("variant") or _spec_value(spec, "variant") or (m and m.group("variant"))
    sigma = summary.get("normal_stress_kpa")
    if sigma is None:
        sigma = _spec_value(spec, "normal_stress_kpa")
    if sigma is None and m:
        sigma = float(m.group("stress"))
    if sigma is None:
        sigma = float(np.median(ts["normal_stress_kpa"]))
        notes.append("normal stress not in summary/spec; median of the records used")
    if not variant:
        variant = "unknown"
        notes.append("variant not in summary/spec/directory name; called 'unknown'")
    return str(variant), float(sigma)


def read_run(run_dir: str | Path) -> RunData:
    """Read one run directory.

    Parameters
    ----------
    run_dir : str or Path
        A directory written by ``srmyade run dst`` (and run by YADE).

    Returns
    -------
    RunData
        ``complete`` is False (with the reason in ``notes``) when there is no ``summary.json``,
        its status is not ``ok``, or the last record is short of the target shear displacement.

    Raises
    ------
    InputError
        When the directory or its ``timeseries.csv`` is missing, lacks a contract column, or has
        fewer than two complete records.

    Notes
    -----
    ``cracks.csv``, ``summary.json``, ``yade.log`` and rotation snapshots are optional. The
    variant and normal stress come from ``summary.json``, else ``spec.json``, else the directory
    name ``<variant>_<stress>kpa``.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(f"run directory {run_dir} does not exist; pass directories written by "
                         "`srmyade run dst`")
    notes: list[str] = []
    spec = _read_json(run_dir / "spec.json", notes)
    summary = _read_json(run_dir / "summary.json", notes)
    ts = _read_timeseries(run_dir / "timeseries.csv", notes)
    cracks = _read_cracks(run_dir / "cracks.csv", ts, notes)
    variant, sigma = _identity(run_dir, spec, summary, ts, notes)

    status = str(summary.get("status", "incomplete")) if summary else "incomplete"
    complete = status == "ok"
    if not summary:
        notes.append("no summary.json: the run was killed or is still running; using the records so far")
    elif status != "ok":
        notes.append(f"run status is '{status}'; using the records so far")
    target = None
    v = _spec_value(spec, "numerics", "shear_displacement")
    if v is not None:
        target = 1000.0 * float(v)
    reached = float(ts["shear_disp_mm"].max())
    if target is not None and reached < _COMPLETE_FRACTION * target:
        complete = False
        notes.append(f"reached {reached:.2f} of {target:.2f} mm shear displacement")
    log_tail = ""
    log = run_dir / "yade.log"
    if log.is_file():
        log_tail = "\n".join(log.read_text(errors="replace").splitlines()[-15:])
    return RunData(run_dir=run_dir, name=run_dir.name, variant=variant, normal_stress_kpa=sigma,
                   status=status, complete=complete, timeseries=ts, cracks=cracks, summary=summary,
                   spec=spec, notes=notes, rotation_files=_rotation_files(run_dir),
                   target_shear_disp_mm=target, shear_plane_z_mm=_shear_plane_z_mm(run_dir, spec),
                   log_tail=log_tail)


def read_rotation_snapshot(path: str | Path) -> pd.DataFrame:
    """Read one ``rotations/rot_<δ>mm.csv`` snapshot (columns ``ROTATION_COLUMNS``).

    Raises
    ------
    InputError
        If a column is missing or no row is complete.
    """
    path = Path(path)
    df = _read_csv(path, ROTATION_COLUMNS, "rotation snapshot")
    for c in ROTATION_COLUMNS:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    df = df.dropna(subset=list(ROTATION_COLUMNS)).reset_index(drop=True)
    if df.empty:
        raise InputError(f"{path}: no complete rows; expected columns {', '.join(ROTATION_COLUMNS)}")
    return df


def read_lab_csv(path: str | Path) -> pd.DataFrame:
    """Read measured lab direct-shear curves.

    Parameters
    ----------
    path : str or Path
        CSV with columns ``normal_stress_kpa, shear_disp_mm, shear_stress_kpa`` (one row per
        record, all curves in one file, told apart by the normal stress) and optionally
        ``vertical_disp_mm`` (contraction negative).

    Returns
    -------
    pandas.DataFrame
        Sorted by normal stress then shear displacement.

    Raises
    ------
    InputError
        If the file is missing, lacks a column, or has no numeric rows.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"lab CSV {path} not found; give a CSV with columns {', '.join(LAB_COLUMNS)}")
    df = _read_csv(path, LAB_COLUMNS, "lab CSV")
    cols = [c for c in (*LAB_COLUMNS, "vertical_disp_mm") if c in df.columns]
    for c in cols:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    df = df.dropna(subset=list(LAB_COLUMNS))
    if df.empty:
        raise InputError(f"lab CSV {path}: no numeric rows in {', '.join(LAB_COLUMNS)}")
    return df[cols].sort_values(["normal_stress_kpa", "shear_disp_mm"]).reset_index(drop=True)
