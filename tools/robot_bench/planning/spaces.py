"""Configuration-space distances and motions.

Torus (Problem 12.2, generalized for Problem 12.7): a coordinate that wraps (a revolute joint
whose range is a whole turn) differs by Delta_i = min(|a_i - b_i|, 2 pi - |a_i - b_i|), one that
does not (a prismatic joint, or a revolute joint with a narrower range) by |a_i - b_i|;
d(a, b) = sqrt(sum Delta_i^2) (the manual's d_3). The straight motion from a to b moves each
coordinate by its shortest signed difference, so a wrapping coordinate may cross +-pi.

R^2 x SO(2) (Problem 12.8): d(a, b) = sqrt(dx^2 + dy^2 + (w Delta_theta)^2), Delta_theta as
above, w in m/rad (1 by default): the adaptation of d_3 to a unicycle's configuration.

The unicycle's motion under a constant (v, omega) for t is the exact arc (as odometry's exact
formula, Problem 11.17): with dth = omega t, x += v t sinc(dth/2) cos(theta + dth/2), y likewise
with sin, theta += dth.
"""
import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap(a):
    """Angles a mapped into [-pi, pi)."""
    return np.mod(np.asarray(a, float) + math.pi, TWO_PI) - math.pi


class Torus:
    """The configuration space of Problem 12.7: wraps[i] says whether coordinate i wraps."""

    def __init__(self, wraps):
        self.wraps = np.asarray(wraps, bool)

    def diff(self, a, b):
        """The shortest signed difference b - a (arrays (..., n), broadcast)."""
        d = np.asarray(b, float) - np.asarray(a, float)
        return np.where(self.wraps, wrap(d), d)

    def dist(self, a, b):
        return np.linalg.norm(self.diff(a, b), axis=-1)

    def canon(self, q):
        """q with its wrapping coordinates in [-pi, pi)."""
        q = np.asarray(q, float)
        return np.where(self.wraps, wrap(q), q)

    def steps(self, a, b, resolution):
        """The configurations of the straight motion a -> b at most resolution apart, ends
        included: (m, n), m = ceil(d(a, b) / resolution) + 1; not wrapped (continuous)."""
        d = self.diff(a, b)
        m = max(1, int(math.ceil(float(np.linalg.norm(d)) / resolution)))
        s = np.linspace(0.0, 1.0, m + 1)[:, None]
        return np.asarray(a, float) + s * d


def se2_dist(a, b, w_m_rad=1.0):
    """Distance on R^2 x SO(2) between poses a, b (arrays (..., 3) [x, y, theta], broadcast)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    dth = np.abs(wrap(b[..., 2] - a[..., 2]))
    return np.sqrt((b[..., 0] - a[..., 0]) ** 2 + (b[..., 1] - a[..., 1]) ** 2 +
                   (w_m_rad * dth) ** 2)


def arc(pose, v, omega, t):
    """The unicycle's poses after times t (array (m,)) from pose [x, y, theta] under constant
    (v, omega): (m, 3), theta not wrapped."""
    t = np.asarray(t, float)
    x, y, th = (float(c) for c in pose)
    dth = omega * t
    chord = v * t * np.sinc(dth / (2.0 * math.pi))  # np.sinc(u) = sin(pi u) / (pi u)
    mid = th + 0.5 * dth
    return np.stack([x + chord * np.cos(mid), y + chord * np.sin(mid), th + dth], axis=-1)
