"""Vendor Leaflet into ``covplan/data/js/leaflet/`` for offline maps.

:func:`covplan.explore.explore` inlines Leaflet's JavaScript and CSS into the
HTML it writes, so the map opens without any network. This script fetches
the npm package ``leaflet`` (:data:`VERSION`) with ``npm pack`` (the npm
registry's ordinary client), checks the tarball's SHA-512 against the
registry's ``dist.integrity``, and copies into ``covplan/data/js/leaflet/``:

* ``leaflet.js``, ``leaflet.css`` (from the package's ``dist/``),
* ``images/layers.png``, ``images/layers-2x.png``, ``images/marker-icon.png``
  (the images ``leaflet.css`` refers to; inlined as data URIs),
* ``LICENSE`` (Leaflet's BSD 2-Clause licence).

Run: ``python scripts/vendor_leaflet.py`` (needs ``npm`` on PATH). The
output is byte-for-byte the package's files, so it is the same on every run.
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import io
import json
import shutil
import subprocess
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "covplan" / "data" / "js" / "leaflet"
PACKAGE = "leaflet"
VERSION = "1.9.4"
#: Path in the npm tarball -> path under ``OUT``.
FILES = {
    "package/dist/leaflet.js": "leaflet.js",
    "package/dist/leaflet.css": "leaflet.css",
    "package/dist/images/layers.png": "images/layers.png",
    "package/dist/images/layers-2x.png": "images/layers-2x.png",
    "package/dist/images/marker-icon.png": "images/marker-icon.png",
    "package/LICENSE": "LICENSE",
}


def _npm(*args: str, cwd: Path) -> str:
    npm = shutil.which("npm")
    if npm is None:
        msg = "npm is not on PATH; install Node.js/npm (Debian: apt-get install npm)"
        raise SystemExit(msg)
    proc = subprocess.run([npm, *args], cwd=cwd, capture_output=True, text=True, check=True)
    return proc.stdout


def fetch(out: Path = OUT) -> dict[str, str]:
    """Fetch ``leaflet@VERSION`` from the npm registry; write FILES under ``out``.

    Returns the SHA-256 of every file written, by its path under ``out``.
    """
    spec = f"{PACKAGE}@{VERSION}"
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        integrity = json.loads(_npm("view", spec, "dist.integrity", "--json", cwd=work))
        name = _npm("pack", spec, "--silent", cwd=work).strip().splitlines()[-1]
        data = (work / name).read_bytes()
    algo, _, want = integrity.partition("-")
    got = base64.b64encode(hashlib.new(algo, data).digest()).decode()
    if algo != "sha512" or got != want:
        msg = f"{spec}: tarball {algo} {got} does not match the registry's {integrity}"
        raise SystemExit(msg)
    sums: dict[str, str] = {}
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        for member, target in FILES.items():
            fh = tar.extractfile(member)
            if fh is None:
                msg = f"{spec}: {member} is missing from the package"
                raise SystemExit(msg)
            content = fh.read()
            path = out / target
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(content)
            sums[target] = hashlib.sha256(content).hexdigest()
    return sums


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help="output directory")
    args = parser.parse_args()
    sums = fetch(args.out)
    print(f"{PACKAGE} {VERSION} -> {args.out}")
    for target, digest in sums.items():
        size = (args.out / target).stat().st_size
        print(f"  {target:24s} {size:>8,d} B  sha256 {digest}")


if __name__ == "__main__":
    main()
