"""Cameras: named views, auto-framing, and the projection of vertices to pixels.

World frame: the mesh's own axes with ``up`` (``"y"``, the OBJ/glTF convention, or ``"z"``)
pointing up. A view is an azimuth and an elevation in degrees: azimuth 0 looks at the front
of the mesh (the camera on +Z for Y-up, on -Y for Z-up), 90 at its right side (camera on +X),
elevation 90 straight down from above.

Pixels: ``x`` to the right, ``y`` down; pixel ``(i, j)`` (column, row) has its centre at
``(i + 0.5, j + 0.5)``.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: named views as (azimuth, elevation) in degrees
VIEWS = {
    "front": (0.0, 0.0),
    "back": (180.0, 0.0),
    "side": (90.0, 0.0),
    "right": (90.0, 0.0),
    "left": (-90.0, 0.0),
    "top": (0.0, 90.0),
    "bottom": (0.0, -90.0),
    "three-quarter": (35.0, 25.0),
}

#: the views of ``--view grid``
GRID_VIEWS = ("front", "side", "top", "three-quarter")


def parse_view(text):
    """A view name or ``"AZIMUTH,ELEVATION"`` (degrees) as ``(azimuth, elevation)``.

    Raises
    ------
    InputError
        Unknown name, or numbers that do not parse or an elevation outside [-90, 90].
    """
    key = str(text).strip().lower()
    if key in VIEWS:
        return VIEWS[key]
    try:
        az, el = (float(t) for t in key.split(","))
    except ValueError:
        raise InputError(f"unknown view {text!r} (use one of {', '.join(VIEWS)}, 'grid', "
                         "or AZIMUTH,ELEVATION in degrees)") from None
    if not (np.isfinite(az) and np.isfinite(el) and -90 <= el <= 90):
        raise InputError(f"view {text!r}: azimuth must be finite and elevation within [-90, 90]")
    return az, el


@dataclass
class Camera:
    """A pinhole (or orthographic) camera framed on a mesh.

    Attributes
    ----------
    eye : (3,) float64
        Camera position (for an orthographic camera: a point behind the whole mesh).
    right, up, forward : (3,) float64
        Orthonormal camera axes (``forward`` points into the scene).
    scale : float
        Pixels per unit of the image plane (``x / z`` for perspective, ``x`` for orthographic).
    center : (2,) float64
        Image-plane point shown at the centre of the image.
    width, height : int
        Image size in pixels.
    ortho : bool
    """

    eye: np.ndarray
    right: np.ndarray
    up: np.ndarray
    forward: np.ndarray
    scale: float
    center: np.ndarray
    width: int
    height: int
    ortho: bool = False

    def camera_coordinates(self, V):
        """Vertices in camera axes, (n, 3): right, up, depth along `forward`."""
        D = np.asarray(V, dtype=np.float64) - self.eye
        return np.stack([D @ self.right, D @ self.up, D @ self.forward], axis=1)

    def project(self, V):
        """Pixel positions, a screen-affine depth key, and the perspective weights of vertices.

        Returns
        -------
        P : (n, 2) float64
            Pixel coordinates (x right, y down).
        key : (n,) float64
            Depth, affine in screen space, non-negative, smaller is nearer: ``1 - zmin / z``
            for perspective (``1/z`` is what interpolates linearly on the screen), the
            normalized distance for orthographic.
        q : (n,) float64
            ``1 / z`` (perspective) or ones: attribute ``a`` interpolates perspective-correctly
            as ``sum(b q a) / sum(b q)`` with ``b`` the screen-space barycentric coordinates.
        """
        C = self.camera_coordinates(V)
        z = C[:, 2]
        if self.ortho:
            s = C[:, :2]
            q = np.ones(len(C))
            lo = float(z.min()) if len(z) else 0.0
            span = float(np.ptp(z)) if len(z) else 0.0
            key = (z - lo) / max(span, 1e-12 * (1.0 + abs(lo)))
        else:
            z = np.maximum(z, 1e-12)
            s = C[:, :2] / z[:, None]
            q = 1.0 / z
            key = 1.0 - (float(z.min()) if len(z) else 1.0) * q
        P = np.empty((len(C), 2))
        P[:, 0] = self.width / 2 + self.scale * (s[:, 0] - self.center[0])
        P[:, 1] = self.height / 2 - self.scale * (s[:, 1] - self.center[1])
        return P, np.maximum(key, 0.0), q


def view_axes(azimuth, elevation, up="y"):
    """Camera axes (right, up, forward) for a view, in world coordinates.

    The right axis follows the azimuth alone, so views straight from above or below stay
    well defined (the front of the mesh then shows at the bottom of the top view).
    """
    az, el = np.radians(azimuth), np.radians(elevation)
    # in a Y-up frame: x right, y up, z towards the front camera
    to_eye = np.array([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)])
    right = np.array([np.cos(az), 0.0, -np.sin(az)])
    forward = -to_eye
    cam_up = np.cross(right, forward)
    if up == "z":
        # Y-up (x, y, z) -> Z-up (x, -z, y): front camera on -Y, up +Z
        M = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
        right, cam_up, forward = M @ right, M @ cam_up, M @ forward
    elif up != "y":
        raise InputError(f"unknown up axis {up!r} (use y or z)")
    return right, cam_up / np.linalg.norm(cam_up), forward


def frame(V, width, height, view=(35.0, 25.0), up="y", ortho=False, fov=30.0, margin=0.05):
    """A camera looking at the points `V` from `view`, framed so they fill the image.

    The camera sits on the view direction at the distance that shows the bounding sphere in
    a vertical field of view of `fov` degrees; the image is then zoomed and shifted so the
    projected points fill ``1 - margin`` of the limiting image side, centred.

    Parameters
    ----------
    V : (n, 3) float64
        Points to frame (the mesh's vertices).
    width, height : int
        Image size in pixels.
    view : (azimuth, elevation) in degrees
    up : {"y", "z"}
    ortho : bool
        Orthographic projection (parallel rays along the view direction).
    fov : float
        Vertical field of view in degrees (perspective only; sets the camera distance).
    margin : float
        Fraction of the image left empty around the mesh (0: the mesh touches the border).

    Returns
    -------
    Camera
    """
    V = np.asarray(V, dtype=np.float64)
    right, cam_up, forward = view_axes(view[0], view[1], up)
    lo, hi = V.min(axis=0), V.max(axis=0)
    c = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-12)
    dist = radius / np.sin(np.radians(fov) / 2)
    if ortho:
        dist = 2 * radius  # anywhere behind the mesh: depth only orders the faces
    eye = c - dist * forward
    cam = Camera(eye=eye, right=right, up=cam_up, forward=forward, scale=1.0, center=np.zeros(2),
                 width=int(width), height=int(height), ortho=bool(ortho))
    C = cam.camera_coordinates(V)
    s = C[:, :2] if ortho else C[:, :2] / np.maximum(C[:, 2:], 1e-12)
    slo, shi = s.min(axis=0), s.max(axis=0)
    ext = np.maximum(shi - slo, 1e-12)
    cam.center = (slo + shi) / 2
    cam.scale = float(min(width / ext[0], height / ext[1]) * (1.0 - margin))
    return cam
