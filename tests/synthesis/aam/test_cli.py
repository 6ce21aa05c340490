"""``build-aam`` and ``reconstruction`` as a user runs them."""

import json

import cv2
import numpy as np
import pytest

from synthesis.aam import load_model
from tests.synthesis.cli_helpers import assert_usage_error
from tests.synthesis.cli_helpers import run_cli as run


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["base", "full"])
def test_build_aam_writes_a_loadable_model(small_corpus, tmp_path, kind):
    out = tmp_path / f"{kind}.npz"
    result = run("build-aam", small_corpus[0], "-o", out, "--kind", kind, "--train-frames", 30)
    assert result.returncode == 0, result.stderr
    assert f"AAM {kind}, 17 modes" in result.stdout
    model = load_model(out)
    assert model.kind == kind and model.n_modes == 17
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no temporary left behind


@pytest.mark.slow
def test_build_aam_with_fewer_modes(small_corpus, tmp_path):
    out = tmp_path / "small.npz"
    assert run("build-aam", small_corpus[0], "-o", out, "--kind", "decomp", "--modes", 6).returncode == 0
    assert load_model(out).mode_names_ == ["pose1", "pose2", "blink", "deform1", "deform2", "deform3"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--kind", "fancy"], "invalid choice: 'fancy'"),
        (["--modes", "2", "--kind", "regions"], "n_modes=2"),
        (["--train-frames", "3"], "--train-frames 3"),
    ],
)
@pytest.mark.slow
def test_build_aam_bad_options(small_corpus, tmp_path, args, fragment):
    assert_usage_error(run("build-aam", small_corpus[0], "-o", tmp_path / "m.npz", *args), fragment)
    assert list(tmp_path.iterdir()) == []


def test_build_aam_refuses_a_directory_that_is_not_a_corpus(tmp_path):
    assert_usage_error(run("build-aam", tmp_path, "-o", tmp_path / "m.npz"), "no corpus.json")


def test_build_aam_refuses_a_damaged_corpus_index(tmp_path):
    (tmp_path / "corpus.json").write_text("{not json")
    assert_usage_error(run("build-aam", tmp_path, "-o", tmp_path / "m.npz"), "not valid JSON")


@pytest.mark.slow
def test_reconstruction_writes_results_and_figures(small_corpus, tmp_path):
    out = tmp_path / "recon"
    result = run("reconstruction", small_corpus[0], "-o", out, "--max-modes", 7, "--train-frames", 30)
    assert result.returncode == 0, result.stderr
    data = json.loads((out / "reconstruction.json").read_text())
    assert data["modes"] == [5, 7]
    assert set(data["mean_error"]) == {"base", "decomp", "regions", "full"}
    n_sentences = sum(c["kind"] == "speech" for c in small_corpus[1]["clips"])
    for kind, errors in data["mean_error"].items():
        assert len(errors) == 2 and all(e > 0 for e in errors)
        # more modes, less error
        assert errors[1] <= errors[0] + 1e-9, kind
        assert len(data["sentence_max_error"][kind]) == n_sentences
    for name in (
        "fig3a_mean_error.png",
        "fig3b_sentence_max_error.png",
        "fig1_modes_base.png",
        "fig1_modes_decomp.png",
    ):
        image = cv2.imread(str(out / name))
        assert image is not None and image.std() > 5, name


def test_reconstruction_bad_kinds(small_corpus, tmp_path):
    assert_usage_error(
        run("reconstruction", small_corpus[0], "-o", tmp_path / "r", "--kinds", "base,nope"),
        "--kinds 'base,nope'",
    )


@pytest.mark.slow
def test_mode_pictures_differ_along_the_mode(small_corpus, tmp_path):
    out = tmp_path / "m.npz"
    assert run("build-aam", small_corpus[0], "-o", out, "--kind", "decomp", "--train-frames", 30).returncode == 0
    model = load_model(out)
    minus, plus = np.zeros(17), np.zeros(17)
    minus[0], plus[0] = -2 * model.mode_sd_[0], 2 * model.mode_sd_[0]
    assert np.abs(model.render(minus).astype(int) - model.render(plus)).mean() > 1
