"""``python -m synthesis say "TEXT" -o OUT``: a talking head speaking text with an expression."""

from __future__ import annotations

import argparse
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
    parser.add_argument("--size", type=int, default=256, help="frame side in pixels (default 256)")
    parser.add_argument("--fps", type=float, default=25, help="frame rate (default 25)")
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.set_defaults(run=run)


def parse_weights(items: list[str]) -> dict[str, float]:
    from synthesis import EMOTIONS
    from synthesis.errors import UsageError

    weights: dict[str, float] = {}
    for item in items or ["neutral=1"]:
        name, _, value = item.partition("=")
        name = name.strip().lower()
        if name not in EMOTIONS:
            raise UsageError(f"--emotion {item!r}: unknown emotion {name!r}; choose from {', '.join(EMOTIONS)}")
        try:
            weight = float(value) if value else 1.0
        except ValueError:
            raise UsageError(f"--emotion {item!r}: {value!r} is not a number") from None
        if weight < 0 or weight != weight:
            raise UsageError(f"--emotion {item!r}: weights must be >= 0")
        weights[name] = weights.get(name, 0.0) + weight
    if not any(weights.values()):
        raise UsageError("the --emotion weights are all zero: give at least one a positive weight")
    return weights


def run(args: argparse.Namespace) -> int:
    from synthesis.errors import UsageError
    from synthesis.files import check_parent
    from synthesis.output import write_synthesis

    weights = parse_weights(args.emotion)
    suffix = args.output.suffix.lower()
    allowed = {"av": (".mp4",), "video": (".mp4",), "audio": (".wav", ".m4a")}[args.modality]
    if suffix not in allowed:
        raise UsageError(f"-o {str(args.output)!r}: --modality {args.modality} writes {' or '.join(allowed)}")
    check_parent(args.output)
    if args.size < 64 or args.size % 2:
        raise UsageError(f"--size {args.size} must be an even number >= 64")
    if not 1 <= args.fps <= 120:
        raise UsageError(f"--fps {args.fps} must be between 1 and 120")
    from synthesis.voice import Synthesizer

    if args.voice is None:
        from synthesis.commands.progress import CountBar, frame_bar
        from synthesis.defaults import ensure_default_voice

        with CountBar("training the default voice", "step") as training:
            voice_dir = ensure_default_voice(recording=frame_bar("recording the default actor"), training=training)
    else:
        voice_dir = args.voice
    synthesizer = Synthesizer(voice_dir)
    durations = "model" if args.modality == "video" else "audio"
    result = synthesizer.synthesize(args.text, weights, durations=durations, fps=args.fps, size=args.size)
    write_synthesis(result, args.output, args.modality)
    print(
        f"wrote {args.output}: {result.n_frames / result.fps:.2f} s, {args.modality}, "
        + ", ".join(f"{k}={v:g}" for k, v in weights.items())
    )
    return 0
