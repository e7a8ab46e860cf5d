"""One TinyRenderer image from a pinhole camera: rgb, true z-depth and body-id segmentation."""

import numpy as np
import pybullet as p

LIGHT_DIRECTION = (0.4, 0.2, 1.0)  # from above and a little to the side: side faces look darker


def tiny_renderer_projection(intrinsics, near_m, far_m):
    """The OpenGL projection (pybullet's column-major list) that renders exactly `intrinsics`.

    Measured, not documented: with a symmetric frustum the TinyRenderer's image matches a
    pinhole with cx = W/2 and cy = H/2 - 1, half a pixel away from OpenCV's pixel centres
    ((W-1)/2, (H-1)/2) in both u and v. Shifting the frustum (the projection's third column)
    moves every ray to where the intrinsics put it, for any cx, cy.
    """
    w, h = intrinsics.width, intrinsics.height
    shift_x = (w - 2 * intrinsics.cx) / w
    shift_y = 2 * (intrinsics.cy - h / 2 + 1) / h
    P = np.array(
        [
            [2 * intrinsics.fx / w, 0, shift_x, 0],
            [0, 2 * intrinsics.fy / h, shift_y, 0],
            [0, 0, (far_m + near_m) / (near_m - far_m), 2 * far_m * near_m / (near_m - far_m)],
            [0, 0, -1, 0],
        ]
    )
    return P.T.flatten().tolist()


def linear_depth(buffer, near_m, far_m):
    """True z-depth in metres from OpenGL's non-linear depth buffer (values in [0, 1])."""
    return far_m * near_m / (far_m - (far_m - near_m) * buffer)


def render_pinhole(client, intrinsics, T_world_cam, near_m, far_m, shadows=False):
    """(rgb uint8 (H, W, 3), depth float32 (H, W) metres, segmentation int32 (H, W))."""
    w, h = intrinsics.width, intrinsics.height
    # OpenGL's camera looks along -z with y up: flip OpenCV's y and z.
    view = np.diag([1.0, -1.0, -1.0, 1.0]) @ np.linalg.inv(T_world_cam)
    _, _, rgba, buffer, seg = p.getCameraImage(
        w,
        h,
        viewMatrix=view.T.flatten().tolist(),
        projectionMatrix=tiny_renderer_projection(intrinsics, near_m, far_m),
        renderer=p.ER_TINY_RENDERER,
        shadow=int(shadows),
        lightDirection=list(LIGHT_DIRECTION),
        physicsClientId=client,
    )
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
    depth = linear_depth(np.asarray(buffer, dtype=np.float64).reshape(h, w), near_m, far_m)
    return rgb, depth.astype(np.float32), np.asarray(seg, dtype=np.int32).reshape(h, w)
