"""``place --heatmap``: the route heat map as the path weight w(x) for the other objectives.

Each path sample's weight is multiplied by P(cell of the sample) / mean P over the samples, so
the weights keep their scale and the cells the trips use most count most; a sample where no
trip went gets weight 0. The samples keep the path file's order (an objective that follows
the route in order still does).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from beaconnav.errors import BeaconnavError
from beaconnav.maps.paths import SampledPath
from beaconnav.placement.mobility.heatmap import HeatMap


def weighted_by_heatmap(path: SampledPath, heat: HeatMap, source: str | Path) -> SampledPath:
    at_samples = heat.at(path.sample_xy)
    mean = float(at_samples.mean())
    if not mean > 0:
        raise BeaconnavError(f"{source}: the heat map is 0 all along the path: no trip used it")
    factor = at_samples / mean
    return replace(path, sample_w=np.asarray(path.sample_w * factor, dtype=np.float64))
