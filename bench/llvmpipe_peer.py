"""Mesa llvmpipe (real OpenGL on the CPU) as a peer: bilinear and trilinear full-screen passes.

Run by ``bench/perf_table.py`` in a subprocess per measurement (Mesa picks its driver once per
process). The workload matches bench/workloads.py: a 2048x2048 RGBA float32 texture, 1920x1080
pixels, uv = R(θ)·(x, y)·1.5/2048 + 0.1 with its exact derivatives through textureGrad.
Prints one JSON line: {"bilinear": Mpix/s, "trilinear": Mpix/s} per pattern asked for.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time

FRAG = """
#version 330
uniform sampler2D tex;
uniform vec2 rot;   // (cos θ, sin θ)
uniform float scale;
out vec4 colour;
void main() {
    vec2 p = gl_FragCoord.xy - 0.5;
    vec2 uv = vec2(rot.x * p.x - rot.y * p.y, rot.y * p.x + rot.x * p.y) * scale + 0.1;
    vec2 dx = vec2(rot.x, rot.y) * scale;
    vec2 dy = vec2(-rot.y, rot.x) * scale;
    colour = textureGrad(tex, uv, dx, dy);
}
"""
VERT = """
#version 330
in vec2 pos;
void main() { gl_Position = vec4(pos, 0.0, 1.0); }
"""


def measure(angle_deg: float, frames: int) -> dict:
    import moderngl
    import numpy as np

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    size, (w, h) = 2048, (1920, 1080)
    data = np.random.default_rng(0).random((size, size, 4), dtype=np.float32)
    tex = ctx.texture((size, size), 4, data.tobytes(), dtype="f4")
    tex.build_mipmaps()
    tex.repeat_x = tex.repeat_y = True
    tex.use(0)
    prog = ctx.program(vertex_shader=VERT, fragment_shader=FRAG)
    a = math.radians(angle_deg)
    prog["rot"].value = (math.cos(a), math.sin(a))
    prog["scale"].value = 1.5 / size
    vbo = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], dtype="f4").tobytes())
    vao = ctx.simple_vertex_array(prog, vbo, "pos")
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((w, h), 4, dtype="f4")])
    fbo.use()
    out = {}
    for name, filt in (("bilinear", (moderngl.LINEAR, moderngl.LINEAR)),
                       ("trilinear", (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR))):  # fmt: skip
        tex.filter = filt
        vao.render(moderngl.TRIANGLES)
        ctx.finish()
        t = time.perf_counter()
        for _ in range(frames):
            vao.render(moderngl.TRIANGLES)
            # one frame at a time: llvmpipe's binner drops the commands of a tile that a later opaque
            # triangle covers whole, so unflushed back-to-back passes would render only the last one
            ctx.finish()
        out[name] = w * h * frames / (time.perf_counter() - t) / 1e6
    pixels = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
    if not 0.3 < float(pixels.mean()) < 0.7:  # the random texture averages 0.5 (alpha included)
        raise RuntimeError(f"llvmpipe rendered nothing plausible (mean {pixels.mean():.3f})")
    out["renderer"] = ctx.info["GL_RENDERER"]
    return out


def run(angle_deg: float, frames: int = 5, threads: int = 2) -> dict | None:
    """Measure in a subprocess; None when no EGL/llvmpipe is available."""
    import subprocess

    env = dict(os.environ, EGL_PLATFORM="surfaceless", GALLIUM_DRIVER="llvmpipe", LP_NUM_THREADS=str(threads))
    proc = subprocess.run([sys.executable, __file__, str(angle_deg), str(frames)], env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    if proc.returncode != 0:
        return None
    return json.loads(proc.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    print(json.dumps(measure(float(sys.argv[1]), int(sys.argv[2]))))
