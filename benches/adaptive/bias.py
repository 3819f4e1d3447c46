#!/usr/bin/env python3
"""Bias of the adaptive modes, measured from many seeds against a reference.

usage: bias.py REF.exr DIR [--render SCENE --width W --height H --spp N[,N…] --seeds K
                            [--pathlab BIN]]

DIR holds renders named MODE-SPP-SEED.exr (MODE: none, pilot or threshold), all of one scene
and size as REF.exr, a pathlab EXR of far more samples (R, G, B and stderr.Y layers). With
--render the script makes them first, for every mode, spp and seed 1..K:

    pathlab render SCENE --width W --height H --spp SPP --sampler independent --seed SEED
        [--adaptive MODE] -o DIR/MODE-SPP-SEED.exr

For each (mode, spp) it prints, over the R renders x_r of luminance Y (0.2126 R + 0.7152 G +
0.0722 B) and the reference's ref and its variance of the mean v = stderr.Y²:

  relative MSE   mean_r mean_p (x_rp − ref_p)² / (ref_p² + ε), ε = 1e-4, as `pathlab converge`
  bias² share    mean_p w_p [(x̄_p − ref_p)² − s²_p / R − v_p] over mean_p w_p [(x_rp − ref_p)²],
                 w_p = 1 / (ref_p² + ε), x̄ and s² the mean and unbiased variance over the
                 renders: the unbiased estimate of the squared bias as a share of the error;
                 then the same unweighted (as `converge`'s bias2 / mse)
  mean shift     mean_p x̄_p / mean_p ref_p − 1, its standard error from the spread of the
                 renders' image means and the reference's v, and their ratio z

Standard errors of the shares are jackknife ones over the renders (each left out in turn). An
unbiased mode's shares and shift are within a few standard errors of 0.

Needs numpy and OpenEXR (the bench venv of ../shared/bench has both).
"""
import argparse
import glob
import os
import re
import subprocess
import sys

import numpy as np
import OpenEXR
import Imath

EPSILON = 1e-4
MODES = ('none', 'pilot', 'threshold')


def load(path, names):
    f = OpenEXR.InputFile(path)
    dw = f.header()['dataWindow']
    w, h = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
    kind = Imath.PixelType(Imath.PixelType.FLOAT)
    have = f.header()['channels']
    for name in names:
        if name not in have:
            sys.exit(f"{path}: no layer {name!r} (a pathlab EXR has R, G, B and stderr.Y)")
    return [np.frombuffer(f.channel(n, kind), dtype=np.float32).astype(np.float64).reshape(h, w)
            for n in names]


def luminance(path):
    r, g, b = load(path, ['R', 'G', 'B'])
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def render(args):
    os.makedirs(args.dir, exist_ok=True)
    for spp in args.spp.split(','):
        for mode in MODES:
            for seed in range(1, args.seeds + 1):
                cmd = [args.pathlab, 'render', args.render, '--width', str(args.width),
                       '--height', str(args.height), '--spp', spp, '--sampler', 'independent',
                       '--seed', str(seed), '-o', f'{args.dir}/{mode}-{spp}-{seed}.exr']
                if mode != 'none':
                    cmd += ['--adaptive', mode]
                try:
                    done = subprocess.run(cmd, capture_output=True, text=True)
                except OSError as e:
                    sys.exit(f"{args.pathlab}: {e.strerror} (build it: cargo build --release)")
                if done.returncode != 0:
                    sys.exit(f"{' '.join(cmd)}: exit {done.returncode}\n{done.stderr}")


def main():
    p = argparse.ArgumentParser(usage=__doc__.split('\n\n')[1].removeprefix('usage: '))
    p.add_argument('ref')
    p.add_argument('dir')
    p.add_argument('--render', metavar='SCENE')
    p.add_argument('--width', type=int, default=128)
    p.add_argument('--height', type=int, default=128)
    p.add_argument('--spp', default='32,128')
    p.add_argument('--seeds', type=int, default=32)
    p.add_argument('--pathlab', default='target/release/pathlab')
    args = p.parse_args()
    if args.render:
        render(args)

    ref = luminance(args.ref)
    ref_var = load(args.ref, ['stderr.Y'])[0] ** 2
    weight = 1.0 / (ref ** 2 + EPSILON)
    groups = {}
    for path in glob.glob(os.path.join(args.dir, '*.exr')):
        m = re.fullmatch(r'(\w+)-(\d+)-(\d+)\.exr', os.path.basename(path))
        if m:
            groups.setdefault((m[1], int(m[2])), []).append(path)
    if not groups:
        sys.exit(f"{args.dir}: no MODE-SPP-SEED.exr renders")

    def shares(x):
        n = len(x)
        err2 = (x - ref) ** 2
        b2 = (x.mean(0) - ref) ** 2 - x.var(0, ddof=1) / n - ref_var
        return ((b2 * weight).mean() / (err2 * weight).mean(),
                b2.mean() / (err2.mean() - ref_var.mean()))

    print('mode       spp   R  relative MSE  bias² share (relative)  bias² share (plain)'
          '  mean shift            z')
    for key in sorted(groups, key=lambda k: (k[1], MODES.index(k[0]) if k[0] in MODES else 9)):
        x = np.stack([luminance(q) for q in sorted(groups[key])])
        n = len(x)
        if n < 3:
            print(f'{key[0]:9s} {key[1]:5d} {n:3d}  (too few renders)')
            continue
        if x.shape[1:] != ref.shape:
            sys.exit(f'{key[0]}-{key[1]}: {x.shape[1:]} pixels, the reference {ref.shape}')
        rel_mse = ((x - ref) ** 2 * weight).mean()
        rel, plain = shares(x)
        jack = np.array([shares(np.delete(x, i, 0)) for i in range(n)])
        se = np.sqrt((n - 1) / n * ((jack - jack.mean(0)) ** 2).sum(0))
        means = x.mean((1, 2))
        shift = means.mean() / ref.mean() - 1
        se_shift = np.sqrt(means.var(ddof=1) / n + ref_var.sum() / ref.size ** 2) / ref.mean()
        print(f'{key[0]:9s} {key[1]:5d} {n:3d}  {rel_mse:12.4e}  {100 * rel:+7.2f} ± {100 * se[0]:.2f}%'
              f'         {100 * plain:+7.2f} ± {100 * se[1]:.2f}%'
              f'    {100 * shift:+.3f} ± {100 * se_shift:.3f}%  {shift / se_shift:+.1f}')


if __name__ == '__main__':
    main()
