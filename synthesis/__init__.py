"""Expressive visual text-to-speech with active appearance models (Anderson et al., CVPR 2013).

An embedded package: it never imports Django. Text plus continuous expression weights go in;
a talking-head video with synchronised speech comes out. See ``python -m synthesis --help``.
"""

__version__ = "0.1.0"

EMOTIONS = ("neutral", "tender", "angry", "afraid", "happy", "sad")

__all__ = ["EMOTIONS", "__version__"]
