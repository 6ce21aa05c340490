"""H.264 writing: the encoder options at small and large frame sizes, checked on real encodes."""

import numpy as np
import pytest

from synthesis.media import SINGLE_THREAD_PIXELS, VideoWriter, probe, x264_options


@pytest.mark.parametrize("size", [(256, 256), (640, 480)])
def test_frames_encode_to_h264_at_either_thread_setting(tmp_path, rng, size):
    width, height = size
    single = width * height <= SINGLE_THREAD_PIXELS
    assert ("threads=1" in x264_options(size)[-1]) == single
    path = tmp_path / "clip.mp4"
    with VideoWriter(path, size, 25) as writer:
        for i in range(12):
            frame = np.full((height, width, 3), 40 + 10 * i, np.uint8)
            frame[: height // 2] = rng.integers(0, 255, (height // 2, width, 3), dtype=np.uint8)
            writer.write(frame)
    facts = probe(path)
    assert facts["video_codec"] == "h264" and facts["pix_fmt"] == "yuv420p"
    assert facts["size"] == size and facts["frames"] == 12 and facts["audio_codec"] is None
