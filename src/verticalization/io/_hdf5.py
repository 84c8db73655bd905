"""HDF5 helpers shared by the trajectory writer and reader (private)."""

from __future__ import annotations

import numbers
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..errors import ConfigError, TrajectoryError

PKG = "verticalization"  # the package's own group beside /VTKHDF
INT64 = (-(2**63), 2**63 - 1)


def ascii_attr(obj: h5py.HLObject, name: str, text: str) -> None:
    # VTK reads Type and similar attributes as fixed-length ASCII strings.
    data = text.encode("ascii")
    obj.attrs.create(name, np.bytes_(data), dtype=h5py.string_dtype("ascii", len(data)))


def str_attr(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.bytes_):
        return bytes(value).decode("utf-8")
    return str(value)


def extendable(group: h5py.Group, name: str, shape: tuple[int, ...], dtype: np.dtype,
                chunk: int) -> h5py.Dataset:
    return group.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape),
                                dtype=dtype, chunks=(chunk, *shape))


def append(ds: h5py.Dataset, data: np.ndarray) -> None:
    k = data.shape[0]
    if k == 0:
        return
    n0 = ds.shape[0]
    ds.resize((n0 + k, *ds.shape[1:]))
    ds[n0:] = data


def truncate(ds: h5py.Dataset, n: int) -> None:
    if ds.shape[0] != n:
        ds.resize((n, *ds.shape[1:]))


def json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serializable")


def h5open(path: Path, mode: str) -> h5py.File:
    """Open without HDF5's file lock, so that a running simulation's file can be read.

    Within one process HDF5 refuses to open a file twice with different locking
    settings; if the file is already open with the lock, open it that way too.
    """
    try:
        return h5py.File(path, mode, locking=False)
    except OSError as exc:
        if "locking flag" not in str(exc):
            raise
    return h5py.File(path, mode)


def no_metadata_eviction(f: h5py.File) -> None:
    """Keep dirty HDF5 metadata in memory until the next flush.

    Without this the metadata cache may write parts of the file's structure at
    any moment, and a kill between two flushes could leave it inconsistent.
    """
    config = f.id.get_mdc_config()
    config.evictions_enabled = False
    config.incr_mode = 0  # H5C_incr__off
    config.flash_incr_mode = 0  # H5C_flash_incr__off
    config.decr_mode = 0  # H5C_decr__off
    f.id.set_mdc_config(config)



def encode_attr(name: str, value: Any) -> tuple[Any, str]:
    if isinstance(value, (bool, np.bool_)):
        return np.bool_(value), "bool"
    if isinstance(value, numbers.Integral):
        value = int(value)
        if INT64[0] <= value <= INT64[1]:
            return np.int64(value), "int"
        return str(value), "bigint"
    if isinstance(value, numbers.Real):
        return np.float64(value), "float"
    if isinstance(value, str):
        return value, "str"
    if isinstance(value, (bytes, bytearray, memoryview)):
        data = bytes(value)
        return (np.frombuffer(data, np.uint8) if data else h5py.Empty("u1")), "bytes"
    raise ConfigError(f"checkpoint attribute {name!r} must be int, float, str or bytes, "
                      f"got {type(value).__name__}")


def decode_attr(value: Any, kind: str) -> Any:
    if kind == "bool":
        return bool(value)
    if kind == "int":
        return int(value)
    if kind == "bigint":
        return int(str_attr(value))
    if kind == "float":
        return float(value)
    if kind == "str":
        return str_attr(value)
    if kind == "bytes":
        return b"" if isinstance(value, h5py.Empty) else np.asarray(value, np.uint8).tobytes()
    raise TrajectoryError(f"checkpoint attribute of unknown kind {kind!r}")


def seed_attr(seed: int) -> Any:
    return np.int64(seed) if INT64[0] <= seed <= INT64[1] else str(seed)
