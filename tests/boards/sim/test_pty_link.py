"""The simulated robot's USB serial port as a pty (beaconnav-sim --pty-link): the host's own
ingest reads it as it reads a board, and what the host writes reaches the robot."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from beaconnav.ingest import ReplaySource
from beaconnav.ingest.events import RangeEvent
from beaconnav.protocol import StreamDecoder
from tests.boards.sim.simrun import static_scene

BEACONS = [{"id": 1, "x": 0.0, "y": 1.2, "theta_deg": -90.0}]


def wait_for(path: Path, timeout_s: float) -> None:
    give_up = time.monotonic() + timeout_s
    while not path.exists():
        assert time.monotonic() < give_up, f"{path} never appeared"
        time.sleep(0.05)


def test_that_beaconnav_record_on_the_pty_gets_the_robots_frames(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(static_scene(BEACONS, robot={"schedule": [1]})))
    link, frames_out, recording = tmp_path / "robot.tty", tmp_path / "frames.bin", tmp_path / "r"
    sim = subprocess.Popen(
        [
            str(sim_binary),
            *("--scene", str(scene), "--duration-s", "4"),
            *("--robot-elf", str(avr_out / "robot" / "robot.elf")),
            *("--beacon-elf", str(avr_out / "beacon" / "beacon.elf")),
            *("--pty-link", str(link), "--frames-out", str(frames_out), "--realtime"),
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for(link, 60)
        record = subprocess.Popen(
            [
                *(sys.executable, "-m", "beaconnav", "record", "--port", str(link)),
                *("--out", str(recording), "--duration-s", "600"),
            ],
            stderr=subprocess.PIPE,
            text=True,
        )
        _, sim_err = sim.communicate(timeout=600)
        assert sim.returncode == 0, sim_err
        time.sleep(1.0)
        record.send_signal(signal.SIGINT)
        _, record_err = record.communicate(timeout=60)
    finally:
        for proc in (sim,):
            if proc.poll() is None:
                proc.kill()
    assert recording.exists(), record_err
    events = list(ReplaySource(recording))
    ranges = [e for e in events if isinstance(e, RangeEvent)]
    sent = [f for f in StreamDecoder().feed(frames_out.read_bytes()) if f.type == "RANGE"]
    # The recorder opened the port a moment after the robot started (pyserial flushes what
    # was waiting): it has a stretch of what the robot sent, every range intact and in order.
    assert len(ranges) >= 20, record_err
    sent_seq = [f.fields["seq"] for f in sent]
    first = sent_seq.index(ranges[0].seq)
    stretch = sent[first : first + len(ranges)]
    assert [(e.seq, round(e.range_m * 1000, 4)) for e in ranges] == [
        (f.fields["seq"], round(f.fields["range_mm"], 4)) for f in stretch
    ]


def test_that_beaconnav_configure_on_the_pty_reaches_the_robot_and_gets_its_ack(
    sim_binary: Path, avr_out: Path, tmp_path: Path
) -> None:
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(static_scene(BEACONS)))
    link, frames_out = tmp_path / "robot.tty", tmp_path / "frames.bin"
    sim = subprocess.Popen(
        [
            str(sim_binary),
            *("--scene", str(scene), "--duration-s", "6"),
            *("--robot-elf", str(avr_out / "robot" / "robot.elf")),
            *("--beacon-elf", str(avr_out / "beacon" / "beacon.elf")),
            *("--pty-link", str(link), "--frames-out", str(frames_out), "--realtime"),
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for(link, 60)
        configure = subprocess.run(
            [
                *(sys.executable, "-m", "beaconnav", "configure", "--port", str(link), "CONFIG"),
                *("action=1", "temperature_override_cC=-32768", "slot_us=0"),
                *("beacon_ids=1,0,0,0,0,0,0,0", "--timeout-s", "20"),
            ],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        _, sim_err = sim.communicate(timeout=600)
    finally:
        if sim.poll() is None:
            sim.kill()
    assert configure.returncode == 0, configure.stderr
    assert '"result": "OK"' in configure.stdout
    assert sim.returncode == 0, sim_err
    frames = list(StreamDecoder().feed(frames_out.read_bytes()))
    acks = [f.fields for f in frames if f.type == "ACK"]
    assert [a["result"] for a in acks] == [0]
    # From the ACK on, the robot pings beacon 1 only: no more timeouts for 2..8 (but for the
    # one ping that was in flight when the CONFIG arrived).
    after = frames[[f.type for f in frames].index("ACK") + 1 :]
    pings = [f.fields["beacon_id"] for f in after if f.type in ("RANGE", "RANGE_TIMEOUT")]
    assert len(pings) >= 10 and set(pings[1:]) == {1}
