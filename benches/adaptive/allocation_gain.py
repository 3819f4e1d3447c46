#!/usr/bin/env python3
"""Gain at equal spp of per-pixel sample allocations, evaluated on an independent render.

usage: allocation_gain.py ALLOC.exr EVAL.exr

Both files are pathlab EXRs of one scene and size (R, G, B and variance.Y layers), rendered
with different seeds. From ALLOC's per-pixel relative variance per sample,
a_i = variance.Y / (Y² + ε) with ε = 1e-4 as `pathlab converge` weighs pixels, each rule
below makes an allocation n_i ∝ √a_i (the optimum for known a, by Lagrange), floored at 1/8 of
the mean as the pilot mode floors its weights, and is scored by the relative MSE it would give
with EVAL's a: gain = mean(a) / mean(a / n) against uniform sampling at the same mean spp.
ALLOC rendered at high spp gives about the most any allocation can gain on the scene (its own
bound, mean(a) / mean(√a)², overestimates it, since a's noise counts there); ALLOC rendered at
a pilot's spp shows what a pilot of that size can tell: per pixel, pooled over k × k pixels
(variances and means pooled separately, dark pixels counted as a tenth of the mean luminance,
as src/render/adaptive.rs does), and the geometric mean of the 3 × 3 and 9 × 9 estimates.

Needs numpy and OpenEXR (the bench venv of ../shared/bench has both).
"""
import sys

import numpy as np
import OpenEXR
import Imath
from numpy.lib.stride_tricks import sliding_window_view

EPSILON = 1e-4


def load(path):
    f = OpenEXR.InputFile(path)
    dw = f.header()['dataWindow']
    w, h = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
    kind = Imath.PixelType(Imath.PixelType.FLOAT)

    def channel(name):
        return np.frombuffer(f.channel(name, kind), dtype=np.float32).astype(np.float64).reshape(h, w)
    y = 0.2126 * channel('R') + 0.7152 * channel('G') + 0.0722 * channel('B')
    return y, channel('variance.Y')


def pool(x, k):
    return sliding_window_view(np.pad(x, k // 2, mode='edge'), (k, k)).mean(axis=(2, 3))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    y_alloc, v_alloc = load(sys.argv[1])
    y_eval, v_eval = load(sys.argv[2])
    if y_alloc.shape != y_eval.shape:
        sys.exit(f"{sys.argv[1]} is {y_alloc.shape}, {sys.argv[2]} is {y_eval.shape}")
    a_eval = v_eval / (y_eval ** 2 + EPSILON)

    def gain(weight):
        n = weight / weight.mean()
        n = np.maximum(n, 0.125)
        n = n / n.mean()
        return a_eval.mean() / (a_eval / n).mean()

    a_alloc = v_alloc / (y_alloc ** 2 + EPSILON)
    print(f"bound of EVAL (its own a): {a_eval.mean() / np.sqrt(a_eval).mean() ** 2:.3f}")
    print(f"per pixel, as converge weighs it: {gain(np.sqrt(a_alloc)):.3f}")
    dark = (0.1 * y_alloc.mean()) ** 2
    rel = {}
    for k in (1, 3, 5, 9):
        rel[k] = pool(v_alloc, k) / np.maximum(pool(y_alloc, k) ** 2, dark)
        print(f"pooled {k}x{k}: {gain(np.sqrt(rel[k])):.3f}")
    print(f"geometric mean of 3x3 and 9x9: {gain(np.sqrt(np.sqrt(rel[3] * rel[9]))):.3f}")


if __name__ == '__main__':
    main()
