// chiaro serve's page: every control is a scene-file key; a change sends the
// edits to /api/render, and the newest finished render is shown.
"use strict";

const $ = (id) => document.getElementById(id);
const state = {
  scene: null,      // /api/scene: the base document's controls
  edits: {},        // scene-file key -> value, the settings "A"
  saved: null,      // the edits saved as "B"
  sent: 0,          // requests sent (page side)
  shown: 0,         // the newest request whose render is shown
  generation: null, // the server's generation of the shown render
  info: null,       // the shown render's /api/render answer
  hoverBusy: false,
  hoverWanted: null, // the newest hovered pixel not yet read
  hoverLast: null,   // the pixel the readout shows
};

function value(key, fallback) {
  return key in state.edits ? state.edits[key] : fallback;
}

function setEdit(key, v) {
  state.edits[key] = v;
  rerender();
}

// The difference view's B, from A and the chosen comparison.
function compareEdits() {
  const b = Object.assign({}, state.edits);
  switch ($("compare").value) {
    case "saved": return state.saved || {};
    case "affine": b["renderer.perspective_correct"] = false; return b;
    case "no_shadows": b["renderer.shadow_map.enabled"] = false; return b;
    case "no_detail":
      for (const m of state.scene.materials) {
        b[`materials.${m.name}.normal_map`] = null;
        b[`materials.${m.name}.bump_map`] = null;
      }
      return b;
  }
  return b;
}

async function errorText(res) {
  try { return (await res.json()).error; } catch (e) { return res.statusText; }
}

async function rerender() {
  const seq = ++state.sent;
  const view = $("view").value;
  const body = { edits: state.edits };
  if (view === "difference") body.compare = compareEdits();
  $("status").textContent = "rendering…";
  $("status").className = "status";
  let res;
  try {
    res = await fetch("/api/render", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  } catch (e) {
    $("status").textContent = "server unreachable";
    return;
  }
  // 409: a newer change replaced this one before it started.
  if (res.status === 409 || seq < state.shown) return;
  if (!res.ok) {
    if (seq === state.sent) {
      $("status").textContent = "error: " + await errorText(res);
      $("status").className = "status";
    }
    return;
  }
  const info = await res.json();
  if (seq < state.shown) return;
  state.shown = seq;
  state.info = info;
  state.generation = info.generation;
  $("render-ms").textContent = info.render_ms.toFixed(1);
  $("generation").textContent = info.generation;
  $("difference-info").textContent = info.differing_pixels == null ? "" : `${info.differing_pixels} pixels differ`;
  updateLightChoices(info.shadow_lights);
  await Promise.all([showImage($("color-img"), "color", null), showImage($("view-img"), view, $("view-msg"))]);
  // The readout follows the new render under a still mouse.
  if (state.hoverLast && !state.hoverWanted) {
    state.hoverWanted = state.hoverLast;
    readHovered();
  }
  if (seq === state.sent) {
    $("status").textContent = "ready";
    $("status").className = "status ok";
  }
  document.body.dataset.generation = info.generation;
}

async function showImage(img, view, msg) {
  const k = $("light-k").value || 0;
  const url = `/api/view/${view}.png?gen=${state.generation}&light=${k}`;
  const res = await fetch(url);
  if (!res.ok) {
    if (msg) msg.textContent = await errorText(res);
    img.removeAttribute("src");
    img.dataset.view = "";
    return;
  }
  if (msg) msg.textContent = "";
  const blob = await res.blob();
  const old = img.src;
  await new Promise((resolve) => { img.onload = resolve; img.onerror = resolve; img.src = URL.createObjectURL(blob); });
  if (old && old.startsWith("blob:")) URL.revokeObjectURL(old);
  img.dataset.view = view;
  img.dataset.generation = state.generation;
  if (img.id === "view-img") $("view-caption").textContent = `${view}` + (needsLight(view) ? ` (light K = ${k})` : "");
}

function needsLight(view) {
  return view === "shadow" || view === "light_depth" || view === "depth_mismatch";
}

// Light K counts the shadow-casting lights, in scene order.
function updateLightChoices(count) {
  const select = $("light-k");
  const casting = state.scene.lights.filter((l) => value(`lights[${l.index}].cast_shadow`, l.cast_shadow));
  const current = select.value;
  select.innerHTML = "";
  for (let k = 0; k < count; k++) {
    const l = casting[k];
    const opt = document.createElement("option");
    opt.value = k;
    opt.textContent = l ? `${k}: lights[${l.index}] (${l.type})` : `${k}`;
    select.appendChild(opt);
  }
  if (current !== "" && current < count) select.value = current;
}

function label(parent, text, input, readout) {
  const l = document.createElement("label");
  if (input.type === "checkbox") { l.appendChild(input); l.append(" " + text); }
  else { l.append(text + " "); l.appendChild(input); }
  if (readout) l.appendChild(readout);
  parent.appendChild(l);
  return l;
}

function checkbox(parent, key, text, initial) {
  const input = document.createElement("input");
  input.type = "checkbox";
  input.checked = initial;
  input.dataset.key = key;
  input.addEventListener("change", () => setEdit(key, input.checked));
  label(parent, text, input);
  return input;
}

function slider(parent, key, text, initial, min, max, step, onValue) {
  const input = document.createElement("input");
  input.type = "range";
  Object.assign(input, { min, max, step });
  input.value = initial;
  input.dataset.key = key;
  const out = document.createElement("span");
  out.className = "value";
  out.textContent = " " + Number(initial).toFixed(4);
  input.addEventListener("input", () => {
    out.textContent = " " + Number(input.value).toFixed(4);
    onValue(Number(input.value));
  });
  label(parent, text, input, out);
  return input;
}

function select(parent, key, text, options, initial, onValue) {
  const s = document.createElement("select");
  s.dataset.key = key;
  for (const [v, t] of options) {
    const o = document.createElement("option");
    o.value = v;
    o.textContent = t;
    s.appendChild(o);
  }
  s.value = initial;
  s.addEventListener("change", () => onValue(s.value));
  label(parent, text, s);
  return s;
}

function buildLights(scene) {
  const box = $("lights");
  for (const l of scene.lights) {
    const item = document.createElement("div");
    item.className = "item";
    item.append(`lights[${l.index}]: ${l.type}`);
    box.appendChild(item);
    const castable = l.type === "directional" || l.type === "point" || l.type === "spot";
    if (castable) checkbox(item, `lights[${l.index}].cast_shadow`, "cast_shadow", l.cast_shadow);
    if (l.type !== "ambient") {
      const range = Math.max(10, 2 * Math.max(...l.position.map(Math.abs)));
      const pos = l.position.slice();
      ["x", "y", "z"].forEach((axis, i) => {
        slider(item, `lights[${l.index}].position.${axis}`, `position.${axis}`, pos[i], -range, range, 0.05, (v) => {
          pos[i] = v;
          setEdit(`lights[${l.index}].position`, pos.slice());
        });
      });
    }
    if (castable) {
      slider(item, `lights[${l.index}].shadow.bias`, "shadow.bias", l.shadow.bias, -0.005, 0.005, 0.0001,
        (v) => setEdit(`lights[${l.index}].shadow.bias`, v));
      slider(item, `lights[${l.index}].shadow.normal_bias`, "shadow.normal_bias", l.shadow.normal_bias, 0, 0.2, 0.001,
        (v) => setEdit(`lights[${l.index}].shadow.normal_bias`, v));
      const sizes = [64, 128, 256, 512, 1024, 2048, 4096];
      if (!sizes.includes(l.shadow.map_size)) sizes.push(l.shadow.map_size);
      select(item, `lights[${l.index}].shadow.map_size`, "shadow.map_size", sizes.sort((a, b) => a - b).map((s) => [s, s]),
        l.shadow.map_size, (v) => setEdit(`lights[${l.index}].shadow.map_size`, Number(v)));
    }
  }
}

function buildObjects(scene) {
  const box = $("objects");
  for (const o of scene.objects) {
    const item = document.createElement("div");
    item.className = "item";
    item.append(`objects[${o.index}]: ${o.name}`);
    box.appendChild(item);
    checkbox(item, `objects[${o.index}].cast_shadow`, "cast_shadow", o.cast_shadow);
    checkbox(item, `objects[${o.index}].receive_shadow`, "receive_shadow", o.receive_shadow);
  }
}

function mapChoices(scene, own) {
  const choices = [["none", "(none)"]];
  if (own !== null) choices.push(["own", `(scene's: ${typeof own === "string" ? own : own.path})`]);
  for (const f of scene.images) choices.push(["file:" + f, f]);
  return choices;
}

function buildMaterials(scene) {
  const box = $("materials");
  for (const m of scene.materials) {
    const item = document.createElement("div");
    item.className = "item";
    item.append(`materials.${m.name}`);
    box.appendChild(item);
    for (const slot of ["map", "bump_map", "normal_map"]) {
      const key = `materials.${m.name}.${slot}`;
      select(item, key, slot, mapChoices(scene, m[slot]), m[slot] === null ? "none" : "own", (v) => {
        setEdit(key, v === "none" ? null : v === "own" ? m[slot] : v.slice(5));
      });
      if (slot === "bump_map") {
        const s = m.bump_scale === null ? 1 : m.bump_scale;
        slider(item, `materials.${m.name}.bump_scale`, "bump_scale", s, 0, Math.max(0.2, 2 * s), 0.001,
          (v) => setEdit(`materials.${m.name}.bump_scale`, v));
      }
    }
    const ns = (m.normal_scale || [1, 1]).slice();
    ["x", "y"].forEach((axis, i) => {
      slider(item, `materials.${m.name}.normal_scale.${axis}`, `normal_scale.${axis}`, ns[i], -2, 2, 0.01, (v) => {
        ns[i] = v;
        setEdit(`materials.${m.name}.normal_scale`, ns.slice());
      });
    });
    const tangents = [["auto", "auto"], ["mesh", "mesh"], ["mikktspace", "mikktspace"], ["derivative", "derivative"]];
    select(item, `materials.${m.name}.tangents`, "tangents (tangent source)", tangents, m.tangents || "auto",
      (v) => setEdit(`materials.${m.name}.tangents`, v));
  }
}

// Orbit: dragging turns the camera around its look_at point.
function setupOrbit(scene) {
  const target = scene.camera.look_at;
  let drag = null;
  const spherical = (p) => {
    const d = p.map((x, i) => x - target[i]);
    const r = Math.hypot(...d);
    return { r, az: Math.atan2(d[0], d[2]), el: Math.asin(d[1] / r) };
  };
  for (const img of [$("color-img"), $("view-img")]) {
    img.addEventListener("mousedown", (e) => {
      drag = { x: e.clientX, y: e.clientY, start: spherical(value("camera.position", scene.camera.position)) };
      e.preventDefault();
    });
    img.addEventListener("mousemove", (e) => hover(img, e));
  }
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const az = drag.start.az - (e.clientX - drag.x) * 0.01;
    const el = Math.max(-1.5, Math.min(1.5, drag.start.el + (e.clientY - drag.y) * 0.01));
    const r = drag.start.r;
    setEdit("camera.position", [
      target[0] + r * Math.cos(el) * Math.sin(az),
      target[1] + r * Math.sin(el),
      target[2] + r * Math.cos(el) * Math.cos(az),
    ]);
  });
  $("reset-camera").addEventListener("click", () => { delete state.edits["camera.position"]; rerender(); });
}

function fmt(v, digits = 4) {
  if (v === null || v === undefined) return "–";
  if (Array.isArray(v)) return v.map((x) => fmt(x, digits)).join(", ");
  return typeof v === "number" ? v.toFixed(digits) : String(v);
}

// Hover: the values under the pixel, from the shown render; one request at a
// time, and the newest position is read when it ends.
async function hover(img, e) {
  const view = img.dataset.view;
  if (!img.naturalWidth || state.generation === null || view === "light_depth") return;
  // From the client position (fractional), not offsetX (rounded to whole CSS pixels).
  const rect = img.getBoundingClientRect();
  const x = Math.floor((e.clientX - rect.left) * img.naturalWidth / rect.width);
  const y = Math.floor((e.clientY - rect.top) * img.naturalHeight / rect.height);
  if (x < 0 || y < 0 || x >= img.naturalWidth || y >= img.naturalHeight) return;
  state.hoverWanted = [x, y];
  readHovered();
}

// Reads the newest wanted pixel (and any wanted while that read ran).
async function readHovered() {
  if (state.hoverBusy) return;
  state.hoverBusy = true;
  try {
    while (state.hoverWanted) {
      const [px, py] = state.hoverWanted;
      state.hoverWanted = null;
      state.hoverLast = [px, py];
      await readPixel(px, py);
    }
  } finally {
    state.hoverBusy = false;
  }
}

async function readPixel(x, y) {
  const res = await fetch(`/api/pixel?gen=${state.generation}&x=${x}&y=${y}`);
  if (!res.ok) return;
  const p = await res.json();
  const k = Number($("light-k").value || 0);
  const l = p.lights[k] || {};
  $("ro-object").textContent = p.object_id === null ? "background" : `${p.object_id}: ${p.object}`;
  $("ro-color").textContent = p.color.join(", ");
  $("ro-uv").textContent = fmt(p.uv);
  $("ro-depth").textContent = fmt(p.depth);
  $("ro-normal").textContent = fmt(p.normal, 3);
  $("ro-light-depth").textContent = fmt(l.light_depth);
  $("ro-stored-depth").textContent = p.depth === null || l.in_map === undefined ? "–"
    : l.in_map === false ? "outside the map" : l.stored_depth === null ? "nothing (no caster)" : fmt(l.stored_depth);
  $("ro-lit").textContent = l.lit === undefined || p.depth === null ? "–" : `${fmt(l.lit, 3)} (${l.lit >= 0.5 ? "lit" : "shadowed"})`;
  markTexel(l, p.depth !== null);
  // Last, so a reader of the position sees the values that go with it.
  $("ro-xy").textContent = `(${p.x}, ${p.y})`;
  $("readout").dataset.generation = p.generation;
}

// On light K's depth map, a ring at the texel the hovered pixel is compared
// with (square maps; a point light's six faces side by side are not marked).
function markTexel(l, surface) {
  const img = $("view-img");
  const marker = $("texel-marker");
  const square = img.naturalWidth > 0 && img.naturalWidth === img.naturalHeight;
  if (!surface || !l.in_map || !l.texel || img.dataset.view !== "light_depth" || !square) {
    marker.style.display = "none";
    return;
  }
  marker.style.left = `${img.offsetLeft + l.texel[0] / img.naturalWidth * img.clientWidth}px`;
  marker.style.top = `${img.offsetTop + l.texel[1] / img.naturalHeight * img.clientHeight}px`;
  marker.style.display = "block";
}

async function exportAll() {
  const links = $("export-links");
  links.innerHTML = "";
  const g = state.generation;
  const add = (href, text, name) => {
    const a = document.createElement("a");
    a.href = href;
    a.textContent = text;
    a.download = name;
    links.appendChild(a);
    return a;
  };
  const scene = add(`/api/export.toml?gen=${g}`, "scene file (.toml)", state.scene.name.replace(/\.[^.]*$/, "") + "-export.toml");
  add(`/api/view/color.png?gen=${g}`, "image (.png)", "color.png");
  for (const p of ["depth", "uv", "normal", "object_id"]) add(`/api/pass/${p}.npy?gen=${g}`, `${p} (.npy)`, `${p}.npy`);
  if (state.info.shadow_lights > 0 && state.info.shadows_enabled) {
    add(`/api/pass/shadow.npy?gen=${g}`, "shadow (.npy)", "shadow.npy");
    for (let k = 0; k < state.info.shadow_lights; k++) add(`/api/pass/light_depth.${k}.npy?gen=${g}`, `light_depth.${k} (.npy)`, `light_depth.${k}.npy`);
  }
  scene.click();
}

async function main() {
  const res = await fetch("/api/scene");
  const scene = await res.json();
  state.scene = scene;
  $("scene-name").textContent = scene.name;
  const r = scene.renderer;
  $("perspective_correct").checked = r.perspective_correct;
  $("shadow_enabled").checked = r.shadow_map.enabled;
  $("shadow_type").value = r.shadow_map.type;
  $("width").value = r.width;
  $("height").value = r.height;
  $("width").max = $("height").max = scene.limits.max_side;
  $("samples").value = r.samples;
  $("perspective_correct").addEventListener("change", (e) => setEdit("renderer.perspective_correct", e.target.checked));
  $("shadow_enabled").addEventListener("change", (e) => setEdit("renderer.shadow_map.enabled", e.target.checked));
  $("shadow_type").addEventListener("change", (e) => setEdit("renderer.shadow_map.type", e.target.value));
  $("width").addEventListener("change", (e) => setEdit("renderer.width", Number(e.target.value)));
  $("height").addEventListener("change", (e) => setEdit("renderer.height", Number(e.target.value)));
  $("samples").addEventListener("change", (e) => setEdit("renderer.samples", Number(e.target.value)));
  $("view").addEventListener("change", rerender);
  $("light-k").addEventListener("change", rerender);
  $("compare").addEventListener("change", rerender);
  $("save-b").addEventListener("click", () => { state.saved = Object.assign({}, state.edits); rerender(); });
  $("export").addEventListener("click", exportAll);
  buildLights(scene);
  buildObjects(scene);
  buildMaterials(scene);
  setupOrbit(scene);
  await rerender();
}

main();
