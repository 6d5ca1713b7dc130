#!/bin/sh
# pycocotools, the COCO reference loader that a test checks `twin dataset`'s coco.json
# against. Idempotent: does nothing when python3 already imports it.
set -e
if ! command -v python3 >/dev/null 2>&1; then
	echo "python3 is missing: install it (apt-get install python3 python3-pip)" >&2
	exit 1
fi
if python3 -c 'import pycocotools.coco' >/dev/null 2>&1; then
	exit 0
fi
echo "installing pycocotools (pip)"
# A Debian system python refuses system-wide pip installs (PEP 668): install for the user.
python3 -m pip install --quiet pycocotools ||
	python3 -m pip install --quiet --user --break-system-packages pycocotools
python3 -c 'import pycocotools.coco'
