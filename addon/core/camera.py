# SPDX-License-Identifier: GPL-3.0-or-later
"""Camera rays exactly as Blender's render camera casts them, one per pixel centre.

The formula (checked against bpy_extras.object_utils.world_to_camera_view) is in
DESIGN.md. Directions are R @ (x, y, -1) and are not normalised, so t along a ray is the
distance along the view axis and the clip range is simply tmin = clip_start, tmax = clip_end.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraParams:
    type: str = "PERSP"          # PERSP or ORTHO
    lens: float = 50.0           # mm
    sensor_width: float = 36.0   # mm
    sensor_height: float = 24.0  # mm
    sensor_fit: str = "AUTO"     # AUTO, HORIZONTAL, VERTICAL
    shift_x: float = 0.0
    shift_y: float = 0.0
    ortho_scale: float = 7.0
    clip_start: float = 0.1
    clip_end: float = 1000.0
    resolution_x: int = 1920
    resolution_y: int = 1080
    resolution_percentage: int = 100
    pixel_aspect_x: float = 1.0
    pixel_aspect_y: float = 1.0

    def __post_init__(self):
        if self.type not in ("PERSP", "ORTHO"):
            raise ValueError(f"camera type {self.type!r} is not supported (only PERSP and ORTHO)")
        if self.sensor_fit not in ("AUTO", "HORIZONTAL", "VERTICAL"):
            raise ValueError(f"sensor_fit must be AUTO, HORIZONTAL or VERTICAL, got {self.sensor_fit!r}")
        w, h = self.size
        if w < 1 or h < 1:
            raise ValueError(f"render size {w}x{h} is empty (resolution or percentage too small)")
        if self.pixel_aspect_x <= 0 or self.pixel_aspect_y <= 0:
            raise ValueError("pixel aspect must be positive")
        if self.type == "PERSP" and self.lens <= 0:
            raise ValueError("lens must be positive")
        if self.clip_start < 0 or self.clip_end <= self.clip_start:
            raise ValueError(f"clip range [{self.clip_start}, {self.clip_end}] is empty")

    @property
    def size(self):
        pct = int(self.resolution_percentage)
        return int(self.resolution_x) * pct // 100, int(self.resolution_y) * pct // 100

    def frame(self):
        """(pixel size, viewfac, ycor): the camera-plane geometry shared by rays and culling."""
        w, h = self.size
        ycor = self.pixel_aspect_y / self.pixel_aspect_x
        fit = self.sensor_fit
        if fit == "AUTO":
            fit = "HORIZONTAL" if self.pixel_aspect_x * w >= self.pixel_aspect_y * h else "VERTICAL"
        viewfac = float(w) if fit == "HORIZONTAL" else ycor * h
        sensor = self.sensor_height if self.sensor_fit == "VERTICAL" else self.sensor_width
        if self.type == "ORTHO":
            pix = self.ortho_scale / viewfac
        else:
            pix = sensor / self.lens / viewfac
        return pix, viewfac, ycor

    def plane_bounds(self):
        """(xmin, xmax, ymin, ymax) of the frame on the plane z = -1 (PERSP) or z = 0 (ORTHO)."""
        w, h = self.size
        pix, viewfac, ycor = self.frame()
        x0 = (-w / 2 + self.shift_x * viewfac) * pix
        y0 = (-ycor * h / 2 + self.shift_y * viewfac) * pix
        return x0, x0 + w * pix, y0, y0 + ycor * h * pix


def rotation_location(matrix_world):
    """Blender's render camera ignores object scale: orthonormalise the 3x3 part."""
    m = np.asarray(matrix_world, dtype=np.float64)
    if m.shape != (4, 4):
        raise ValueError(f"matrix_world must be 4x4, got {m.shape}")
    r = m[:3, :3]
    norms = np.linalg.norm(r, axis=0)
    if np.any(norms == 0) or not np.all(np.isfinite(r)):
        raise ValueError("camera matrix has a zero or non-finite axis")
    return r / norms, m[:3, 3].copy()


def camera_space_samples(params, pixels_x=None, pixels_y=None):
    """Camera-space (x, y) of every pixel centre, row-major from the bottom-left: (H*W,) each."""
    w, h = params.size
    pix, viewfac, ycor = params.frame()
    px = np.arange(w, dtype=np.float64) if pixels_x is None else np.asarray(pixels_x, np.float64)
    py = np.arange(h, dtype=np.float64) if pixels_y is None else np.asarray(pixels_y, np.float64)
    x = (px + 0.5 - w / 2 + params.shift_x * viewfac) * pix
    y = ((py + 0.5) * ycor - ycor * h / 2 + params.shift_y * viewfac) * pix
    gx, gy = np.meshgrid(x, y)
    return gx.ravel(), gy.ravel()


def camera_rays(params, matrix_world):
    """Origins and directions (float32, (H*W, 3)) plus (tmin, tmax); pixel (px, py) is row
    py*W + px with (0, 0) at the bottom-left as in Blender's images."""
    rot, loc = rotation_location(matrix_world)
    x, y = camera_space_samples(params)
    n = x.size
    if params.type == "ORTHO":
        local_o = np.stack([x, y, np.zeros(n)], axis=1)
        origins = local_o @ rot.T + loc
        directions = np.broadcast_to(rot @ np.array([0.0, 0.0, -1.0]), (n, 3))
    else:
        local_d = np.stack([x, y, -np.ones(n)], axis=1)
        origins = np.broadcast_to(loc, (n, 3))
        directions = local_d @ rot.T
    return (np.ascontiguousarray(origins, np.float32), np.ascontiguousarray(directions, np.float32),
            float(params.clip_start), float(params.clip_end))


def project_points(params, matrix_world, points):
    """World points -> (x_ndc, y_ndc, depth) like world_to_camera_view: x, y in [0, 1] across
    the frame, depth along the view axis (negative behind the camera)."""
    rot, loc = rotation_location(matrix_world)
    p = (np.asarray(points, np.float64) - loc) @ rot
    depth = -p[:, 2]
    xmin, xmax, ymin, ymax = params.plane_bounds()
    with np.errstate(divide="ignore", invalid="ignore"):
        if params.type == "ORTHO":
            xs, ys = p[:, 0], p[:, 1]
        else:
            xs, ys = p[:, 0] / depth, p[:, 1] / depth
    return (xs - xmin) / (xmax - xmin), (ys - ymin) / (ymax - ymin), depth


def in_frame(params, matrix_world, points):
    """True where a point lies inside the rendered frame and the clip range."""
    x, y, depth = project_points(params, matrix_world, points)
    return ((x >= 0) & (x <= 1) & (y >= 0) & (y <= 1)
            & (depth >= params.clip_start) & (depth <= params.clip_end))


def box_outside_frustum(params, matrix_world, corners):
    """True when all 8 world-space corners of a box are on the outer side of one frustum plane
    (conservative: a box that straddles a corner of the frustum is kept)."""
    rot, loc = rotation_location(matrix_world)
    p = (np.asarray(corners, np.float64) - loc) @ rot
    depth = -p[:, 2]
    if np.all(depth < params.clip_start) or np.all(depth > params.clip_end):
        return True
    xmin, xmax, ymin, ymax = params.plane_bounds()
    scale = np.ones_like(depth) if params.type == "ORTHO" else depth
    x, y = p[:, 0], p[:, 1]
    # Planes x = xmin*depth etc. (PERSP) or x = xmin (ORTHO); no division, so points behind
    # the camera are handled by the sign of depth.
    return bool(np.all(x < xmin * scale) or np.all(x > xmax * scale)
                or np.all(y < ymin * scale) or np.all(y > ymax * scale))
