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
import struct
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

    def timing_only(self, sample_rate: int = 8000) -> bytes:
        """A voice file with this voice's duration model and nothing else worth computing.

        Every other stream gets one PDF per state (a flat spectrum of order zero; log-F0
        unvoiced throughout), no global variance, and the sampling rate drops to
        ``sample_rate`` with the frame period scaled to keep its length in seconds. The HMM
        engine draws durations from the duration model alone, so this voice gives the same
        phone timings to the sample as the full one (``tests/synthesis/frontend``), in about a
        fifth of the time: ``say`` takes its timings from it and lets the full voice speak
        while the face is rendered.
        """
        fields = self.fields
        n_states = self._int("NUM_STATES")
        period = self._int("FRAME_PERIOD") * sample_rate / self._int("SAMPLING_FREQUENCY")
        if period != int(period):
            raise ModelFileError(
                f"{self.source}: frame period {self._int('FRAME_PERIOD')} does not scale to {sample_rate} Hz"
            )
        streams = fields["STREAM_TYPE"].split(",")
        pieces: list[bytes] = []
        positions: dict[str, str] = {}

        def add(blob: bytes) -> str:
            start = sum(len(piece) for piece in pieces)
            pieces.append(blob)
            return f"{start}-{start + len(blob) - 1}"

        for name in ("DURATION_PDF", "DURATION_TREE"):
            start, end = self.section(name)
            positions[name] = add(self.data[start:end])
        for stream in streams:
            windows = []
            for window in fields[f"STREAM_WIN[{stream}]"].split(","):
                first, last = (int(v) for v in window.split("-"))
                windows.append(add(self.data[self.base + first : self.base + last + 1]))
            positions[f"STREAM_WIN[{stream}]"] = ",".join(windows)
        for stream in streams:
            n_windows = self._int(f"NUM_WINDOWS[{stream}]")
            # means, variances and, for a multi-space stream, the voiced weight (0: unvoiced)
            pdf = [0.0] * n_windows + [1.0] * n_windows + ([0.0] if fields.get(f"IS_MSD[{stream}]") == "1" else [])
            counts = struct.pack(f"<{n_states}i", *([1] * n_states))
            positions[f"STREAM_PDF[{stream}]"] = add(counts + np.array(pdf * n_states, "<f4").tobytes())
        for stream in streams:
            # One leaf per state: the engine's tree reader takes a name without a question list
            # as a leaf, numbered by the name's last digits.
            trees = "".join(f'{{*}}[{k}]\n"{stream.lower()}_s{k}_1"\n\n' for k in range(2, n_states + 2))
            positions[f"STREAM_TREE[{stream}]"] = add(trees.encode("ascii"))
        overrides = {"SAMPLING_FREQUENCY": str(sample_rate), "FRAME_PERIOD": str(int(period))}
        lines = ["[GLOBAL]"]
        for name in ("HTS_VOICE_VERSION", "SAMPLING_FREQUENCY", "FRAME_PERIOD", "NUM_STATES", "NUM_STREAMS"):
            lines.append(f"{name}:{overrides.get(name, fields[name])}")
        for name in ("STREAM_TYPE", "FULLCONTEXT_FORMAT", "FULLCONTEXT_VERSION", "GV_OFF_CONTEXT", "COMMENT"):
            lines.append(f"{name}:{fields.get(name, '')}")
        lines.append("[STREAM]")
        for stream in streams:
            lines += [
                f"VECTOR_LENGTH[{stream}]:1",
                f"IS_MSD[{stream}]:{fields.get(f'IS_MSD[{stream}]', '0')}",
                f"NUM_WINDOWS[{stream}]:{fields[f'NUM_WINDOWS[{stream}]']}",
                f"USE_GV[{stream}]:0",
                f"OPTION[{stream}]:{fields.get(f'OPTION[{stream}]', '')}",
            ]
        lines.append("[POSITION]")
        lines += [f"{name}:{value}" for name, value in positions.items()]
        lines.append("[DATA]")
        return ("\n".join(lines) + "\n").encode("ascii") + b"".join(pieces)
