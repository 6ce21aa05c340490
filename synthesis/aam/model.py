"""The active appearance model and its variants (paper section 3, models of section 5).

``base``     Cootes et al.'s combined AAM: one parameter vector drives shape and appearance.
``decomp``   pose modes (3.1) and a blink mode (3.2) separated from the deformation modes.
``regions``  as decomp, with the deformation modes split into upper and lower face (3.3).
``full``     as regions, plus the extended domain (hair, ears, neck; 3.4) and static teeth (3.5).
"""

from __future__ import annotations

import cv2
import numpy as np

from synthesis.aam.backdrop import BackdropLayers
from synthesis.aam.decomposition import (
    AVERAGE,
    LAPLACIAN,
    Stage,
    combined_modes,
    greedy_region_modes,
    least_squares_stage,
    linear_blend,
)
from synthesis.aam.extension import extend_modes
from synthesis.aam.laplacian import laplacian_operator
from synthesis.aam.procrustes import apply, generalised_procrustes, invert, similarity
from synthesis.aam.reference import ReferenceFrame
from synthesis.aam.teeth import StaticTeeth
from synthesis.aam.training import Sample, TrainingSet
from synthesis.geometry import constrained_delaunay, mesh_box, triangle_affines, triangles_inside, warp_into
from synthesis.geometry.warp import rasterise

KINDS = ("base", "decomp", "regions", "full")
OPENINGS = ("eye_left", "eye_right", "lips_inner")


class AAM:
    """An active appearance model.

    Parameters
    ----------
    kind : {"base", "decomp", "regions", "full"}
    n_modes : int
        Total parameters (the paper: 17).
    n_pose, n_blink : int
        Semantic modes of decomp, regions and full (the paper: 2 and 1).
    region_modes : (int, int), optional
        Maximum (lower, upper) region modes; by default 8 and 6 scaled to ``n_modes - 3``.
    band : float
        Half-width of the blending band between regions, in inter-ocular distances.

    Attributes
    ----------
    reference_ : ReferenceFrame
        The mean shape s0 laid out in pixels, and the P pixels of the appearance.
    mean_shape_ : ndarray of shape (V, 2)
    mean_appearance_ : ndarray of shape (3P,)
    shape_modes_ : ndarray of shape (n_modes, 2V)
    appearance_modes_ : ndarray of shape (n_modes, 3P)
    mode_names_ : list of str
    mode_sd_ : ndarray of shape (n_modes,)
        Standard deviation of each parameter over the training frames.
    shape_weight_ : float
    placement_ : ndarray of shape (2, 3)
        Model frame -> image: the mean of the training frames' similarity transforms.
    backdrop_ : ndarray of shape (H, W, 3), uint8
    """

    def __init__(
        self,
        kind: str = "base",
        n_modes: int = 17,
        n_pose: int = 2,
        n_blink: int = 1,
        region_modes: tuple[int, int] | None = None,
        band: float = 0.15,
    ):
        if kind not in KINDS:
            raise ValueError(f"{kind=} must be one of {', '.join(KINDS)}")
        semantic = 0 if kind == "base" else n_pose + n_blink
        if n_modes < semantic + (2 if kind in ("regions", "full") else 1):
            raise ValueError(f"{n_modes=} is too few for a {kind} model with {semantic} pose and blink modes")
        self.kind, self.n_modes, self.n_pose, self.n_blink = kind, n_modes, n_pose, n_blink
        self.region_modes, self.band = region_modes, band

    # ------------------------------------------------------------------ fitting
    def fit(self, data: TrainingSet) -> AAM:
        """Build the model from labelled frames (and the rotation and blink clips)."""
        self.point_index_ = np.asarray(data.face_points)
        self.groups_ = {
            name: _renumber(points, self.point_index_)
            for name, points in data.groups.items()
            if set(points) <= set(self.point_index_.tolist())
        }
        frames = data.frames
        shapes = frames.landmarks[:, self.point_index_]
        mean, transforms = generalised_procrustes(shapes)
        triangles = constrained_delaunay(mean, self._opening_constraints())
        self.reference_ = ReferenceFrame.build(mean, triangles)
        # The model frame is the reference frame's pixel grid: s0 is the mean shape laid out there.
        offset = self.reference_.shape - mean
        self.mean_shape_ = self.reference_.shape
        self.placement_ = np.mean([t @ _translation(-offset[0]) for t in transforms], axis=0)
        self.openings_ = {
            name: triangles_inside(self.mean_shape_, triangles, self.groups_[name])
            for name in OPENINGS
            if name in self.groups_
        }
        norm_shapes, appearances = self._normalise(frames)
        self.mean_appearance_ = appearances.mean(0)
        shape_res = norm_shapes - self.mean_shape_.ravel()
        app_res = appearances - self.mean_appearance_
        self.shape_weight_ = _shape_weight(shape_res, app_res)
        self.laplacian_ = laplacian_operator(self.mean_shape_, triangles)
        self.stages_: list[Stage] = []
        self.mode_names_: list[str] = []
        if self.kind == "base":
            s_modes, a_modes, _ = combined_modes(shape_res, app_res, self.shape_weight_, self.n_modes)
            self._add(
                least_squares_stage(s_modes, a_modes, self.shape_weight_),
                [f"mode{i + 1}" for i in range(len(s_modes))],
            )
        else:
            shape_res, app_res = self._semantic_stages(data, shape_res, app_res)
            self._deformation_stage(shape_res, app_res)
        self.shape_modes_ = np.vstack([s.shape_modes for s in self.stages_])
        self.appearance_modes_ = np.vstack([s.appearance_modes for s in self.stages_])
        self.encoder_ = joint_encoder(self.shape_modes_, self.appearance_modes_, self.shape_weight_)
        self.training_params_ = self.encode_normalised(norm_shapes, appearances)
        self.mode_sd_ = np.maximum(self.training_params_.std(0), 1e-9)
        self._fit_backdrop(data)
        self.teeth_ = self.extension_ = None
        if self.kind == "full":
            self._extend(data, transforms, offset)
            self.teeth_ = StaticTeeth.from_frames(self, frames)
        return self

    def _fit_backdrop(self, data: TrainingSet) -> None:
        """The plate, head layer and alpha around the face (``backdrop.BackdropLayers``), from
        every training frame (the rotation clip's turns tell the head from the world best)."""
        samples = [s for s in (data.frames, data.rotation, data.blink) if s is not None]
        images = np.concatenate([s.images for s in samples])
        points = np.concatenate([s.landmarks[:, self.point_index_] for s in samples])
        placements = np.stack([self.placement_for(p) for p in points])
        height, width = images.shape[1:3]
        face = rasterise(apply(self.placement_, self.mean_shape_), self.reference_.triangles, (width, height)) >= 0
        layers = BackdropLayers.fit(images, placements, self.placement_, face)
        self.backdrop_, self.head_layer_, self.head_alpha_ = layers.plate, layers.head, layers.alpha

    @property
    def pose_modes(self) -> np.ndarray:
        """Indices of the head-pose parameters (``pose1``, ``pose2``; none for ``base``): ndarray of int."""
        return np.array([i for i, name in enumerate(self.mode_names_) if name.startswith("pose")], int)

    @property
    def backdrop_layers(self) -> BackdropLayers | None:
        """The backdrop's layers, or None for a model from before them (its ``backdrop_`` is one
        still frame). Made once (it caches the layers per output size)."""
        if getattr(self, "head_layer_", None) is None:
            return None
        layers = self.__dict__.get("_layers")
        if layers is None or layers.head is not self.head_layer_:
            layers = BackdropLayers(self.backdrop_, self.head_layer_, self.head_alpha_, self.placement_)
            self.__dict__["_layers"] = layers
        return layers

    def _opening_constraints(self):
        pairs = []
        for name in (*OPENINGS, "lips_outer"):
            ring = self.groups_.get(name)
            if ring:
                pairs += [(ring[i], ring[(i + 1) % len(ring)]) for i in range(len(ring))]
        return pairs

    def _add(self, stage: Stage, names: list[str]) -> None:
        self.stages_.append(stage)
        self.mode_names_ += names

    def _normalise(self, sample: Sample):
        """Shapes in the model frame (flattened) and appearances (flattened) of a sample."""
        shapes = sample.landmarks[:, self.point_index_]
        normalised = np.stack([self.to_model_frame(s) for s in shapes]).reshape(len(shapes), -1)
        appearances = np.stack(
            [self.reference_.sample(img, s).ravel() for img, s in zip(sample.images, shapes, strict=True)]
        )
        return normalised, appearances

    def _semantic_stages(self, data: TrainingSet, shape_res, app_res):
        """Pose modes from the rotation clip (eqs. 3-6), then the blink mode (eqs. 7-8)."""
        for name, clip, count, rule in (
            ("pose", data.rotation, self.n_pose, AVERAGE),
            ("blink", data.blink, self.n_blink, LAPLACIAN),
        ):
            if clip is None:
                clip_kind = "rotation" if name == "pose" else "blink"
                raise ValueError(
                    f"a {self.kind} model needs the corpus's {clip_kind} clip for its {name} modes: build it from "
                    "a corpus that has one, or use kind='base'"
                )
            clip_shapes, clip_apps = self._normalise(clip)
            s_clip = clip_shapes - self.mean_shape_.ravel()
            a_clip = clip_apps - self.mean_appearance_
            # What earlier stages explain is removed from the clip before its own modes are found.
            for stage in self.stages_:
                c = stage.coefficients(s_clip, a_clip, self.shape_weight_, self.laplacian_)
                s_clip, a_clip = s_clip - c @ stage.shape_modes, a_clip - c @ stage.appearance_modes
            s_modes, a_modes, _ = combined_modes(s_clip, a_clip, self.shape_weight_, count)
            stage = Stage(rule, s_modes, a_modes)
            self._add(stage, [f"{name}{i + 1}" if count > 1 else name for i in range(count)])
            c = stage.coefficients(shape_res, app_res, self.shape_weight_, self.laplacian_)
            shape_res, app_res = shape_res - c @ s_modes, app_res - c @ a_modes  # eq. (5)
        return shape_res, app_res

    def _deformation_stage(self, shape_res, app_res):
        n_deform = self.n_modes - self.n_pose - self.n_blink
        if self.kind == "decomp":
            s_modes, a_modes, _ = combined_modes(shape_res, app_res, self.shape_weight_, n_deform)
            self._add(
                least_squares_stage(s_modes, a_modes, self.shape_weight_),
                [f"deform{i + 1}" for i in range(len(s_modes))],
            )
            return
        lower, upper = self.region_modes or _split(n_deform)
        weights_v, weights_p = self.region_weights()
        shape_w = np.repeat(weights_v, 2, axis=1)
        app_w = np.repeat(weights_p, 3, axis=1)
        s_modes, a_modes, owners = greedy_region_modes(
            shape_res, app_res, self.shape_weight_, shape_w, app_w, [lower, upper]
        )
        self.mode_regions_ = owners
        counters = {0: 0, 1: 0}
        names = []
        for owner in owners:
            counters[owner] += 1
            names.append(f"{('lower', 'upper')[owner]}{counters[owner]}")
        self._add(least_squares_stage(s_modes, a_modes, self.shape_weight_), names)

    def region_boundary(self) -> tuple[float, float]:
        """The upper/lower boundary on the mean shape (y) and the blending band's half-width."""
        boundary = float(self.mean_shape_[self.groups_["nose_bridge"][2], 1])
        left = self.mean_shape_[self.groups_["eye_left"]].mean(0)
        right = self.mean_shape_[self.groups_["eye_right"]].mean(0)
        return boundary, self.band * float(np.linalg.norm(left - right))

    def region_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """Blending weights (lower, upper) of every vertex (2, V) and every pixel (2, P)."""
        boundary, half = self.region_boundary()
        lower_v = linear_blend(self.mean_shape_[:, 1], boundary, half)
        lower_p = linear_blend(self.reference_.pixels[:, 1].astype(float), boundary, half)
        return np.stack([lower_v, 1 - lower_v]), np.stack([lower_p, 1 - lower_p])

    def _extend(self, data: TrainingSet, transforms, offset):
        """Hair, ears and neck by eq. (10): new modes from the existing coefficients."""
        ext = np.asarray(data.extension_points)
        if not len(ext):
            raise ValueError("a full model needs extension points (hair, ears, neck) in the corpus")
        frames = data.frames
        # Extended points in the model frame of each training image (the face's own similarity).
        ext_shapes = np.stack(
            [
                apply(invert(t @ _translation(-offset[0])), p[ext])
                for t, p in zip(transforms, frames.landmarks, strict=True)
            ]
        )
        all_mean = np.vstack([self.mean_shape_, ext_shapes.mean(0)])
        n_face = len(self.mean_shape_)
        hull = _hull_ring(self.mean_shape_)
        constraints = [(hull[i], hull[(i + 1) % len(hull)]) for i in range(len(hull))]
        triangles = constrained_delaunay(all_mean, constraints)
        outside = np.array([np.any(t >= n_face) for t in triangles])
        # The extension's own reference frame: only the triangles outside the face, so the face
        # model's appearance is untouched.
        # Laid out in the face frame's own coordinates, moved by whole pixels only, so the face frame
        # fits into the extension frame's hole pixel for pixel (one texture image for both).
        shift = np.ceil(np.maximum(0, 2 - all_mean.min(0)))
        reference = ReferenceFrame.build(all_mean + shift, triangles[outside], keep_position=True)
        coefficients = self.training_params_
        shape_mean, shape_modes = extend_modes(ext_shapes.reshape(len(frames), -1), coefficients)
        all_shapes = np.concatenate([frames.landmarks[:, self.point_index_], frames.landmarks[:, ext]], axis=1)
        appearances = np.stack(
            [reference.sample(img, s).ravel() for img, s in zip(frames.images, all_shapes, strict=True)]
        )
        app_mean, app_modes = extend_modes(appearances, coefficients)
        self.extension_ = {
            "points": ext,
            "reference": reference,
            "shape_mean": shape_mean,
            "shape_modes": shape_modes,
            "appearance_mean": app_mean,
            "appearance_modes": app_modes,
        }

    # ------------------------------------------------------------------ using
    def placement_for(self, points: np.ndarray) -> np.ndarray:
        """The model frame -> image similarity (2, 3) of a face whose vertices (V, 2) are ``points``
        (the inverse of the one :meth:`to_model_frame` applies)."""
        return invert(similarity(points, self.mean_shape_))

    def extension_shape(self, params: np.ndarray) -> np.ndarray:
        """The extension's own points (hair, ears, neck) in the model frame for parameters c:
        ndarray (E, 2). Only for ``full``."""
        ext = self.extension_
        return (ext["shape_mean"] + np.asarray(params, float) @ ext["shape_modes"]).reshape(-1, 2)

    def to_model_frame(self, landmarks: np.ndarray) -> np.ndarray:
        """A face's landmarks (V, 2) in the model frame, by the similarity that best fits the mean."""
        return apply(similarity(landmarks, self.mean_shape_), landmarks)

    def encode_normalised(self, shapes: np.ndarray, appearances: np.ndarray, sequential: bool = False) -> np.ndarray:
        """Parameters for model-frame shapes (n, 2V) and appearances (n, 3P): ndarray (n, n_modes).

        By default the parameters minimise the weighted reconstruction error over all modes at
        once, so ``encode(decode(c)) == c``. With ``sequential=True`` they are found stage by stage
        by the paper's rules (eq. 6 for pose, eq. 7 for blink, then the deformation modes), as the
        model was built; the semantic modes are not orthogonal, so the two differ slightly.
        """
        s = np.atleast_2d(shapes) - self.mean_shape_.ravel()
        a = np.atleast_2d(appearances) - self.mean_appearance_
        if not sequential:
            # The encoder's shape and appearance columns apart: stacking the (n, 2V + 3P) input
            # first copied every frame's appearance and took longer than both products.
            split = s.shape[1]
            return (self.shape_weight_ * s) @ self.encoder_[:, :split].T + a @ self.encoder_[:, split:].T
        out = []
        for stage in self.stages_:
            c = stage.coefficients(s, a, self.shape_weight_, self.laplacian_)
            s, a = s - c @ stage.shape_modes, a - c @ stage.appearance_modes
            out.append(c)
        return np.hstack(out)

    def encode(self, image: np.ndarray, landmarks: np.ndarray) -> np.ndarray:
        """Parameters c of a frame with known landmarks.

        Parameters
        ----------
        image : ndarray of shape (H, W, 3)
        landmarks : ndarray of shape (n_points, 2)
            All of the corpus's points, or just the model's V vertices.

        Returns
        -------
        ndarray of shape (n_modes,)
        """
        points = landmarks[self.point_index_] if len(landmarks) != len(self.mean_shape_) else landmarks
        shape = self.to_model_frame(points).ravel()
        appearance = self.reference_.sample(image, points).ravel()
        return self.encode_normalised(shape, appearance)[0]

    def decode(self, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Shape (V, 2) in the model frame and appearance (P, 3) for parameters c (eqs. 1-2)."""
        params = np.asarray(params, float)
        shape = self.mean_shape_.ravel() + params @ self.shape_modes_
        appearance = self.mean_appearance_ + params @ self.appearance_modes_
        return shape.reshape(-1, 2), appearance.reshape(-1, 3)

    def reconstruct_appearance(self, params: np.ndarray) -> np.ndarray:
        """The generated appearance on the reference frame (P, 3), teeth included for ``full``."""
        shape, appearance = self.decode(params)
        if self.teeth_ is not None:
            appearance = self.teeth_.fill_reference(self, shape, appearance)
        return appearance

    def render(
        self,
        params: np.ndarray,
        size: tuple[int, int] | int | None = None,
        placement: np.ndarray | None = None,
        texture: np.ndarray | None = None,
    ) -> np.ndarray:
        """An RGB frame for parameters c.

        Parameters
        ----------
        params : ndarray of shape (n_modes,)
        size : (width, height) or int, optional
            Defaults to the training frames' size; the backdrop is resized to it.
        placement : ndarray of shape (2, 3), optional
            Model frame -> image; defaults to ``placement_`` (scaled with ``size``).
        texture : ndarray, optional
            This frame's row of :meth:`textures`, when it was computed for many frames at once.

        Returns
        -------
        ndarray of shape (height, width, 3), uint8
        """
        backdrop, backdrop_float, scale = self._backdrop(size, placement)
        if placement is None:
            placement = self.placement_ * scale
        params = np.asarray(params, float)
        if texture is None:
            texture = self.textures(params[None])[0]
        shapes, meshes, affines = self._frame_geometry(params[None], placement)
        return self._compose(backdrop, backdrop_float, texture, shapes[0], meshes[0], affines[0], placement)

    def _frame_geometry(self, params: np.ndarray, placement: np.ndarray):
        """What the warp of each of many frames needs, in one pass: the model-frame shapes
        (n, V, 2), the meshes the texture is warped onto in the image (n, V', 2), and their
        triangles' affine maps back onto the texture (n, n_triangles, 2, 3)."""
        shapes = (self.mean_shape_.ravel() + params @ self.shape_modes_).reshape(len(params), -1, 2)
        image_shapes = apply(placement, shapes)
        if self.extension_ is None:
            meshes = image_shapes
        else:
            # Face and extension in one warp, from an atlas holding both reference frames: they
            # share the face outline, so one pass also leaves no seam between them.
            ext = self.extension_
            extension = (ext["shape_mean"] + params @ ext["shape_modes"]).reshape(len(params), -1, 2)
            meshes = np.concatenate([image_shapes, image_shapes, apply(placement, extension)], axis=1)
        basis = self._texture_basis()
        return shapes, meshes, triangle_affines(np.asarray(basis["src"], float), meshes, basis["triangles"])

    def _compose(self, backdrop, backdrop_float, texture, shape, dst, affines, placement) -> np.ndarray:
        """One frame: the texture warped onto ``dst`` over the backdrop, the teeth inside the lips."""
        basis = self._texture_basis()
        frame = backdrop.copy()
        # Only the box warp_into paints is composited in floating point; the rest of the frame is
        # the backdrop as it is.
        box = mesh_box(dst, frame.shape[:2])
        if box is None:
            return frame
        x0, y0, x1, y1 = box
        region = backdrop_float[y0:y1, x0:x1].copy()
        origin = np.array([x0, y0], float)
        warp_into(region, texture, basis["src"], dst - origin, basis["triangles"], affines=_shifted(affines, origin))
        if self.teeth_ is not None:
            # The teeth over the face's own mouth texture, inside the inner lips only and in
            # proportion to how far the lips are apart (StaticTeeth.opacity).
            to_region = placement.copy()
            to_region[:, 2] -= origin
            self.teeth_.paint(region, shape, to_region)
        # Negative values (extrapolated appearance) clip to 0 first; convertScaleAbs then rounds and
        # saturates at 255 in one pass.
        frame[y0:y1, x0:x1] = cv2.convertScaleAbs(cv2.max(region, 0.0))
        return frame

    def textures(self, params: np.ndarray) -> np.ndarray:
        """The rendering textures of many frames: ndarray of shape (n, h, w, 3), float32.

        The texture is linear in the parameters (the ring of edge pixels included), so a batch is
        one matrix product, which reads the mode images once for all its frames rather than once
        per frame (a frame's product alone is bound by memory, not arithmetic).
        """
        basis = self._texture_basis()
        params = np.atleast_2d(np.asarray(params, np.float32))
        flat = params @ basis["modes_flat"]
        flat += basis["mean"].reshape(1, -1)
        return flat.reshape(len(params), *basis["mean"].shape)

    def render_frames(self, params: np.ndarray, size=None, batch: int = 32):
        """Frames for a sequence of parameters (n, n_modes), one at a time: textures and warp
        geometry in batches (one matrix product and one pass of small-array arithmetic for many
        frames), the pixels frame by frame; each frame is the one :meth:`render` gives."""
        params = np.asarray(params, float)
        backdrop, backdrop_float, scale = self._backdrop(size)
        placement = self.placement_ * scale
        for start in range(0, len(params), batch):
            chunk = params[start : start + batch]
            geometry = zip(self.textures(chunk), *self._frame_geometry(chunk, placement), strict=True)
            for texture, shape, mesh, affines in geometry:
                yield self._compose(backdrop, backdrop_float, texture, shape, mesh, affines, placement)

    def _backdrop(self, size=None, placement: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float]:
        """The backdrop of a frame at an output size with its face at ``placement`` (None: the
        model's own, scaled): uint8 (H, W, 3), float32 (H, W, 3), and the scale from the training
        frames' size. Cached per size at the model's own placement, which every frame of a
        synthesised clip uses (head pose is in the parameters)."""
        if size is None:
            size = (self.backdrop_.shape[1], self.backdrop_.shape[0])
        width, height = (int(size), int(size)) if np.isscalar(size) else (int(size[0]), int(size[1]))
        scale = width / self.backdrop_.shape[1]
        layers = self.backdrop_layers
        if placement is not None and layers is not None:
            return (*layers.compose_frame(placement, (width, height)), scale)
        cache = self.__dict__.setdefault("_backdrop_cache", {})
        if (width, height) not in cache:
            if layers is not None:
                cache[(width, height)] = (*layers.compose_frame(None, (width, height)), scale)
            else:
                backdrop = self.backdrop_
                if (width, height) != (backdrop.shape[1], backdrop.shape[0]):
                    backdrop = cv2.resize(backdrop, (width, height), interpolation=cv2.INTER_AREA)
                cache[(width, height)] = (backdrop, backdrop.astype(np.float32), scale)
        return cache[(width, height)]

    def _texture_basis(self) -> dict:
        """The rendering texture as images: mean (h, w, 3) and one image per mode (M, h, w, 3),
        float32, with the source mesh they are laid out on. For ``full`` the face frame and the
        extension frame are stacked in one atlas (face on top)."""
        if getattr(self, "_basis_cache", None) is not None:
            return self._basis_cache
        face = self.reference_
        vectors = [self.mean_appearance_, *self.appearance_modes_]
        if self.extension_ is None:
            images = [face.to_image(v) for v in vectors]
            src, triangles = face.shape, face.triangles
        else:
            # The face frame sits in the extension frame's hole, offset by whole pixels: one image,
            # and bilinear sampling across the face outline reads the true neighbouring texture.
            ext = self.extension_
            ext_ref = ext["reference"]
            shift = np.round(ext_ref.shape[0] - face.shape[0]).astype(int)
            width, height = ext_ref.size
            ext_pixels = np.zeros((height, width), bool)
            ext_pixels[ext_ref.pixels[:, 1], ext_ref.pixels[:, 0]] = True
            fw, fh = face.size
            face_box = (slice(shift[1], shift[1] + fh), slice(shift[0], shift[0] + fw))
            ext_vectors = [ext["appearance_mean"], *ext["appearance_modes"]]
            images = []
            for face_vector, ext_vector in zip(vectors, ext_vectors, strict=True):
                atlas = ext_ref.to_image(ext_vector)
                face_image = face.to_image(face_vector)  # its pixels and their ring
                # the face's ring only where the extension has no pixel of its own
                ring = (face_image != 0).any(axis=2) & ~ext_pixels[face_box]
                atlas[face_box][ring] = face_image[ring]
                atlas[face.pixels[:, 1] + shift[1], face.pixels[:, 0] + shift[0]] = face_vector.reshape(-1, 3)
                images.append(atlas)
            src = np.vstack([face.shape + shift, ext_ref.shape])
            triangles = np.vstack([face.triangles, ext_ref.triangles + len(face.shape)])
        stack = np.stack(images).astype(np.float32)
        self._basis_cache = {
            "mean": stack[0],
            "modes_flat": stack[1:].reshape(len(stack) - 1, -1),
            "src": src,
            "triangles": triangles,
        }
        return self._basis_cache

    def landmarks(self, params: np.ndarray, placement: np.ndarray | None = None) -> np.ndarray:
        """The model's vertices in the image for parameters c: ndarray of shape (V, 2)."""
        shape, _ = self.decode(params)
        return apply(self.placement_ if placement is None else placement, shape)


def joint_encoder(shape_modes: np.ndarray, appearance_modes: np.ndarray, shape_weight: float) -> np.ndarray:
    """Pseudo-inverse of the weighted, stacked modes: ndarray of shape (n_modes, 2V + 3P)."""
    return np.linalg.pinv(np.hstack([shape_weight * shape_modes, appearance_modes]).T)


def _renumber(points: list[int], index: np.ndarray) -> list[int]:
    lookup = {int(p): i for i, p in enumerate(index)}
    return [lookup[p] for p in points]


def _translation(delta) -> np.ndarray:
    """A (3, 3)-compatible (2, 3) matrix for translating by ``delta`` before a transform."""
    return np.array([[1.0, 0, delta[0]], [0, 1.0, delta[1]], [0, 0, 1.0]])


def _shape_weight(shape_res, app_res) -> float:
    from synthesis.aam.pca import shape_weight

    return shape_weight(float(np.sum(shape_res.var(0))), float(np.sum(app_res.var(0))))


def _split(n_deform: int) -> tuple[int, int]:
    """The paper's 8 lower and 6 upper modes, scaled to other totals."""
    lower = int(round(n_deform * 8 / 14))
    lower = min(max(lower, 1), n_deform - 1)
    return lower, n_deform - lower


def _hull_ring(points: np.ndarray) -> list[int]:
    from scipy.spatial import ConvexHull

    return [int(i) for i in ConvexHull(points).vertices]


def _shifted(affines: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Maps from image points (n_triangles, 2, 3) as maps from points relative to ``origin``."""
    out = affines.copy()
    out[:, :, 2] += out[:, :, :2] @ origin
    return out
