#!/usr/bin/env python3
"""Writes a ground-truth set (gt.json + maps) with its maps drawn at another resolution.

usage: rescale_set.py SRC_DIR OUT_DIR FACTOR [SUFFIX]

FACTOR > 1 enlarges each map FACTOR times (nearest neighbour: a map made on a finer grid, a plan
exported large); FACTOR < 1 pools each 1/FACTOR x 1/FACTOR block (a wall if any pixel of it is,
else free if mostly free, else unknown: a coarser grid). The truth, keypoints and residuals move
with the maps. With SUFFIX only the maps whose names end in it are rescaled: `_layout` the
Halmstad layouts, `_src` / `_dst` make_pairs' sources / destinations. Needs numpy and OpenCV's
Python module (Debian: python3-numpy, python3-opencv).
"""
import json
import os
import sys

import cv2
import numpy as np


def pooled(image, k):
    h, w = image.shape[:2]
    h -= h % k
    w -= w % k
    blocks = image[:h, :w].reshape(h // k, k, w // k, k).swapaxes(1, 2).reshape(h // k, w // k, k * k)
    mean = blocks.mean(axis=2)
    wall = blocks.min(axis=2) < 100
    return np.where(wall, 0, np.where(mean > 191, 255, np.where(mean < 160, 127, 255))).astype(np.uint8)


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    src, out, factor = sys.argv[1], sys.argv[2], float(sys.argv[3])
    suffix = sys.argv[4] if len(sys.argv) > 4 else ''
    if not factor > 0:
        sys.exit(__doc__)
    gt = json.load(open(os.path.join(src, 'gt.json')))

    def rescaled(name):
        return name.endswith(suffix)

    for name, rel in gt['maps'].items():
        image = cv2.imread(os.path.join(src, rel), cv2.IMREAD_GRAYSCALE)
        if image is None:
            sys.exit(f'rescale_set: cannot read map {name} ({rel})')
        if rescaled(name):
            if factor < 1:
                image = pooled(image, int(round(1 / factor)))
            else:
                image = cv2.resize(image, None, fx=factor, fy=factor, interpolation=cv2.INTER_NEAREST)
        path = os.path.join(out, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        cv2.imwrite(path, image)
    for pair in gt['pairs'].values():
        fs = factor if rescaled(pair['src']) else 1.0
        fd = factor if rescaled(pair['dst']) else 1.0
        m = np.diag([fd, fd, 1.0]) @ np.array(pair['matrix']) @ np.linalg.inv(np.diag([fs, fs, 1.0]))
        pair['matrix'] = m.tolist()
        pair['src_keypoints'] = [[x * fs, y * fs] for x, y in pair['src_keypoints']]
        pair['dst_keypoints'] = [[x * fd, y * fd] for x, y in pair['dst_keypoints']]
        for key in ('rms_residual', 'max_residual', 'median_residual'):
            if key in pair:
                pair[key] *= fd
    json.dump(gt, open(os.path.join(out, 'gt.json'), 'w'))


if __name__ == '__main__':
    main()
