"""MuJoCo geoms as MeshCat objects: shapes, sizes, materials, the checker texture."""

from __future__ import annotations

import io
import math

import numpy as np

_VISIBLE_GROUPS = 3
"""Geom groups 0, 1, 2 are drawn (MuJoCo's default mjvOption.geomgroup)."""


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _pose(pos, mat) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.asarray(mat, float).reshape(3, 3)
    T[:3, 3] = pos
    return T


def _material(model, g: int):
    """A MeshLambertMaterial with the geom's colour (its material's rgba if it has one)
    and, for a textured 2D material, the texture as a PNG repeated like MuJoCo does."""
    import meshcat.geometry as mg
    import mujoco

    mat = int(model.geom_matid[g])
    rgba = np.asarray(model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g], float)
    opts = {"opacity": float(rgba[3])} if rgba[3] < 1 else {}
    if mat >= 0:
        tex = np.atleast_1d(model.mat_texid[mat])
        tid = int(tex[int(mujoco.mjtTextureRole.mjTEXROLE_RGB)] if tex.size > 1 else tex[0])
        if tid >= 0 and int(model.tex_type[tid]) == int(mujoco.mjtTexture.mjTEXTURE_2D):
            from PIL import Image

            w, h, c = (int(model.tex_width[tid]), int(model.tex_height[tid]),
                       int(model.tex_nchannel[tid]))
            a = int(model.tex_adr[tid])
            img = np.asarray(model.tex_data[a:a + w * h * c], np.uint8).reshape(h, w, c)
            buf = io.BytesIO()
            Image.fromarray(img[..., :3] if c >= 3 else img[..., 0]).save(buf, "PNG",
                                                                          optimize=True)
            rep = np.asarray(model.mat_texrepeat[mat], float)
            if model.mat_texuniform[mat]:  # texrepeat per metre: repeats over the extent
                size = np.where(model.geom_size[g][:2] > 0, model.geom_size[g][:2],
                                model.stat.extent)
                # MuJoCo draws a plane's uniform texture once per 2 / texrepeat metres
                # (measured on its offscreen render), other geoms once per 1 / texrepeat
                plane = int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_PLANE)
                rep = rep * size * (1 if plane else 2)
            opts["map"] = mg.ImageTexture(mg.PngImage(buf.getvalue()), wrap=[1000, 1000],
                                          repeat=[float(rep[0]), float(rep[1])])
    color = int(np.clip(rgba[0] * 255, 0, 255)) << 16 | int(np.clip(rgba[1] * 255, 0, 255)) \
        << 8 | int(np.clip(rgba[2] * 255, 0, 255))
    return mg.MeshLambertMaterial(color=color, **opts)


def _geom_parts(model, g: int) -> list[tuple[object, np.ndarray]]:
    """MeshCat geometries and their transforms in the geom's frame (MuJoCo -> MeshCat)."""
    import meshcat.geometry as mg
    import mujoco

    T = mujoco.mjtGeom
    kind, size = int(model.geom_type[g]), np.asarray(model.geom_size[g], float)
    if kind == T.mjGEOM_PLANE:
        sx, sy = (s if s > 0 else model.stat.extent for s in size[:2])
        thick = 0.002 * max(sx, sy)
        off = np.eye(4)
        off[2, 3] = -thick / 2  # the top face is the plane
        return [(mg.Box([2 * sx, 2 * sy, thick]), off)]
    if kind == T.mjGEOM_BOX:  # MuJoCo: half sizes; MeshCat: full lengths
        return [(mg.Box(list(2 * size)), np.eye(4))]
    if kind == T.mjGEOM_SPHERE:
        return [(mg.Sphere(size[0]), np.eye(4))]
    if kind == T.mjGEOM_ELLIPSOID:
        return [(mg.Ellipsoid(list(size)), np.eye(4))]
    if kind in (T.mjGEOM_CYLINDER, T.mjGEOM_CAPSULE):  # MuJoCo: along z; MeshCat: along y
        parts = [(mg.Cylinder(2 * size[1], size[0]), _rot_x(math.pi / 2))]
        if kind == T.mjGEOM_CAPSULE:
            for sign in (-1, 1):
                end = np.eye(4)
                end[2, 3] = sign * size[1]
                parts.append((mg.Sphere(size[0]), end))
        return parts
    return []  # meshes, height fields, SDFs: not in the floor's model


def _clean(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def _add_geoms(vis, model, geoms, frame: np.ndarray) -> None:
    """Set each geom under ``vis``; frame: 4x4 world -> parent (inverse of its pose)."""
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for g in geoms:
        parts = _geom_parts(model, g)
        if not parts:
            continue
        name = _clean(model.geom(g).name or f"geom{g}")
        T = frame @ _pose(data.geom_xpos[g], data.geom_xmat[g])
        mat = _material(model, g)
        node = vis[name]
        if len(parts) == 1:
            geom, local = parts[0]
            node.set_object(geom, mat)
            node.set_transform(T @ local)
            continue
        node.set_transform(T)
        for i, (geom, local) in enumerate(parts):
            node[f"part{i}"].set_object(geom, mat)
            node[f"part{i}"].set_transform(local)
