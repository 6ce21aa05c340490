import pytest

from synthesis.actor.corpus import record_corpus


@pytest.fixture(scope="session")
def small_corpus(tmp_path_factory):
    """A 6 emotions x 3 sentences corpus at 160 px, recorded once per test session."""
    out = tmp_path_factory.mktemp("corpora") / "small"
    corpus = record_corpus(out, sentences_per_emotion=3, seed=7, size=160, fps=25, test_fraction=0.34)
    return out, corpus
