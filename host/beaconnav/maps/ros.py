"""ROS map_server maps: a YAML file naming a PGM/PNG image, read and written.

Reading follows map_server's ``trinary`` rule: with ``p`` the pixel's mean colour channel
(0..255), occupancy is ``(255 - p) / 255`` (or ``p / 255`` with ``negate: 1``); above
``occupied_thresh`` the cell is occupied, below ``free_thresh`` free, otherwise unknown.
``scale`` mode is read the same way (we only need free / not free). Pixels with alpha < 255 are
unknown. ``origin`` is the pose of the lower-left pixel; a non-zero yaw is refused.

Writing follows map_saver: free 254, occupied 0, unknown 205, ``occupied_thresh: 0.65``,
``free_thresh: 0.196``, ``negate: 0``, ``mode: trinary``, image as binary PGM beside the YAML.
"""

from __future__ import annotations

import io
import math
import stat
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from PIL import Image, ImageFile, UnidentifiedImageError

from beaconnav.errors import BeaconnavError, InputFileError
from beaconnav.fileio import write_files_atomic
from beaconnav.limits import FLAGS, check_size, current
from beaconnav.maps.floorplan import FREE, OCCUPIED, UNKNOWN, FloorPlan, floor_plan_from_grid
from beaconnav.yamlio import LocatedYaml, validate

ROS_MAP_SCHEMA: dict[str, Any] = {
    "type": "object",
    "required": ["image", "resolution", "origin"],
    "properties": {
        "image": {"type": "string", "minLength": 1},
        "resolution": {"type": "number", "exclusiveMinimum": 0},
        "origin": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 3},
        "negate": {"enum": [0, 1, True, False]},
        "occupied_thresh": {"type": "number", "minimum": 0, "maximum": 1},
        "free_thresh": {"type": "number", "minimum": 0, "maximum": 1},
        "mode": {"enum": ["trinary", "scale"]},
    },
}

SAVED_FREE, SAVED_OCCUPIED, SAVED_UNKNOWN = 254, 0, 205


def read_ros_map(located: LocatedYaml) -> FloorPlan:
    """A FloorPlan from a parsed ROS map YAML (image path relative to the YAML)."""
    validate(located, ROS_MAP_SCHEMA)
    data = located.data
    origin = [float(value) for value in data["origin"]]
    if len(origin) == 3 and abs(origin[2]) > 1e-9:
        raise located.error(
            ("origin",), f"field origin: yaw {origin[2]} is not supported (rotate the map to 0)"
        )
    occupied_thresh = float(data.get("occupied_thresh", 0.65))
    free_thresh = float(data.get("free_thresh", 0.196))
    if free_thresh > occupied_thresh:
        raise located.error(
            ("free_thresh",),
            f"free_thresh {free_thresh} is above occupied_thresh {occupied_thresh}",
        )
    image_path = (located.path.parent / data["image"]).resolve()
    pixels, alpha = _read_image(image_path, located)
    negate = bool(data.get("negate", 0))
    occupancy = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
    state = np.full(pixels.shape, UNKNOWN, dtype=np.int8)
    state[occupancy > occupied_thresh] = OCCUPIED
    state[occupancy < free_thresh] = FREE
    if alpha is not None:
        state[alpha < 255] = UNKNOWN
    if not np.any(state == FREE):
        raise InputFileError(
            image_path,
            f"map image has no free cells under free_thresh {free_thresh} "
            f"(negate={int(bool(data.get('negate', 0)))}); does it match {located.path.name}?",
        )
    # Image row 0 is the top of the map; our grid's row 0 is the bottom.
    plan = floor_plan_from_grid(
        np.flipud(state).copy(), float(data["resolution"]), (origin[0], origin[1]), located.path
    )
    plan.extra["image"] = str(data["image"])
    return plan


def _read_image(path: Path, located: LocatedYaml) -> tuple[np.ndarray, np.ndarray | None]:
    line = located.line_of(("image",))
    try:
        is_file = stat.S_ISREG(path.stat().st_mode)
    except FileNotFoundError:
        raise InputFileError(located.path, f"map image {path} does not exist", line) from None
    except OSError as error:  # a name too long, a loop of links, no permission
        raise InputFileError(
            located.path, f"map image {path}: {error.strerror or error}", line
        ) from None
    if not is_file:
        raise InputFileError(located.path, f"map image {path} is not a file", line)
    budget_cells = current().max_cells
    try:
        with warnings.catch_warnings():
            # Pillow's own bomb check warns at our budget and refuses at twice it; the budget
            # check below is the one that speaks (it names the flag).
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            saved_limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, budget_cells
            try:
                image = Image.open(path)
            finally:
                Image.MAX_IMAGE_PIXELS = saved_limit
        with image:
            # The header gives the size: check the budget before decoding a single pixel.
            width, height = image.size
            check_size(width * height, f"map image {width} x {height} px", "max_cells", str(path))
            if image.mode in ("I", "I;16", "I;16B", "F"):
                raise InputFileError(path, f"map image has {image.mode} pixels; need 8-bit")
            # A truncated map image is refused whatever another library set process-wide
            # (weasyprint, imported by `beaconnav sheet`, turns LOAD_TRUNCATED_IMAGES on).
            saved_truncated, ImageFile.LOAD_TRUNCATED_IMAGES = (
                ImageFile.LOAD_TRUNCATED_IMAGES,
                False,
            )
            try:
                image.load()
            finally:
                ImageFile.LOAD_TRUNCATED_IMAGES = saved_truncated
            has_alpha = image.mode in ("LA", "RGBA", "PA") or "transparency" in image.info
            alpha = np.asarray(image.convert("RGBA"))[:, :, 3].copy() if has_alpha else None
            if image.mode == "L":
                pixels = np.asarray(image, dtype=np.float64)
            else:
                # map_server's mean of the colour channels, one channel at a time.
                rgb = image.convert("RGB")
                pixels = np.zeros((height, width), dtype=np.float64)
                for band in rgb.split():
                    pixels += np.asarray(band, dtype=np.float64)
                pixels /= 3.0
    except Image.DecompressionBombError:
        raise BeaconnavError(
            f"{path}: map image would be more than twice the limit of {budget_cells:g} cells "
            f"(raise it with {FLAGS['max_cells']} if this is really meant)"
        ) from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as error:
        raise InputFileError(path, f"not a PGM/PNG image Pillow can read: {error}") from None
    if pixels.size == 0:
        raise InputFileError(path, "map image is empty")
    return pixels, alpha


def ros_map_files(plan: FloorPlan, yaml_path: Path) -> tuple[str, bytes]:
    """The YAML text and PGM bytes map_saver would write for ``plan``."""
    if not all(math.isfinite(value) for value in plan.origin_xy):
        raise ValueError("map origin must be finite")
    image_name = yaml_path.with_suffix(".pgm").name
    pixels = np.full(plan.cell_state.shape, SAVED_UNKNOWN, dtype=np.uint8)
    pixels[plan.cell_state == FREE] = SAVED_FREE
    pixels[plan.cell_state == OCCUPIED] = SAVED_OCCUPIED
    buffer = io.BytesIO()
    Image.fromarray(np.flipud(pixels).copy(), mode="L").save(buffer, format="PPM")
    meta = {
        "image": image_name,
        "mode": "trinary",
        "resolution": float(plan.resolution_m),
        "origin": [float(plan.origin_xy[0]), float(plan.origin_xy[1]), 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    return yaml.safe_dump(meta, sort_keys=False, default_flow_style=None), buffer.getvalue()


def write_ros_map(plan: FloorPlan, yaml_path: str | Path) -> None:
    """Write ``yaml_path`` and its PGM (same stem) together: both appear, or neither changes."""
    target = Path(yaml_path)
    text, image = ros_map_files(plan, target)
    write_files_atomic({target.with_suffix(".pgm"): image, target: text})
