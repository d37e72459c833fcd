"""The localiser's parameters as one table: units, defaults, presets, a YAML file, the CLI.

Every parameter of :class:`~beaconnav.localize.filter.LocalizerConfig` (with its
``ranges`` :class:`~beaconnav.localize.sensor.RangeNoise` and ``odometry``
:class:`~beaconnav.localize.motion.OdometryNoise`) and of
:class:`~beaconnav.localize.runner.RunnerOptions` has a dotted name (``ranges.sigma0_m``,
``runner.update_policy``), a unit and one line of help in :data:`PARAMETERS`. A settings file
(``--config filter.yaml``) holds any subset in sections::

    ranges: {sigma0_m: 0.3, sigma_per_m: 0.0, tail_scale_sigmas: 10}
    odometry: {alpha3: 0.0004}
    filter: {n_particles: 10000}
    runner: {update_policy: arrival}

Precedence: built-in defaults < preset (``--sensor srf04|uwb|radio``) < file < command-line
flags. :func:`render` prints the merged result with units and defaults
(``beaconnav localize --print-config``), and that output is itself a valid settings file.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from beaconnav.errors import BeaconnavError
from beaconnav.localize.filter import DEFAULT_SLIP_PROBABILITY, LocalizerConfig
from beaconnav.localize.motion import OdometryNoise
from beaconnav.localize.resample import RESAMPLERS
from beaconnav.localize.runner import UPDATE_POLICIES, RunnerOptions
from beaconnav.localize.sensor import RangeNoise
from beaconnav.protocol.constants import RANGE_CAPTURE_MAX_MM
from beaconnav.yamlio import load_located_yaml, validate

Nested = dict[str, dict[str, Any]]

#: z_max_m when neither a preset, the file nor a flag sets it: derived from the deployment, at
#: least the longest range a board reports (the spec's capture range; longer is a TOO_FAR
#: timeout). The factor leaves room for ranges from other sources (bags, files).
Z_MAX_FLOOR_M = RANGE_CAPTURE_MAX_MM / 1000.0
Z_MAX_FACTOR = 1.5


@dataclass(frozen=True)
class Parameter:
    section: str
    name: str
    unit: str
    help: str
    #: JSON-schema type: "number", "integer", "boolean", "string", or a tuple of choices.
    kind: str | tuple[str, ...] = "number"
    nullable: bool = False
    minimum: float | None = None

    @property
    def key(self) -> str:
        return f"{self.section}.{self.name}"


P = Parameter
PARAMETERS: tuple[Parameter, ...] = (
    # Range noise model.
    P("ranges", "sigma0_m", "m", "range noise sigma at 0 m", minimum=0.0),
    P("ranges", "sigma_per_m", "m/m", "growth of sigma per metre of range", minimum=0.0),
    P(
        "ranges",
        "scale_sigma",
        "1",
        "range scale error (1 sigma, 0.03 = 3 %) counted as noise unless calibrating",
        minimum=0.0,
    ),
    P("ranges", "w_hit", "1", "mixture weight of the Gaussian (hit) part", minimum=0.0),
    P("ranges", "w_nlos", "1", "weight of the long tail (echoes, NLOS, multipath)", minimum=0.0),
    P("ranges", "tail_scale_sigmas", "sigma", "scale of the long tail, in sigmas", minimum=0.0),
    P("ranges", "w_rand", "1", "weight of the uniform outlier part on [0, z_max_m]", minimum=0.0),
    P(
        "ranges",
        "z_max_m",
        "m",
        "longest range weighed (longer: counted out of range); null: "
        f"{Z_MAX_FACTOR:g}x the deployment's max_range_m, at least {Z_MAX_FLOOR_M:g} m (the "
        "board's capture range)",
        nullable=True,
        minimum=0.0,
    ),
    P("ranges", "p_detect_visible", "1", "P(range) where the beacon is visible", minimum=0.0),
    P("ranges", "p_detect_hidden", "1", "P(range) where it is not (walls, beam)", minimum=0.0),
    # Odometry model.
    P("odometry", "alpha1", "rad^2/rad^2", "rotation noise from rotation", minimum=0.0),
    P("odometry", "alpha2", "rad^2/m^2", "rotation noise from translation", minimum=0.0),
    P("odometry", "alpha3", "m^2/m^2", "translation noise from translation", minimum=0.0),
    P("odometry", "alpha4", "m^2/rad^2", "translation noise from rotation", minimum=0.0),
    # Particles, resampling, KLD.
    P("filter", "n_particles", "particles", "particle count", "integer", minimum=1),
    P("filter", "resampler", "", "resampling scheme", tuple(sorted(RESAMPLERS))),
    P("filter", "resample_threshold", "1", "resample when ESS < this x N", minimum=0.0),
    P(
        "filter",
        "regularise_below_ess",
        "1",
        "jitter the resampled copies (mean, covariance kept) when ESS < this x N; 0: off",
        minimum=0.0,
    ),
    P(
        "filter",
        "receiver_height_m",
        "m",
        "receiver height (slant ranges); null: 2-D",
        "number",
        True,
    ),
    P("filter", "occupied_log_weight", "log", "log-weight for a particle inside a wall"),
    P("filter", "visibility_cell_m", "m", "cell of the visibility raster", minimum=0.001),
    P("filter", "kld", "", "adapt the particle count (KLD-sampling)", "boolean"),
    P("filter", "kld_epsilon", "1", "KLD bound", minimum=0.0),
    P("filter", "kld_quantile", "1", "KLD bound's probability", minimum=0.0),
    P("filter", "kld_bin_m", "m", "KLD histogram bin (position)", minimum=0.001),
    P("filter", "kld_bin_rad", "rad", "KLD histogram bin (heading)", minimum=0.001),
    P("filter", "kld_min_particles", "particles", "KLD lower limit", "integer", minimum=1),
    P("filter", "kld_max_particles", "particles", "KLD upper limit", "integer", minimum=1),
    P("filter", "mode_samples", "samples", "samples of the two-mode test", "integer", minimum=2),
    P("filter", "mode_min_mass", "1", "two-mode test: smaller mode's mass", minimum=0.0),
    P("filter", "mode_min_separation_m", "m", "two-mode test: separation", minimum=0.0),
    P("filter", "lateration_agree_sigmas", "sigma", "lateration fit that counts as agreeing"),
    P("filter", "dead_beacon_timeouts", "timeouts", "misses before presumed dead", "integer"),
    P(
        "filter",
        "odometry_slip_probability",
        "1",
        f"chance a prediction's translation slips; null: {DEFAULT_SLIP_PROBABILITY:g} if "
        "calibrating, else 0 (Gaussian)",
        "number",
        True,
        0.0,
    ),
    P(
        "filter",
        "odometry_slip_sigma",
        "m/m",
        "error of a slipped prediction, x its length",
        minimum=0.0,
    ),
    P("filter", "calibrate", "", "estimate range scale and offsets with the pose", "boolean"),
    P(
        "filter",
        "scale_prior_sigma",
        "1",
        "calibration: prior sigma of the range scale",
        minimum=0.0,
    ),
    P(
        "filter",
        "offset_prior_sigma_m",
        "m",
        "calibration: prior sigma of each offset (the residual on the board's own)",
        minimum=0.0,
    ),
    P(
        "filter",
        "offset_zero_sigmas",
        "sigma",
        "calibration: an offset this close to 0 (known to sigma/2) is taken as 0; 0: all kept",
        minimum=0.0,
    ),
    P(
        "filter",
        "offset_unlock_sigmas",
        "sigma",
        "calibration: median residual that starts estimating a beacon's offset again",
        minimum=0.0,
    ),
    P(
        "filter",
        "offset_spread_sigmas",
        "sigma",
        "calibration: largest residual spread (1.4826 MAD) that counts as a constant offset",
        minimum=0.0,
    ),
    P(
        "filter",
        "offset_drop_sigmas",
        "sigma",
        "calibration: residual spread that drops an offset (beacon not where deployed)",
        minimum=0.0,
    ),
    P(
        "filter",
        "offset_drop_min_ranges",
        "ranges",
        "calibration: an offset whose median residual over this many is beyond drop sigmas goes",
        "integer",
        minimum=1,
    ),
    P(
        "filter",
        "offset_unlock_max_prior_sigmas",
        "prior sigma",
        "calibration: largest median residual (x the offset prior sigma) that unlocks an offset",
        minimum=0.0,
    ),
    P(
        "filter",
        "offset_window_ranges",
        "ranges",
        "calibration: a beacon's recent residuals those tests use",
        "integer",
        minimum=2,
    ),
    P(
        "filter",
        "adapt_scale_sigmas",
        "sigma",
        "uncalibrated: innovations this large (robust RMS, configured sigmas) and of one sign "
        "add their scale error to sigma; 0: off",
        minimum=0.0,
    ),
    P(
        "filter",
        "adapt_scale_window_ranges",
        "ranges",
        "uncalibrated: recent ranges that test and the added scale error use",
        "integer",
        minimum=2,
    ),
    P(
        "filter",
        "adapt_scale_one_sign",
        "1",
        "uncalibrated: share of the window's innovations of one sign that takes it up",
        minimum=0.0,
    ),
    P(
        "filter",
        "adapt_scale_max",
        "1",
        "uncalibrated: largest range scale error added",
        minimum=0.0,
    ),
    # Injection (augmented MCL).
    P(
        "injection",
        "alpha_slow",
        "1/range",
        "rate of the long-term likelihood average",
        minimum=0.0,
    ),
    P("injection", "alpha_fast", "1/range", "rate of the short-term average (0: off)", minimum=0.0),
    P("injection", "max_inject_fraction", "1", "largest share replaced per update", minimum=0.0),
    P("injection", "min_inject_fraction", "1", "smaller shares are noise: none", minimum=0.0),
    P(
        "injection",
        "inject_window_updates",
        "updates",
        "recent updates with ranges that the lost test looks at",
        "integer",
        minimum=1,
    ),
    P(
        "injection",
        "inject_min_inconsistent",
        "updates",
        "inject only when this many of them were outliers (2+ beacons; 0: off)",
        "integer",
        minimum=0,
    ),
    P("runner", "recent_window_s", "s", "ranges this recent define the annuli", minimum=0.0),
    P("runner", "motion_m_per_s", "m/s", "annuli of older ranges widen this fast", minimum=0.0),
    # Update policy.
    P("runner", "update_policy", "", "when an update ends", UPDATE_POLICIES),
    P("runner", "batch_window_s", "s", "'repeat' policy: longest update", minimum=0.0),
    P("runner", "lateration_window_s", "s", "global start: ranges this recent", minimum=0.0),
    P("runner", "lateration_min_agree_m", "m", "agreement never tighter than this", minimum=0.0),
    P("runner", "lateration_spread_m", "m", "spread around a lateration fix", minimum=0.0),
    P(
        "runner",
        "rate_hz",
        "Hz",
        "odometry-only poses at this rate in gaps; null: none",
        "number",
        True,
        0.0,
    ),
)
del P

#: Where each section's values live: (dataclass, attribute of LocalizerConfig or None).
_SECTIONS: dict[str, tuple[type[Any], str | None]] = {
    "ranges": (RangeNoise, "ranges"),
    "odometry": (OdometryNoise, "odometry"),
    "filter": (LocalizerConfig, None),
    "injection": (LocalizerConfig, None),
    "runner": (RunnerOptions, None),
}

#: Modelling choices, not measurements: the sensors' typical noise and failure modes.
PRESETS: dict[str, Nested] = {
    # Devantech SRF04 ultrasound: ~1 cm, growing slowly; wall echoes tens of cm long; a
    # beacon behind a wall is (almost) never heard.
    "srf04": {
        "ranges": {"sigma0_m": 0.01, "sigma_per_m": 0.002, "tail_scale_sigmas": 20.0},
    },
    # UWB two-way ranging: ~10 cm, NLOS biases of tens of cm to a metre, heard through walls.
    "uwb": {
        "ranges": {
            "sigma0_m": 0.1,
            "sigma_per_m": 0.0,
            "w_hit": 0.8,
            "w_nlos": 0.14,
            "tail_scale_sigmas": 10.0,
            "p_detect_hidden": 0.6,
        },
    },
    # Radio ranging at tens of metres (e.g. narrow-band time of flight): ~0.5 m and more,
    # metre-scale biases, heard through walls. Uncalibrated, its ranges run several percent
    # long or short (the real Plaza runs: 7 %): a 5 % scale sigma keeps such ranges in the
    # Gaussian core, where they pull as a Huber kernel would (self-calibration estimates the
    # scale instead and leaves it out).
    "radio": {
        "ranges": {
            "sigma0_m": 0.5,
            "sigma_per_m": 0.01,
            "scale_sigma": 0.05,
            "w_hit": 0.8,
            "w_nlos": 0.14,
            "tail_scale_sigmas": 10.0,
            "p_detect_visible": 0.9,
            "p_detect_hidden": 0.6,
        },
    },
}


def parameter(key: str) -> Parameter:
    for item in PARAMETERS:
        if item.key == key:
            return item
    raise KeyError(key)


def defaults() -> Nested:
    config = LocalizerConfig()
    options = RunnerOptions()
    sources: dict[str, Any] = {
        "ranges": dataclasses.replace(config.ranges, z_max_m=math.nan),
        "odometry": config.odometry,
        "filter": config,
        "injection": config,
        "runner": options,
    }
    nested: Nested = {}
    for item in PARAMETERS:
        value = getattr(sources[item.section], item.name)
        if item.key == "ranges.z_max_m":
            value = None
        nested.setdefault(item.section, {})[item.name] = value
    return nested


def merge(
    base: Mapping[str, Mapping[str, Any]], *overrides: Mapping[str, Mapping[str, Any]]
) -> Nested:
    merged: Nested = {section: dict(values) for section, values in base.items()}
    for override in overrides:
        for section, values in override.items():
            merged.setdefault(section, {}).update(values)
    return merged


def schema() -> dict[str, Any]:
    sections: dict[str, Any] = {}
    for item in PARAMETERS:
        if isinstance(item.kind, tuple):
            spec: dict[str, Any] = {"enum": list(item.kind)}
        else:
            spec = {"type": [item.kind, "null"] if item.nullable else item.kind}
            if item.minimum is not None and item.kind in ("number", "integer"):
                spec["minimum"] = item.minimum
        section = sections.setdefault(
            item.section, {"type": "object", "additionalProperties": False, "properties": {}}
        )
        section["properties"][item.name] = spec
    return {"type": ["object", "null"], "additionalProperties": False, "properties": sections}


def load_settings_file(path: str | Path) -> Nested:
    """A settings file as nested values; unknown or ill-typed fields name file and line."""
    located = load_located_yaml(path, "filter config file")
    validate(located, schema())
    data = located.data or {}
    return {section: dict(values or {}) for section, values in data.items()}


def build(
    nested: Nested, deployment_max_range_m: float | None = None
) -> tuple[LocalizerConfig, RunnerOptions]:
    """The dataclasses from merged values (``ranges.z_max_m`` null: from the deployment)."""
    values = merge(defaults(), nested)
    ranges_values = dict(values["ranges"])
    if ranges_values.get("z_max_m") is None:
        reach = deployment_max_range_m if deployment_max_range_m is not None else 0.0
        ranges_values["z_max_m"] = max(Z_MAX_FLOOR_M, Z_MAX_FACTOR * reach)
    try:
        ranges = RangeNoise(**ranges_values)
        odometry = OdometryNoise(**values["odometry"])
        config = LocalizerConfig(
            **values["filter"], **values["injection"], ranges=ranges, odometry=odometry
        )
        options = RunnerOptions(**values["runner"])
    except (TypeError, ValueError) as error:
        raise BeaconnavError(f"filter settings: {error}") from None
    return config, options


def _format(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else "null"  # shortest exact form
    if isinstance(value, str):
        return value
    return str(value)


def render(nested: Nested) -> str:
    """The merged settings as YAML: every parameter, its unit, help and built-in default."""
    values = merge(defaults(), nested)
    builtin = defaults()
    lines = [
        "# beaconnav localize settings (--config). Precedence: defaults < --sensor preset <",
        "# this file < command-line flags. After each value: [unit], help, (built-in default).",
    ]
    section = None
    for item in PARAMETERS:
        if item.section != section:
            section = item.section
            lines.append(f"{section}:")
        value = values[item.section][item.name]
        default = builtin[item.section][item.name]
        unit = f" [{item.unit}]" if item.unit else ""
        changed = f" (default {_format(default)})"
        choices = f" ({'|'.join(item.kind)})" if isinstance(item.kind, tuple) else ""
        lines.append(f"  {item.name}: {_format(value)}  #{unit} {item.help}{choices}{changed}")
    return "\n".join(lines) + "\n"
