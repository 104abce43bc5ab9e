#!/usr/bin/env python3
"""The peer benchmark's llvmpipe side: draws a scene exported by
`chiaro bench --export-scene DIR` with OpenGL 3.3 on Mesa's llvmpipe (EGL,
headless), with the same formulas as Chiaro's shade stage:

- three.js Phong: Lambert diffuse (colour/pi), BlinnPhong specular (Schlick in
  its exp2 form, D = (1/pi)(shininess/2+1) dot_nh^shininess, times 1/4),
  ambient + hemisphere irradiance (crates/chiaro/src/shade/lights.rs);
- tangent-space normal maps in the mesh tangent frame: decode rgb*2-1,
  renormalise, normal_scale, T made orthogonal to N, B = sign(w) N x T
  (crates/chiaro/src/shade/normal_map.rs);
- colour maps as GL_SRGB8_ALPHA8 with Chiaro's own mip levels (trilinear);
- PCF shadows: 5 bilinear sampler2DShadow compares on a Vogel disk rotated by
  interleaved gradient noise, each against the receiver's plane depth at the
  tap plus Chiaro's slope tolerance (crates/chiaro/src/shadow/filter.rs, lookup.rs);
- output encoded to sRGB with three.js's 0.41666 exponent (crates/chiaro/src/color.rs).

Usage (LP_NUM_THREADS sets llvmpipe's rasterizer threads):
  race.py time DIR [--frames N] [--warmup N] [-o out.png]   # prints one JSON line
  race.py oneshot DIR -o out.png                           # create, load, draw once, write
"""

import argparse
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

import moderngl
import numpy as np
from PIL import Image

EXPORT_VERSION = 1
GL_SRGB8_ALPHA8 = 0x8C43
GOLDEN_ANGLE = 2.3999632
VOGEL5 = ", ".join(
    "vec2(%.9f, %.9f)" % (math.sqrt((i + 0.5) / 5) * math.cos(i * GOLDEN_ANGLE), math.sqrt((i + 0.5) / 5) * math.sin(i * GOLDEN_ANGLE))
    for i in range(5)
)

SHADOW_VS = """
#version 330
uniform mat4 u_light_vp;
in vec3 in_position;
void main() { gl_Position = u_light_vp * vec4(in_position, 1.0); }
"""

SHADOW_FS = """
#version 330
void main() {}
"""

MAIN_VS = """
#version 330
uniform mat4 u_view_proj;
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec4 in_tangent;
out vec3 v_pos;
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_tangent;
void main() {
    v_pos = in_position;
    v_normal = in_normal;
    v_uv = in_uv;
    v_tangent = in_tangent;
    gl_Position = u_view_proj * vec4(in_position, 1.0);
}
"""

# Specialised per material permutation and light count by #defines, as
# three.js compiles its programs (USE_MAP, USE_NORMALMAP, NUM_DIR_LIGHTS...).
MAIN_FS = """
const float PI = 3.141592653589793;
in vec3 v_pos;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_tangent;
out vec4 f_color;

uniform vec3 u_color;
uniform vec3 u_specular;
uniform vec3 u_emissive;
uniform float u_shininess;
uniform sampler2D u_map;
uniform sampler2D u_normal_map;
uniform mat3 u_map_uv;
uniform mat3 u_normal_uv;
uniform vec2 u_normal_scale;

uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;
uniform bool u_ortho;

uniform vec3 u_ambient;
uniform vec3 u_hemi_sky[ARRAY_HEMI];
uniform vec3 u_hemi_ground[ARRAY_HEMI];
uniform vec3 u_hemi_up[ARRAY_HEMI];
uniform vec3 u_dir_to_light[ARRAY_DIR];
uniform vec3 u_dir_color[ARRAY_DIR];

uniform bool u_receive;
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_shadow_view;
uniform float u_sh_near;
uniform float u_sh_far;
uniform float u_sh_size;
uniform vec4 u_sh_lrtb;        // left, right, top, bottom
uniform float u_sh_bias;
uniform float u_sh_normal_bias;
uniform float u_sh_slope_bias;
uniform float u_sh_radius;

// Chiaro's LightMaps::visibility + probe + pcf (5 taps), with one
// sampler2DShadow bilinear compare per tap against the receiver's plane
// depth at the tap.
// Tap i of 5 on the unit Vogel disk: radius sqrt((i+.5)/5), angle i * golden angle.
const vec2 VOGEL5[5] = vec2[5](%(VOGEL5)s);

float shadow_visibility(vec3 p, vec3 n, vec3 to_light) {
    if (dot(n, to_light) < 0.0) n = -n;
    p += n * u_sh_normal_bias;
    vec3 pv = (u_shadow_view * vec4(p, 1.0)).xyz;
    vec3 nv = mat3(u_shadow_view) * n;
    nv = length(nv) > 0.0 ? normalize(nv) : vec3(0.0);
    float left = u_sh_lrtb.x, right = u_sh_lrtb.y, top = u_sh_lrtb.z, bottom = u_sh_lrtb.w;
    float s = u_sh_size;
    float d = -pv.z;
    float nx = 2.0 * (pv.x - left) / (right - left) - 1.0;
    float ny = 2.0 * (pv.y - bottom) / (top - bottom) - 1.0;
    float tx = (nx * 0.5 + 0.5) * s;
    float ty = (0.5 - ny * 0.5) * s;
    if (!(d >= u_sh_near && d <= u_sh_far)) return 1.0;
    if (!(tx >= 0.0 && ty >= 0.0 && tx <= s && ty <= s)) return 1.0;
    float c = max(abs(nv.z), 1e-6);
    float tn = min(sqrt(max(1.0 - c * c, 0.0)) / c, 20.0);
    float texel = (right - left) / s;
    float tolerance = u_sh_slope_bias * texel * (1.0 + tn) - u_sh_bias * (u_sh_far - u_sh_near);
    float k = -1.0 / nv.z;
    float pa = (dot(nv, pv) - nv.x * left - nv.y * top) * k;
    float pb = -nv.x * (right - left) / s * k;
    float pc = nv.y * (top - bottom) / s * k;
    float f = fract(0.06711056 * gl_FragCoord.x + 0.00583715 * gl_FragCoord.y);
    float phi = fract(52.9829189 * f) * 2.0 * PI;
    // The unrotated disk, turned by one sin/cos per pixel (as Chiaro's rotated_disk).
    float sp = sin(phi), cp = cos(phi);
    float sum = 0.0;
    for (int i = 0; i < 5; i++) {
        vec2 o = VOGEL5[i];
        float x = tx + (o.x * cp - o.y * sp) * u_sh_radius;
        float y = ty + (o.x * sp + o.y * cp) * u_sh_radius;
        float q = pa + pb * x + pc * y;
        float reach = 20.0 * texel * (1.0 + abs(x - tx) + abs(y - ty));
        q = min(max(q, d - reach), d + reach);
        float ref = (q - tolerance - u_sh_near) / (u_sh_far - u_sh_near);
        sum += textureLod(u_shadow_map, vec3(x / s, 1.0 - y / s, ref), 0.0);
    }
    return sum / 5.0;
}

float encode(float c) {
    c = clamp(c, 0.0, 1.0);
    return c <= 0.0031308 ? c * 12.92 : 1.055 * pow(c, 0.41666) - 0.055;
}

void main() {
    vec3 normal = normalize(v_normal);
    // Geometric normal of the triangle's plane (shadow lookups).
    vec3 gn = cross(dFdx(v_pos), dFdy(v_pos));
    gn = length(gn) > 0.0 ? normalize(gn) : normal;
#if HAS_NORMAL_MAP
    {
        vec2 nuv = (u_normal_uv * vec3(v_uv, 1.0)).xy;
        vec3 m = texture(u_normal_map, nuv).rgb * 2.0 - 1.0;
        m = length(m) > 0.0 ? normalize(m) : vec3(0.0, 0.0, 1.0);
        m.xy *= u_normal_scale;
        vec3 t = v_tangent.xyz;
        t = t - normal * dot(normal, t);
        if (v_tangent.w != 0.0 && length(t) > 0.0) {
            t = normalize(t);
            vec3 b = cross(normal, t) * sign(v_tangent.w);
            vec3 pn = mat3(t, b, normal) * m;
            normal = length(pn) > 0.0 ? normalize(pn) : normal;
        }
    }
#endif
    vec3 view_dir = u_ortho ? -u_camera_forward : normalize(u_camera_pos - v_pos);
    vec3 diffuse = u_color;
#if HAS_MAP
    vec2 muv = (u_map_uv * vec3(v_uv, 1.0)).xy;
    diffuse *= texture(u_map, muv).rgb;
#endif
    vec3 color;
#if KIND == 0
    color = diffuse;
#else
    {
        vec3 dd = vec3(0.0);
        vec3 ds = vec3(0.0);
        for (int i = 0; i < NUM_DIR; i++) {
            vec3 l = u_dir_to_light[i];
            float dot_nl = clamp(dot(normal, l), 0.0, 1.0);
            if (dot_nl <= 0.0) continue;
            float vis = (u_receive && i == SHADOW_LIGHT) ? shadow_visibility(v_pos, gn, l) : 1.0;
            vec3 irradiance = u_dir_color[i] * (dot_nl * vis);
            dd += irradiance * diffuse * (1.0 / PI);
#if KIND == 2
            {
                vec3 hv = l + view_dir;
                vec3 h = length(hv) > 0.0 ? normalize(hv) : vec3(0.0);
                float dot_nh = clamp(dot(normal, h), 0.0, 1.0);
                float dot_vh = clamp(dot(view_dir, h), 0.0, 1.0);
                float fresnel = exp2((-5.55473 * dot_vh - 6.98316) * dot_vh);
                vec3 F = u_specular * (1.0 - fresnel) + vec3(fresnel);
                float D = (1.0 / PI) * (u_shininess * 0.5 + 1.0) * pow(dot_nh, u_shininess);
                ds += irradiance * F * (0.25 * D);
            }
#endif
        }
        vec3 irr = u_ambient;
        for (int i = 0; i < NUM_HEMI; i++) {
            float w = 0.5 * dot(normal, u_hemi_up[i]) + 0.5;
            irr += mix(u_hemi_ground[i], u_hemi_sky[i], w);
        }
        color = dd + ds + irr * diffuse * (1.0 / PI) + u_emissive;
    }
#endif
    f_color = vec4(encode(color.r), encode(color.g), encode(color.b), 1.0);
}
""" % {"VOGEL5": VOGEL5}


def mat_bytes(values):
    return np.asarray(values, dtype="f4").tobytes()


def set_uniform(prog, name, value):
    """Sets a uniform the compiler kept (unused ones are optimised out)."""
    if name in prog:
        u = prog[name]
        if isinstance(value, (bytes, bytearray)):
            u.write(value)
        else:
            u.value = value


FILTERS = {
    "nearest": moderngl.NEAREST,
    "linear": moderngl.LINEAR,
    "nearest_mipmap_nearest": moderngl.NEAREST_MIPMAP_NEAREST,
    "linear_mipmap_nearest": moderngl.LINEAR_MIPMAP_NEAREST,
    "nearest_mipmap_linear": moderngl.NEAREST_MIPMAP_LINEAR,
    "linear_mipmap_linear": moderngl.LINEAR_MIPMAP_LINEAR,
}


class Race:
    """The exported scene as GL objects, drawn as a shadow pass then a main pass."""

    def __init__(self, ctx, data_dir, order="front-to-back"):
        self.ctx = ctx
        d = Path(data_dir)
        doc = json.loads((d / "scene.json").read_text())
        if doc.get("version") != EXPORT_VERSION:
            sys.exit(f"{d}/scene.json: export version {doc.get('version')}, expected {EXPORT_VERSION}")
        self.doc = doc
        self.width, self.height = doc["width"], doc["height"]
        b = doc["buffers"]
        read = lambda name: (d / b[name]).read_bytes()
        vbos = {k: ctx.buffer(read(k)) for k in ("position", "normal", "uv", "tangent")}
        ibo = ctx.buffer(read("index"))

        self.shadow_prog = ctx.program(vertex_shader=SHADOW_VS, fragment_shader=SHADOW_FS)
        self.shadow_vao = ctx.vertex_array(
            self.shadow_prog, [(vbos["position"], "3f", "in_position")], index_buffer=ibo, index_element_size=4
        )
        self.vbos, self.ibo = vbos, ibo
        # Uniforms every main-pass program gets, set when it is built.
        self.globals = []

        # Textures: every mip level as Chiaro built it.
        self.textures = []
        for t in doc["textures"]:
            levels = t["levels"]
            l0 = levels[0]
            fmt = GL_SRGB8_ALPHA8 if t["srgb"] else None
            kw = {"internal_format": fmt} if fmt else {}
            tex = ctx.texture((l0["width"], l0["height"]), 4, (d / l0["file"]).read_bytes(), **kw)
            if len(levels) > 1:
                tex.build_mipmaps(0, len(levels) - 1)
                for i, lv in enumerate(levels[1:], start=1):
                    tex.write((d / lv["file"]).read_bytes(), level=i)
            self.textures.append(tex)

        def slot(s):
            if s is None:
                return None
            for w in (s["wrap_s"], s["wrap_t"]):
                if w == "mirror":
                    sys.exit("mirrored wrapping is not supported by the peer script")
            sampler = ctx.sampler(
                repeat_x=s["wrap_s"] == "repeat",
                repeat_y=s["wrap_t"] == "repeat",
                filter=(FILTERS[s["min_filter"]], FILTERS[s["mag_filter"]]),
                anisotropy=float(s["anisotropy"]),
                texture=self.textures[s["texture"]],
            )
            return sampler, mat_bytes(s["uv_matrix"])

        self.materials = []
        for m in doc["materials"]:
            self.materials.append(
                {
                    "kind": {"basic": 0, "lambert": 1, "phong": 2}[m["kind"]],
                    "color": tuple(m["color"]),
                    "specular": tuple(m["specular"]),
                    "emissive": tuple(m["emissive"]),
                    "shininess": float(m["shininess"]),
                    "map": slot(m["map"]),
                    "normal_map": slot(m["normal_map"]),
                    "normal_scale": tuple(m["normal_scale"]),
                }
            )
        self.objects = doc["objects"]
        if order == "front-to-back":
            # Opaque objects nearest first by view depth of their vertices'
            # centre (three.js sorts opaque objects front to back too), so
            # llvmpipe's early depth test skips hidden fragments.
            pos = np.frombuffer(read("position"), "f4").reshape(-1, 3)
            idx = np.frombuffer(read("index"), "u4")
            eye, fwd = np.array(doc["camera"]["position"]), np.array(doc["camera"]["forward"])
            for o in self.objects:
                verts = pos[idx[o["first_index"] : o["first_index"] + o["index_count"]]]
                o["_z"] = float((verts.mean(axis=0) - eye) @ fwd)
            self.objects = sorted(self.objects, key=lambda o: o["_z"])

        # Lights.
        lights = doc["lights"]
        dirs = lights["directional"]
        hemis = lights["hemispheres"]
        casting = [i for i, l in enumerate(dirs) if l["shadow"] is not None]
        if len(casting) > 1:
            sys.exit("the peer script draws one shadow-casting light")
        self.defines = {
            "NUM_DIR": len(dirs),
            "NUM_HEMI": len(hemis),
            "ARRAY_DIR": max(len(dirs), 1),
            "ARRAY_HEMI": max(len(hemis), 1),
            "SHADOW_LIGHT": casting[0] if casting else -1,
        }
        cam = doc["camera"]
        g = self.globals.append
        g(("u_view_proj", self._view_proj(cam["projection"], cam["view"])))
        g(("u_camera_pos", tuple(cam["position"])))
        g(("u_camera_forward", tuple(cam["forward"])))
        g(("u_ortho", bool(cam["orthographic"])))
        g(("u_ambient", tuple(lights["ambient"])))
        arr = lambda xs: np.array(list(xs) or [[0.0, 0.0, 0.0]], "f4").tobytes()
        g(("u_hemi_sky", arr(h["sky"] for h in hemis)))
        g(("u_hemi_ground", arr(h["ground"] for h in hemis)))
        g(("u_hemi_up", arr(h["up"] for h in hemis)))
        g(("u_dir_to_light", arr(l["to_light"] for l in dirs)))
        g(("u_dir_color", arr(l["color"] for l in dirs)))
        g(("u_map", 0))
        g(("u_normal_map", 1))
        g(("u_shadow_map", 2))

        self.shadow = None
        if casting:
            sh = dirs[casting[0]]["shadow"]
            size = int(sh["size"])
            depth = ctx.depth_texture((size, size))
            depth.repeat_x = False
            depth.repeat_y = False
            depth.filter = (moderngl.LINEAR, moderngl.LINEAR)
            depth.compare_func = "<="
            self.shadow = {
                "size": size,
                "texture": depth,
                "fbo": ctx.framebuffer(depth_attachment=depth),
                "light_vp": self._view_proj(sh["projection"], sh["view"]),
            }
            set_uniform(self.shadow_prog, "u_light_vp", self.shadow["light_vp"])
            g(("u_shadow_view", mat_bytes(sh["view"])))
            g(("u_sh_near", float(sh["near"])))
            g(("u_sh_far", float(sh["far"])))
            g(("u_sh_size", float(size)))
            g(("u_sh_lrtb", (sh["left"], sh["right"], sh["top"], sh["bottom"])))
            g(("u_sh_bias", float(sh["bias"])))
            g(("u_sh_normal_bias", float(sh["normal_bias"])))
            g(("u_sh_slope_bias", float(sh["slope_bias"])))
            g(("u_sh_radius", float(max(sh["radius"], 0.0))))

        self.fbo = ctx.framebuffer(
            color_attachments=[ctx.renderbuffer((self.width, self.height), 4)],
            depth_attachment=ctx.depth_renderbuffer((self.width, self.height)),
        )
        self.clear = tuple(c / 255.0 for c in doc["background_srgb8"])
        self.programs = {}
        for o in self.objects:
            self.program(self.materials[o["material"]])

    def program(self, m):
        """The main-pass program and vertex array for a material's permutation."""
        key = (m["kind"], m["map"] is not None, m["normal_map"] is not None)
        if key not in self.programs:
            defines = dict(self.defines, KIND=key[0], HAS_MAP=int(key[1]), HAS_NORMAL_MAP=int(key[2]))
            head = "#version 330\n" + "".join(f"#define {k} {v}\n" for k, v in defines.items())
            p = self.ctx.program(vertex_shader=MAIN_VS, fragment_shader=head + MAIN_FS)
            for name, value in self.globals:
                set_uniform(p, name, value)
            v = self.vbos
            vao = self.ctx.vertex_array(
                p,
                [
                    (v["position"], "3f", "in_position"),
                    (v["normal"], "3f", "in_normal"),
                    (v["uv"], "2f", "in_uv"),
                    (v["tangent"], "4f", "in_tangent"),
                ],
                index_buffer=self.ibo,
                index_element_size=4,
            )
            self.programs[key] = (p, vao)
        return self.programs[key]

    @staticmethod
    def _view_proj(projection, view):
        """Column-major bytes of projection * view (both column-major lists)."""
        pm = np.array(projection, "f8").reshape(4, 4).T
        vm = np.array(view, "f8").reshape(4, 4).T
        return (pm @ vm).T.astype("f4").tobytes()

    def shadow_pass(self):
        if self.shadow is None:
            return
        ctx = self.ctx
        self.shadow["fbo"].use()
        self.shadow["fbo"].clear(depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE)  # casters draw both faces, as Chiaro's depth pass
        ctx.depth_func = "<="
        for o in self.objects:
            if o["cast_shadow"]:
                self.shadow_vao.render(moderngl.TRIANGLES, vertices=o["index_count"], first=o["first_index"])

    def main_pass(self):
        ctx = self.ctx
        self.fbo.use()
        r, g, b = self.clear
        self.fbo.clear(r, g, b, 1.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        ctx.cull_face = "back"
        ctx.front_face = "ccw"
        ctx.depth_func = "<="
        if self.shadow is not None:
            self.shadow["texture"].use(location=2)
        for o in self.objects:
            m = self.materials[o["material"]]
            p, vao = self.program(m)
            set_uniform(p, "u_color", m["color"])
            set_uniform(p, "u_specular", m["specular"])
            set_uniform(p, "u_emissive", m["emissive"])
            set_uniform(p, "u_shininess", m["shininess"])
            set_uniform(p, "u_normal_scale", m["normal_scale"])
            set_uniform(p, "u_receive", bool(o["receive_shadow"]) and self.shadow is not None)
            if m["map"] is not None:
                m["map"][0].use(location=0)
                set_uniform(p, "u_map_uv", m["map"][1])
            if m["normal_map"] is not None:
                m["normal_map"][0].use(location=1)
                set_uniform(p, "u_normal_uv", m["normal_map"][1])
            vao.render(moderngl.TRIANGLES, vertices=o["index_count"], first=o["first_index"])

    def read_png(self, path):
        data = self.fbo.read(components=3, alignment=1)
        img = np.frombuffer(data, np.uint8).reshape(self.height, self.width, 3)[::-1]
        Image.fromarray(img).save(path)


def context():
    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    renderer = ctx.info["GL_RENDERER"]
    if "llvmpipe" not in renderer:
        print(f"warning: GL renderer is {renderer!r}, not llvmpipe", file=sys.stderr)
    return ctx


def cmd_time(args):
    ctx = context()
    race = Race(ctx, args.dir, args.order)
    for _ in range(args.warmup):
        race.shadow_pass()
        race.main_pass()
        ctx.finish()
    shadow, main, frame = [], [], []
    for _ in range(max(args.frames, 1)):
        t0 = time.perf_counter()
        race.shadow_pass()
        ctx.finish()
        t1 = time.perf_counter()
        race.main_pass()
        ctx.finish()
        t2 = time.perf_counter()
        shadow.append((t1 - t0) * 1e3)
        main.append((t2 - t1) * 1e3)
        frame.append((t2 - t0) * 1e3)
    if args.output:
        race.read_png(args.output)
    print(
        json.dumps(
            {
                "renderer": ctx.info["GL_RENDERER"],
                "threads": os.environ.get("LP_NUM_THREADS"),
                "frames": len(frame),
                "shadow_ms": statistics.median(shadow),
                "main_ms": statistics.median(main),
                "frame_ms": statistics.median(frame),
            }
        )
    )


def cmd_oneshot(args):
    ctx = context()
    race = Race(ctx, args.dir, args.order)
    race.shadow_pass()
    race.main_pass()
    race.read_png(args.output)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("time", help="median frame time after warm-up; prints JSON")
    t.add_argument("dir")
    t.add_argument("--frames", type=int, default=10)
    t.add_argument("--warmup", type=int, default=2)
    t.add_argument("-o", "--output")
    t.add_argument("--order", choices=["front-to-back", "scene"], default="front-to-back")
    o = sub.add_parser("oneshot", help="create the context, load, draw once, write the PNG")
    o.add_argument("dir")
    o.add_argument("-o", "--output", required=True)
    o.add_argument("--order", choices=["front-to-back", "scene"], default="front-to-back")
    args = ap.parse_args()
    {"time": cmd_time, "oneshot": cmd_oneshot}[args.cmd](args)


if __name__ == "__main__":
    main()
