"""``python -m synthesis say "TEXT" -o OUT``: a talking head speaking text with an expression."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

MODALITIES = ("av", "video", "audio")


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="synthesise a talking-head video (or audio) of text in an expression",
        description="Synthesise TEXT with continuous expression weights. Without --voice the embedded default "
        "voice is used, built from the default actor on first use (cached under var/).",
    )
    parser.add_argument("text")
    parser.add_argument(
        "--emotion",
        action="append",
        default=[],
        metavar="NAME=WEIGHT",
        help="an expression weight, repeatable: --emotion happy=0.5 --emotion sad=0.5 "
        "(a bare name means weight 1; default neutral=1)",
    )
    parser.add_argument("--voice", type=Path, help="voice directory from train (default: the embedded voice)")
    parser.add_argument(
        "--modality",
        choices=MODALITIES,
        default="av",
        help="av: video with speech; video: no audio track; audio: speech only (.wav or .m4a)",
    )
    parser.add_argument(
        "--speech",
        choices=("model", "festival", "espeak"),
        help="who speaks: model, the voice's own acoustic streams (the default for a voice trained with them); "
        "festival, the HMM voice that spoke the default actor's corpus, with the emotion's delivery; espeak, "
        "espeak-ng with the emotion's prosody (the baselines)",
    )
    parser.add_argument(
        "--timing",
        choices=("speech", "model"),
        default="speech",
        help="speech: phone timings from the speech, so --modality video is the AV clip's picture, frame for "
        "frame (default; the model's own speech is timed by its duration model); model: from the voice's "
        "duration model whoever speaks (with festival or espeak: video only)",
    )
    parser.add_argument(
        "--no-gv",
        dest="gv",
        action="store_false",
        help="plain MLPG, without the voice's global-variance model (smoother, for comparison)",
    )
    parser.add_argument("--size", type=int, default=256, help="frame side in pixels (default 256)")
    parser.add_argument("--fps", type=float, default=25, help="frame rate (default 25)")
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.add_argument("--overwrite", action="store_true", help="replace OUTPUT if it exists (refused otherwise)")
    parser.set_defaults(run=run)


def parse_weights(items: list[str]) -> dict[str, float]:
    """``NAME=WEIGHT`` flags as weights by emotion; each emotion at most once, each weight a finite
    number from 0 to ``MAX_WEIGHT``, not all zero."""
    import math

    from synthesis import EMOTIONS
    from synthesis.actor.expression import MAX_WEIGHT
    from synthesis.errors import UsageError

    weights: dict[str, float] = {}
    for item in items or ["neutral=1"]:
        name, _, value = item.partition("=")
        name = name.strip().lower()
        if name not in EMOTIONS:
            raise UsageError(f"--emotion {item!r}: unknown emotion {name!r}; choose from {', '.join(EMOTIONS)}")
        if name in weights:
            raise UsageError(f"--emotion {item!r}: {name} is given twice; give each emotion once")
        try:
            weight = float(value) if value else 1.0
        except ValueError:
            raise UsageError(f"--emotion {item!r}: {value!r} is not a number") from None
        if not (math.isfinite(weight) and 0 <= weight <= MAX_WEIGHT):
            raise UsageError(
                f"--emotion {item!r}: weights are numbers from 0 to {MAX_WEIGHT:g} "
                "(1 is the emotion as recorded, above 1 exaggerates it)"
            )
        weights[name] = weight
    if not any(weights.values()):
        raise UsageError("the --emotion weights are all zero: give at least one a positive weight")
    return weights


def _prestart_festival(voice: Path | None, engine: str | None) -> None:
    """Start festival's processes first thing when the voice's front end is festival (the default
    voice's is), so that they load during this command's second of imports rather than after it:
    the one that speaks only when festival is to speak (``--speech festival``, or a voice without
    speech streams of its own). The voice is read properly later, and refused there if broken."""
    try:
        meta = (
            {"info": {"speech": "festival", "streams": "av"}}
            if voice is None
            else json.loads((voice / "voice.json").read_text())
        )
        front_end, streams = meta["info"]["speech"], meta["info"].get("streams", "video")
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return
    if front_end == "festival":
        from synthesis.frontend import festival

        festival.prestart(speech=engine == "festival" or (engine is None and streams != "av"))


def run(args: argparse.Namespace) -> int:
    _prestart_festival(args.voice, args.speech)
    from synthesis.actor.corpus import MAX_SIZE, MIN_SIZE
    from synthesis.errors import UsageError
    from synthesis.files import check_output
    from synthesis.output import write_synthesis

    weights = parse_weights(args.emotion)
    suffix = args.output.suffix.lower()
    allowed = {"av": (".mp4",), "video": (".mp4",), "audio": (".wav", ".m4a")}[args.modality]
    if suffix not in allowed:
        raise UsageError(f"-o {str(args.output)!r}: --modality {args.modality} writes {' or '.join(allowed)}")
    if args.timing == "model" and args.modality != "video" and args.speech in ("festival", "espeak"):
        raise UsageError(
            f"--timing model with --speech {args.speech} and --modality {args.modality}: {args.speech}'s speech "
            "has its own timing; use --timing model with --modality video, or --speech model"
        )
    check_output(args.output, overwrite=args.overwrite)
    if not args.text.strip():
        raise UsageError("TEXT is empty: give the words to say")
    if not (MIN_SIZE <= args.size <= MAX_SIZE) or args.size % 2:
        raise UsageError(f"--size {args.size} must be an even number from {MIN_SIZE} to {MAX_SIZE}")
    if not 1 <= args.fps <= 120:
        raise UsageError(f"--fps {args.fps} must be between 1 and 120")
    from synthesis.voice import Synthesizer, default_engine

    if args.voice is None:
        from synthesis.commands.progress import CountBar, frame_bar
        from synthesis.defaults import ensure_default_voice

        with CountBar("training the default voice", "step") as training:
            voice_dir = ensure_default_voice(recording=frame_bar("recording the default actor"), training=training)
    else:
        voice_dir = args.voice
    import sys

    synthesizer = Synthesizer(voice_dir)
    engine = args.speech or default_engine(synthesizer.voice)
    if args.speech is None and engine != "model" and args.modality != "video":
        print(
            f"note: {voice_dir} has no speech streams (trained with --streams video, or before version 3): "
            f"speaking with {engine}; train it again with --streams av for its own speech",
            file=sys.stderr,
        )
    if args.gv and synthesizer.voice.gv is None:
        print(
            f"note: {voice_dir} has no global-variance model (a voice from before version 2): generating with "
            "plain MLPG; train it again for generation with GV",
            file=sys.stderr,
        )
    result = synthesizer.synthesize(
        args.text,
        weights,
        durations="model" if args.timing == "model" else "audio",
        speech=args.modality != "video",
        gv=args.gv,
        engine=engine,
        fps=args.fps,
        size=args.size,
    )
    write_synthesis(result, args.output, args.modality)
    print(
        f"wrote {args.output}: {result.n_frames / result.fps:.2f} s, {args.modality}, speech by {engine}, "
        + ", ".join(f"{k}={v:g}" for k, v in weights.items())
    )
    return 0
