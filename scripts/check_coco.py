#!/usr/bin/env python3
"""Checks a COCO file as the reference loader (pycocotools) reads it.

Usage: check_coco.py COCO.json

Loads the file with pycocotools.coco.COCO, then for every annotation rasterises its
polygon with pycocotools.mask and checks that the mask's area and bounding box agree with
the annotation's `area` and `bbox`, that the box lies inside its image, and that the image
file exists beside the COCO file. Prints one summary line; exits 1 on the first problem.
"""
import os
import sys

from pycocotools import mask as mask_utils
from pycocotools.coco import COCO


def fail(message):
    print(f"check_coco: {message}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 2:
        fail("usage: check_coco.py COCO.json")
    path = sys.argv[1]
    coco = COCO(path)
    base = os.path.dirname(os.path.abspath(path))
    images = coco.loadImgs(coco.getImgIds())
    annotations = coco.loadAnns(coco.getAnnIds())
    categories = coco.loadCats(coco.getCatIds())
    if not images or not annotations or not categories:
        fail("no images, annotations or categories")
    for img in images:
        if not os.path.exists(os.path.join(base, img["file_name"])):
            fail(f"image {img['id']}: {img['file_name']} does not exist")
    for ann in annotations:
        img = coco.imgs[ann["image_id"]]
        if ann["category_id"] not in coco.cats:
            fail(f"annotation {ann['id']}: unknown category {ann['category_id']}")
        x, y, w, h = ann["bbox"]
        if x < 0 or y < 0 or x + w > img["width"] or y + h > img["height"] or w <= 0 or h <= 0:
            fail(f"annotation {ann['id']}: bbox {ann['bbox']} outside its image")
        m = coco.annToMask(ann)
        area = float(m.sum())
        if abs(area - ann["area"]) > 0.03 * ann["area"] + 2.0:
            fail(f"annotation {ann['id']}: mask area {area} but area {ann['area']}")
        rle = mask_utils.encode(m)
        bx, by, bw, bh = mask_utils.toBbox(rle).tolist()
        if abs(bx - x) > 1.5 or abs(by - y) > 1.5 or abs(bw - w) > 2.5 or abs(bh - h) > 2.5:
            fail(f"annotation {ann['id']}: mask box {[bx, by, bw, bh]} but bbox {ann['bbox']}")
    print(f"ok: {len(images)} images, {len(annotations)} annotations, {len(categories)} categories")


if __name__ == "__main__":
    main()
