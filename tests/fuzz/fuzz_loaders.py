"""atheris harness for the input loaders: `python tests/fuzz/fuzz_loaders.py -runs=N`.

Every input is one file given to one loader (deployment, plain or ROS map with its image,
path, candidates, truth / poses / odometry JSON lines, route scenario, filter settings); see
loader_harness for what counts as a crash.
"""

from __future__ import annotations

import sys

import atheris

# The libraries first, uninstrumented (instrumenting numpy, scipy, shapely and Pillow takes
# over a minute and their coverage is not what this fuzzer explores); then beaconnav's own
# loaders, instrumented.
import jsonschema  # noqa: F401
import numpy  # noqa: F401
import PIL.Image  # noqa: F401
import scipy.sparse.csgraph  # noqa: F401
import shapely  # noqa: F401
import yaml  # noqa: F401

with atheris.instrument_imports(include=["beaconnav"]):
    import beaconnav.deployment
    import beaconnav.ingest.odometry_file
    import beaconnav.limits
    import beaconnav.localize.score
    import beaconnav.localize.settings
    import beaconnav.maps.mapio
    import beaconnav.maps.paths
    import beaconnav.placement.candidates
    import beaconnav.placement.mobility.scenario
    import beaconnav.yamlio  # noqa: F401 - instrumented for coverage feedback
    from tests.fuzz.loader_harness import KINDS, PGM, TOKENS, Workspace, check_loader_input, spliced

WORKSPACE = Workspace()


def test_one_input(data: bytes) -> None:
    fdp = atheris.FuzzedDataProvider(data)
    kind = KINDS[fdp.ConsumeIntInRange(0, len(KINDS) - 1)]
    mode = fdp.ConsumeIntInRange(0, 2)
    image = None
    if kind == "ros-map":
        image = PGM if fdp.ConsumeBool() else fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 256))
    if mode == 0:  # raw bytes as the whole file
        document = fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 2048))
    else:  # a valid document with a fuzzed value and a spliced token
        value = fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 40)) if mode == 2 else "1.5"
        token = TOKENS[fdp.ConsumeIntInRange(0, len(TOKENS) - 1)]
        document = spliced(kind, value or "0", token, fdp.ConsumeIntInRange(0, 400))
    check_loader_input(WORKSPACE, kind, document, image)


def main() -> None:
    atheris.Setup(sys.argv, test_one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
