#!/bin/sh
# The Python that the tests run their reference consumers in: a virtual environment in
# target/venv (never the system Python), with pycocotools (the COCO reference loader
# that `twin dataset`'s coco.json is checked against) and scikit-image (whose
# threshold_multiotsu the zone-2 fallback threshold is checked against; its SciPy gives
# the reference Wilcoxon test of `twin compare`), opencv-python-headless (the example
# OpenCV recognizer plug-in, examples/opencv_recognizer.py) and junitparser (the JUnit
# XML reader that `--bounds`'s junit.xml is checked with). Idempotent: does nothing when
# the environment already imports them all.
set -e
venv=${TWIN_VENV:-target/venv}
if ! command -v python3 >/dev/null 2>&1; then
	echo "install-python-tools: python3 is missing: install it (apt-get install python3 python3-venv)" >&2
	exit 1
fi
if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c 'import pycocotools.coco, skimage.filters, scipy.stats, cv2, junitparser' >/dev/null 2>&1; then
	exit 0
fi
if ! python3 -m venv "$venv" >/dev/null 2>&1; then
	# Debian's python3 ships venv in a package of its own.
	if [ "$(id -u)" -ne 0 ]; then
		echo "install-python-tools: python3 -m venv failed; install python3-venv (as root)" >&2
		exit 1
	fi
	DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends python3-venv
	python3 -m venv "$venv"
fi
echo "install-python-tools: installing pycocotools, scikit-image, opencv-python-headless and junitparser into $venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check pycocotools scikit-image opencv-python-headless junitparser
"$venv/bin/python" -c 'import pycocotools.coco, skimage.filters, scipy.stats, cv2, junitparser'
