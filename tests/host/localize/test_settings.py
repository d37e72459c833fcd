"""Filter settings: every parameter listed with a unit; preset < file < flags; a file that
--print-config wrote reads back to the same settings; bad fields name file and line."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from beaconnav.cli import main
from beaconnav.errors import InputFileError
from beaconnav.localize.filter import LocalizerConfig
from beaconnav.localize.motion import OdometryNoise
from beaconnav.localize.runner import RunnerOptions
from beaconnav.localize.sensor import RangeNoise
from beaconnav.localize.settings import (
    PARAMETERS,
    PRESETS,
    build,
    defaults,
    load_settings_file,
    render,
)


def test_that_every_parameter_of_the_filter_is_in_the_table_once() -> None:
    fields = {f"ranges.{f.name}" for f in dataclasses.fields(RangeNoise)}
    fields |= {f"odometry.{f.name}" for f in dataclasses.fields(OdometryNoise)}
    fields |= {f"runner.{f.name}" for f in dataclasses.fields(RunnerOptions)}
    tabled = {p.key for p in PARAMETERS}
    assert len(tabled) == len(PARAMETERS)
    config_fields = {f.name for f in dataclasses.fields(LocalizerConfig)} - {"ranges", "odometry"}
    in_config = {p.name for p in PARAMETERS if p.section in ("filter", "injection")}
    assert in_config == config_fields
    assert fields <= tabled


def test_that_the_defaults_build_the_default_dataclasses() -> None:
    config, options = build(defaults(), deployment_max_range_m=3.0)
    assert config == LocalizerConfig()
    assert options == RunnerOptions()
    far, _ = build(defaults(), deployment_max_range_m=40.0)
    assert far.ranges.z_max_m == 60.0


def _printed(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, dict[str, object]]:
    assert main(["localize", "--print-config", *args]) == 0
    text = capsys.readouterr().out
    loaded: dict[str, dict[str, object]] = yaml.safe_load(text)
    return loaded


def test_that_a_preset_a_file_and_a_flag_override_in_that_order(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "filter.yaml"
    config.write_text("ranges:\n  sigma0_m: 0.7\n  w_nlos: 0.2\nfilter:\n  n_particles: 800\n")
    printed = _printed(capsys, "--sensor", "radio")
    assert printed["ranges"]["sigma0_m"] == PRESETS["radio"]["ranges"]["sigma0_m"]
    printed = _printed(capsys, "--sensor", "radio", "--config", str(config))
    assert printed["ranges"]["sigma0_m"] == 0.7
    assert printed["ranges"]["p_detect_hidden"] == PRESETS["radio"]["ranges"]["p_detect_hidden"]
    printed = _printed(
        capsys, "--sensor", "radio", "--config", str(config), "--range-sigma-m", "0.9"
    )
    assert printed["ranges"]["sigma0_m"] == 0.9
    assert printed["ranges"]["w_nlos"] == 0.2
    assert printed["filter"]["n_particles"] == 800


def test_that_printed_settings_read_back_as_a_config_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["localize", "--print-config", "--sensor", "uwb", "--particles", "1234"]) == 0
    text = capsys.readouterr().out
    assert "sigma0_m: 0.1  # [m] range noise sigma at 0 m (default 0.01)" in text
    saved = tmp_path / "filter.yaml"
    saved.write_text(text)
    again = load_settings_file(saved)
    assert build(again, 3.0) == build(
        {
            "ranges": dict(PRESETS["uwb"]["ranges"]),
            "filter": {"n_particles": 1234},
        },
        3.0,
    )
    assert render(again) == text


@pytest.mark.parametrize(
    ("text", "line", "field"),
    [
        ("ranges:\n  sigma0_m: 0.1\n  sigma_m: 0.2\n", None, "sigma_m"),
        ("ranges:\n  sigma0_m: -0.1\n", 2, "ranges.sigma0_m"),
        ("filter:\n  resampler: best\n", 2, "filter.resampler"),
        ("runner:\n  update_policy: sometimes\n", 2, "runner.update_policy"),
    ],
)
def test_that_a_bad_field_names_the_file_and_line(
    tmp_path: Path, text: str, line: int | None, field: str
) -> None:
    path = tmp_path / "filter.yaml"
    path.write_text(text)
    with pytest.raises(InputFileError) as caught:
        load_settings_file(path)
    assert str(path) in str(caught.value)
    assert field in str(caught.value)
    if line is not None:
        assert caught.value.line == line
