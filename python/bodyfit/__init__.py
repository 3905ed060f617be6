"""bodyfit: statistical 3D human body shape spaces (S-SCAPE) and body reconstruction from
depth sensors, from Python with numpy arrays.

The functions call the same Rust library operations as the ``bodyfit`` command line, so a
body reconstructed here is the body ``bodyfit reconstruct`` writes. Units: millimetres and
radians; meshes are ``(N, 3)`` float64 vertex arrays with ``(F, 3)`` int64 faces.

>>> import bodyfit
>>> model = bodyfit.load_model()            # the built-in broad model
>>> vertices, faces = model.pose()          # its mean in the zero pose

Errors raise :class:`BodyfitError` (a ``ValueError``) with the command line's messages.
"""

from ._bodyfit import BodyfitError, Model, load_model, measure, reconstruct, register, __version__

__all__ = ["BodyfitError", "Model", "load_model", "measure", "reconstruct", "register", "__version__"]
