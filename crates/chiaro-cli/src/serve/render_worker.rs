//! One worker thread renders only the newest request: a generation counter
//! numbers requests, a new one replaces any that is still waiting (that one
//! is answered "superseded") and cancels the one being rendered
//! ([`Renderer::render_cancellable`]: its remaining tiles are skipped, and it
//! too is answered "superseded"), and the finished frames are kept for the
//! views, the pixel readouts and the exports that name their generation.

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Instant;

use chiaro::shadow::ShadowSet;
use chiaro::{Frame, PassSet, Renderer, Scene};

/// Finished renders kept for the page's follow-up requests.
const KEPT: usize = 4;

/// What to render: the edited scene, and for the difference view a second one.
pub struct Job {
    pub scene: Scene,
    pub compare: Option<Scene>,
    /// Fill the shadow pass now (the shadow view is shown): it costs a second,
    /// scalar visibility lookup per pixel and light, so it is made only on demand.
    pub shadow_pass: bool,
    /// The scene-file text the scene was parsed from (what "Export" writes).
    pub text: String,
}

/// A finished render and what the views derive from it.
pub struct Rendered {
    pub generation: u64,
    pub scene: Scene,
    pub frame: Frame,
    pub compare: Option<Frame>,
    pub render_ms: f64,
    pub text: String,
    /// The light maps, made again on the first pixel readout or depth-mismatch view.
    shadows: OnceLock<ShadowSet>,
    /// The shadow pass, when the render did not fill it: rendered on first use.
    shadow_frame: OnceLock<Result<Frame, String>>,
    renderer: Arc<Renderer>,
}

impl Rendered {
    pub fn shadows(&self) -> &ShadowSet {
        self.shadows.get_or_init(|| ShadowSet::prepare(&self.scene, &self.scene.camera))
    }

    /// The shadow pass (1 lit, 0 shadowed, `shadow_channels` per pixel).
    pub fn shadow_pass(&self) -> Result<&[f32], String> {
        if let Some(s) = &self.frame.shadow {
            return Ok(s);
        }
        let frame = self.shadow_frame.get_or_init(|| {
            let passes = PassSet { shadow: true, ..PassSet::default() };
            self.renderer.render(&self.scene, &self.scene.camera, passes).map_err(|e| e.to_string())
        });
        match frame {
            Ok(f) => Ok(f.shadow.as_deref().unwrap_or_default()),
            Err(e) => Err(e.clone()),
        }
    }
}

/// How a submitted request ended.
pub enum Outcome {
    Done(Arc<Rendered>),
    /// A newer request came before this one started.
    Superseded {
        latest: u64,
    },
    Failed(String),
}

#[derive(Default)]
struct Queue {
    latest: u64,
    pending: Option<(u64, Job)>,
    /// The render in flight and its cancel flag.
    running: Option<(u64, Arc<AtomicBool>)>,
    finished: HashMap<u64, Outcome>,
    recent: VecDeque<Arc<Rendered>>,
    stop: bool,
}

#[derive(Default)]
pub struct Worker {
    queue: Mutex<Queue>,
    /// Signalled when a job is queued (or on stop).
    queued: Condvar,
    /// Signalled when a job ends (rendered, failed or superseded).
    ended: Condvar,
}

/// The passes the views and the readouts use, but the shadow pass (see [`Job::shadow_pass`]).
pub const PASSES: PassSet =
    PassSet { depth: true, uv: true, normal: true, object_id: true, albedo: false, shadow: false, light_depth: true };

impl Worker {
    fn lock(&self) -> std::sync::MutexGuard<'_, Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Queues `job` as the newest request and waits for its outcome.
    pub fn submit(&self, job: Job) -> Outcome {
        let mut q = self.lock();
        q.latest += 1;
        let generation = q.latest;
        if let Some((old, _)) = q.pending.replace((generation, job)) {
            q.finished.insert(old, Outcome::Superseded { latest: generation });
            self.ended.notify_all();
        }
        // The render in flight is stale now: stop it.
        if let Some((_, cancel)) = &q.running {
            cancel.store(true, Ordering::Relaxed);
        }
        self.queued.notify_one();
        loop {
            if let Some(outcome) = q.finished.remove(&generation) {
                return outcome;
            }
            if q.stop {
                return Outcome::Failed("the server is stopping".into());
            }
            q = self.ended.wait(q).unwrap_or_else(|p| p.into_inner());
        }
    }

    /// A kept render by generation, or the newest with `None`.
    pub fn rendered(&self, generation: Option<u64>) -> Option<Arc<Rendered>> {
        let q = self.lock();
        match generation {
            Some(g) => q.recent.iter().find(|r| r.generation == g).cloned(),
            None => q.recent.back().cloned(),
        }
    }

    /// Renders queued jobs until [`Worker::stop`].
    pub fn run(&self, renderer: &Arc<Renderer>) {
        loop {
            let (generation, job) = {
                let mut q = self.lock();
                loop {
                    if q.stop {
                        return;
                    }
                    if let Some(p) = q.pending.take() {
                        break p;
                    }
                    q = self.queued.wait(q).unwrap_or_else(|p| p.into_inner());
                }
            };
            let cancel = Arc::new(AtomicBool::new(false));
            self.lock().running = Some((generation, cancel.clone()));
            let outcome = render(renderer, generation, job, &cancel);
            let mut q = self.lock();
            q.running = None;
            // Cancelled by a newer request: answered as one still waiting would be.
            let outcome = match outcome {
                Outcome::Superseded { .. } => Outcome::Superseded { latest: q.latest },
                other => other,
            };
            if let Outcome::Done(r) = &outcome {
                q.recent.push_back(r.clone());
                if q.recent.len() > KEPT {
                    q.recent.pop_front();
                }
            }
            q.finished.insert(generation, outcome);
            self.ended.notify_all();
        }
    }

    pub fn stop(&self) {
        self.lock().stop = true;
        self.queued.notify_all();
        self.ended.notify_all();
    }
}

fn render(renderer: &Arc<Renderer>, generation: u64, job: Job, cancel: &AtomicBool) -> Outcome {
    let start = Instant::now();
    let passes = PassSet { shadow: job.shadow_pass, ..PASSES };
    let frame = match renderer.render_cancellable(&job.scene, &job.scene.camera, passes, cancel) {
        Ok(f) => f,
        Err(chiaro::RenderError::Cancelled) => return Outcome::Superseded { latest: generation },
        Err(e) => return Outcome::Failed(e.to_string()),
    };
    let render_ms = start.elapsed().as_secs_f64() * 1e3;
    let compare = match &job.compare {
        Some(s) => match renderer.render_cancellable(s, &s.camera, PassSet::default(), cancel) {
            Ok(f) => Some(f),
            Err(chiaro::RenderError::Cancelled) => return Outcome::Superseded { latest: generation },
            Err(e) => return Outcome::Failed(format!("the compared settings: {e}")),
        },
        None => None,
    };
    Outcome::Done(Arc::new(Rendered {
        generation,
        scene: job.scene,
        frame,
        compare,
        render_ms,
        text: job.text,
        shadows: OnceLock::new(),
        shadow_frame: OnceLock::new(),
        renderer: renderer.clone(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job() -> Job {
        let mut scene = Scene::default();
        (scene.renderer.width, scene.renderer.height) = (8, 8);
        Job { scene, compare: None, shadow_pass: false, text: String::new() }
    }

    #[test]
    fn a_queued_request_is_superseded_by_a_newer_one_and_only_the_newest_renders() {
        let worker = Arc::new(Worker::default());
        // No worker thread yet: both requests wait in the queue.
        let first = {
            let w = worker.clone();
            std::thread::spawn(move || w.submit(job()))
        };
        while worker.lock().latest < 1 {
            std::thread::yield_now();
        }
        let second = {
            let w = worker.clone();
            std::thread::spawn(move || w.submit(job()))
        };
        assert!(matches!(first.join().unwrap(), Outcome::Superseded { latest: 2 }));
        let renderer = Arc::new(Renderer::builder().threads(1).build().unwrap());
        let running = {
            let w = worker.clone();
            std::thread::spawn(move || w.run(&renderer))
        };
        match second.join().unwrap() {
            Outcome::Done(r) => assert_eq!(r.generation, 2),
            _ => panic!("the newest request is rendered"),
        }
        assert_eq!(worker.rendered(None).map(|r| r.generation), Some(2));
        assert!(worker.rendered(Some(1)).is_none(), "the superseded request was never rendered");
        worker.stop();
        running.join().unwrap();
    }

    #[test]
    fn a_render_in_flight_is_cancelled_by_a_newer_request() {
        let worker = Arc::new(Worker::default());
        let renderer = Arc::new(Renderer::builder().threads(1).build().unwrap());
        let running = {
            let (w, r) = (worker.clone(), renderer.clone());
            std::thread::spawn(move || w.run(&r))
        };
        // A frame big enough to be in flight when the next request comes.
        let mut big = job();
        (big.scene.renderer.width, big.scene.renderer.height) = (4096, 4096);
        big.scene.renderer.samples = 16;
        let first = {
            let w = worker.clone();
            std::thread::spawn(move || w.submit(big))
        };
        while worker.lock().running.is_none() {
            std::thread::yield_now();
        }
        let second = worker.submit(job());
        assert!(matches!(first.join().unwrap(), Outcome::Superseded { latest: 2 }));
        assert!(matches!(second, Outcome::Done(ref r) if r.generation == 2));
        assert!(worker.rendered(Some(1)).is_none(), "the cancelled render is not kept");
        worker.stop();
        running.join().unwrap();
    }
}
