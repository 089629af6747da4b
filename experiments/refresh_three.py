"""Refresh the vendored three.js of the booklet's 3D viewer (legocp/instructions/vendor/).

    python experiments/refresh_three.py [--version 0.187.0]

Installs ``three`` (pinned) and the ``esbuild`` bundler from the npm registry into a
temporary folder, bundles the classes the viewer uses (``ENTRY`` below, with three's
OrbitControls) into one minified classic script that defines the global ``THREE``, and
writes it with three's licence and version next to the viewer. From r176 on the three
package ships no minified build, and its ES modules import each other by relative paths,
which a page opened from disk cannot load without a server: one self-contained script can
be inlined into the booklet. Needs node and npm.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
from pathlib import Path

from legocp.jsonio import dumps

VERSION = "0.187.0"
ESBUILD = "0.25.12"
VENDOR = Path(__file__).resolve().parents[1] / "legocp" / "instructions" / "vendor"

#: What legocp/instructions/viewer.js reads from THREE.
ENTRY = """\
export { WebGLRenderer, Scene, PerspectiveCamera, Color, BoxGeometry, CylinderGeometry,
  InstancedMesh,
  MeshLambertMaterial, MeshBasicMaterial, LineBasicMaterial, LineSegments, BufferGeometry,
  Float32BufferAttribute, Matrix4, Vector3, Vector2, Raycaster, AmbientLight,
  DirectionalLight, HemisphereLight, Box3, Object3D, SRGBColorSpace } from 'three';
export { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--version", default=VERSION, help=f"three's version (default {VERSION})")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "package.json").write_text(dumps({"name": "vendor", "private": True}))
        subprocess.run(["npm", "install", "--no-audit", "--no-fund", "--silent",
                        f"three@{args.version}", f"esbuild@{ESBUILD}"], cwd=root, check=True)
        (root / "entry.js").write_text(ENTRY)
        out = root / "three.min.js"
        subprocess.run([str(root / "node_modules" / ".bin" / "esbuild"), "entry.js",
                        "--bundle", "--minify", "--format=iife", "--global-name=THREE",
                        "--legal-comments=inline", f"--outfile={out.name}"],
                       cwd=root, check=True)
        text = out.read_text()
        if "</script" in text.lower():
            raise SystemExit("the bundle contains '</script': it cannot be inlined as it is")
        VENDOR.mkdir(parents=True, exist_ok=True)
        (VENDOR / "three.min.js").write_text(f"/* three.js {args.version} (MIT), "
                                             "see LICENSE */\n" + text)
        shutil.copy(root / "node_modules" / "three" / "LICENSE", VENDOR / "LICENSE")
        (VENDOR / "VERSION").write_text(args.version + "\n")
    print(f"{VENDOR / 'three.min.js'}: three {args.version}, "
          f"{(VENDOR / 'three.min.js').stat().st_size} bytes")


if __name__ == "__main__":
    main()
