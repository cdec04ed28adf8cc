"""Cubic Hermite splines with monotone (Fritsch–Carlson) tangents: pure functions of key
times (s) and values, shared by the interpolation and the contact clean-up's swing paths."""

from __future__ import annotations

import numpy as np


def monotone_tangents(key_t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(K, D) Fritsch–Carlson (PCHIP) tangents of ``values`` (K, D) at ``key_t`` (K,): the
    weighted harmonic mean of the neighbouring slopes where they agree in sign, zero where they
    do not and at both ends (motion starts and ends at rest)."""
    return monotone_tangents_from_slopes(np.diff(key_t), np.diff(values, axis=0)
                                         / np.diff(key_t)[:, None])


def monotone_tangents_from_slopes(dt: np.ndarray, slopes: np.ndarray) -> np.ndarray:
    """As :func:`monotone_tangents`, from the K-1 intervals ``dt`` and slopes (K-1, D)."""
    k = len(dt) + 1
    out = np.zeros((k, slopes.shape[1]))
    if k < 3:
        return out
    d0, d1 = slopes[:-1], slopes[1:]
    h0, h1 = dt[:-1, None], dt[1:, None]
    w1, w2 = 2 * h1 + h0, h1 + 2 * h0
    same = (d0 * d1) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        m = (w1 + w2) / (w1 / d0 + w2 / d1)
    out[1:-1] = np.where(same, m, 0.0)
    return out


def hermite_basis(s: np.ndarray) -> tuple[np.ndarray, ...]:
    """The four cubic Hermite basis functions h00, h10, h01, h11 at ``s`` in [0, 1]."""
    s2, s3 = s * s, s * s * s
    return 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2


def segments(key_t: np.ndarray, query_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Interval index and its parameter s in [0, 1] of each query time."""
    seg = np.clip(np.searchsorted(key_t, query_t, side="right") - 1, 0, len(key_t) - 2)
    s = np.clip((query_t - key_t[seg]) / (key_t[seg + 1] - key_t[seg]), 0.0, 1.0)
    return seg, s


def hermite_curve(key_t: np.ndarray, values: np.ndarray, tangents: np.ndarray,
                  query_t: np.ndarray) -> np.ndarray:
    """(T, D) cubic Hermite spline through ``values`` (K, D) with ``tangents`` (K, D, per
    second) at ``key_t``, evaluated at ``query_t`` (clamped to the key range)."""
    if len(key_t) == 1:
        return np.repeat(values[:1], len(query_t), axis=0)
    seg, s = segments(key_t, query_t)
    dt = (key_t[seg + 1] - key_t[seg])[:, None]
    h00, h10, h01, h11 = (h[:, None] for h in hermite_basis(s))
    return (h00 * values[seg] + h10 * dt * tangents[seg] + h01 * values[seg + 1]
            + h11 * dt * tangents[seg + 1])
