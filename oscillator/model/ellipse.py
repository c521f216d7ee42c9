"""Ellipse of a single-harmonic 2D motion: principal axes, phase, sense.

A single-harmonic motion ``u(t) = Re(z exp(i omega t))`` with complex
amplitudes ``z = (X, Y)`` traces an ellipse.  In its principal axes (eq. 11 of
the paper) it reads ``(a cos theta, b sin theta)`` with ``theta = omega t + phi``
and ``a >= b >= 0``; the motion is counter-clockwise (CCW) in that frame.  A
clockwise ellipse is its mirror image: with the rotation ``R(angle)`` and
``S = diag(1, sense)``, ``sense = +1`` (CCW) or ``-1`` (CW),

.. math::

    \\mathbf u(t) = R(\\text{angle})\\, S \\begin{bmatrix} a\\cos\\theta \\\\ b \\sin\\theta\\end{bmatrix},
    \\qquad
    \\mathbf z = e^{i\\phi} R(\\text{angle}) S \\begin{bmatrix} a \\\\ -i b\\end{bmatrix}.

Invariants used (``p = Re z``, ``q = Im z``): ``a^2 + b^2 = |z|^2``,
``a^2 - b^2 = |z^T z|`` (no conjugate), ``a b = |p x q|``, ``2 phi = arg(z^T z)``,
and the motion is CCW iff ``p x q = Im(conj(X) Y) < 0``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from contact.validation import FrictionInputError

__all__ = ["Ellipse", "decompose_ellipse", "compose_ellipse"]


class Ellipse(NamedTuple):
    """Principal-axis description of a single-harmonic 2D motion (arrays or floats).

    Attributes
    ----------
    a, b : semi-major and semi-minor axes, ``a >= b >= 0`` [units of z].
    phase : ``phi`` [rad]: ``theta = omega t + phi``.
    angle : direction of the major axis from the x axis [rad], in (-pi/2, pi/2].
    sense : +1 counter-clockwise, -1 clockwise (+1 when ``b == 0``).
    aspect_ratio : ``b / a`` (0 when ``a == 0``).
    """

    a: np.ndarray
    b: np.ndarray
    phase: np.ndarray
    angle: np.ndarray
    sense: np.ndarray
    aspect_ratio: np.ndarray


def decompose_ellipse(z) -> Ellipse:
    """Principal axes, phase and sense of rotation of ``Re(z exp(i omega t))``.

    Parameters
    ----------
    z : array_like, complex, shape S + (2,)
        Complex amplitudes ``(X, Y)``.

    Returns
    -------
    Ellipse
        Fields of shape S (0-d arrays for a single motion).

    Notes
    -----
    Degenerate cases: a circle (``a == b``) has no principal direction; its
    ``angle`` is 0 and ``phase = arg(X)``.  A straight line (``b == 0``) has
    ``sense = +1``.  Zero motion gives all zeros.  The round trip
    :func:`compose_ellipse` o :func:`decompose_ellipse` is exact to round-off
    (absolute error ~1e-16 |z|) in every case, near-degenerate ones included.
    """
    z = np.asarray(z)
    if z.shape[-1:] != (2,):
        raise FrictionInputError(f"`z` must have shape (..., 2), got shape {z.shape}")
    z = z.astype(complex)
    if not np.all(np.isfinite(z)):
        raise FrictionInputError("`z` must be finite")
    # normalise (no under/overflow in the squares), rescale a and b at the end
    m = np.max(np.abs(np.stack([z.real, z.imag], axis=-1)), axis=(-1, -2))
    m = np.where(m > 0, m, 1.0)
    zr = z.real / m[..., None]  # real division (complex / subnormal would give nan)
    zi = z.imag / m[..., None]
    X = zr[..., 0] + 1j * zi[..., 0]
    Y = zr[..., 1] + 1j * zi[..., 1]
    S = (X * X.conjugate()).real + (Y * Y.conjugate()).real
    w = X * X + Y * Y
    D = np.abs(w)
    a = np.sqrt(np.maximum(0.5 * (S + D), 0.0))
    cross = (X.conjugate() * Y).imag  # p x q
    with np.errstate(invalid="ignore", divide="ignore"):
        b = np.where(a > 0, np.abs(cross) / np.where(a > 0, a, 1.0), 0.0)
    b = np.minimum(b, a)
    sense = np.where(cross > 0, -1.0, 1.0)
    # phase from 2 phi = arg(z^T z); near-circular motion: arg(X)
    circ = D <= 1e-14 * S
    phi = np.where(circ, np.angle(X), 0.5 * np.angle(w))
    e = np.exp(-1j * phi)
    Ax = (X * e).real
    Ay = (Y * e).real
    ang = np.where(circ, 0.0, np.arctan2(Ay, Ax))
    # fold the major-axis direction into (-pi/2, pi/2]: A -> -A is theta -> theta + pi
    flip = (ang <= -np.pi / 2) | (ang > np.pi / 2)
    ang = np.where(flip, np.where(ang > 0, ang - np.pi, ang + np.pi), ang)
    phi = np.where(flip, phi + np.pi, phi)
    phi = (phi + np.pi) % (2 * np.pi) - np.pi
    with np.errstate(invalid="ignore", divide="ignore"):
        lam = np.where(a > 0, b / np.where(a > 0, a, 1.0), 0.0)
    return Ellipse(a * m, b * m, phi, ang, sense, lam)


def compose_ellipse(a, b, phase, angle=0.0, sense=1.0) -> np.ndarray:
    """Complex amplitudes ``z = exp(i phase) R(angle) diag(1, sense) (a, -i b)``.

    Inverse of :func:`decompose_ellipse`; accepts broadcastable arrays and
    returns shape S + (2,).
    """
    a, b, phase, angle, sense = np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                                      for v in (a, b, phase, angle, sense)))
    e = np.exp(1j * phase)
    u = a * e
    v = -1j * sense * b * e
    c = np.cos(angle)
    s = np.sin(angle)
    return np.stack([c * u - s * v, s * u + c * v], axis=-1)
