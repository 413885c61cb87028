"""A float64 NumPy supersampler of a small scene that shares no code with texsim.

It checks the fused ground truth (sampling/report/truth.py, docs/truth.md) from outside: its own
camera rays, ray-quad and ray-sphere intersection, uv mapping, REPEAT wrap and bilinear texel
fetch, cube-map face selection (GL 4.6 Table 8.19) with seamless bilinear filtering (the missing
corner texel the mean of the three that exist), and its own sky, rasterised into its own cube map.
Only the scene's numbers and the texture file's bytes are shared.

Box pixel filter: pixel (i, j) covers [i, i+1) x [j, j+1) in image coordinates (row j downward),
jittered n x n strata, R independent replicates; the standard error is that of the replicates' means.
"""

from __future__ import annotations

import math

import numpy as np

# ---- the sky, from its definition (a horizon-to-zenith gradient, a ground, a sun disc and its glow)


def sky_radiance(d: np.ndarray, sky: dict) -> np.ndarray:
    """Radiance (..., 3) of directions (..., 3): gradient by √max(y, 0), a 0.05-wide blend into the
    ground below the horizon, the glow exp(−angle/width) added, the sun's radiance inside its disc."""
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    y = d[..., 1:2]
    up = np.sqrt(np.clip(y, 0.0, 1.0))
    out = (1 - up) * np.array(sky["horizon"]) + up * np.array(sky["zenith"])
    g = np.clip(-y / 0.05, 0.0, 1.0)
    out = (1 - g) * out + g * np.array(sky["ground"])
    sun = np.array(sky["sun_direction"], float)
    sun /= np.linalg.norm(sun)
    angle = np.arccos(np.clip(d @ sun, -1.0, 1.0))[..., None]
    out = out + np.array(sky["glow"]) * np.exp(-angle / sky["glow_width"])
    return np.where(angle <= sky["sun_angular_radius"], np.array(sky["sun_radiance"], float), out)


# ---- cube maps (GL 4.6 Table 8.19: faces +X, −X, +Y, −Y, +Z, −Z; texel row j runs along t)


def face_direction(face: int, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The (unnormalised) direction of face coordinates (s, t) in [0, 1]: Table 8.19 inverted."""
    sc, tc = 2 * s - 1, 2 * t - 1
    one = np.ones_like(sc)
    return np.stack({0: (one, -tc, -sc), 1: (-one, -tc, sc), 2: (sc, one, tc), 3: (sc, -one, -tc),
                     4: (sc, -tc, one), 5: (-sc, -tc, -one)}[face], axis=-1)  # fmt: skip


def select_face(d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(face, s, t) of directions (n, 3): the major axis (ties to z, then y), s = (sc/|ma| + 1)/2."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    face = np.where((az >= ax) & (az >= ay), np.where(z >= 0, 4, 5),
                    np.where(ay >= ax, np.where(y >= 0, 2, 3), np.where(x >= 0, 0, 1)))  # fmt: skip
    sc = np.choose(face, [-z, z, x, x, x, -x])
    tc = np.choose(face, [-y, -y, z, -z, -y, -y])
    ma = np.choose(face, [ax, ax, ay, ay, az, az])
    return face, (sc / ma + 1) / 2, (tc / ma + 1) / 2


def rasterise_cube(sky: dict, size: int, supersample: int) -> np.ndarray:
    """(6, size, size, 3): each texel the mean radiance over supersample² points of its square."""
    n = size * supersample
    c = (np.arange(n) + 0.5) / n
    s, t = np.meshgrid(c, c)
    faces = [sky_radiance(face_direction(f, s, t), sky).reshape(size, supersample, size, supersample, 3)
             .mean(axis=(1, 3)) for f in range(6)]  # fmt: skip
    return np.stack(faces).astype(np.float32).astype(np.float64)


def cube_bilinear(cube: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Seamless LINEAR lookup of level 0 at directions (n, 3).

    A tap beyond a face edge reads the texel its centre falls in once the face plane is extended
    and the point re-projected (the neighbouring face's edge texel); a tap beyond two edges (a
    corner) is the mean of the footprint's other three taps.
    """
    size = cube.shape[1]
    face, s, t = select_face(d)
    x, y = s * size - 0.5, t * size - 0.5
    i0, j0 = np.floor(x).astype(int), np.floor(y).astype(int)
    a, b = (x - i0)[:, None], (y - j0)[:, None]

    def tap(i, j):
        out = np.zeros((len(d), 3))
        inside_i, inside_j = (i >= 0) & (i < size), (j >= 0) & (j < size)
        on = inside_i & inside_j
        out[on] = cube[face[on], j[on], i[on]]
        edge = inside_i ^ inside_j
        for f in range(6):
            k = edge & (face == f)
            if k.any():
                g, s2, t2 = select_face(face_direction(f, (i[k] + 0.5) / size, (j[k] + 0.5) / size))
                ii = np.clip(np.floor(s2 * size).astype(int), 0, size - 1)
                jj = np.clip(np.floor(t2 * size).astype(int), 0, size - 1)
                out[k] = cube[g, jj, ii]
        return out, ~(inside_i | inside_j)

    taps = [tap(i0 + di, j0 + dj) for dj in (0, 1) for di in (0, 1)]
    vals = [v for v, _ in taps]
    for k, (_, corner) in enumerate(taps):
        if corner.any():
            others = [vals[m][corner] for m in range(4) if m != k]
            vals[k][corner] = sum(others) / 3
    t00, t10, t01, t11 = vals
    return (1 - a) * (1 - b) * t00 + a * (1 - b) * t10 + (1 - a) * b * t01 + a * b * t11


# ---- textures (REPEAT, LINEAR on level 0; texel (i, j) centred at ((i + ½)/W, (j + ½)/H))


def bilinear_repeat(tex: np.ndarray, uv: np.ndarray) -> np.ndarray:
    h, w = tex.shape[:2]
    x, y = uv[:, 0] * w - 0.5, uv[:, 1] * h - 0.5
    i0, j0 = np.floor(x).astype(int), np.floor(y).astype(int)
    a, b = (x - i0)[:, None], (y - j0)[:, None]
    i1, j1 = (i0 + 1) % w, (j0 + 1) % h
    i0, j0 = i0 % w, j0 % h
    return ((1 - a) * (1 - b) * tex[j0, i0] + a * (1 - b) * tex[j0, i1] + (1 - a) * b * tex[j1, i0]
            + a * b * tex[j1, i1])  # fmt: skip


# ---- the scene: rays, hits, shading


def camera_rays(cam: dict, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Unit directions through image points (px, py) (pixel units, y downward), gluLookAt-style basis."""
    w, h = cam["resolution"]
    f = np.subtract(cam["look_at"], cam["position"]).astype(float)
    f /= np.linalg.norm(f)
    s = np.cross(f, cam["up"])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    step = 2 * math.tan(math.radians(cam["fov_y"]) / 2) / h
    d = f + (px - w / 2)[:, None] * (s * step) + (py - h / 2)[:, None] * (-u * step)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def hit_quad(o, d, quad) -> tuple[np.ndarray, np.ndarray]:
    """(t, uv) of rays against {corner + a·edge_u + b·edge_v, 0 ≤ a, b ≤ 1}; t = inf on a miss."""
    c, eu, ev = (np.array(quad[k], float) for k in ("corner", "edge_u", "edge_v"))
    n = np.cross(eu, ev)
    denom = d @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((c - o) @ n) / denom
    p = o + t[:, None] * d - c
    # a, b from p = a·eu + b·ev (least squares on the plane: the 2x2 Gram system)
    g = np.array([[eu @ eu, eu @ ev], [eu @ ev, ev @ ev]])
    ab = np.linalg.solve(g, np.stack([p @ eu, p @ ev])).T
    ok = (np.abs(denom) > 1e-300) & (t > 1e-9) & np.all((ab >= 0) & (ab <= 1), axis=1)
    scale = np.array(quad.get("uv", {}).get("scale", (1, 1)), float)
    return np.where(ok, t, np.inf), ab * scale


def hit_sphere(o, d, sphere) -> tuple[np.ndarray, np.ndarray]:
    """(t, unit normal) of rays against a sphere; t = inf on a miss."""
    c, r = np.array(sphere["center"], float), float(sphere["radius"])
    oc = o - c
    bq = d @ oc
    disc = bq * bq - (oc @ oc - r * r)
    root = np.sqrt(np.maximum(disc, 0))
    t = np.where(-bq - root > 1e-9, -bq - root, -bq + root)
    t = np.where((disc >= 0) & (t > 1e-9), t, np.inf)
    n = (o + np.where(np.isfinite(t), t, 0)[:, None] * d - c) / r
    return t, n


def shade(scene: dict, textures: dict, cube: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Radiance along rays from the camera: the nearest quad (textured) or sphere (mirror), else the sky."""
    o = np.array(scene["camera"]["position"], float)
    best = np.full(len(d), np.inf)
    out = cube_bilinear(cube, d)
    for prim in scene["primitives"]:
        mat = scene["materials"][prim["material"]]
        if prim["kind"] == "quad":
            t, uv = hit_quad(o, d, prim)
            near = t < best
            if near.any():
                out[near] = bilinear_repeat(textures[mat["texture"]], uv[near])
        else:
            t, n = hit_sphere(o, d, prim)
            near = t < best
            if near.any():
                dn = d[near]
                r = dn - 2 * np.sum(dn * n[near], axis=1, keepdims=True) * n[near]
                out[near] = np.array(mat.get("tint", (1, 1, 1)), float) * cube_bilinear(cube, r)
        best = np.minimum(best, t)
    return out


def supersample(scene: dict, textures: dict, cube: np.ndarray, strata: int, replicates: int,
                seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Box-filtered image (H, W, 3) and its standard error (H, W) of the channel mean, float64."""
    w, h = scene["camera"]["resolution"]
    rng = np.random.default_rng(seed)
    jj, ii = np.mgrid[0:h, 0:w]
    means = []
    for _ in range(replicates):
        acc = np.zeros((h * w, 3))
        for sy in range(strata):
            for sx in range(strata):
                px = ii.ravel() + (sx + rng.random(h * w)) / strata
                py = jj.ravel() + (sy + rng.random(h * w)) / strata
                acc += shade(scene, textures, cube, camera_rays(scene["camera"], px, py))
        means.append((acc / strata**2).reshape(h, w, 3))
    means = np.stack(means)
    se = means.std(axis=0, ddof=1) / math.sqrt(replicates)
    return means.mean(axis=0), se.mean(axis=-1)
