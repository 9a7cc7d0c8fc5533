"""Input checking shared by the public API: shapes, dtypes and finiteness are
checked here, before any work, so errors name the argument at fault."""

from __future__ import annotations

from typing import Any, Tuple

import numpy as np

from ._rps3 import ArgumentError


def as_float_array(x: Any, name: str) -> np.ndarray:
    """``x`` as a contiguous float64 array; TypeError for non-numeric input."""
    if isinstance(x, (str, bytes)):
        raise TypeError(f"{name} must be a numeric array, got {type(x).__name__}")
    try:
        arr = np.asarray(x)
    except OverflowError:  # Python ints beyond any float
        raise ArgumentError(f"{name} holds a number beyond the float range") from None
    except Exception as exc:  # ragged lists and the like
        raise ArgumentError(f"{name} could not be read as an array: {exc}") from None
    if arr.dtype == object or arr.dtype.kind not in "fiu":
        raise TypeError(f"{name} must be a real numeric array, got dtype {arr.dtype}")
    return np.asarray(arr, dtype=np.float64, order="C")


def number(x: Any, name: str) -> float:
    """A finite float; TypeError for a non-number, ArgumentError for NaN, ±inf
    or an int beyond the float range (``10**400``)."""
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(x).__name__}")
    try:
        v = float(x)
    except OverflowError:
        digits = str(x)
        shown = digits if len(digits) <= 24 else f"{digits[:12]}… ({len(digits)} digits)"
        raise ArgumentError(f"{name} = {shown} is beyond the float range") from None
    if not np.isfinite(v):
        raise ArgumentError(f"{name} must be finite, got {v}")
    return v


def integer(x: Any, name: str, low: int, high: int) -> int:
    """An int in [low, high]; TypeError for a non-int."""
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {type(x).__name__}")
    if not low <= int(x) <= high:
        raise ArgumentError(f"{name} must lie in [{low}, {high}], got {x}")
    return int(x)


def check_finite(arr: np.ndarray, name: str) -> None:
    """Rps3Error naming the first non-finite entry."""
    bad = ~np.isfinite(arr)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ArgumentError(f"{name} contains a non-finite value at index {index}")


def as_rows(x: Any, name: str, width: int = 3) -> Tuple[np.ndarray, bool]:
    """``x`` of shape (width,) or (N, width) as (N, width); True if it was a single row."""
    arr = as_float_array(x, name)
    if arr.ndim == 1 and arr.shape[0] == width:
        single = True
        arr = arr[None, :]
    elif arr.ndim == 2 and arr.shape[1] == width:
        single = False
    else:
        raise ArgumentError(f"{name} must have shape ({width},) or (N, {width}), got {arr.shape}")
    check_finite(arr, name)
    return arr, single


def as_vector(x: Any, name: str, length: int) -> np.ndarray:
    """A finite 1-D array of the given length."""
    arr = as_float_array(x, name)
    if arr.shape != (length,):
        raise ArgumentError(f"{name} must have shape ({length},), got {arr.shape}")
    check_finite(arr, name)
    return arr


def as_1d(x: Any, name: str) -> Tuple[np.ndarray, bool]:
    """A finite scalar or 1-D array as 1-D; True if it was a scalar."""
    arr = as_float_array(x, name)
    if arr.ndim == 0:
        arr = arr[None]
        single = True
    elif arr.ndim == 1:
        single = False
    else:
        raise ArgumentError(f"{name} must be a scalar or 1-D array, got shape {arr.shape}")
    check_finite(arr, name)
    return arr, single


def non_negative(x: Any, name: str) -> float:
    """A non-negative finite float."""
    v = number(x, name)
    if v < 0:
        raise ArgumentError(f"{name} must be non-negative, got {v}")
    return v


def positive(x: Any, name: str) -> float:
    """A positive finite float."""
    v = number(x, name)
    if v <= 0:
        raise ArgumentError(f"{name} must be positive and finite, got {v}")
    return v
