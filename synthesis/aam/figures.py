"""Figures of the AAM experiments: Fig. 3(a), Fig. 3(b), and mode pictures like Fig. 1."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

COLOURS = {"base": "#d62728", "decomp": "#1f77b4", "regions": "#2ca02c", "full": "#9467bd"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_mean_error(result, path: Path) -> None:
    """Fig. 3(a): mean reconstruction error against the number of modes."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(5, 3.6), dpi=120)
    for kind, errors in result.mean_error.items():
        axes.plot(result.modes, errors, marker="o", label=f"AAM {kind}", color=COLOURS.get(kind))
    axes.set_xlabel("number of AAM modes")
    axes.set_ylabel("mean reconstruction error (RGB, 0-255)")
    axes.set_title(f"Reconstruction error over {result.frames} frames")
    axes.grid(alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def plot_sentence_errors(result, path: Path) -> None:
    """Fig. 3(b): number of sentences whose worst frame stays below a given error."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(5, 3.6), dpi=120)
    for kind, maxima in result.sentence_max_error.items():
        values = np.sort(maxima)
        axes.step(values, np.arange(1, len(values) + 1), where="post", label=f"AAM {kind}", color=COLOURS.get(kind))
    axes.set_xlabel(f"maximum error in the sentence ({result.modes[-1]} modes)")
    axes.set_ylabel("sentences below that error")
    axes.grid(alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def mode_sheet(model, path: Path, n_modes: int = 3, side: int = 160) -> np.ndarray:
    """Fig. 1: each row one mode at -2 sd, mean, +2 sd (rendered faces, cropped to the face)."""
    rows = []
    points = model.landmarks(np.zeros(model.n_modes))
    x0, y0 = np.floor(points.min(0)).astype(int) - 8
    x1, y1 = np.ceil(points.max(0)).astype(int) + 8
    for i in range(min(n_modes, model.n_modes)):
        tiles = []
        for k in (-2, 0, 2):
            params = np.zeros(model.n_modes)
            params[i] = k * model.mode_sd_[i]
            frame = model.render(params)
            crop = frame[max(y0, 0) : y1, max(x0, 0) : x1]
            tile = cv2.resize(crop, (side, side), interpolation=cv2.INTER_AREA)
            label = f"{model.mode_names_[i]} {k:+d} sd" if k else f"{model.mode_names_[i]} mean"
            cv2.rectangle(tile, (0, side - 16), (side, side), (0, 0, 0), -1)
            cv2.putText(tile, label, (3, side - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
            tiles.append(tile)
        rows.append(np.hstack(tiles))
    sheet = np.vstack(rows)
    cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    return sheet
