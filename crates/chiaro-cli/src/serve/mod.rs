//! `chiaro serve`: the lecture's switches on a local page. An HTTP server
//! (tiny_http, 127.0.0.1 by default) serves a page embedded in the binary and
//! renders each change through the library: the page's controls are
//! scene-file keys (`edits.rs`), applied to the served scene's document
//! (`session.rs`), rendered by one worker that takes only the newest request
//! (`render_worker.rs`), and shown as views and pixel readouts (`views.rs`).

mod edits;
mod files;
mod http_error;
mod render_worker;
mod session;
mod views;

use std::io::Read;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::thread::JoinHandle;

use anyhow::{Context, Result};
use serde_json::json;
use tiny_http::{Header, Method, Request, Response};

pub use http_error::HttpError;
use render_worker::{Job, Outcome, Worker};
pub use session::Session;
use views::Scratch;

/// Largest request body read (a request's edits fit in a few KiB).
pub const MAX_BODY: usize = 64 * 1024;
/// Requests handled at once: renders wait in theirs, readouts must not queue behind them.
const HANDLERS: usize = 8;

const INDEX_HTML: &str = include_str!("page/index.html");
const PAGE_JS: &str = include_str!("page/page.js");
const PAGE_CSS: &str = include_str!("page/page.css");
/// The page's default scene: the lecture's switches in one view.
pub const LECTURE_SCENE: &str = include_str!("lecture.toml");

#[derive(clap::Args)]
pub struct ServeArgs {
    /// Scene file (.toml, .json) or model (.gltf, .glb, .obj) to serve; only
    /// files in its folder are readable [default: the lecture scene, written
    /// with its textures to a temporary folder].
    pub scene: Option<PathBuf>,
    /// TCP port (0 = any free port).
    #[arg(long, default_value_t = 8000)]
    pub port: u16,
    /// Address to listen on; the default serves this machine only.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: std::net::IpAddr,
    /// Render threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Serves until the process is stopped. `write_textures` writes the lecture
/// scene's procedural textures into a folder (the demo's).
pub fn run(args: &ServeArgs, write_textures: fn(&Path) -> Result<()>) -> Result<()> {
    let scene = match &args.scene {
        Some(s) => s.clone(),
        None => {
            let dir = std::env::temp_dir().join(format!("chiaro-serve-lecture-{}", std::process::id()));
            write_textures(&dir.join("textures"))?;
            let path = dir.join("lecture.toml");
            std::fs::write(&path, LECTURE_SCENE).with_context(|| format!("writing {}", path.display()))?;
            path
        }
    };
    let session = Session::open(&scene)?;
    let server = Server::start(session, SocketAddr::new(args.host, args.port), args.threads)?;
    // The one line a script waits for: the URL, flushed before serving.
    println!("chiaro serve: {} at {}", scene.display(), server.url());
    use std::io::Write;
    std::io::stdout().flush()?;
    server.wait();
    Ok(())
}

struct State {
    session: Session,
    worker: Worker,
    scratch: Scratch,
}

/// A running server: handler threads and the render worker.
pub struct Server {
    http: Arc<tiny_http::Server>,
    state: Arc<State>,
    addr: SocketAddr,
    threads: Vec<JoinHandle<()>>,
}

impl Server {
    /// Binds `addr` and starts serving `session` in background threads.
    pub fn start(session: Session, addr: SocketAddr, threads: usize) -> Result<Server> {
        let http = tiny_http::Server::http(addr).map_err(|e| anyhow::anyhow!("cannot listen on {addr}: {e}"))?;
        let addr = http.server_addr().to_ip().context("not an IP listener")?;
        let http = Arc::new(http);
        let renderer = Arc::new(chiaro::Renderer::builder().threads(threads).build()?);
        let state = Arc::new(State { session, worker: Worker::default(), scratch: Scratch::new()? });
        let mut handles = Vec::new();
        let worker_state = state.clone();
        handles.push(std::thread::spawn(move || worker_state.worker.run(&renderer)));
        for _ in 0..HANDLERS {
            let (http, state) = (http.clone(), state.clone());
            handles.push(std::thread::spawn(move || {
                while let Ok(request) = http.recv() {
                    handle(&state, request);
                }
            }));
        }
        Ok(Server { http, state, addr, threads: handles })
    }

    pub fn port(&self) -> u16 {
        self.addr.port()
    }

    pub fn url(&self) -> String {
        format!("http://{}:{}/", self.addr.ip(), self.port())
    }

    /// Blocks while the server runs.
    pub fn wait(mut self) {
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.state.worker.stop();
        for _ in 0..HANDLERS {
            self.http.unblock();
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

fn header(name: &str, value: &str) -> Header {
    // Names and values here are ASCII made by this module.
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("ASCII header")
}

type Reply = Response<std::io::Cursor<Vec<u8>>>;

fn bytes(status: u16, content_type: &str, body: Vec<u8>) -> Reply {
    // Content-Length, never chunked: every body is whole in memory already.
    Response::from_data(body)
        .with_chunked_threshold(usize::MAX)
        .with_status_code(status)
        .with_header(header("Content-Type", content_type))
        .with_header(header("Cache-Control", "no-store"))
        .with_header(header("X-Content-Type-Options", "nosniff"))
}

fn json_reply(status: u16, value: &serde_json::Value) -> Reply {
    bytes(status, "application/json", value.to_string().into_bytes())
}

fn error_reply(e: &HttpError) -> Reply {
    json_reply(e.status, &json!({ "error": e.message }))
}

fn handle(state: &State, mut request: Request) {
    // A bug in one route answers 500 and leaves the server running.
    let routed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| route(state, &mut request)));
    let reply = match routed {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => error_reply(&e),
        Err(_) => error_reply(&HttpError::new(500, "internal error (the server keeps running)")),
    };
    // A client gone before its answer is not the server's problem.
    let _ = request.respond(reply);
}

/// The request's body as JSON, at most [`MAX_BODY`] bytes.
fn read_json(request: &mut Request) -> Result<serde_json::Value, HttpError> {
    if request.body_length().is_some_and(|n| n > MAX_BODY) {
        return Err(HttpError::new(413, format!("the body is over {MAX_BODY} bytes")));
    }
    let mut body = Vec::new();
    request
        .as_reader()
        .take(MAX_BODY as u64 + 1)
        .read_to_end(&mut body)
        .map_err(|e| HttpError::bad_request(format!("cannot read the body: {e}")))?;
    if body.len() > MAX_BODY {
        return Err(HttpError::new(413, format!("the body is over {MAX_BODY} bytes")));
    }
    let json: serde_json::Value =
        serde_json::from_slice(&body).map_err(|e| HttpError::bad_request(format!("the body is not JSON: {e}")))?;
    if !json.is_object() {
        return Err(HttpError::bad_request("the body must be a JSON object, e.g. {\"edits\": {}}"));
    }
    Ok(json)
}

/// The query's `key=value` pairs (values percent-decoded).
fn query(url: &str) -> Result<Vec<(String, String)>, HttpError> {
    let Some((_, q)) = url.split_once('?') else { return Ok(Vec::new()) };
    q.split('&')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let (k, v) = p.split_once('=').unwrap_or((p, ""));
            let v = files::percent_decode(&v.replace('+', " "))
                .ok_or_else(|| HttpError::bad_request(format!("query '{k}': bad escape")))?;
            Ok((k.to_string(), v))
        })
        .collect()
}

fn query_number<T: std::str::FromStr>(q: &[(String, String)], key: &str) -> Result<Option<T>, HttpError> {
    match q.iter().find(|(k, _)| k == key) {
        None => Ok(None),
        Some((_, v)) => v
            .parse()
            .map(Some)
            .map_err(|_| HttpError::bad_request(format!("query '{key}': '{v}' is not a whole number in range"))),
    }
}

fn rendered(state: &State, q: &[(String, String)]) -> Result<Arc<render_worker::Rendered>, HttpError> {
    let generation = query_number::<u64>(q, "gen")?;
    state.worker.rendered(generation).ok_or_else(|| match generation {
        Some(g) => HttpError::new(410, format!("render {g} is no longer kept; render again")),
        None => HttpError::not_found("nothing rendered yet"),
    })
}

fn route(state: &State, request: &mut Request) -> Result<Reply, HttpError> {
    let url = request.url().to_string();
    if url.len() > 4096 {
        return Err(HttpError::new(414, "the URL is over 4096 bytes"));
    }
    let path = url.split('?').next().unwrap_or("");
    let method = request.method().clone();
    let get = method == Method::Get;
    let post = method == Method::Post;
    let q = query(&url)?;
    match path {
        "/" | "/index.html" if get => Ok(bytes(200, "text/html; charset=utf-8", INDEX_HTML.into())),
        "/page.js" if get => Ok(bytes(200, "text/javascript; charset=utf-8", PAGE_JS.into())),
        "/page.css" if get => Ok(bytes(200, "text/css; charset=utf-8", PAGE_CSS.into())),
        // No icon: an empty answer keeps the browser's console clean.
        "/favicon.ico" if get => Ok(bytes(204, "image/x-icon", Vec::new())),
        "/api/scene" if get => Ok(json_reply(200, &state.session.describe())),
        "/api/render" if post => render(state, &read_json(request)?),
        "/api/export" if post => export(state, &read_json(request)?),
        // The scene file of one finished render, exactly the text it was parsed from.
        "/api/export.toml" if get => {
            let r = rendered(state, &q)?;
            Ok(bytes(200, "application/toml; charset=utf-8", r.text.clone().into_bytes()).with_header(header(
                "Content-Disposition",
                &format!("attachment; filename=\"{}\"", export_name(state)),
            )))
        }
        "/api/pixel" if get => {
            let r = rendered(state, &q)?;
            let x = query_number::<u32>(&q, "x")?.ok_or_else(|| HttpError::bad_request("query 'x' is missing"))?;
            let y = query_number::<u32>(&q, "y")?.ok_or_else(|| HttpError::bad_request("query 'y' is missing"))?;
            Ok(json_reply(200, &views::pixel(&r, x, y)?))
        }
        _ if get && path.starts_with("/api/view/") && path.ends_with(".png") => {
            let r = rendered(state, &q)?;
            let view = &path["/api/view/".len()..path.len() - ".png".len()];
            let light = query_number::<usize>(&q, "light")?.unwrap_or(0);
            let png = views::view_png(&r, view, light, &state.scratch)?;
            Ok(bytes(200, "image/png", png).with_header(header("X-Generation", &r.generation.to_string())))
        }
        _ if get && path.starts_with("/api/pass/") && path.ends_with(".npy") => {
            let r = rendered(state, &q)?;
            let name = &path["/api/pass/".len()..path.len() - ".npy".len()];
            let npy = views::pass_npy(&r, name, &state.scratch)?;
            Ok(bytes(200, "application/octet-stream", npy)
                .with_header(header("Content-Disposition", &format!("attachment; filename=\"{name}.npy\""))))
        }
        _ if get && path.starts_with("/files/") => {
            let relative = files::percent_decode(&path["/files/".len()..])
                .ok_or_else(|| HttpError::bad_request("bad escape in the path"))?;
            let full = files::resolve(&state.session.root, &relative)?;
            let data = std::fs::read(&full).map_err(|e| HttpError::not_found(format!("'{relative}': {e}")))?;
            Ok(bytes(200, files::content_type(&full), data))
        }
        "/" | "/index.html" | "/page.js" | "/page.css" | "/api/scene" | "/api/render" | "/api/export"
        | "/api/export.toml" | "/api/pixel" => Err(HttpError::new(405, format!("{method} is not allowed on {path}"))),
        _ => Err(HttpError::not_found(format!("no such page: {path}"))),
    }
}

/// `POST /api/render {edits, compare?, view?}`: renders the edited scene (and, for
/// the difference view, the `compare` edits; `view` = "shadow" fills the shadow pass now) and answers its generation, or
/// 409 when a newer request replaced it before it started.
fn render(state: &State, body: &serde_json::Value) -> Result<Reply, HttpError> {
    let session = &state.session;
    let edits = session.parse_edits(body.get("edits").unwrap_or(&json!({})))?;
    let built = session.build(&edits)?;
    let compare = match body.get("compare") {
        None | Some(serde_json::Value::Null) => None,
        Some(c) => Some(session.build(&session.parse_edits(c)?)?.scene),
    };
    let shadow_pass = body.get("view").and_then(serde_json::Value::as_str) == Some("shadow");
    let job = Job { scene: built.scene, compare, shadow_pass, text: built.text };
    match state.worker.submit(job) {
        Outcome::Done(r) => {
            let f = &r.frame;
            let differing = r.compare.as_ref().map(|_| views::difference(&r)).transpose()?.map(|(_, n)| n);
            Ok(json_reply(
                200,
                &json!({
                    "generation": r.generation,
                    "render_ms": r.render_ms,
                    "width": f.width,
                    "height": f.height,
                    "shadow_lights": f.shadow_channels,
                    "shadows_enabled": r.scene.renderer.shadow_map.enabled,
                    "differing_pixels": differing,
                    "triangles": f.stats.input_triangles,
                }),
            ))
        }
        Outcome::Superseded { latest } => Err(HttpError::new(409, format!("superseded by request {latest}"))),
        Outcome::Failed(message) => Err(HttpError::bad_request(message)),
    }
}

/// `POST /api/export {edits}`: the settings as a scene file `chiaro render` renders to the same image.
fn export(state: &State, body: &serde_json::Value) -> Result<Reply, HttpError> {
    let session = &state.session;
    let edits = session.parse_edits(body.get("edits").unwrap_or(&json!({})))?;
    // Built so an export is always a scene that loads.
    let built = session.build(&edits)?;
    Ok(bytes(200, "application/toml; charset=utf-8", built.text.into_bytes())
        .with_header(header("Content-Disposition", &format!("attachment; filename=\"{}\"", export_name(state)))))
}

/// `NAME-export.toml`, in ASCII (a header value).
fn export_name(state: &State) -> String {
    let stem: String = Path::new(&state.session.name)
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .chars()
        .filter(|c| c.is_ascii_alphanumeric() || "-_.".contains(*c))
        .collect();
    format!("{stem}-export.toml")
}
