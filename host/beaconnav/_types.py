"""The numpy array aliases every module uses (one definition, so annotations agree).

``FloatArray`` is float64 (metres, radians, seconds); ``Float32Array`` is only for the
localiser's particle hot loop; ``IntArray`` is int64 (ids, counts, classes); ``IndexArray``
is ``intp`` (what ``take``/fancy indexing returns and wants); ``UInt8Array`` holds rasters
and raw bytes, ``UInt64Array`` bitsets, ``Int8Array`` occupancy-grid cell states.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Float32Array = npt.NDArray[np.float32]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]
Int32Array = npt.NDArray[np.int32]
IndexArray = npt.NDArray[np.intp]
UInt8Array = npt.NDArray[np.uint8]
UInt64Array = npt.NDArray[np.uint64]
Int8Array = npt.NDArray[np.int8]

__all__ = [
    "BoolArray",
    "Float32Array",
    "FloatArray",
    "IndexArray",
    "Int8Array",
    "IntArray",
    "UInt8Array",
    "UInt64Array",
]
