"""OpenSim data files: ``.mot`` / ``.sto`` (read and write) and ``.trc`` (read).

Read (:func:`read_storage`):

* version 1 (``Storage``): a name line, ``key=value`` lines (``version``, ``nRows``,
  ``nColumns``, ``inDegrees``), free description lines, ``endheader``, the column labels
  (first ``time``), rows of numbers (tabs or spaces);
* versions 2 and 3 (``STOFileAdapter``, ``TimeSeriesTable``): ``key=value`` metadata lines
  (``inDegrees``, ``DataType``, ``version``, ``OpenSimVersion``), ``endheader``, labels, rows;
* old SIMM motion headers (``datacolumns``, ``datarows``, ``range``) likewise.

``inDegrees=yes`` is returned as :attr:`Storage.in_degrees`; :func:`to_radians` converts the
rotational columns of a model (OpenSim converts only coordinates whose motion type is
rotational). Column labels may be coordinate names, ``<joint>/<coordinate>/value`` or state
paths ``/jointset/<joint>/<coordinate>/value`` (:func:`coordinate_column`).

Write (:func:`write_sto`): OpenSim's version-1 Storage layout (what StaticOptimization
writes), readable by ``opensim.Storage`` and ``opensim.TimeSeriesTable``; atomically.

``.trc`` (:func:`read_trc`): marker trajectories (``PathFileType 4``), returned as
``(time, {marker: (n, 3) array}, metadata)``; ``Units`` are converted to metres.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import TrialError
from ..io import write_atomic


@dataclass
class Storage:
    """Columns of a .mot / .sto file. ``data`` is (n_rows, n_columns) without time."""

    path: str
    name: str
    time: np.ndarray
    labels: list[str]
    data: np.ndarray
    in_degrees: bool
    header: dict[str, str] = field(default_factory=dict)
    description: list[str] = field(default_factory=list)
    version: int = 1

    def column(self, label: str) -> np.ndarray:
        if label not in self.labels:
            more = " ..." if len(self.labels) > 20 else ""
            raise TrialError(f"{self.path}: no column {label!r} (columns: "
                             f"{', '.join(self.labels[:20])}{more})")
        return self.data[:, self.labels.index(label)]

    @property
    def n_rows(self) -> int:
        return len(self.time)


def _err(path: object, msg: str) -> TrialError:
    return TrialError(f"{path}: {msg}")


_KV = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_ ]*?)\s*=\s*(.*?)\s*$")


def read_storage(path: str | os.PathLike[str]) -> Storage:
    """Read a .mot / .sto file (see the module doc); errors name the file and the line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise _err(path, f"cannot read file: {exc.strerror}") from exc
    lines = text.splitlines()
    try:
        end = next(i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader")
    except StopIteration:
        raise _err(path, "no 'endheader' line: not an OpenSim .mot/.sto file") from None
    header: dict[str, str] = {}
    description: list[str] = []
    name = ""
    for i, ln in enumerate(lines[:end]):
        s = ln.strip()
        if not s:
            continue
        m = _KV.match(s)
        if m:
            header[m.group(1).strip()] = m.group(2)
            continue
        parts = s.split()
        if len(parts) == 2 and parts[0].lower() in ("datacolumns", "datarows"):
            header[parts[0].lower()] = parts[1]
            continue
        if len(parts) == 3 and parts[0].lower() == "range":
            header["range"] = f"{parts[1]} {parts[2]}"
            continue
        if i == 0 and not name:
            name = s
        else:
            description.append(s)
    try:
        version = int(float(header.get("version", "1")))
    except ValueError:
        version = 1
    deg = header.get("inDegrees", "no").strip().lower()
    if deg not in ("yes", "no", "true", "false"):
        raise _err(path, f"inDegrees={header.get('inDegrees')!r}; expected yes or no")
    rows = [(k + 1, ln) for k, ln in enumerate(lines) if k > end and ln.strip()]
    if not rows:
        raise _err(path, "no column labels after endheader")
    lab_line = rows[0][1]
    labels = lab_line.split("\t") if "\t" in lab_line else lab_line.split()
    labels = [s.strip() for s in labels]
    while labels and labels[-1] == "":
        labels.pop()
    if not labels or labels[0].lower() != "time":
        raise _err(path, f"line {rows[0][0]}: the first column label must be 'time', got "
                   f"{labels[0] if labels else '(none)'!r}")
    dup = sorted({s for s in labels if labels.count(s) > 1})
    if dup:
        raise _err(path, f"duplicate column labels: {', '.join(dup[:5])}")
    values = []
    for lineno, ln in rows[1:]:
        cells = ln.split()
        if len(cells) != len(labels):
            raise _err(path, f"line {lineno}: {len(cells)} values for {len(labels)} columns")
        try:
            values.append([float(c) for c in cells])
        except ValueError:
            bad = next(c for c in cells if not _is_float(c))
            raise _err(path, f"line {lineno}: {bad!r} is not a number") from None
    if not values:
        raise _err(path, "no data rows")
    arr = np.array(values, float)
    if not np.all(np.isfinite(arr)):
        r, c = np.argwhere(~np.isfinite(arr))[0]
        raise _err(path, f"non-finite value in column {labels[c]!r}, row {r + 1}")
    t = arr[:, 0]
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise _err(path, f"time is not increasing at row {k + 1} (t = {t[k]!r} after "
                   f"{t[k - 1]!r})")
    n_rows = header.get("nRows", header.get("datarows"))
    if n_rows is not None:
        try:
            if int(float(n_rows)) != len(t):
                raise _err(path, f"header says nRows={n_rows} but the file has {len(t)} rows")
        except ValueError:
            pass
    return Storage(str(path), name, t, labels[1:], arr[:, 1:], deg in ("yes", "true"), header,
                   description, version)


def _is_float(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def coordinate_column(labels: list[str], coordinate: str, joint: str | None = None
                      ) -> int | None:
    """Index of the column holding ``coordinate`` (name, joint/coord/value or state path)."""
    cands = [coordinate]
    if joint:
        cands += [f"{joint}/{coordinate}/value", f"/jointset/{joint}/{coordinate}/value",
                  f"{joint}/{coordinate}"]
    for c in cands:
        if c in labels:
            return labels.index(c)
    for i, lab in enumerate(labels):
        parts = [p for p in lab.split("/") if p]
        if len(parts) >= 2 and parts[-1] == "value" and parts[-2] == coordinate:
            return i
    return None


def write_sto(path: str | os.PathLike[str], time: np.ndarray, labels: list[str],
              data: np.ndarray, name: str = "Storage", description: str = "",
              in_degrees: bool = False, precision: int = 8) -> Path:
    """Write an OpenSim version-1 storage file (atomically)."""
    path = Path(path)
    time = np.asarray(time, float)
    data = np.asarray(data, float).reshape(len(time), -1)
    if data.shape[1] != len(labels):
        raise ValueError(f"{len(labels)} labels for {data.shape[1]} data columns")
    bad = [s for s in labels if not s or any(ch in s for ch in "\t\n")]
    if bad:
        raise ValueError(f"column labels must be non-empty without tabs/newlines: {bad[:3]}")
    out = [name, "version=1", f"nRows={len(time)}", f"nColumns={len(labels) + 1}",
           f"inDegrees={'yes' if in_degrees else 'no'}"]
    if description:
        out += [ln for ln in description.splitlines()]
    out += ["endheader", "\t".join(["time"] + list(labels))]
    fmt = f"{{:{precision + 8}.{precision}f}}"
    for k in range(len(time)):
        vals = [time[k]] + list(data[k])
        out.append("\t".join(fmt.format(v) if math.isfinite(v) else "NaN" for v in vals))
    return write_atomic(path, "\n".join(out) + "\n")


def to_radians(st: Storage, rotational: set[str], columns: dict[str, int]) -> np.ndarray:
    """Data with rotational coordinate columns converted to radians if the file is in
    degrees (``columns``: coordinate -> column index)."""
    data = st.data.copy()
    if st.in_degrees:
        for name, col in columns.items():
            if name in rotational:
                data[:, col] = np.deg2rad(data[:, col])
    return data


_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "dm": 1e-1, "in": 0.0254}


def read_trc(path: str | os.PathLike[str]) -> tuple[np.ndarray, dict[str, np.ndarray],
                                                    dict[str, Any]]:
    """Read a .trc marker file: (time, marker -> (n, 3) positions [m], metadata)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise _err(path, f"cannot read file: {exc.strerror}") from exc
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise _err(path, "not a .trc file (first line must start with PathFileType)")
    keys = lines[1].split("\t")
    vals = lines[2].split("\t")
    meta = {k.strip(): v.strip() for k, v in zip(keys, vals, strict=False) if k.strip()}
    units = meta.get("Units", "m").strip().lower()
    if units not in _UNITS:
        raise _err(path, f"Units={meta.get('Units')!r}; expected one of {sorted(_UNITS)}")
    scale = _UNITS[units]
    names_row = lines[3].split("\t")
    if len(names_row) < 2 or names_row[0].strip() != "Frame#" or names_row[1].strip() != "Time":
        raise _err(path, "line 4 must start with 'Frame#<tab>Time'")
    markers = [s.strip() for s in names_row[2:] if s.strip()]
    try:
        n_markers = int(meta.get("NumMarkers", len(markers)))
    except ValueError:
        n_markers = len(markers)
    if n_markers != len(markers):
        raise _err(path, f"NumMarkers={n_markers} but line 4 names {len(markers)} markers")
    rows = []
    for k, ln in enumerate(lines[5:], start=6):
        if not ln.strip():
            continue
        cells = ln.split("\t")
        cells = cells[: 2 + 3 * len(markers)]
        if len(cells) < 2:
            raise _err(path, f"line {k}: expected Frame# and Time")
        row = []
        for c in cells[1:]:
            c = c.strip()
            row.append(float(c) if c else math.nan)  # empty cell: missing marker
        row += [math.nan] * (1 + 3 * len(markers) - len(row))
        rows.append(row)
    if not rows:
        raise _err(path, "no data rows")
    arr = np.array(rows, float)
    t = arr[:, 0]
    out = {m: arr[:, 1 + 3 * i: 4 + 3 * i] * scale for i, m in enumerate(markers)}
    return t, out, meta
