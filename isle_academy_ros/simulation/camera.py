"""The endoscope's pinhole model: intrinsics, and whether a point is in its view.

Pure (numpy only). The camera frame is ``ECM_tip`` in the optical convention: z along
the view, x image-right, y image-down; pixels (u right, v down) from the top-left
corner; lengths in m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ['CameraModel', 'camera_from_parameters']


@dataclass(frozen=True)
class CameraModel:
    """``width`` × ``height`` pixels, vertical field of view ``fov_y_deg``, square
    pixels, the principal point at the image centre; depth range ``near_m``..``far_m``."""
    width: int = 320
    height: int = 240
    fov_y_deg: float = 60.0
    near_m: float = 0.002
    far_m: float = 1.0

    def __post_init__(self):
        if self.width < 1 or self.height < 1:
            raise ValueError(f'image size must be positive, got {self.width}×{self.height}')
        if not 1.0 <= self.fov_y_deg <= 170.0:
            raise ValueError(f'fov_y_deg must be in 1..170, got {self.fov_y_deg}')
        if not 0.0 < self.near_m < self.far_m:
            raise ValueError(f'need 0 < near_m < far_m, got {self.near_m}, {self.far_m}')

    @property
    def focal_px(self) -> float:
        return (self.height / 2.0) / math.tan(math.radians(self.fov_y_deg) / 2.0)

    def intrinsics(self) -> np.ndarray:
        """K (3×3), as in sensor_msgs/CameraInfo."""
        f = self.focal_px
        return np.array([[f, 0.0, self.width / 2.0], [0.0, f, self.height / 2.0],
                         [0.0, 0.0, 1.0]])

    def project(self, point_camera) -> tuple[float, float] | None:
        """Pixel (u, v) of a point in the camera frame, None when behind the near plane."""
        x, y, z = (float(v) for v in point_camera)
        if z < self.near_m:
            return None
        f = self.focal_px
        return self.width / 2.0 + f * x / z, self.height / 2.0 + f * y / z

    def in_view(self, T_world_camera: np.ndarray, point_world) -> bool:
        """Whether ``point_world`` projects inside the image within the depth range."""
        p = np.linalg.inv(T_world_camera) @ np.append(np.asarray(point_world, float), 1.0)
        if p[2] > self.far_m:
            return False
        uv = self.project(p[:3])
        return uv is not None and 0.0 <= uv[0] <= self.width and 0.0 <= uv[1] <= self.height


def camera_from_parameters(get) -> CameraModel:
    """The endoscope's model from ``endoscope.<field>`` parameters (``get(name, default)``:
    arm_sim's ``declare_parameter`` or its parameter file read headless)."""
    d = CameraModel
    return CameraModel(int(get('endoscope.width', d.width)),
                       int(get('endoscope.height', d.height)),
                       float(get('endoscope.fov_y_deg', d.fov_y_deg)),
                       float(get('endoscope.near_m', d.near_m)),
                       float(get('endoscope.far_m', d.far_m)))
