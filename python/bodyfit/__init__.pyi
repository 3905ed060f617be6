"""Type stubs of the bodyfit Python package (units: mm, radians)."""

from typing import Any, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

class BodyfitError(ValueError):
    """Bad input (the message names the argument or file and the problem), or a fit that
    cannot be made (e.g. no person found in a frame)."""

PoseDict = Mapping[str, Any]
"""A pose as params.json holds it: ``rotation`` (3, axis-angle about the root joint, rad),
``translation`` (3, mm), ``angles`` (one per non-root joint, rad), optional ``scale``."""

class Model:
    """A body model: PCA shape space over vertex coordinates and linear blend skinning."""

    @property
    def path(self) -> str:
        """Where it was read from: a ``.npz`` file or ``builtin:NAME``."""
    @property
    def n_vertices(self) -> int: ...
    @property
    def n_components(self) -> int: ...
    @property
    def n_pose(self) -> int:
        """Pose values: rotation 3 + translation 3 + one angle per non-root joint."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def faces(self) -> npt.NDArray[np.int64]:
        """``(F, 3)`` triangles, 0-based, counter-clockwise seen from outside."""
    @property
    def eigenvalues(self) -> npt.NDArray[np.float64]:
        """``(D,)`` shape variances, mm²."""
    @property
    def landmarks(self) -> dict[str, int]:
        """Landmark name -> vertex index."""
    def pose(
        self,
        shape: Optional[Sequence[float]] = None,
        pose: Optional[Union[PoseDict, Sequence[float]]] = None,
        scale: Optional[float] = None,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
        """Pose the model: ``shape`` (K <= D coefficients, mm along unit eigenvectors;
        default the mean), ``pose`` (a params.json pose dict or ``[rotation(3),
        translation(3), angles]``; default the zero pose), ``scale`` (overrides the pose's).
        Returns ``(vertices (N, 3) mm, faces (F, 3))``."""

def load_model(path: Optional[str] = None) -> Model:
    """Load a model: a ``.npz`` file, ``builtin:broad`` or ``builtin:narrow``; default the
    built-in broad model (the command line's default)."""

class Reconstruction(TypedDict):
    fit_front: npt.NDArray[np.float64]
    """``(N, 3)`` the body posed in the front frame's camera frame (x right, y down, z forward), mm."""
    fit_back: npt.NDArray[np.float64]
    """``(N, 3)`` the body posed in the back frame's camera frame, mm."""
    standard: npt.NDArray[np.float64]
    """``(N, 3)`` the body in the model's standard posture (zero pose, fitted scale), mm."""
    faces: npt.NDArray[np.int64]
    shape: npt.NDArray[np.float64]
    """``(K,)`` shape coefficients, mm along unit eigenvectors."""
    scale: float
    poses: dict[str, dict[str, Any]]
    """``{"front": pose, "back": pose}``, params.json's layout."""
    measurements: dict[str, float]
    """ISO 7250-1 measurements, mm (the keys of measurements.json)."""
    warnings: list[str]
    report: dict[str, Any]
    """Points kept, noise, fit stages (the command line's report.json without paths and timings)."""

def reconstruct(
    front: npt.ArrayLike,
    back: npt.ArrayLike,
    K: npt.ArrayLike,
    depth_scale: float = 1000.0,
    model: Optional[Union[Model, str]] = None,
    components: int = 0,
    fit_components: int = 100,
    mask_front: Optional[npt.ArrayLike] = None,
    mask_back: Optional[npt.ArrayLike] = None,
    up: Optional[npt.ArrayLike] = None,
) -> Reconstruction:
    """A body from a front and a back depth frame (``bodyfit reconstruct``).

    ``front``, ``back``: ``(height, width)`` arrays, uint16 at ``depth_scale`` units per
    metre (0 = no reading) or float in metres (NaN or 0 = no reading). ``K``: the 3x3 camera
    matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`` in pixels. ``model``: a Model, a path,
    or None for the built-in broad model. ``components``/``fit_components``: as the command
    line's flags. ``mask_front``/``mask_back``: person masks of the frame's shape (non-zero =
    person) that replace the person search. ``up``: the person's up ``(x, y, z)`` in the
    camera's frame (x right, y down, z forward), for frames without a floor in view, as the
    command line's ``--up``."""

class Registration(TypedDict):
    vertices: npt.NDArray[np.float64]
    """``(N, 3)`` the registered template, mm."""
    initial: npt.NDArray[np.float64]
    """``(N, 3)`` its S-SCAPE initialisation, mm."""
    faces: npt.NDArray[np.int64]
    affines: npt.NDArray[np.float64]
    """``(N, 3, 4)`` per-vertex affines, ``v = A [p; 1]`` with p the initial vertex."""
    report: dict[str, Any]

def register(
    points: npt.ArrayLike,
    normals: Optional[npt.ArrayLike] = None,
    landmarks: Optional[Mapping[str, Sequence[float]]] = None,
    template: Optional[str] = None,
) -> Registration:
    """Register a scan (``bodyfit register`` with its default options): ``points`` ``(M, 3)``
    mm, ``normals`` ``(M, 3)`` (estimated when None; NaN or zero rows repaired), landmarks
    by CAESAR name in mm; ``template`` a model path (default ``builtin:narrow``)."""

def measure(vertices: npt.ArrayLike, model: Optional[str] = None) -> dict[str, Any]:
    """ISO 7250-1 measurements (mm, floats by name) of a body in the model's topology and
    standard posture, with ``ansur`` (ANSUR II's definitions) and ``warnings`` (list of str,
    also issued with :mod:`warnings`): vertices in metres or centimetres are scaled to mm and
    a body turned from the model's frame (z up) is turned into it, each with a warning; a
    shuffled vertex order or NaN vertices raise :class:`BodyfitError`."""
