//! `chiaro serve` over HTTP on 127.0.0.1 (an ephemeral port, in this process):
//! every control renders as its scene-file key does (the served PNG equals
//! `chiaro render` of the exported scene file, byte for byte), bad requests
//! are 400s, paths out of the served folder are 403/404, and a newer request
//! supersedes a waiting one.

#[allow(dead_code)]
#[path = "../src/serve/mod.rs"]
mod serve;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::{Value, json};

/// A fresh folder with the lecture scene and the example textures.
fn lecture_folder(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("serve").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("textures")).unwrap();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/textures");
    for f in ["checker.png", "uvgrid.png", "stone_albedo.png", "stone_height.png", "stone_normal.png"] {
        std::fs::copy(examples.join(f), dir.join("textures").join(f)).unwrap();
    }
    std::fs::write(dir.join("lecture.toml"), serve::LECTURE_SCENE).unwrap();
    dir
}

fn start(scene: &Path) -> serve::Server {
    let session = serve::Session::open(scene).unwrap();
    serve::Server::start(session, "127.0.0.1:0".parse().unwrap(), 2).unwrap()
}

struct Reply {
    status: u16,
    headers: String,
    body: Vec<u8>,
}

impl Reply {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// One HTTP/1.1 request, `path` sent exactly as given (no normalisation).
fn request(server: &serve::Server, method: &str, path: &str, body: &[u8]) -> Reply {
    let mut s = TcpStream::connect(("127.0.0.1", server.port())).unwrap();
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).unwrap();
    // A refused body may be cut off by the server; the reply still comes.
    let _ = s.write_all(body);
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    let split = raw.windows(4).position(|w| w == b"\r\n\r\n").expect("an HTTP reply");
    let headers = String::from_utf8_lossy(&raw[..split]).into_owned();
    let status = headers.split_whitespace().nth(1).unwrap().parse().unwrap();
    Reply { status, headers, body: raw[split + 4..].to_vec() }
}

fn get(server: &serve::Server, path: &str) -> Reply {
    request(server, "GET", path, b"")
}

fn post(server: &serve::Server, path: &str, body: &Value) -> Reply {
    request(server, "POST", path, body.to_string().as_bytes())
}

/// Renders `edits` and returns (generation, the colour PNG).
fn render(server: &serve::Server, edits: &Value) -> (u64, Vec<u8>) {
    let r = post(server, "/api/render", &json!({ "edits": edits }));
    assert_eq!(r.status, 200, "{edits}: {}", r.text());
    let generation = r.json()["generation"].as_u64().unwrap();
    let png = get(server, &format!("/api/view/color.png?gen={generation}"));
    assert_eq!(png.status, 200, "{}", png.text());
    (generation, png.body)
}

/// `chiaro render` of the exported scene file, written in the served folder.
fn cli_render(folder: &Path, name: &str, scene: &str) -> Vec<u8> {
    let file = folder.join(format!("{name}.toml"));
    std::fs::write(&file, scene).unwrap();
    let out = folder.join(format!("{name}.png"));
    let run = Command::new(env!("CARGO_BIN_EXE_chiaro")).arg("render").arg(&file).arg("-o").arg(&out).output().unwrap();
    assert!(run.status.success(), "{name}: {}", String::from_utf8_lossy(&run.stderr));
    std::fs::read(out).unwrap()
}

/// Each of the page's controls, with a value that changes the lecture scene's image.
fn controls() -> Vec<(&'static str, Value)> {
    vec![
        ("renderer.perspective_correct", json!(false)),
        ("renderer.shadow_map.enabled", json!(false)),
        ("renderer.shadow_map.type", json!("basic")),
        ("renderer.shadow_map.type", json!("pcf-soft")),
        ("renderer.shadow_map.type", json!("vsm")),
        ("renderer.shadow_map.type", json!("pcss")),
        ("renderer.width", json!(320)),
        ("renderer.height", json!(200)),
        ("renderer.samples", json!(4)),
        ("camera.position", json!([3.0, 2.5, 5.5])),
        ("camera.look_at", json!([0.3, 0.5, 0.0])),
        ("lights[1].cast_shadow", json!(false)),
        ("lights[2].cast_shadow", json!(false)),
        ("lights[1].position", json!([-3.0, 6.0, 4.0])),
        ("lights[2].position", json!([4.0, 5.0, 2.0])),
        ("lights[1].shadow.bias", json!(0.004)),
        ("lights[1].shadow.normal_bias", json!(0.15)),
        ("lights[1].shadow.map_size", json!(128)),
        ("objects[1].cast_shadow", json!(false)),
        ("objects[0].receive_shadow", json!(false)),
        ("materials.floor.map", json!(null)),
        ("materials.floor.map", json!("textures/checker.png")),
        ("materials.floor.map", json!({ "path": "textures/checker.png", "wrap": "repeat", "repeat": [4, 4] })),
        ("materials.stone_normal.normal_map", json!(null)),
        ("materials.stone_normal.normal_scale", json!([1.0, -1.0])),
        ("materials.stone_bump.bump_map", json!(null)),
        ("materials.stone_bump.bump_scale", json!(0.1)),
        ("materials.stone_bump.normal_map", json!("textures/stone_normal.png")),
    ]
}

#[test]
fn each_control_renders_as_its_scene_file_key_does() {
    let folder = lecture_folder("controls");
    let server = start(&folder.join("lecture.toml"));
    let (_, base) = render(&server, &json!({}));
    assert!(base == cli_render(&folder, "base", &post(&server, "/api/export", &json!({})).text()));
    // On the sphere, whose derivative frame differs from its mesh tangents.
    let sphere_mapped = json!({ "materials.stone_bump.normal_map": "textures/stone_normal.png" });
    let (_, sphere_base) = render(&server, &sphere_mapped);
    let in_context = controls().into_iter().map(|(k, v)| (k, v, json!({}), &base)).chain([(
        "materials.stone_bump.tangents",
        json!("derivative"),
        sphere_mapped.clone(),
        &sphere_base,
    )]);
    for (i, (key, value, context, before)) in in_context.enumerate() {
        let mut edits = context.clone();
        edits[key] = value.clone();
        let (generation, png) = render(&server, &edits);
        assert!(&png != before, "{key} = {value} changed nothing");
        let exported = post(&server, "/api/export", &json!({ "edits": edits }));
        assert_eq!(exported.status, 200, "{}", exported.text());
        // The export of the finished render is the same text.
        assert_eq!(get(&server, &format!("/api/export.toml?gen={generation}")).text(), exported.text());
        let cli = cli_render(&folder, &format!("control-{i}"), &exported.text());
        assert!(cli == png, "{key} = {value}: the served PNG differs from `chiaro render` of the exported file");
    }
}

#[test]
fn all_controls_at_once_render_as_the_exported_file() {
    let folder = lecture_folder("together");
    let server = start(&folder.join("lecture.toml"));
    let mut edits = serde_json::Map::new();
    for (key, value) in controls() {
        // One value per key: the later one wins, as in the page's edit list.
        edits.insert(key.to_string(), value);
    }
    let edits = Value::Object(edits);
    let (_, png) = render(&server, &edits);
    let exported = post(&server, "/api/export", &json!({ "edits": edits })).text();
    assert!(exported.contains("perspective_correct = false"), "{exported}");
    assert!(cli_render(&folder, "together", &exported) == png);
}

#[test]
fn a_served_model_renders_as_its_exported_scene_file() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("serve").join("model");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // A unit cube with uvs.
    let obj = "v -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.5\nv 0.5 0.5 -0.5\nv -0.5 0.5 -0.5\n\
               v -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv 0.5 0.5 0.5\nv -0.5 0.5 0.5\n\
               vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
               f 5/1 6/2 7/3 8/4\nf 2/1 1/2 4/3 3/4\nf 6/1 2/2 3/3 7/4\nf 1/1 5/2 8/3 4/4\nf 8/1 7/2 3/3 4/4\nf 1/1 2/2 6/3 5/4\n";
    std::fs::write(dir.join("cube.obj"), obj).unwrap();
    let server = start(&dir.join("cube.obj"));
    let scene = get(&server, "/api/scene").json();
    assert_eq!(scene["objects"][1]["name"], "ground", "{scene}");
    for edits in [json!({}), json!({ "renderer.shadow_map.type": "pcf-soft", "objects[1].receive_shadow": false })] {
        let (_, png) = render(&server, &edits);
        let exported = post(&server, "/api/export", &json!({ "edits": edits })).text();
        assert!(cli_render(&dir, "cube-export", &exported) == png, "{edits}");
    }
}

#[test]
fn a_json_scene_file_is_served_and_exported_as_toml() {
    let folder = lecture_folder("json");
    let doc: toml::Table = toml::from_str(serve::LECTURE_SCENE).unwrap();
    std::fs::write(folder.join("lecture.json"), serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    let server = start(&folder.join("lecture.json"));
    let edits = json!({ "renderer.shadow_map.type": "vsm", "materials.floor.map": null });
    let (_, png) = render(&server, &edits);
    let exported = post(&server, "/api/export", &json!({ "edits": edits })).text();
    assert!(exported.contains("type = \"vsm\""), "{exported}");
    assert!(cli_render(&folder, "from-json", &exported) == png);
    // Texture paths in a refusal name the key, once.
    let r = post(&server, "/api/render", &json!({ "edits": { "materials.floor.map": "../x.png" } }));
    assert!(
        r.json()["error"].as_str().unwrap().starts_with("materials.floor.map: '../x.png': only files"),
        "{}",
        r.text()
    );
}

#[test]
fn views_passes_and_pixel_readouts_answer() {
    let folder = lecture_folder("views");
    let server = start(&folder.join("lecture.toml"));
    let r = post(&server, "/api/render", &json!({ "edits": {}, "compare": { "renderer.perspective_correct": false } }));
    assert_eq!(r.status, 200, "{}", r.text());
    let info = r.json();
    let g = info["generation"].as_u64().unwrap();
    assert_eq!(info["shadow_lights"], 2);
    assert!(info["differing_pixels"].as_u64().unwrap() > 1000, "{info}");
    assert!(info["render_ms"].as_f64().unwrap() > 0.0);
    let mut seen = Vec::new();
    for view in ["color", "uv", "depth", "normal", "object_id", "shadow", "light_depth", "depth_mismatch", "difference"]
    {
        for light in [0, 1] {
            let png = get(&server, &format!("/api/view/{view}.png?gen={g}&light={light}"));
            assert_eq!(png.status, 200, "{view}: {}", png.text());
            assert!(png.body.starts_with(b"\x89PNG"), "{view}");
            assert!(png.headers.contains("image/png"));
            seen.push(png.body);
        }
    }
    // Light 0's and light 1's depth maps are different images.
    assert_ne!(seen[12], seen[13]);
    assert_eq!(get(&server, &format!("/api/view/light_depth.png?gen={g}&light=2")).status, 409);
    for pass in ["color", "depth", "uv", "normal", "object_id", "shadow", "light_depth.0", "light_depth.1"] {
        let npy = get(&server, &format!("/api/pass/{pass}.npy?gen={g}"));
        assert_eq!(npy.status, 200, "{pass}: {}", npy.text());
        assert!(npy.body.starts_with(b"\x93NUMPY"), "{pass}");
    }
    // The sphere's shadow on the floor: a floor pixel the sun does not reach.
    let mut shadowed = None;
    for y in (240..470).step_by(6) {
        for x in (330..630).step_by(6) {
            let p = get(&server, &format!("/api/pixel?gen={g}&x={x}&y={y}")).json();
            if p["object"] == "floor" && p["lights"][0]["lit"].as_f64() == Some(0.0) {
                shadowed = Some(p);
                break;
            }
        }
        if shadowed.is_some() {
            break;
        }
    }
    let p = shadowed.expect("a floor pixel in the sun's shadow");
    let sun = &p["lights"][0];
    let (light_depth, stored) = (sun["light_depth"].as_f64().unwrap(), sun["stored_depth"].as_f64().unwrap());
    assert!(light_depth > stored + 0.1, "the shadowed point is behind the stored caster depth: {p}");
    assert!(p["uv"].is_array() && p["normal"].is_array() && p["depth"].as_f64().unwrap() > 0.0, "{p}");
    // The background has no surface values.
    let sky = get(&server, &format!("/api/pixel?gen={g}&x=5&y=5")).json();
    assert!(sky["object_id"].is_null() && sky["depth"].is_null() && sky["uv"].is_null(), "{sky}");
}

#[test]
fn bad_requests_get_400_with_a_message() {
    let folder = lecture_folder("bad");
    let server = start(&folder.join("lecture.toml"));
    let (g, _) = render(&server, &json!({}));
    let bad_bodies: Vec<&[u8]> =
        vec![b"", b"not json", b"[1, 2]", b"{\"edits\": 3}", b"{\"edits\": {\"renderer\": {}}}"];
    for body in bad_bodies {
        let r = request(&server, "POST", "/api/render", body);
        assert_eq!(r.status, 400, "{}: {}", String::from_utf8_lossy(body), r.text());
        assert!(r.json()["error"].as_str().is_some_and(|m| !m.is_empty()));
    }
    let bad_edits = [
        json!({ "renderer.width": 0 }),
        json!({ "renderer.width": 100000 }),
        json!({ "renderer.width": 1.5 }),
        json!({ "renderer.samples": 3 }),
        json!({ "renderer.perspective_correct": "yes" }),
        json!({ "renderer.shadow_map.type": "soft" }),
        json!({ "renderer.tone_mapping": "aces" }),
        json!({ "camera.position": [0, 1] }),
        json!({ "camera.position": [0, 1, 1e300] }),
        json!({ "lights[9].cast_shadow": true }),
        json!({ "lights[0].cast_shadow": true }),
        json!({ "lights[1].shadow.map_size": 100000 }),
        json!({ "lights[1].shadow.bias": "x" }),
        json!({ "objects[7].cast_shadow": true }),
        json!({ "materials.nope.map": null }),
        json!({ "materials.floor.map": 5 }),
        json!({ "materials.floor.map": "lecture.toml" }),
        json!({ "materials.floor.map": { "path": "textures/checker.png", "wrapp": "repeat" } }),
        json!({ "materials.floor.tangents": "sideways" }),
        json!({ "lights[a].position": [0, 1, 0] }),
        json!({ "": 1 }),
    ];
    for edits in bad_edits {
        let r = post(&server, "/api/render", &json!({ "edits": edits }));
        assert_eq!(r.status, 400, "{edits}: {}", r.text());
        assert!(!r.json()["error"].as_str().unwrap().is_empty());
        let r = post(&server, "/api/export", &json!({ "edits": edits }));
        assert_eq!(r.status, 400, "export {edits}: {}", r.text());
    }
    for path in [
        format!("/api/pixel?gen={g}"),
        format!("/api/pixel?gen={g}&x=1"),
        format!("/api/pixel?gen={g}&x=-1&y=2"),
        format!("/api/pixel?gen={g}&x=abc&y=2"),
        format!("/api/pixel?gen={g}&x=100000&y=2"),
        "/api/pixel?gen=zz&x=1&y=2".to_string(),
        format!("/api/pixel?gen={g}&x=%zz&y=2"),
    ] {
        let r = get(&server, &path);
        assert_eq!(r.status, 400, "{path}: {}", r.text());
    }
    assert_eq!(post(&server, "/api/render", &json!({ "edits": { "x": "y".repeat(70 * 1024) } })).status, 413);
    assert_eq!(get(&server, "/api/render").status, 405);
    assert_eq!(request(&server, "DELETE", "/", b"").status, 405);
    assert_eq!(get(&server, "/nope").status, 404);
    assert_eq!(get(&server, &format!("/api/view/nope.png?gen={g}")).status, 404);
    assert_eq!(get(&server, "/api/view/color.png?gen=999999").status, 410);
    assert_eq!(get(&server, &format!("/api/view/{}.png", "a".repeat(5000))).status, 414);
    // A request that is not HTTP at all, then the server still answers.
    let mut s = TcpStream::connect(("127.0.0.1", server.port())).unwrap();
    s.write_all(b"\x00\x01garbage\r\n\r\n").unwrap();
    let mut sink = Vec::new();
    let _ = s.read_to_end(&mut sink);
    assert_eq!(get(&server, "/api/scene").status, 200);
    assert_eq!(render(&server, &json!({})).1.len(), render(&server, &json!({})).1.len());
}

#[test]
fn paths_out_of_the_served_folder_are_refused() {
    let folder = lecture_folder("paths");
    let server = start(&folder.join("lecture.toml"));
    let outside = folder.parent().unwrap().join("outside-secret.png");
    std::fs::copy(folder.join("textures/checker.png"), &outside).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&outside, folder.join("textures/link-out.png")).unwrap();
    assert_eq!(get(&server, "/files/textures/checker.png").status, 200);
    assert_eq!(
        get(&server, "/files/textures/checker.png").body,
        std::fs::read(folder.join("textures/checker.png")).unwrap()
    );
    for path in [
        "/files/../outside-secret.png",
        "/files/textures/../../outside-secret.png",
        "/files/%2e%2e/outside-secret.png",
        "/files/textures%2f..%2f..%2foutside-secret.png",
        "/files//etc/passwd",
        "/files/%2fetc%2fpasswd",
        "/files/..%5coutside-secret.png",
        "/files/C:/Windows/win.ini",
        "/files/textures/link-out.png",
    ] {
        let r = get(&server, path);
        assert!(r.status == 403 || r.status == 404, "{path}: {} {}", r.status, r.text());
        assert!(!r.body.starts_with(b"\x89PNG"), "{path} served a file");
    }
    assert_eq!(get(&server, "/files/textures/missing.png").status, 404);
    assert_eq!(get(&server, "/files/textures").status, 404);
    for map in ["../outside-secret.png", "/etc/passwd", "textures/link-out.png", "textures/../../outside-secret.png"] {
        let r = post(&server, "/api/render", &json!({ "edits": { "materials.floor.map": map } }));
        assert_eq!(r.status, 403, "{map}: {}", r.text());
        let r = post(&server, "/api/render", &json!({ "edits": { "materials.floor.map": { "path": map } } }));
        assert_eq!(r.status, 403, "{map}: {}", r.text());
    }
    let r = post(&server, "/api/render", &json!({ "edits": { "materials.floor.map": "textures/missing.png" } }));
    assert_eq!(r.status, 404, "{}", r.text());
}

#[test]
fn a_newer_request_supersedes_one_waiting_and_cancels_the_one_in_flight() {
    let folder = lecture_folder("generations");
    let server = std::sync::Arc::new(start(&folder.join("lecture.toml")));
    // A slow render (the largest frame, 16 samples, PCSS) holds the worker while the others queue.
    let slow = {
        let server = server.clone();
        std::thread::spawn(move || {
            let edits = json!({ "renderer.width": 2048, "renderer.height": 1536, "renderer.samples": 16,
                                "renderer.shadow_map.type": "pcss", "lights[1].shadow.map_size": 4096 });
            post(&server, "/api/render", &json!({ "edits": edits }))
        })
    };
    std::thread::sleep(std::time::Duration::from_millis(100));
    let waiting: Vec<_> = (0..4)
        .map(|i| {
            let server = server.clone();
            let handle = std::thread::spawn(move || {
                post(&server, "/api/render", &json!({ "edits": { "lights[1].position": [i as f64, 7.0, 3.0] } }))
            });
            std::thread::sleep(std::time::Duration::from_millis(30));
            handle
        })
        .collect();
    // The render in flight is stale once a newer request comes: it is cancelled and superseded too.
    let slow = slow.join().unwrap();
    assert_eq!(slow.status, 409, "{}", slow.text());
    assert!(slow.json()["error"].as_str().unwrap().contains("superseded"), "{}", slow.text());
    let replies: Vec<Reply> = waiting.into_iter().map(|h| h.join().unwrap()).collect();
    let statuses: Vec<u16> = replies.iter().map(|r| r.status).collect();
    assert!(statuses.iter().all(|s| [200, 409].contains(s)), "{statuses:?}");
    assert!(statuses.contains(&409), "older waiting requests are superseded: {statuses:?}");
    for r in replies.iter().filter(|r| r.status == 409) {
        assert!(r.json()["error"].as_str().unwrap().contains("superseded"), "{}", r.text());
    }
    // The newest of the five requests is the one rendered.
    let rendered: Vec<u64> =
        replies.iter().filter(|r| r.status == 200).map(|r| r.json()["generation"].as_u64().unwrap()).collect();
    assert_eq!(rendered.iter().max(), Some(&5), "{statuses:?} {rendered:?}");
}

#[test]
fn the_page_is_served_from_the_binary() {
    let folder = lecture_folder("page");
    let server = start(&folder.join("lecture.toml"));
    let page = get(&server, "/");
    assert_eq!(page.status, 200);
    assert!(page.headers.contains("text/html"));
    for asset in ["/page.js", "/page.css"] {
        assert_eq!(get(&server, asset).status, 200, "{asset}");
    }
    // Nothing is fetched from elsewhere: every src and href is the server's own.
    let html = page.text();
    assert!(!html.contains("http://") && !html.contains("https://"), "{html}");
    let scene = get(&server, "/api/scene").json();
    assert_eq!(scene["materials"].as_array().unwrap().len(), 3, "{scene}");
    assert_eq!(scene["lights"][1]["type"], "directional");
    assert!(scene["images"].as_array().unwrap().iter().any(|i| i == "textures/stone_normal.png"));
}
