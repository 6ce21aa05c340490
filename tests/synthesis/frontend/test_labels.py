import numpy as np

from synthesis.frontend import analyse
from synthesis.frontend.labels import TimedPhone, contexts, transfer_words
from synthesis.frontend.questions import answer_matrix, question_set


def phones(spec):
    """(name, word) pairs laid out 0.1 s apart."""
    return [TimedPhone(name, i * 0.1, (i + 1) * 0.1, word) for i, (name, word) in enumerate(spec)]


def test_quinphone_stress_and_positions():
    # "_ b 'oU t _ h 'i: _": two words, two phrases
    seq = phones([("_", -1), ("b", 0), ("'oU", 0), ("t", 0), ("_", 0), ("h", 1), ("'i:", 1), ("_", 1)])
    ctx = contexts(seq)
    o = ctx[2]
    assert (o.ll, o.left, o.phone, o.right, o.rr) == ("pau", "b", "oU", "t", "pau")
    assert o.stress == 1 and o.is_vowel
    assert (o.phone_in_word, o.phones_in_word) == (2, 3)
    assert (o.syllable_in_word, o.syllables_in_word) == (1, 1)
    assert (o.phrase_in_sentence, o.phrases_in_sentence) == (1, 2)
    assert ctx[6].phrase_in_sentence == 2 and ctx[0].phone == "pau" and ctx[0].ll == "x"
    assert o.label(0.2, 0.3).startswith("2000000 3000000 pau^b-oU+t=pau@2_3/A:1")


def test_words_are_transferred_by_matching_phones():
    reference = phones([("_", 0), ("h", 0), ("@", 0), ("l", 0), ("'oU", 0), ("D", 1), ("'e@", 1)])
    labelled = [
        ("_", 0.0, 0.2),
        ("h", 0.2, 0.3),
        ("@", 0.3, 0.35),
        ("l", 0.35, 0.4),
        ("'oU", 0.4, 0.5),
        ("D", 0.5, 0.6),
        ("'e@", 0.6, 0.8),
    ]
    words = [p.word for p in transfer_words(labelled, reference)]
    assert words == [0, 0, 0, 0, 0, 1, 1]


def test_analysis_gives_contiguous_phones_with_contexts():
    u = analyse("Hello there. How are you?", lead_in=0.2)
    assert u.sentences == ["Hello there.", "How are you?"]
    assert u.phones[0].start == 0 and u.phones[0].end >= 0.2
    assert abs(u.phones[-1].end - u.duration) < 1e-3
    assert all(a.end == b.start for a, b in zip(u.phones, u.phones[1:], strict=False))
    assert len(u.labels()) == len(u.phones)


def test_questions_answer_as_expected():
    seq = phones([("_", -1), ("m", 0), ("'u:", 0), ("_", 0)])
    ctx = contexts(seq)
    questions = question_set(("m", "pau", "u:"))
    answers = answer_matrix(ctx, questions)
    names = [q.name for q in questions]

    def ask(name, row):
        return bool(answers[row, names.index(name)])

    assert ask("phone==u:", 2) and ask("left-is-bilabial", 2) and ask("phone-is-rounded", 2)
    assert ask("stressed", 2) and not ask("stressed", 1)
    assert ask("phone-viseme-bilabial", 1) and ask("word-initial", 1)
    assert not ask("phone-is-vowel", 1)


def test_answers_limited_to_asked_columns_match_the_full_matrix():
    seq = phones([("_", -1), ("m", 0), ("'u:", 0), ("s", 1), ("_", 0)])
    ctx = contexts(seq)
    questions = question_set(("m", "pau", "u:", "s"))
    full = answer_matrix(ctx, questions)
    asked = np.array([0, 5, 17, len(questions) - 1, *np.flatnonzero(full.any(0))[:20]])
    asked = np.unique(asked)
    part = answer_matrix(ctx, questions, asked)
    assert (part[:, asked] == full[:, asked]).all()
    others = np.setdiff1d(np.arange(len(questions)), asked)
    assert not part[:, others].any()
    assert full[:, others].any()  # the left-out columns did have answers to leave out
