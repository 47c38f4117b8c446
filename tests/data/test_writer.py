"""data/writer.py: what our stages add around lerobot's dataset writer."""

import os
import threading

import av
import numpy as np
import pytest

from data.writer import keep_scheduling

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_getscheduler"), reason="Linux scheduling API")


def _encode_av1(path) -> None:
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libsvtav1", rate=10)
        stream.width, stream.height, stream.pix_fmt = 64, 48, "yuv420p"
        for _ in range(3):
            frame = av.VideoFrame.from_ndarray(np.zeros((48, 64, 3), np.uint8), format="rgb24")
            for packet in stream.encode(frame):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)


def _policy_after(fn) -> int:
    """Scheduling policy of a fresh thread after it ran fn (a thread, so this test's own thread is untouched)."""
    out = {}

    def run():
        fn()
        out["policy"] = os.sched_getscheduler(0)

    t = threading.Thread(target=run)
    t.start()
    t.join()
    return out["policy"]


def test_keep_scheduling_undoes_svt_av1_switching_a_root_thread_to_real_time(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("SVT-AV1 only raises the priority of threads that run as root")
    # The precondition this guard exists for: without it, the encoding thread comes back SCHED_FIFO.
    assert _policy_after(lambda: _encode_av1(tmp_path / "a.mp4")) == os.SCHED_FIFO

    def guarded():
        with keep_scheduling():
            _encode_av1(tmp_path / "b.mp4")

    assert _policy_after(guarded) == os.SCHED_OTHER
