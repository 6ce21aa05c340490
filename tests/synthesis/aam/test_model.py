"""The four AAMs built from the small recorded corpus."""

import cv2
import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.aam import AAM, KINDS, TrainingSet, load_model, save_model
from synthesis.aam.evaluation import encode_clips, lip_gap_change, r_squared, region_leakage
from synthesis.corpus import Corpus
from synthesis.errors import ModelFileError, UsageError


@pytest.fixture(scope="module")
def corpus(small_corpus):
    return Corpus.open(small_corpus[0])


@pytest.fixture(scope="module")
def training(corpus):
    return TrainingSet.from_corpus(corpus, 48)


@pytest.fixture(scope="module")
def models(training):
    return {kind: AAM(kind).fit(training) for kind in KINDS}


def test_models_have_the_papers_parameter_layout(models):
    assert models["base"].mode_names_ == [f"mode{i}" for i in range(1, 18)]
    assert models["decomp"].mode_names_[:3] == ["pose1", "pose2", "blink"]
    assert sum(n.startswith("deform") for n in models["decomp"].mode_names_) == 14
    for kind in ("regions", "full"):
        names = models[kind].mode_names_
        assert sum(n.startswith("lower") for n in names) == 8
        assert sum(n.startswith("upper") for n in names) == 6
    assert models["full"].extension_ is not None and models["full"].teeth_ is not None


def test_training_frames_are_spread_over_the_emotions(training, corpus):
    assert len(training.frames) == 48
    assert len(training.rotation) == corpus.clip("rotation")["frames"]


@pytest.mark.parametrize("kind", KINDS)
def test_encode_then_decode_round_trips(models, kind, rng):
    model = models[kind]
    params = rng.standard_normal(model.n_modes) * model.mode_sd_
    shape, appearance = model.decode(params)
    assert_allclose(
        model.encode_normalised(shape.ravel(), appearance.ravel())[0],
        params,
        rtol=1e-6,
        atol=1e-6 * model.mode_sd_.max(),
    )


def test_encode_of_a_training_frame_reconstructs_it_closely(models, training):
    model = models["base"]
    image, landmarks = training.frames.images[0], training.frames.landmarks[0]
    params = model.encode(image, landmarks)
    shape, appearance = model.decode(params)
    target = model.to_model_frame(landmarks[model.point_index_])
    assert np.abs(shape - target).mean() < 0.5  # pixels
    sampled = model.reference_.sample(image, landmarks[model.point_index_])
    assert np.linalg.norm(sampled - appearance, axis=1).mean() < 8  # RGB units


@pytest.mark.slow
def test_pose_modes_track_head_rotation_and_leave_the_mouth_alone(models, corpus):
    model = models["decomp"]
    params, truth = encode_clips(model, corpus, corpus.clips())
    assert r_squared(params[:, :2], truth["yaw"]) >= 0.9
    assert r_squared(params[:, :2], truth["pitch"]) >= 0.9
    for mode in range(2):
        assert lip_gap_change(model, mode) < 1.0
    # the base model's first two modes do not separate pose as cleanly
    base, _ = encode_clips(models["base"], corpus, corpus.clips())
    assert r_squared(base[:, :2], truth["yaw"]) < r_squared(params[:, :2], truth["yaw"])


@pytest.mark.slow
def test_blink_mode_tracks_the_eyelids(models, corpus):
    model = models["decomp"]
    params, truth = encode_clips(model, corpus, corpus.clips("blink"))
    assert r_squared(params[:, [2]], truth["eyelid_closure"]) >= 0.9
    # over the whole corpus no single mode of the base model follows the blinks as well (Fig. 1)
    params, truth = encode_clips(model, corpus, corpus.clips())
    base, _ = encode_clips(models["base"], corpus, corpus.clips())
    best_base = max(r_squared(base[:, [i]], truth["eyelid_closure"]) for i in range(base.shape[1]))
    assert best_base < r_squared(params[:, [2]], truth["eyelid_closure"])


def test_lower_face_modes_do_not_move_the_upper_face(models):
    for kind in ("regions", "full"):
        leakage = region_leakage(models[kind])
        assert leakage["lower_modes_on_upper"] < 1e-9
        assert leakage["upper_modes_on_lower"] < 1e-9


def test_extension_leaves_the_face_model_unchanged(models):
    regions, full = models["regions"], models["full"]
    assert_allclose(full.shape_modes_, regions.shape_modes_)
    assert_allclose(full.appearance_modes_, regions.appearance_modes_)


def test_full_model_reproduces_the_training_hair_outline(models, training):
    full = models["full"]
    ext = full.extension_
    index = training.extension_points
    # eq. (10) fitted on these coefficients: the training frames' hair points come back on average
    predicted = ext["shape_mean"] + full.training_params_ @ ext["shape_modes"]
    frames = training.frames.landmarks
    actual = []
    for points in frames:
        from synthesis.aam.procrustes import apply, similarity

        to_model = similarity(points[full.point_index_], full.mean_shape_)
        actual.append(apply(to_model, points[index]).ravel())
    error = np.abs(predicted - np.array(actual)).reshape(len(frames), -1, 2)
    assert np.linalg.norm(error, axis=2).mean() < 1.5


def test_render_draws_the_face_where_the_landmarks_say(models, training):
    from synthesis.aam.procrustes import similarity

    model = models["regions"]
    image, landmarks = training.frames.images[3], training.frames.landmarks[3]
    params = model.encode(image, landmarks)
    # the frame's own placement: parameters carry no global position, scale or in-plane angle
    placement = similarity(model.mean_shape_, landmarks[model.point_index_])
    frame = model.render(params, placement=placement)
    assert frame.shape == image.shape and frame.dtype == np.uint8
    points = model.landmarks(params, placement)
    assert np.abs(points - landmarks[model.point_index_]).mean() < 1.0
    assert (points > 0).all() and (points < frame.shape[0]).all()
    # inside the face, the rendering resembles the frame it was encoded from more than the mean face does
    import cv2

    mask = np.zeros(frame.shape[:2], np.uint8)
    cv2.fillConvexPoly(mask, cv2.convexHull(points.astype(np.float32)).astype(np.int32), 1)
    face = mask > 0
    target = training.frames.images[3].astype(float)
    error = np.abs(frame.astype(float) - target)[face].mean()
    mean_face = model.render(np.zeros(model.n_modes), placement=placement)
    mean_error = np.abs(mean_face.astype(float) - target)[face].mean()
    assert error < 0.8 * mean_error


def test_full_model_shows_teeth_only_when_the_mouth_opens(models):
    full = models["full"]
    inner = full.groups_["lips_inner"]
    upper, lower = inner[1:6], inner[11:6:-1]
    params = full.training_params_
    gaps = []
    for p in params:
        shape, _ = full.decode(p)
        gaps.append(np.mean(shape[lower, 1] - shape[upper, 1]))
    open_params, shut_params = params[int(np.argmax(gaps))], params[int(np.argmin(gaps))]
    mouth = np.isin(full.reference_.pixel_triangle, full.openings_["lips_inner"])
    opened = full.reconstruct_appearance(open_params)[mouth].mean(1)
    shut = full.reconstruct_appearance(shut_params)[mouth].mean(1)
    # where the lips part, the dark cavity shows; where they close, the lips painted over it do
    assert (opened < 60).mean() > 0.25
    assert (opened < 60).mean() > 3 * (shut < 60).mean()


def test_teeth_fade_in_as_the_lips_part_and_leave_no_rim_when_they_meet(models):
    """Barely parted lips render as the face's own texture (no dark rim of cavity round the
    mouth); a wide opening shows the static teeth; in between they are partly drawn."""
    full = models["full"]
    teeth = full.teeth_
    inner = full.groups_["lips_inner"]
    upper, lower = inner[1:6], inner[11:6:-1]
    shapes = [full.decode(p)[0] for p in full.training_params_]
    gaps = np.array([np.mean(s[lower, 1] - s[upper, 1]) for s in shapes])
    opacities = np.array([teeth.opacity(s) for s in shapes])
    assert np.all(np.diff(opacities[np.argsort(gaps)]) >= -1e-12)  # more open, more teeth
    shut, wide = int(np.argmin(gaps)), int(np.argmax(gaps))
    assert opacities[shut] == 0 and opacities[wide] == 1
    without = models["full"].render(full.training_params_[shut])
    full.teeth_ = None
    try:
        bare = full.render(full.training_params_[shut])
        bare_open = full.render(full.training_params_[wide])
    finally:
        full.teeth_ = teeth
    assert np.array_equal(without, bare)
    assert np.abs(full.render(full.training_params_[wide]).astype(int) - bare_open).max() > 40


@pytest.mark.parametrize("kind", ["base", "full"])
def test_model_files_round_trip_without_pickle(models, training, tmp_path, kind):
    path = tmp_path / f"{kind}.npz"
    save_model(models[kind], path)
    loaded = load_model(path)
    image, landmarks = training.frames.images[2], training.frames.landmarks[2]
    assert_allclose(loaded.encode(image, landmarks), models[kind].encode(image, landmarks))
    assert np.array_equal(
        loaded.render(loaded.encode(image, landmarks)),
        models[kind].render(models[kind].encode(image, landmarks)),
    )
    with np.load(path, allow_pickle=False) as data:
        assert all(data[key].dtype != object for key in data.files)


def test_corrupt_or_foreign_model_files_are_refused(models, tmp_path):
    good = tmp_path / "good.npz"
    save_model(models["base"], good)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[: len(good.read_bytes()) // 2])
    with pytest.raises(ModelFileError, match="not a readable model file"):
        load_model(truncated)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, weights=np.ones(3))
    with pytest.raises(ModelFileError, match="not an AAM model"):
        load_model(foreign)
    text = tmp_path / "text.npz"
    text.write_text("hello")
    with pytest.raises(ModelFileError):
        load_model(text)
    with pytest.raises(UsageError, match="does not exist"):
        load_model(tmp_path / "missing.npz")


def test_model_of_another_format_version_is_refused(models, tmp_path):
    import json

    path = tmp_path / "model.npz"
    save_model(models["base"], path)
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["__meta__"]))
    meta["version"] = 99
    arrays["__meta__"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    with pytest.raises(ModelFileError, match="version 99"):
        load_model(path)


def test_bad_options_name_the_value():
    with pytest.raises(ValueError, match="kind='fancy'"):
        AAM("fancy")
    with pytest.raises(ValueError, match="n_modes=3"):
        AAM("regions", n_modes=3)


def test_a_model_from_before_the_backdrop_layers_loads_with_its_still_backdrop(models, tmp_path):
    import json

    path = tmp_path / "model.npz"
    save_model(models["base"], path)
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files if k not in ("head_layer", "head_alpha")}
    meta = json.loads(str(arrays["__meta__"]))
    meta["version"] = 2
    arrays["__meta__"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    old = load_model(path)
    assert old.backdrop_layers is None and models["base"].backdrop_layers is not None
    from synthesis.aam.fidelity import region_masks

    params = np.zeros(old.n_modes)
    frame = old.render(params)
    height, width = frame.shape[:2]
    face = region_masks(old, params, old.placement_, (width, height))["face"]
    outside = ~cv2.dilate(face.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    assert np.array_equal(frame[outside], old.backdrop_[outside])
    assert not np.array_equal(models["base"].render(params)[outside], old.backdrop_[outside])


def test_the_backdrop_moves_the_hair_with_the_face(models, corpus):
    """A held-out frame rendered back at its own placement: with the head layer, the hair and neck
    follow the face, so the frame is nearer the recording (SSIM over the head) than with the
    plate alone, and the head's outline against the backdrop is no worse than the rest."""
    from synthesis.aam.fidelity import frame_fidelity

    model = models["base"]
    clip = corpus.clips("speech", "test")[0]
    frames, landmarks = corpus.frames(clip), corpus.landmarks(clip)
    layered, still = [], []
    for i in range(0, len(frames), 10):
        layered.append(frame_fidelity(model, frames[i], landmarks[i]))
        layers = model.head_layer_
        model.head_layer_ = None
        try:
            still.append(frame_fidelity(model, frames[i], landmarks[i]))
        finally:
            model.head_layer_ = layers
            model.__dict__.pop("_backdrop_cache", None)
    assert np.mean([f.ssim for f in layered]) > np.mean([f.ssim for f in still]) + 0.02
    assert np.mean([f.bands["backdrop"] for f in layered]) < 0.8 * np.mean([f.bands["backdrop"] for f in still])


@pytest.mark.parametrize("kind", ["base", "full"])
def test_a_clip_s_frames_are_the_frames_render_draws_one_by_one(models, kind, rng):
    """``render_frames`` computes textures and warp geometry for many frames at once; each of its
    frames must be the one ``render`` draws alone, bit for bit (teeth and extension included)."""
    model = models[kind]
    params = rng.normal(0.0, 1.5, (37, len(model.mode_sd_))) * model.mode_sd_  # 37: a batch and a part
    clip = list(model.render_frames(params, 96, batch=16))
    assert len(clip) == len(params)
    for p, frame in zip(params[[0, 15, 16, 36]], [clip[i] for i in (0, 15, 16, 36)], strict=True):
        np.testing.assert_array_equal(frame, model.render(p, 96))
    assert len({frame.tobytes() for frame in clip}) == len(clip)  # every frame its own
