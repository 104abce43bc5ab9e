//! The embeddable renderer: owns its worker threads and the buffers it reuses
//! from frame to frame, and renders any number of scenes and views.

use crate::camera::Camera;
use crate::render::{
    Frame, MAX_THREADS, Recycled, RenderError, SetupBufferSlot, ShadeMode, render_in_pool, validate_camera,
    validate_settings,
};
use crate::scene::Scene;
use crate::shade::PassSet;
use crate::simd::{Isa, SimdPath};

/// Renders frames. Build one and keep it: it owns a thread pool (its threads
/// end when it is dropped) and the setup lists it reuses between frames, so a
/// second frame of a loaded scene starts no threads and writes no fresh pages.
///
/// A `Renderer` is `Send + Sync`: several threads may render through one at
/// once (each call then gets its own set of lists while another holds the
/// kept one). Output depends only on the scene, the camera and the passes:
/// the same bytes for any thread count and any [`SimdPath`].
///
/// ```
/// use chiaro::{Renderer, PassSet, Scene};
/// let renderer = Renderer::builder().threads(1).build()?;
/// let scene = Scene::default();
/// let frame = renderer.render(&scene, &scene.camera, PassSet::default())?;
/// assert_eq!(frame.color.len(), (frame.width * frame.height) as usize);
/// # Ok::<(), chiaro::RenderError>(())
/// ```
pub struct Renderer {
    pool: rayon::ThreadPool,
    mode: ShadeMode,
    buffers: SetupBufferSlot,
}

/// Options for [`Renderer::builder`].
#[derive(Clone, Copy, Debug, Default)]
pub struct RendererBuilder {
    threads: usize,
    simd: SimdPath,
    reference_shading: bool,
}

impl RendererBuilder {
    /// Worker threads; 0 (the default) is one per core (or `RAYON_NUM_THREADS`).
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// The instruction set of the packet shader (`Auto`, the default:
    /// `CHIARO_SIMD` if set, else [`Isa::best`]). Every path gives the same bytes.
    pub fn simd(mut self, simd: SimdPath) -> Self {
        self.simd = simd;
        self
    }

    /// Shade with the scalar reference shader instead of the packet kernels
    /// (for tests and comparisons: slower, and it differs from the packet
    /// kernels by rounding).
    pub fn reference_shading(mut self, on: bool) -> Self {
        self.reference_shading = on;
        self
    }

    /// Starts the renderer's threads; fails on a thread count above
    /// [`MAX_THREADS`], a SIMD path the CPU lacks, or threads the OS refuses.
    pub fn build(self) -> Result<Renderer, RenderError> {
        if self.threads > MAX_THREADS {
            return Err(RenderError::TooManyThreads { requested: self.threads, limit: MAX_THREADS });
        }
        let isa = self.simd.resolve()?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads)
            .thread_name(|i| format!("chiaro-{i}"))
            .build()
            .map_err(|e| RenderError::Threads { requested: self.threads, source: e })?;
        Ok(Renderer {
            pool,
            mode: ShadeMode { isa, reference: self.reference_shading },
            buffers: SetupBufferSlot::default(),
        })
    }
}

impl Renderer {
    /// A renderer with one thread per core and the best SIMD path.
    pub fn new() -> Result<Renderer, RenderError> {
        Renderer::builder().build()
    }

    /// Options for a renderer: threads, SIMD path, reference shading.
    pub fn builder() -> RendererBuilder {
        RendererBuilder::default()
    }

    /// The number of worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The instruction set the packet shader runs on.
    pub fn isa(&self) -> Isa {
        self.mode.isa
    }

    /// Renders `scene` seen from `camera` (often `&scene.camera`) with the
    /// image settings of `scene.renderer`, into the colour image and the
    /// requested `passes`. Scene data (meshes, textures and their mips) is
    /// only read, so one loaded scene renders any number of views.
    pub fn render(&self, scene: &Scene, camera: &Camera, passes: PassSet) -> Result<Frame, RenderError> {
        validate_settings(scene)?;
        validate_camera(camera)?;
        Ok(self
            .pool
            .install(|| render_in_pool(scene, camera, passes, self.mode, &self.buffers, None, Recycled::default())))
    }

    /// [`Renderer::render`] into `frame`, an earlier frame whose images are
    /// drawn into again where they have this frame's size: a viewer or a
    /// benchmark that renders frame after frame then writes no fresh pages
    /// (page faults cost about an eighth of a 1080p frame otherwise). The
    /// result is the same, byte for byte, as `render`'s. On an error `frame`
    /// is left as it was.
    pub fn render_into(
        &self,
        scene: &Scene,
        camera: &Camera,
        passes: PassSet,
        frame: &mut Frame,
    ) -> Result<(), RenderError> {
        validate_settings(scene)?;
        validate_camera(camera)?;
        let recycled = Recycled::take(frame);
        *frame = self.pool.install(|| render_in_pool(scene, camera, passes, self.mode, &self.buffers, None, recycled));
        Ok(())
    }

    /// [`Renderer::render`], stopped early when `cancel` is set (from any
    /// thread): the tiles not yet started are skipped and the result is
    /// [`RenderError::Cancelled`]. An interactive viewer sets the flag of the
    /// render in flight when a newer request arrives. Set at any time before
    /// the call returns, the flag makes it `Cancelled`; never set, the frame
    /// is the same, byte for byte, as `render`'s.
    pub fn render_cancellable(
        &self,
        scene: &Scene,
        camera: &Camera,
        passes: PassSet,
        cancel: &std::sync::atomic::AtomicBool,
    ) -> Result<Frame, RenderError> {
        validate_settings(scene)?;
        validate_camera(camera)?;
        let flag = || cancel.load(std::sync::atomic::Ordering::Relaxed);
        if flag() {
            return Err(RenderError::Cancelled);
        }
        let frame = self.pool.install(|| {
            render_in_pool(scene, camera, passes, self.mode, &self.buffers, Some(cancel), Recycled::default())
        });
        if flag() { Err(RenderError::Cancelled) } else { Ok(frame) }
    }

    /// Frees the lists kept for the next frame (a long-lived renderer that drew
    /// one heavy scene and goes on with small ones keeps them otherwise).
    pub fn release_buffers(&self) {
        self.buffers.clear();
    }
}

// One renderer serves several threads: fails to compile if that stops being true.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<Renderer>();
};

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer").field("threads", &self.threads()).field("isa", &self.mode.isa).finish()
    }
}
