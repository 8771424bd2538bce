"""dangerfield: the danger field, the sensor-based trajectory generator, its
simulator and campaigns, from numpy (docs/python.md).

Units: m, rad, s, N. Arrays are float64 in C order; the compiled module
converts other number arrays and lists, and raises ValueError naming the
argument and the expected shape otherwise. Bad input in parameters and files
raises dangerfield.Error (a ValueError) or dangerfield.ConfigError with
.file, .line and .key.
"""
import json as _json
import os as _os
import typing as _typing

import numpy as _np

from . import _config
from ._dangerfield import *  # noqa: F401,F403
from ._dangerfield import _evaluate_loop, _set_data_dir  # noqa: F401

__version__: str = _config.VERSION

# The interpreter is not one of the project's programs: say where the data is.
if not _os.environ.get("DANGERFIELD_DATA_DIR"):
    _set_data_dir(_config.DATA_DIR)


def load_episodes(path: "str | _os.PathLike[str]") -> _typing.Dict[str, _typing.Any]:
    """A campaign's results (DIR or DIR/episodes.jsonl, docs/campaigns.md) as a
    dict of arrays, one entry per run: numbers as float64 (null: NaN), flags
    as bool, names as str; `bad` as a list of lists, `x` (the episode's drawn
    parameters) as an (N, D) array. Raises ValueError naming the file and
    line of a line that is not a run's."""
    path = _os.fspath(path)
    if _os.path.isdir(path):
        path = _os.path.join(path, "episodes.jsonl")
    if not _os.path.isfile(path):
        e = Error(f"{path}: no campaign results here (expected DIR or DIR/episodes.jsonl)")
        e.file, e.line, e.key, e.expected, e.context = path, 0, "", "DIR or DIR/episodes.jsonl", ""
        raise e
    rows: _typing.List[_typing.Dict[str, _typing.Any]] = []
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                row = _json.loads(line)
            except ValueError as e:
                raise ValueError(f"{path}:{number}: not a JSON line: {e}") from None
            if not isinstance(row, dict) or "episode" not in row or "controller" not in row:
                raise ValueError(f"{path}:{number}: expected a run's line with episode and controller")
            rows.append(row)
    keys: _typing.List[str] = []
    for row in rows:
        for k in row:
            if k not in keys:
                keys.append(k)
    out: _typing.Dict[str, _typing.Any] = {}
    for k in keys:
        values = [row.get(k) for row in rows]
        present = [v for v in values if v is not None]
        if k == "x":
            out[k] = _np.array(values, dtype=float)
        elif present and all(isinstance(v, bool) for v in present):
            out[k] = _np.array([bool(v) for v in values])
        elif present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
            out[k] = _np.array([_np.nan if v is None else v for v in values], dtype=float)
        elif present and all(isinstance(v, str) for v in present):
            out[k] = _np.array(["" if v is None else v for v in values])
        else:
            out[k] = values
    return out
