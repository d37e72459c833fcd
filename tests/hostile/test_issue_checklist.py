"""Every example the hostile-input issue (issue 11, "Nothing lost, nothing hung") lists, mapped to
the case or test that reproduces it, so "every case listed above is in the suite" is checked by
a test instead of by reading.

Each entry quotes the issue and names where it is tested: ``case:<id>`` is a row of the
hostile table (``cases.py``, run by ``test_hostile_inputs.py``), ``module.py::test_name`` a test
function in ``tests/hostile/``. The test below fails when an entry points at nothing (a case
renamed or dropped); the cases and tests themselves run with the rest of the suite.
"""

from __future__ import annotations

import importlib

import pytest

from tests.hostile.cases import ALL_CASES

SIGNALS = "test_signals.py::"
STREAMS = "test_streams.py::"

#: (what the issue says, where the suite reproduces it)
CHECKLIST: list[tuple[str, tuple[str, ...]]] = [
    # ---- Data loss
    ("localize --record p.bnrec deletes or truncates an existing recording",
     ("case:localize-record-over-an-existing-recording",)),
    ("record refuses the same", ("case:record-refuses-an-existing-recording",
                                 "case:record-appends-when-asked")),
    ("decode on a live stream reads blocking 64 KB chunks, so nothing is printed",
     (STREAMS + "test_that_decode_prints_each_frame_while_the_pipe_is_still_open",)),
    ("an unplug or Ctrl-C loses every frame read so far",
     (STREAMS + "test_that_decode_ctrl_c_keeps_every_printed_frame_and_exits_130",
      STREAMS + "test_that_decode_survives_an_unplugged_tty_with_its_frames_printed")),
    ("opened without O_NOCTTY it dies of SIGHUP as a session leader",
     (STREAMS + "test_that_decode_survives_an_unplugged_tty_with_its_frames_printed",)),
    ("simulate --out X --truth X", ("case:simulate-out-equals-truth",)),
    ("score --json X --png X", ("case:score-json-equals-png",)),
    ("localize --out p.png --plot", ("case:localize-out-png-with-plot",)),
    ("localize --replay X --out X", ("case:localize-replay-equals-out",)),
    ("place --path X --out X", ("case:place-path-equals-out",)),
    ("maps convert writing a YAML whose image: is itself",
     ("case:maps-convert-yaml-named-like-its-image",)),
    # ---- Hangs / memory
    ("a 342-byte YAML alias bomb in any YAML input",
     ("case:deployment-alias-bomb-localize", "case:deployment-alias-bomb-simulate",
      "case:deployment-alias-bomb-evaluate", "case:deployment-alias-bomb-score",
      "case:deployment-alias-bomb-record", "case:map-alias-bomb-place",
      "case:map-alias-bomb-evaluate", "case:map-alias-bomb-simulate",
      "case:map-alias-bomb-localize", "case:map-alias-bomb-score", "case:map-alias-bomb-maps-show",
      "case:map-alias-bomb-maps-convert", "case:path-alias-bomb-place",
      "case:path-alias-bomb-evaluate", "case:path-alias-bomb-simulate",
      "case:path-alias-bomb-maps-show", "case:candidates-alias-bomb-place",
      "case:filter-config-alias-bomb-localize", "case:sheet-inputs-alias-bomb-sheet-deployment",
      "case:sheet-inputs-alias-bomb-sheet-map", "case:sheet-inputs-alias-bomb-sheet-path",
      "case:routes-heatmap-scenario-alias-bomb")),
    ("a recursive alias gives RecursionError",
     ("case:deployment-recursive-alias-localize", "case:map-recursive-alias-place",
      "case:path-recursive-alias-place", "case:candidates-recursive-alias-place")),
    ("localize --realtime sleeps through a 10-year clock jump in a recording",
     ("case:localize-realtime-ten-year-clock-jump",)),
    ("place --algorithm exact ignores Ctrl-C until HiGHS returns",
     (SIGNALS + "test_that_an_exact_placement_stops_promptly_inside_highs",)),
    ("a 10000x10000 px ROS map takes 8 GB",
     ("case:image-10000x10000-decompression-bomb", "case:image-2500x2500-over-the-cell-budget")),
    ("--orientations 100000000 runs on",
     ("case:place-orientations-1e8", "case:place-orientations-5000-digits")),
    # ---- Tracebacks
    ("MemoryError from --sample-spacing-m 1e-9",
     ("case:place-sample-spacing-1e-9", "case:path-file-sample-spacing-1e-9")),
    ("MemoryError from --particles 1000000000", ("case:localize-a-billion-particles",)),
    ("MemoryError from simulate --speed-mps 1e-6", ("case:simulate-speed-1e-6",)),
    ("MemoryError from maps random --cols 100000 --rows 100000",
     ("case:maps-random-100000-cols", "case:maps-random-1000x1000-cells")),
    ("MemoryError from a truth line at t = 1e9", ("case:score-truth-line-at-1e9-s",)),
    ("Pillow DecompressionBombError",
     ("case:image-10000x10000-decompression-bomb",
      "case:png-image-20000x20000-decompression-bomb")),
    ("OverflowError from a 400-digit integer in any YAML/JSON number",
     ("case:deployment-400-digit-int", "case:map-400-digit-int", "case:path-400-digit-int",
      "case:candidates-400-digit-int", "case:ros-map-400-digit-int",
      "case:score-truth-all-400-digit", "case:localize-odometry-400-digit-line-refused")),
    ("IndexError for a beacon at 1e308", ("case:deployment-beacon-at-1e308",)),
    ("ZeroDivisionError from simulate --odometry-hz 1e7", ("case:simulate-odometry-hz-1e7",)),
    ("AttributeError with stdin or stdout closed",
     (STREAMS + "test_that_decode_refuses_a_closed_stdin_in_one_line",
      STREAMS + "test_that_decode_refuses_a_closed_stdout_in_one_line",
      STREAMS + "test_that_localize_with_stdout_closed_still_writes_its_poses")),
    # ---- Wrong results
    ('exit 0 with "wrote 0 poses" for an empty or garbage replay',
     ("case:localize-empty-replay", "case:localize-garbage-replay",
      "case:localize-recording-header-only")),
    ("... or a deployment whose ids never appear", ("case:localize-deployment-ids-never-heard",)),
    ("Ctrl-C during localize --replay exits 0 with a truncated poses file",
     (SIGNALS + "test_that_a_signalled_localize_leaves_no_poses_and_no_temp_file",
      SIGNALS + "test_that_keep_partial_writes_whole_poses_so_far_and_still_exits_130")),
    ("SIGTERM leaves a hidden temp file",
     (SIGNALS + "test_that_a_signalled_localize_leaves_no_poses_and_no_temp_file",
      SIGNALS + "test_that_sigterm_leaves_an_earlier_poses_file_as_it_was",
      SIGNALS + "test_that_a_signalled_simulate_writes_neither_output")),
    ("localize accepts a coverage half angle that simulate and evaluate refuse",
     ("case:localize-half-angle-95-as-simulate-refuses", "case:simulate-half-angle-95",
      "case:evaluate-half-angle-95")),
    ("simulate accepts a beacon 130 m off the map",
     ("case:simulate-beacon-130-m-off-the-map", "case:localize-beacon-off-the-map")),
    ("record stops for good at a STATUS with a foreign fingerprint",
     (STREAMS + "test_that_record_keeps_recording_a_board_with_another_fingerprint",)),
    ("full-disk errors name no file",
     ("case:simulate-disk-full", "case:localize-disk-full", "case:score-json-disk-full",
      "case:place-disk-full", "case:evaluate-png-disk-full", "case:maps-convert-disk-full",
      "case:maps-random-disk-full")),
    ("numpy warnings printed before the real error", ("case:localize-zero-range-noise",)),
    # ---- What to build: the policies themselves
    ("sizes bounded by a stated budget; the message says how to raise it (--max-cells)",
     ("case:image-over-a-lowered-cell-budget", "case:evaluate-with-a-lowered-sample-budget",
      "case:simulate-lowered-duration-budget", "case:routes-heatmap-lowered-cell-budget",
      "case:routes-place-heatmap-claiming-1e10-cells")),
    ("a command may replace its own kind of output from an earlier run",
     ("case:simulate-replaces-its-own-outputs", "case:localize-replaces-its-own-poses",
      "case:place-replaces-an-earlier-deployment", "case:evaluate-replaces-its-png",
      "case:smooth-replaces-its-own-output")),
    ("never a file of another kind (a route, a map image, a poses file taken for a plot)",
     ("case:place-out-over-a-route", "case:place-out-over-a-map-image",
      "case:maps-show-png-over-poses", "case:smooth-out-over-a-simulated-truth",
      "case:sheet-csv-over-a-route")),
    ("hard links included",
     ("case:simulate-out-hard-link-to-deployment", "case:localize-out-hard-link-to-replay")),
    ("SIGINT -> 130, SIGTERM -> 143",
     (SIGNALS + "test_that_a_signalled_localize_leaves_no_poses_and_no_temp_file",
      SIGNALS + "test_that_a_signalled_simulate_writes_neither_output",
      STREAMS + "test_that_record_keeps_recording_a_board_with_another_fingerprint")),
    ("survive unplug (print what it had, then exit non-zero with the count)",
     (STREAMS + "test_that_decode_survives_an_unplugged_tty_with_its_frames_printed",)),
    ("a run that produced nothing useful exits non-zero with the reason",
     ("case:decode-garbage", "case:decode-empty", "case:localize-garbage-replay")),
]  # fmt: skip


def _exists(reference: str, case_ids: set[str]) -> bool:
    if reference.startswith("case:"):
        return reference.removeprefix("case:") in case_ids
    module_file, _, function = reference.partition("::")
    module = importlib.import_module(f"tests.hostile.{module_file.removesuffix('.py')}")
    return callable(getattr(module, function, None))


@pytest.mark.parametrize(("claim", "references"), CHECKLIST, ids=[c for c, _ in CHECKLIST])
def test_that_the_issue_example_is_in_the_suite(claim: str, references: tuple[str, ...]) -> None:
    case_ids = {c.id for c in ALL_CASES}
    missing = [r for r in references if not _exists(r, case_ids)]
    assert references and not missing, f"{claim}: nothing at {missing}"
