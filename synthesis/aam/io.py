"""AAM model files: a NumPy ``.npz`` of arrays plus JSON metadata with a format version.

No pickle is involved in writing or reading (``allow_pickle=False``); a file that is not a model,
is damaged, or was written by an incompatible version is refused with a message saying so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from synthesis import __version__
from synthesis.aam.decomposition import Stage
from synthesis.aam.laplacian import laplacian_operator
from synthesis.aam.model import AAM, OPENINGS, joint_encoder
from synthesis.aam.reference import ReferenceFrame
from synthesis.aam.teeth import StaticTeeth
from synthesis.errors import ModelFileError
from synthesis.files import read_npz_with_meta, write_npz_with_meta
from synthesis.geometry import triangles_inside

FORMAT = "vtts-aam"
# 2: the extension frame is laid out in the face frame's coordinates (whole-pixel shift).
VERSION = 3  # 3: the backdrop's head layer and alpha (a version 2 model loads with one still backdrop)


def save_model(model: AAM, path: Path) -> None:
    """Write ``model`` to ``path`` atomically (a temporary file beside it, then a rename)."""
    path = Path(path)
    arrays = {
        "reference_shape": model.reference_.shape,
        "triangles": model.reference_.triangles,
        "mean_appearance": model.mean_appearance_,
        "point_index": model.point_index_,
        "placement": model.placement_,
        "backdrop": model.backdrop_,
        **(
            {"head_layer": model.head_layer_, "head_alpha": model.head_alpha_}
            if model.backdrop_layers is not None
            else {}
        ),
        "mode_sd": model.mode_sd_,
        "training_params": model.training_params_,
    }
    stages = []
    for i, stage in enumerate(model.stages_):
        arrays[f"stage{i}_shape"] = stage.shape_modes
        arrays[f"stage{i}_appearance"] = stage.appearance_modes
        if stage.encoder is not None:
            arrays[f"stage{i}_encoder"] = stage.encoder
        stages.append({"rule": stage.rule, "modes": len(stage.shape_modes), "encoder": stage.encoder is not None})
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "written_by": f"synthesis {__version__}",
        "kind": model.kind,
        "n_modes": model.n_modes,
        "n_pose": model.n_pose,
        "n_blink": model.n_blink,
        "band": model.band,
        "region_modes": list(model.region_modes) if model.region_modes else None,
        "shape_weight": model.shape_weight_,
        "mode_names": model.mode_names_,
        "groups": model.groups_,
        "stages": stages,
        "reference_size": list(model.reference_.size),
        "mode_regions": getattr(model, "mode_regions_", None),
        "extension": model.extension_ is not None,
        "teeth": model.teeth_ is not None,
    }
    if model.extension_ is not None:
        ext = model.extension_
        for key in ("points", "shape_mean", "shape_modes", "appearance_mean", "appearance_modes"):
            arrays[f"ext_{key}"] = ext[key]
        arrays["ext_reference_shape"] = ext["reference"].shape
        arrays["ext_triangles"] = ext["reference"].triangles
    if model.teeth_ is not None:
        teeth = model.teeth_
        arrays.update(teeth_sprites=teeth.sprites, teeth_anchors=teeth.anchors, teeth_cavity=teeth.cavity)
        meta["teeth_anchor_vertices"] = [int(v) for v in teeth.anchor_vertices]
        meta["teeth_lips_inner"] = [int(v) for v in teeth.lips_inner]
    write_npz_with_meta(path, arrays, meta)


def load_model(path: Path) -> AAM:
    """Read a model written by :func:`save_model`.

    Raises
    ------
    UsageError
        If the file does not exist.
    ModelFileError
        If it is not a model file, is damaged, or has another format version.
    """
    meta, arrays = read_npz_with_meta(
        path,
        noun="model",
        what="an AAM model",
        expected=FORMAT,
        versions={2, VERSION},
        make="build one with build-aam",
        remedy="rebuild it with build-aam",
    )
    try:
        return _assemble(meta, arrays)
    except (KeyError, ValueError, IndexError, TypeError) as error:
        raise ModelFileError(f"{path} is damaged or incomplete ({type(error).__name__}: {error})") from error


def _assemble(meta: dict, arrays: dict) -> AAM:
    model = AAM(
        meta["kind"],
        meta["n_modes"],
        meta["n_pose"],
        meta["n_blink"],
        tuple(meta["region_modes"]) if meta["region_modes"] else None,
        meta["band"],
    )
    triangles = arrays["triangles"].astype(np.int32)
    reference = ReferenceFrame.build(arrays["reference_shape"], triangles)
    if not np.allclose(reference.shape, arrays["reference_shape"]) or list(reference.size) != meta["reference_size"]:
        raise ValueError("the reference frame does not match its stored layout")
    model.reference_ = reference
    model.mean_shape_ = reference.shape
    model.mean_appearance_ = arrays["mean_appearance"]
    if model.mean_appearance_.shape != (3 * reference.n_pixels,):
        raise ValueError(f"mean appearance has {model.mean_appearance_.size} values for {reference.n_pixels} pixels")
    model.point_index_ = arrays["point_index"].astype(int)
    model.placement_ = arrays["placement"]
    model.backdrop_ = arrays["backdrop"]
    model.head_layer_ = model.head_alpha_ = None
    if meta["version"] >= 3:
        model.head_layer_, model.head_alpha_ = arrays["head_layer"], arrays["head_alpha"]
        if model.head_layer_.shape != model.backdrop_.shape or model.head_alpha_.shape != model.backdrop_.shape[:2]:
            raise ValueError("the backdrop's head layer does not match its plate")
    model.mode_sd_ = arrays["mode_sd"]
    model.training_params_ = arrays["training_params"]
    model.shape_weight_ = float(meta["shape_weight"])
    model.mode_names_ = list(meta["mode_names"])
    model.groups_ = {k: list(v) for k, v in meta["groups"].items()}
    if meta.get("mode_regions") is not None:
        model.mode_regions_ = list(meta["mode_regions"])
    model.stages_ = []
    for i, stage in enumerate(meta["stages"]):
        encoder = arrays[f"stage{i}_encoder"] if stage["encoder"] else None
        model.stages_.append(Stage(stage["rule"], arrays[f"stage{i}_shape"], arrays[f"stage{i}_appearance"], encoder))
    model.shape_modes_ = np.vstack([s.shape_modes for s in model.stages_])
    model.appearance_modes_ = np.vstack([s.appearance_modes for s in model.stages_])
    if model.shape_modes_.shape != (meta["n_modes"], 2 * len(reference.shape)):
        raise ValueError(f"shape modes of shape {model.shape_modes_.shape} do not match {meta['n_modes']} modes")
    if model.appearance_modes_.shape[1] != 3 * reference.n_pixels:
        raise ValueError("appearance modes do not match the reference frame")
    model.encoder_ = joint_encoder(model.shape_modes_, model.appearance_modes_, model.shape_weight_)
    model.laplacian_ = laplacian_operator(model.mean_shape_, triangles)
    model.openings_ = {
        name: triangles_inside(model.mean_shape_, triangles, model.groups_[name])
        for name in OPENINGS
        if name in model.groups_
    }
    model.extension_ = model.teeth_ = None
    if meta["extension"]:
        ext_reference = ReferenceFrame.build(
            arrays["ext_reference_shape"], arrays["ext_triangles"].astype(np.int32), keep_position=True
        )
        model.extension_ = {
            "points": arrays["ext_points"],
            "reference": ext_reference,
            **{k: arrays[f"ext_{k}"] for k in ("shape_mean", "shape_modes", "appearance_mean", "appearance_modes")},
        }
    if meta["teeth"]:
        model.teeth_ = StaticTeeth(
            arrays["teeth_sprites"],
            arrays["teeth_anchors"],
            tuple(meta["teeth_anchor_vertices"]),
            arrays["teeth_cavity"],
            list(meta["teeth_lips_inner"]),
        )
    return model
