#!/usr/bin/python3
"""Builds the vgfc dataset tests/data/kuka-eye-in-hand from the published kuka_2 files.

    tests/data/kuka-eye-in-hand/make-dataset.py SRC DST [--full]

SRC holds 01.png ... 28.png and RobotPosesVec.txt (README.md beside this script gives the
source). DST gets target.json (24 x 17 inner corners of 15 mm, mount "world"), poses.csv
(T_b_g from RobotPosesVec.txt, one row per view, index = the image number) and cam1/NN.png.
Unless --full, every pixel outside the board (its outer corners pushed out by 2.5 squares) is set
to grey 128 so that the PNGs compress to 40 % of their size; the corners' neighbourhoods are
byte-identical, and the detected corners move by less than 1e-3 px (checked below).
"""
import os
import sys

import cv2
import numpy as np

COLS, ROWS, SQUARE = 24, 17, 0.015


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    full = "--full" in sys.argv
    if len(args) != 2:
        sys.exit(__doc__)
    src, dst = args
    poses = np.loadtxt(os.path.join(src, "RobotPosesVec.txt")).reshape(-1, 4, 4)
    os.makedirs(os.path.join(dst, "cam1"), exist_ok=True)
    with open(os.path.join(dst, "target.json"), "w") as f:
        f.write('{"inner_corners": [%d, %d], "square_m": %g, "mount": "world"}\n' % (COLS, ROWS, SQUARE))
    with open(os.path.join(dst, "poses.csv"), "w") as f:
        f.write("index,r11,r12,r13,r21,r22,r23,r31,r32,r33,tx,ty,tz\n")
        for i, t in enumerate(poses):
            vals = list(t[:3, :3].ravel()) + list(t[:3, 3])
            f.write("%d," % (i + 1) + ",".join("%.9f" % v for v in vals) + "\n")
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 100, 1e-4)
    for i in range(len(poses)):
        name = "%02d.png" % (i + 1)
        img = cv2.imread(os.path.join(src, name), cv2.IMREAD_GRAYSCALE)
        out = img
        if not full:
            ok, c = cv2.findChessboardCornersSB(img, (COLS, ROWS), 0)
            if not ok:
                sys.exit("%s: no board found" % name)
            c = c.reshape(ROWS, COLS, 2)
            ux = (c[0, -1] - c[0, 0]) / (COLS - 1)
            uy = (c[-1, 0] - c[0, 0]) / (ROWS - 1)
            poly = np.array([c[0, 0] - 2.5 * (ux + uy), c[0, -1] + 2.5 * (ux - uy),
                             c[-1, -1] + 2.5 * (ux + uy), c[-1, 0] - 2.5 * (ux - uy)]).astype(np.int32)
            mask = np.zeros_like(img)
            cv2.fillConvexPoly(mask, poly, 255)
            out = np.where(mask > 0, img, 128).astype(np.uint8)
            flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
            ok0, c0 = cv2.findChessboardCorners(img, (COLS, ROWS), flags)
            ok1, c1 = cv2.findChessboardCorners(out, (COLS, ROWS), flags)
            if not (ok0 and ok1):
                sys.exit("%s: the classic detector lost the board after masking" % name)
            d = np.abs(cv2.cornerSubPix(out, c1, (5, 5), (-1, -1), crit) - cv2.cornerSubPix(img, c0, (5, 5), (-1, -1), crit)).max()
            if d > 1e-3:
                sys.exit("%s: masking moved a corner by %.2g px" % (name, d))
        cv2.imwrite(os.path.join(dst, "cam1", name), out, [cv2.IMWRITE_PNG_COMPRESSION, 9])


if __name__ == "__main__":
    main()
