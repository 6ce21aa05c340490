"""An HTS voice file (``.htsvoice``, hts_engine API 1.0x) restyled: F0 level and range, spectral tilt.

An emotion's voice is made the way HTS adapts a voice, in the model rather than in the waveform:
the log-F0 stream's state means are shifted (level) and their deviations from the voice's mean
scaled (range), with the dynamic features' means, the variances and the global-variance targets
scaled to match, so the engine's own parameter generation draws the new contour; the first
mel-cepstral coefficient's means are offset to tilt the spectrum (a softer or a tenser voice).
No resynthesis, so no vocoder artefacts, and nothing costs more than copying the file.

Layout (hts_engine API 1.07, ``HTS_Model_load_pdf``): after the text header, ``[DATA]`` holds the
sections named in ``[POSITION]`` as byte ranges. A stream's PDF section is one int32 count per
state, then for every PDF ``vector_length * num_windows`` means, as many variances and, for an
MSD stream, the voiced weight, all little-endian float32. A GV section is one count, then a mean
and a variance per static coefficient.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synthesis.errors import ModelFileError

_FIELD = re.compile(r"^([A-Z_]+(?:\[[A-Z0-9]+\])?):(.*)$", re.M)


@dataclass(frozen=True)
class HtsStyle:
    """f0_shift: semitones added to voiced frames; f0_range: factor on log-F0 deviations from the
    voice's mean (1 unchanged, 0 monotone); tilt: offset of the first mel-cepstral coefficient
    (positive: more energy low and less high, a softer voice; negative: a brighter, tenser one)."""

    f0_shift: float = 0.0
    f0_range: float = 1.0
    tilt: float = 0.0

    def __post_init__(self):
        limits = {"f0_shift": (-12, 12), "f0_range": (0, 3), "tilt": (-1, 1)}
        for name, (low, high) in limits.items():
            value = getattr(self, name)
            if not low <= value <= high:  # NaN fails this too
                raise ValueError(f"{name}={value} must be within [{low}, {high}]")

    def rounded(self) -> HtsStyle:
        """The style to the precision that a listener could tell apart (0.05 semitones, 1% of
        range, 0.005 of tilt), so that continuous weights reuse a few voice files."""
        return HtsStyle(round(self.f0_shift * 20) / 20, round(self.f0_range, 2), round(self.tilt * 200) / 200)

    @property
    def key(self) -> str:
        """A name of letters, digits and underscores (a file name and a Scheme symbol)."""
        text = f"f{self.f0_shift:+.2f}_r{self.f0_range:.2f}_t{self.tilt:+.3f}"
        return text.replace("+", "u").replace("-", "d").replace(".", "p")


class HtsVoice:
    """A parsed voice file: its header fields and the byte offset of each ``[DATA]`` section."""

    def __init__(self, data: bytes, source: Path):
        marker = data.find(b"[DATA]\n")
        if marker < 0:
            raise ModelFileError(f"{source} is not an HTS voice file (no [DATA] section)")
        self.data = data
        self.source = source
        self.header = data[:marker].decode("ascii", errors="replace")
        self.base = marker + len(b"[DATA]\n")
        self.fields = {name: value.strip() for name, value in _FIELD.findall(self.header)}
        if self.fields.get("HTS_VOICE_VERSION") != "1.0":
            raise ModelFileError(f"{source}: HTS_VOICE_VERSION {self.fields.get('HTS_VOICE_VERSION')!r}, not 1.0")

    @classmethod
    def load(cls, path: Path) -> HtsVoice:
        return cls(Path(path).read_bytes(), Path(path))

    def section(self, name: str) -> tuple[int, int]:
        """Absolute byte range [start, end) of a section."""
        value = self.fields.get(name)
        if value is None or "-" not in value:
            raise ModelFileError(f"{self.source}: no {name} section")
        start, end = (int(v) for v in value.split("-"))
        return self.base + start, self.base + end + 1

    def _int(self, name: str) -> int:
        return int(self.fields[name])

    def pdfs(self, stream: str) -> tuple[int, np.ndarray]:
        """(header bytes, float32 array of shape (n_pdfs, width)) of a stream's PDF section."""
        start, end = self.section(f"STREAM_PDF[{stream}]")
        length = self._int(f"VECTOR_LENGTH[{stream}]") * self._int(f"NUM_WINDOWS[{stream}]")
        width = 2 * length + (1 if self.fields.get(f"IS_MSD[{stream}]") == "1" else 0)
        counts = 4 * self._int("NUM_STATES")
        values = np.frombuffer(self.data, "<f4", count=(end - start - counts) // 4, offset=start + counts)
        if values.size % width:
            raise ModelFileError(f"{self.source}: STREAM_PDF[{stream}] is not a whole number of PDFs")
        return start + counts, values.reshape(-1, width)

    def gv(self, stream: str) -> tuple[int, np.ndarray]:
        """(offset, float32 array of shape (n_pdfs, 2 * vector_length)) of a stream's GV PDFs."""
        start, end = self.section(f"GV_PDF[{stream}]")
        width = 2 * self._int(f"VECTOR_LENGTH[{stream}]")
        values = np.frombuffer(self.data, "<f4", count=(end - start - 4) // 4, offset=start + 4)
        return start + 4, values.reshape(-1, width)

    def mean_log_f0(self) -> float:
        """Mean static log-F0 (natural log, Hz) over the voiced PDFs: the voice's centre."""
        _, lf0 = self.pdfs("LF0")
        return float(lf0[lf0[:, -1] > 0.5, 0].mean())

    def restyled(self, style: HtsStyle) -> bytes:
        """The voice file with ``style`` applied."""
        out = bytearray(self.data)
        spread = style.f0_range
        offset, lf0 = self.pdfs("LF0")
        lf0 = lf0.astype(np.float64)
        voiced = lf0[:, -1] > 0.5
        centre = lf0[voiced, 0].mean()
        # columns: static, delta, delta-delta means; their three variances; the voiced weight
        lf0[voiced, 0] = centre + spread * (lf0[voiced, 0] - centre) + style.f0_shift * np.log(2) / 12
        lf0[:, 1:3] *= spread
        lf0[:, 3:6] *= max(spread, 0.05) ** 2  # a zero variance would be an infinite precision
        out[offset : offset + lf0.size * 4] = lf0.astype("<f4").tobytes()
        if self.fields.get("USE_GV[LF0]") == "1":
            offset, gv = self.gv("LF0")
            gv = gv.astype(np.float64) * [max(spread, 0.05) ** 2, max(spread, 0.05) ** 4]
            out[offset : offset + gv.size * 4] = gv.astype("<f4").tobytes()
        if style.tilt:
            offset, mcp = self.pdfs("MCP")
            mcp = mcp.copy()
            mcp[:, 1] += style.tilt
            out[offset : offset + mcp.size * 4] = mcp.astype("<f4").tobytes()
        return bytes(out)
