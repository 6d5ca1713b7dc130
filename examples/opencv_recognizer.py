#!/usr/bin/env python3
"""A recognizer plug-in for `twin run --recognizer`, written with plain OpenCV.

It knows nothing of the twin's own pipeline: Otsu's threshold, `findContours`,
`minAreaRect` and a class rule on how much of its rectangle a part fills. It reads one
request line per frame on stdin and answers each with one frames-and-poses line on
stdout, as docs/recognizer-plugin.md writes:

    twin run --cycles 18 --recognizer 'target/venv/bin/python examples/opencv_recognizer.py'

Needs numpy and opencv-python-headless (`make deps` puts both in target/venv).
"""

import json
import math
import sys

import cv2
import numpy as np

# How much of its minimum-area rectangle a part fills: a circle pi/4 (0.785), the
# radiused square (one corner rounded with half the side) 1 - (1 - pi/4)/4 (0.946), a
# square 1. The class rule cuts half-way between them.
CIRCLE_BELOW = (math.pi / 4 + 0.946) / 2
RADIUSED_BELOW = (0.946 + 1.0) / 2


def find_leds(grey, cal):
    """The centres of the blobs brighter than the LED grey level whose size fits an LED."""
    _, bright = cv2.threshold(grey, cal["led_grey_min"], 255, cv2.THRESH_BINARY)
    n, _, stats, centroids = cv2.connectedComponentsWithStats(bright, connectivity=8)
    lo, hi = cal["led_perimeter_px"]
    leds = []
    for i in range(1, n):
        x, y, w, h, area = stats[i]
        perimeter = 2.0 * math.sqrt(math.pi * area)
        if lo <= perimeter <= hi and area >= 0.55 * w * h:
            leds.append((centroids[i][0] + 0.5, centroids[i][1] + 0.5, area))
    return leds


def zone_frame(leds, cal):
    """(A, B, scale px/mm) from the one pair of LEDs the spacing rule accepts, else None."""
    pairs = []
    for i in range(len(leds)):
        for j in range(i + 1, len(leds)):
            (ax, ay, aa), (bx, by, ba) = leds[i], leds[j]
            diameter_px = (2 * math.sqrt(aa / math.pi) + 2 * math.sqrt(ba / math.pi)) / 2
            mm = math.hypot(bx - ax, by - ay) / (diameter_px / cal["led_diameter_mm"])
            if abs(mm - cal["led_spacing_mm"]) <= cal["led_spacing_tolerance_mm"]:
                pairs.append(((ax, ay), (bx, by)))
    if len(pairs) != 1:
        return None
    a, b = sorted(pairs[0])
    scale = math.hypot(b[0] - a[0], b[1] - a[1]) / cal["led_spacing_mm"]
    return a, b, scale


def to_zone_mm(p, frame):
    a, b, scale = frame
    ux, uy = (b[0] - a[0]), (b[1] - a[1])
    norm = math.hypot(ux, uy)
    ux, uy = ux / norm, uy / norm
    dx, dy = p[0] - a[0], p[1] - a[1]
    # +Y is +X turned by +90 degrees in image coordinates: (-uy, ux).
    return [(dx * ux + dy * uy) / scale, (-dx * uy + dy * ux) / scale]


def on_plane_mm(p_px, frame, cal):
    """The zone-frame point under a part's top, corrected for perspective when the
    request gives the camera (a pinhole looking down from f / scale above the LEDs)."""
    seen = to_zone_mm(p_px, frame)
    camera = cal.get("camera")
    if not camera:
        return seen
    c = to_zone_mm(camera["principal_px"], frame)
    height = camera["focal_px"] / frame[2]
    k = (height - cal["part_height_mm"]) / height
    return [c[0] + (seen[0] - c[0]) * k, c[1] + (seen[1] - c[1]) * k]


def direction_deg(dx, dy, frame):
    """An image direction as an angle in the zone frame, degrees from +X towards +Y."""
    a, b, _ = frame
    return math.degrees(math.atan2(dy, dx) - math.atan2(b[1] - a[1], b[0] - a[0]))


def piece(contour, mask, frame, cal):
    area_px = int(cv2.countNonZero(mask))
    rect = cv2.minAreaRect(contour)
    (w, h) = rect[1]
    if w < 2 or h < 2:
        return None
    fill = cv2.contourArea(contour) / (w * h)
    m = cv2.moments(mask, binaryImage=True)
    centroid_px = [m["m10"] / m["m00"] + 0.5, m["m01"] / m["m00"] + 0.5]
    if fill < CIRCLE_BELOW:
        cls, orientation = "circle", None
    else:
        corners = cv2.boxPoints(rect)
        # The direction of one edge of the rectangle.
        edge = direction_deg(corners[1][0] - corners[0][0], corners[1][1] - corners[0][1], frame)
        if fill < RADIUSED_BELOW:
            cls = "radiused_square"
            # The rounded corner is the rectangle's corner farthest from the outline; at
            # orientation 0 it lies at (+X, +Y), 45 degrees from +X.
            far = max(corners, key=lambda c: abs(cv2.pointPolygonTest(contour, (float(c[0]), float(c[1])), True)))
            centre = rect[0]
            orientation = (direction_deg(far[0] - centre[0], far[1] - centre[1], frame) - 45.0) % 360.0
        else:
            cls, orientation = "square", edge % 90.0
    x, y, bw, bh = cv2.boundingRect(contour)
    return {
        "class": cls,
        "confidence": 1.0,
        "centroid_px": centroid_px,
        "centroid_mm": on_plane_mm(centroid_px, frame, cal),
        "orientation_deg": orientation,
        "bbox_px": [int(x), int(y), int(x + bw), int(y + bh)],
        "area_px": area_px,
    }


def regions(grey, cal, frame):
    """The masks and outlines of the parts: bright tops in zone 1, the dark holes inside
    bright block tops in zone 2; parts cut by the border and specks are left out."""
    height, width = grey.shape
    _, binary = cv2.threshold(cv2.GaussianBlur(grey, (5, 5), 0), 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    min_area = cal["min_piece_area_mm2"] * frame[2] ** 2
    contours, hierarchy = cv2.findContours(binary, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if hierarchy is None:
        return
    holes = cal["polarity"] == "dark_holes"
    for i, contour in enumerate(contours):
        inner = hierarchy[0][i][3] >= 0
        if inner != holes:
            continue
        x, y, w, h = cv2.boundingRect(contour)
        if x <= 0 or y <= 0 or x + w >= width or y + h >= height:
            continue
        mask = np.zeros_like(grey)
        cv2.drawContours(mask, [contour], -1, 255, thickness=cv2.FILLED)
        if holes:
            # The hole is what the top's inner outline encloses, less its own outline.
            cv2.drawContours(mask, [contour], -1, 0, thickness=1)
        if cv2.countNonZero(mask) < min_area:
            continue
        yield contour, mask


def answer(request):
    grey = cv2.imread(request["frame"], cv2.IMREAD_GRAYSCALE)
    if grey is None:
        return {"frame": request["frame"], "error": "OpenCV cannot read the frame"}
    cal = request["calibration"]
    frame = zone_frame(find_leds(grey, cal), cal)
    reply = {
        "frame": request["frame"],
        "image": {"width": int(grey.shape[1]), "height": int(grey.shape[0])},
        "leds_px": None,
        "scale_px_per_mm": None,
        "pieces": [],
        "rejected": [],
        "timing_us": None,
    }
    if frame is None:
        return reply
    reply["leds_px"] = [list(frame[0]), list(frame[1])]
    reply["scale_px_per_mm"] = frame[2]
    for contour, mask in regions(grey, cal, frame):
        p = piece(contour, mask, frame, cal)
        if p is not None:
            reply["pieces"].append(p)
    return reply


def main():
    for line in sys.stdin:
        try:
            reply = answer(json.loads(line))
        except Exception as e:  # a frame it cannot read fails that frame, not the plug-in
            reply = {"error": f"{type(e).__name__}: {e}"}
        sys.stdout.write(json.dumps(reply) + "\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
