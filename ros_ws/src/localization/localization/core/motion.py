"""Planar pose algebra and the sampled motion model of a differential-drive base.

Pure numpy. A pose is [x (m), y (m), yaw (rad)] in a fixed frame (map or odom); a
motion ``delta`` is [dx (m), dy (m), dyaw (rad)] expressed in the frame of the pose it
starts from (robot frame: x forward, y left). Every yaw returned is wrapped to
[-pi, pi).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SMALL_TURN = 1e-6  # rad, |omega * dt| below this is integrated with the series form
_TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """Angle(s) (rad) wrapped to [-pi, pi); same shape as the input (float for a scalar)."""
    a = np.mod(np.asarray(angle, dtype=float) + math.pi, _TWO_PI) - math.pi
    # np.mod may round a tiny negative input up to exactly 2 pi, giving +pi.
    a = np.where(a >= math.pi, a - _TWO_PI, a)
    return float(a) if a.ndim == 0 else a


def twist_delta(v, omega, dt: float, v_lateral=0.0) -> np.ndarray:
    """Robot-frame motion (dx m, dy m, dyaw rad) of a constant twist held for ``dt`` s.

    ``v`` (m/s, forward), ``omega`` (rad/s, counter-clockwise) and ``v_lateral`` (m/s,
    left: a skid-steer base's sideways slip) are scalars or arrays that broadcast; the
    result has shape broadcast(v, omega).shape + (3,). The path is a circular arc: the
    body velocity (v, v_lateral) turned through the step, i.e. forward
    v dt sin(phi)/phi - v_lateral dt (1 - cos phi)/phi and left
    v dt (1 - cos phi)/phi + v_lateral dt sin(phi)/phi, phi = omega dt; the series form
    when |phi| < SMALL_TURN.
    """
    v, omega, vl = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(omega, dtype=float),
                                       np.asarray(v_lateral, dtype=float))
    s = v * dt  # m, arc length
    sl = vl * dt  # m, sideways
    phi = omega * dt  # rad, heading change
    small = np.abs(phi) < SMALL_TURN
    safe = np.where(small, 1.0, phi)
    sinc = np.where(small, 1.0 - phi * phi / 6.0, np.sin(safe) / safe)
    half_sin = np.sin(0.5 * safe)  # 1 - cos(phi) = 2 sin(phi / 2)^2, free of cancellation
    cosc = np.where(small, phi / 2.0 - phi ** 3 / 24.0, 2.0 * half_sin * half_sin / safe)
    return np.stack([s * sinc - sl * cosc, s * cosc + sl * sinc, phi], axis=-1)


def compose(poses: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Poses after a robot-frame motion: ``poses`` (N, 3) or (3,), ``delta`` (3,) or (N, 3).

    Returns the poses (broadcast shape) reached by moving ``delta`` from each pose,
    expressed in the poses' frame, yaw wrapped to [-pi, pi).
    """
    p = np.asarray(poses, dtype=float)
    d = np.asarray(delta, dtype=float)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    x = p[..., 0] + c * d[..., 0] - s * d[..., 1]
    y = p[..., 1] + s * d[..., 0] + c * d[..., 1]
    yaw = wrap_angle(p[..., 2] + d[..., 2])
    return np.stack(np.broadcast_arrays(x, y, yaw), axis=-1)


def relative_motion(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """The motion (dx m, dy m, dyaw rad) from pose ``p0`` to pose ``p1``, in p0's frame:
    ``compose(p0, relative_motion(p0, p1)) == p1``. Works on (3,) or (N, 3) inputs."""
    a = np.asarray(p0, dtype=float)
    b = np.asarray(p1, dtype=float)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    ddx, ddy = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    out = np.stack(np.broadcast_arrays(c * ddx + s * ddy, -s * ddx + c * ddy,
                                       wrap_angle(b[..., 2] - a[..., 2])), axis=-1)
    return out


def arc_step(poses: np.ndarray, v, omega, dt: float, v_lateral=0.0) -> np.ndarray:
    """Poses (N, 3) or (3,) after driving the constant twist (v m/s, omega rad/s, and
    ``v_lateral`` m/s to the left) for ``dt`` s: the exact arc, a straight line when
    |omega dt| is tiny. Arguments may be scalars or (N,) arrays. Same shape as
    ``poses``; yaw wrapped to [-pi, pi)."""
    return compose(poses, twist_delta(v, omega, dt, v_lateral))


@dataclass
class MotionNoise:
    """Standard deviations of a sampled robot-frame motion (dx, dy, dyaw) per predict.

    Each component's std is proportional to the size of the motion plus a floor that
    grows with the step's duration ``dt``:

        sigma_dx   = trans_per_m   |dx| + trans_per_rad   |dyaw| + trans_floor   dt
        sigma_dy   = lateral_per_m |dx| + lateral_per_rad |dyaw| + lateral_floor dt
        sigma_dyaw = rot_per_rad   |dyaw| + rot_per_m     |dx|   + rot_floor     dt

    With one predict per step of ``dt`` at velocity (v, omega), trans_per_m = 0.05,
    rot_per_rad = 0.10, floors 0.005 m/s and 0.01 rad/s and the rest 0 is the original
    design report's velocity noise (the benchmark's baseline). ``lateral_per_rad`` is the skid-steer base's
    sideways slide when it turns (0.1 - 0.25 m over a turn in place). The noises of
    consecutive calls are independent, so call predict at a steady rate (once per scan).

    ``slip_per_m`` adds to sigma_dx and sigma_dy in proportion to the step's wheel slip
    ``slip`` (m): how far the wheels' surface must have slid over the ground to explain
    the gyro turning at another rate than the wheels say (|omega_wheels - omega_gyro| x
    half the track, integrated). Pushing a cube while turning, the wheels slip 80 % with
    no hint in the wheel rates themselves (measured in the benchmark).
    """
    trans_per_m: float = 0.10  # m of forward error per m driven
    trans_per_rad: float = 0.02  # m of forward error per rad turned
    lateral_per_m: float = 0.02  # m of sideways error per m driven
    lateral_per_rad: float = 0.10  # m of sideways slide per rad turned
    rot_per_rad: float = 0.05  # rad of heading error per rad turned
    rot_per_m: float = 0.02  # rad of heading error per m driven
    trans_floor: float = 0.002  # m/s, forward noise when standing still
    lateral_floor: float = 0.002  # m/s
    rot_floor: float = 0.002  # rad/s
    slip_per_m: float = 1.0  # m of forward and of sideways error per m of wheel slip

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"MotionNoise.{name} must be finite and >= 0, got {value!r}")

    def std(self, delta: np.ndarray, dt: float, slip: float = 0.0) -> np.ndarray:
        """(3,) std devs (m, m, rad) of the motion ``delta`` (3,) over ``dt`` s with
        ``slip`` m of wheel slip."""
        adx, adyaw = abs(float(delta[0])), abs(float(delta[2]))
        dt = max(float(dt), 0.0)
        slipped = self.slip_per_m * max(float(slip), 0.0)
        return np.array([
            self.trans_per_m * adx + self.trans_per_rad * adyaw + self.trans_floor * dt + slipped,
            self.lateral_per_m * adx + self.lateral_per_rad * adyaw + self.lateral_floor * dt + slipped,
            self.rot_per_rad * adyaw + self.rot_per_m * adx + self.rot_floor * dt,
        ])


def sample_motion(poses: np.ndarray, delta: np.ndarray, noise: MotionNoise,
                  rng: np.random.Generator, dt: float, slip: float = 0.0) -> np.ndarray:
    """Poses (N, 3) after the robot-frame motion ``delta`` (3,) over ``dt`` s (with
    ``slip`` m of wheel slip), each with its own Gaussian draw of the motion (std from
    ``noise.std``), from ``rng``."""
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    d = np.asarray(delta, dtype=float).reshape(3)
    noisy = d + rng.standard_normal((p.shape[0], 3)) * noise.std(d, dt, slip)
    return compose(p, noisy)
