"""Restyling an HTS voice file: exact changes on a small file with known numbers, and refusals."""

import struct

import numpy as np
import pytest

from synthesis.errors import ModelFileError
from synthesis.frontend import festival
from synthesis.frontend.htsvoice import HtsStyle, HtsVoice

N_STATES = 2


def small_voice() -> tuple[bytes, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A voice with a 2-coefficient MCP stream and an MSD LF0 stream, 3 windows each."""
    rng = np.random.default_rng(0)
    lf0 = np.column_stack(
        [np.log(rng.uniform(120, 240, 4)), rng.normal(0, 0.1, (4, 2)), rng.uniform(0.01, 0.1, (4, 3))]
    )
    lf0 = np.column_stack([lf0, [1.0, 0.9, 0.0, 0.8]]).astype("<f4")  # third PDF unvoiced
    mcp = rng.normal(0, 1, (3, 12)).astype("<f4")  # 2 coefficients x 3 windows: 6 means, 6 variances
    gv = np.array([[0.008, 1e-5]], "<f4")
    mcp_gv = rng.uniform(0.01, 0.1, (1, 4)).astype("<f4")
    sections = {
        "STREAM_PDF[MCP]": struct.pack("<2i", 2, 1) + mcp.tobytes(),
        "STREAM_PDF[LF0]": struct.pack("<2i", 2, 2) + lf0.tobytes(),
        "GV_PDF[MCP]": struct.pack("<i", 1) + mcp_gv.tobytes(),
        "GV_PDF[LF0]": struct.pack("<i", 1) + gv.tobytes(),
    }
    body, positions, offset = b"", [], 0
    for name, data in sections.items():
        positions.append(f"{name}:{offset}-{offset + len(data) - 1}")
        body, offset = body + data, offset + len(data)
    header = "\n".join(
        [
            "[GLOBAL]",
            "HTS_VOICE_VERSION:1.0",
            f"NUM_STATES:{N_STATES}",
            "[STREAM]",
            "VECTOR_LENGTH[MCP]:2",
            "VECTOR_LENGTH[LF0]:1",
            "IS_MSD[MCP]:0",
            "IS_MSD[LF0]:1",
            "NUM_WINDOWS[MCP]:3",
            "NUM_WINDOWS[LF0]:3",
            "USE_GV[MCP]:1",
            "USE_GV[LF0]:1",
            "[POSITION]",
            *positions,
            "[DATA]",
            "",
        ]
    )
    return header.encode() + body, lf0, mcp, gv, mcp_gv


def test_identity_style_leaves_the_file_unchanged():
    data, *_ = small_voice()
    assert HtsVoice(data, "small").restyled(HtsStyle()) == data


def test_shift_range_and_tilt_change_exactly_what_they_should():
    data, lf0, mcp, _, mcp_gv = small_voice()
    style = HtsStyle(f0_shift=2.0, f0_range=1.5, tilt=0.1)
    new = HtsVoice(HtsVoice(data, "small").restyled(style), "restyled")
    _, lf0_new = new.pdfs("LF0")
    voiced = lf0[:, 6] > 0.5
    centre = lf0[voiced, 0].astype(float).mean()
    expected = centre + 1.5 * (lf0[voiced, 0] - centre) + 2.0 * np.log(2) / 12
    np.testing.assert_allclose(lf0_new[voiced, 0], expected, rtol=1e-6)
    np.testing.assert_allclose(lf0_new[~voiced, 0], lf0[~voiced, 0])  # unvoiced PDFs keep their mean
    np.testing.assert_allclose(lf0_new[:, 1:3], 1.5 * lf0[:, 1:3], rtol=1e-6)
    np.testing.assert_allclose(lf0_new[:, 3:6], 1.5**2 * lf0[:, 3:6], rtol=1e-6)
    np.testing.assert_array_equal(lf0_new[:, 6], lf0[:, 6])
    _, gv_new = new.gv("LF0")
    np.testing.assert_allclose(gv_new[0], [0.008 * 1.5**2, 1e-5 * 1.5**4], rtol=1e-6)
    _, mcp_new = new.pdfs("MCP")
    np.testing.assert_allclose(mcp_new[:, 1], mcp[:, 1] + 0.1, rtol=1e-6)
    np.testing.assert_array_equal(np.delete(mcp_new, 1, axis=1), np.delete(mcp, 1, axis=1))
    np.testing.assert_array_equal(new.gv("MCP")[1], mcp_gv)
    assert new.mean_log_f0() == pytest.approx(centre + 2.0 * np.log(2) / 12, abs=1e-5)


def test_monotone_keeps_positive_variances():
    data, *_ = small_voice()
    _, lf0 = HtsVoice(HtsVoice(data, "small").restyled(HtsStyle(f0_range=0.0)), "flat").pdfs("LF0")
    assert (lf0[:, 3:6] > 0).all()
    assert np.ptp(lf0[lf0[:, 6] > 0.5, 0]) == pytest.approx(0, abs=1e-6)


def test_rounding_reuses_files_for_nearby_weights():
    assert HtsStyle(1.01, 1.004, 0.0012).rounded() == HtsStyle(1.0, 1.0, 0.0)
    assert HtsStyle(-1.5, 0.75, -0.12).key.isidentifier()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"[GLOBAL]\nHTS_VOICE_VERSION:1.0\n", "no \\[DATA\\]"),
        (b"[GLOBAL]\nHTS_VOICE_VERSION:2.0\n[DATA]\n", "HTS_VOICE_VERSION '2.0'"),
    ],
)
def test_files_that_are_not_voices_are_refused(data, message):
    with pytest.raises(ModelFileError, match=message):
        HtsVoice(data, "bad")


def test_a_truncated_stream_is_refused():
    data, *_ = small_voice()
    voice = HtsVoice(data, "small")
    voice.fields["NUM_WINDOWS[LF0]"] = "2"  # 5 values per PDF no longer divide the section
    with pytest.raises(ModelFileError, match="whole number of PDFs"):
        voice.pdfs("LF0")


@pytest.mark.skipif(not festival.available(), reason=festival.INSTALL_HINT)
def test_the_installed_voice_parses_and_its_centre_is_a_female_voice():
    voice = HtsVoice.load(festival.VOICE_FILE)
    _, lf0 = voice.pdfs("LF0")
    _, mcp = voice.pdfs("MCP")
    assert lf0.shape[1] == 7 and mcp.shape[1] == 45 * 3 * 2
    assert 150 < np.exp(voice.mean_log_f0()) < 220  # slt: a US English female speaker
