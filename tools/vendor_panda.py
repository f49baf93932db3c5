"""Write tamp/models/panda/ from example-robot-data's `panda_description` (Apache-2.0): the URDF with its
collision meshes converted from binary STL (which Drake does not read) to OBJ, used for drawing too (the visual
COLLADA meshes are 10 MB Drake cannot read either), the finger `mimic` dropped (each finger joint is driven, as the
UR5 gripper's are) and the SRDF's adjacent-link pairs declared as collision filter groups (the SRDF itself is
kept beside it for planners that read one).

    pip download --no-deps example-robot-data==6.0.0
    python tools/vendor_panda.py example_robot_data-6.0.0-0-py3-none-any.whl

Run once by a maintainer; the library reads only the files it writes (nothing is downloaded at run time).
"""
from __future__ import annotations

import argparse
import struct
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np

SOURCE = "cmeel.prefix/share/example-robot-data/robots/panda_description/"
OUT = Path(__file__).resolve().parents[1] / "tamp" / "models" / "panda"


def stl_to_obj(data: bytes) -> str:
    """A binary STL's triangles as OBJ text: shared vertices merged, one normal per face (Drake's renderer needs
    normals), each face wound counter-clockwise about its normal."""
    (n,) = struct.unpack_from("<I", data, 80)
    tris = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                         count=n, offset=84)["v"].astype(float)
    verts, index = np.unique(np.round(tris.reshape(-1, 3), 7), axis=0, return_inverse=True)
    faces = index.reshape(-1, 3) + 1
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    length = np.linalg.norm(normals, axis=1)
    keep = (length > 1e-12) & np.array([len(set(f)) == 3 for f in faces])
    normals = normals[keep] / length[keep, None]
    lines = [f"v {x:.7g} {y:.7g} {z:.7g}" for x, y, z in verts]
    lines += [f"vn {x:.6g} {y:.6g} {z:.6g}" for x, y, z in normals]
    lines += [f"f {a}//{k} {b}//{k} {c}//{k}" for k, (a, b, c) in enumerate(faces[keep], start=1)]
    return "\n".join(lines) + "\n"


def adjacent_pairs(srdf: str) -> list[tuple[str, str]]:
    """The SRDF's `disable_collisions` link pairs (links that touch by design)."""
    return [(e.get("link1"), e.get("link2")) for e in ET.fromstring(srdf).iter("disable_collisions")]


def convert(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as z:
        read = lambda name: z.read(SOURCE + name)  # noqa: E731
        urdf = ET.fromstring(read("urdf/panda.urdf"))
        meshes = OUT / "meshes"
        meshes.mkdir(parents=True, exist_ok=True)
        for link in urdf.iter("link"):
            collision = link.find("collision/geometry/mesh")
            for visual in link.findall("visual"):
                link.remove(visual)
            if collision is None:
                continue
            stem = Path(collision.get("filename")).stem
            (meshes / f"{stem}.obj").write_text(stl_to_obj(read(f"meshes/collision/{stem}.stl")))
            collision.set("filename", f"meshes/{stem}.obj")
            visual = ET.SubElement(link, "visual")
            ET.SubElement(ET.SubElement(visual, "geometry"), "mesh", filename=f"meshes/{stem}.obj")
        for joint in urdf.iter("joint"):
            for tag in ("mimic", "safety_controller"):
                for e in joint.findall(tag):
                    joint.remove(e)
        for i, (a, b) in enumerate(adjacent_pairs(read("srdf/panda.srdf").decode())):
            group = ET.SubElement(urdf, "drake:collision_filter_group", name=f"adjacent_{i}")
            for link in (a, b):
                ET.SubElement(group, "drake:member", link=link)
            ET.SubElement(group, "drake:ignored_collision_filter_group", name=f"adjacent_{i}")
        urdf.set("xmlns:drake", "http://drake.mit.edu")
        ET.indent(urdf)
        (OUT / "panda.urdf").write_text(
            "<?xml version=\"1.0\"?>\n<!-- Written by tools/vendor_panda.py from example-robot-data 6.0.0's "
            "panda_description (Apache-2.0, LICENSE beside this file); do not edit by hand. -->\n"
            + ET.tostring(urdf, encoding="unicode") + "\n")
        (OUT / "LICENSE").write_bytes(read("LICENSE"))
        (OUT / "panda.srdf").write_bytes(read("srdf/panda.srdf"))  # for planners that read one (mplib)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("wheel", type=Path, help="example_robot_data-6.0.0-0-py3-none-any.whl")
    convert(ap.parse_args().wheel)
