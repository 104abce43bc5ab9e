//! glTF 2.0 (.gltf with .bin / data URIs, and .glb) into Chiaro meshes,
//! standard materials, cameras and KHR_lights_punctual lights.
//!
//! - Node world transforms are baked into the vertex data (a negative
//!   determinant flips the winding), so every primitive becomes one part in
//!   the asset's world space.
//! - uv v is flipped at load (glTF's origin is the image's top-left, Chiaro's
//!   the bottom-left) and KHR_texture_transform converted accordingly.
//! - Missing normals become flat normals, as the spec asks.
//! - Tangents: the file's TANGENT when present (see `file_tangent` for its
//!   handedness under the v flip), else MikkTSpace made here for primitives
//!   whose material has a normal map (on the uv set that map reads).
//!   TEXCOORD_1 becomes `Mesh::uvs1`, read by every texture with `texCoord: 1`
//!   (or KHR_texture_transform's `texCoord: 1`).
//! - Buffers are read here, not by the `gltf` crate: URIs stay inside the
//!   asset's folder unless allowed, declared sizes are checked against real
//!   ones, and every accessor range is checked before it is read.

mod accessor;
mod animation;
mod buffers;
mod draco;
mod instancing;
mod material;
mod meshopt;
mod morph;
mod physical;
mod pose;
mod precheck;
mod skin;
mod variants;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use chiaro::Mesh;
use chiaro::camera::{Camera, Projection};
use chiaro::scene::{Light, LightKind, Material, Object, Scene, Transform};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

pub use animation::AnimationRef;
pub use buffers::{read_uri, resolve_uri};
pub use material::gltf_uv_transform;

/// Why an asset could not be loaded: the file and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {message}", file.display())]
pub struct AssetError {
    pub file: PathBuf,
    pub message: String,
}

impl AssetError {
    pub fn new(file: &Path, message: impl Into<String>) -> Self {
        AssetError { file: file.to_path_buf(), message: message.into() }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct LoadOptions {
    /// Let URIs point outside the asset's folder (absolute paths, `..`).
    pub allow_outside_paths: bool,
    /// The memory one file's loading may take (`--max-memory`): accessor
    /// arrays, meshes and decoded textures are charged before they are made.
    pub max_memory: u64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { allow_outside_paths: false, max_memory: crate::memory_budget::DEFAULT_MAX_MEMORY }
    }
}

/// One drawable piece of an asset: a primitive in the asset's world space.
#[derive(Clone, Debug)]
pub struct Part {
    pub name: String,
    /// Shared by every instance of an EXT_mesh_gpu_instancing node.
    pub mesh: Arc<Mesh>,
    /// Index into [`Asset::materials`].
    pub material: usize,
    /// Where the mesh sits in the asset's world space, for a mesh kept in
    /// its own space (an instance); None: it is already there.
    pub placement: Option<Mat4>,
}

/// A loaded asset, in its own world space.
#[derive(Clone, Debug, Default)]
pub struct Asset {
    pub parts: Vec<Part>,
    pub materials: Vec<Material>,
    /// Cameras placed by their nodes, in node order, named by the camera
    /// (else its node, else `camera_K` with K its index in this list).
    pub cameras: Vec<chiaro::NamedCamera>,
    pub lights: Vec<Light>,
    /// Things that were read but not fully supported.
    pub warnings: Vec<String>,
    /// Bounds to frame the asset by, when they differ from [`Asset::bounds`]:
    /// an animated pose's are the whole animation's, so every time is framed alike.
    pub framing: Option<(Vec3, Vec3)>,
}

impl Asset {
    /// Axis-aligned bounds of every part (None when there is no vertex); a
    /// placed part's are its mesh bounds' corners placed.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.parts.iter().flat_map(|p| -> Box<dyn Iterator<Item = Vec3> + '_> {
            match p.placement {
                None => Box::new(p.mesh.positions.iter().copied()),
                Some(m) => {
                    let Some((lo, hi)) = mesh_bounds(&p.mesh) else { return Box::new(std::iter::empty()) };
                    Box::new((0..8).map(move |k| {
                        let pick = |bit: u32, a: f32, b: f32| if k & (1 << bit) == 0 { a } else { b };
                        m.transform_point3(Vec3::new(pick(0, lo.x, hi.x), pick(1, lo.y, hi.y), pick(2, lo.z, hi.z)))
                    }))
                }
            }
        });
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// The bounds a camera frames: [`Asset::framing`], else [`Asset::bounds`].
    pub fn framing_bounds(&self) -> Option<(Vec3, Vec3)> {
        self.framing.or_else(|| self.bounds())
    }

    /// Adds the asset's parts to a scene as objects with `transform`; their
    /// materials are appended unless `material` overrides them all. A placed
    /// part (an instance) shares its mesh, its placement folded into the
    /// object's transform; one that no position/rotation/scale can express (a
    /// shear from non-uniform scale under rotation) gets a placed copy.
    pub fn add_to_scene(&self, scene: &mut Scene, name: &str, transform: Transform, material: Option<usize>) {
        let base = scene.materials.len();
        if material.is_none() {
            scene.materials.extend(self.materials.iter().cloned());
        }
        for p in &self.parts {
            let (mesh, transform) = match p.placement {
                None => (p.mesh.clone(), transform),
                Some(m) => instancing::object_transform(&p.mesh, transform.matrix() * m),
            };
            scene.objects.push(Object {
                name: if p.name.is_empty() { name.to_string() } else { format!("{name}/{}", p.name) },
                mesh,
                material: material.unwrap_or(base + p.material),
                transform,
                cast_shadow: true,
                receive_shadow: true,
                visible: true,
            });
        }
    }
}

fn mesh_bounds(mesh: &Mesh) -> Option<(Vec3, Vec3)> {
    let mut it = mesh.positions.iter().copied();
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

/// What to pose a glTF at: an animation at a time, and a material variant.
/// All `None` is the rest pose (the nodes' own transforms and weights, as
/// three.js shows a file without playing it) with the default materials.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseRequest {
    /// The animation; with `time` unset it is sampled at t = 0.
    pub animation: Option<AnimationRef>,
    /// Seconds into the animation (the first one unless `animation` says); >= 0.
    pub time: Option<f32>,
    /// A KHR_materials_variants variant by name.
    pub variant: Option<String>,
}

impl PoseRequest {
    /// Whether this asks for anything but the rest pose.
    pub fn is_rest(&self) -> bool {
        *self == PoseRequest::default()
    }

    /// A text that is equal exactly when two requests are (a cache key).
    pub fn key(&self) -> String {
        format!("{:?}|{:?}|{:?}", self.animation, self.time.map(f32::to_bits), self.variant)
    }
}

/// Loads a .gltf or .glb file at its rest pose.
pub fn load_gltf(path: &Path, options: &LoadOptions) -> Result<Asset, AssetError> {
    open_gltf(path, options)?.pose(&PoseRequest::default())
}

/// Loads glTF from memory; `base` resolves relative URIs, `file` names it in errors.
pub fn load_gltf_slice(bytes: &[u8], base: &Path, file: &Path, options: &LoadOptions) -> Result<Asset, AssetError> {
    open_gltf_slice(bytes, base, file, options)?.pose(&PoseRequest::default())
}

/// Reads a .gltf or .glb file's document, buffers and materials, to be posed
/// (at any time, with any variant) by [`Model::pose`].
pub fn open_gltf(path: &Path, options: &LoadOptions) -> Result<Model, AssetError> {
    let bytes = crate::input_file::read_file(path, buffers::MAX_BYTES).map_err(|e| AssetError::new(path, e))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let base = if base.as_os_str().is_empty() { PathBuf::from(".") } else { base };
    open_gltf_slice(&bytes, &base, path, options)
}

/// [`open_gltf`] from memory; `base` resolves relative URIs, `file` names it in errors.
pub fn open_gltf_slice(bytes: &[u8], base: &Path, file: &Path, options: &LoadOptions) -> Result<Model, AssetError> {
    crate::panic_guard::guard(|| open_document(bytes, base, file, options), |m| AssetError::new(file, m))
}

/// A read glTF: its document, buffers and materials (textures decoded), from
/// which [`Model::pose`] makes assets.
pub struct Model {
    document: gltf::Document,
    buffers: Vec<Vec<u8>>,
    materials: Vec<Material>,
    file: PathBuf,
    options: LoadOptions,
    warnings: Vec<String>,
    /// Bytes the buffers and textures took of the memory budget.
    opened: u64,
    /// Framing bounds by animation index, computed once (they do not depend
    /// on the time asked for, nor on the variant).
    framing: std::sync::Mutex<std::collections::HashMap<usize, Option<(Vec3, Vec3)>>>,
}

fn open_document(bytes: &[u8], base: &Path, file: &Path, options: &LoadOptions) -> Result<Model, AssetError> {
    if bytes.is_empty() {
        return Err(AssetError::new(file, "the file is empty"));
    }
    let gltf = precheck::parse(bytes).map_err(|e| AssetError::new(file, e))?;
    let budget = crate::memory_budget::MemoryBudget::new(options.max_memory);
    let buffers = buffers::load_buffers(&gltf.document, gltf.blob.as_deref(), base, options, file, &budget)?;
    let mut loader = Loader {
        file,
        base,
        options,
        document: &gltf.document,
        buffers: &buffers,
        textures: Default::default(),
        warnings: Vec::new(),
        budget,
        bounds_only: false,
    };
    // An extension used but neither required nor read changes nothing here: say so once.
    for ext in gltf.document.extensions_used() {
        if !precheck::SUPPORTED_EXTENSIONS.contains(&ext) {
            loader.warnings.push(format!("uses extension {ext}, which Chiaro ignores (it is not required)"));
        }
    }
    let mut materials = Vec::new();
    for m in gltf.document.materials() {
        materials.push(loader.material(m)?);
    }
    materials.push(material::default_material());
    let (warnings, opened) = (std::mem::take(&mut loader.warnings), loader.budget.used());
    Ok(Model {
        document: gltf.document,
        buffers,
        materials,
        file: file.to_path_buf(),
        options: *options,
        warnings,
        opened,
        framing: Default::default(),
    })
}

/// A request checked: the animation read (with its index), the time, and
/// the budget with the file's buffers and textures charged.
struct Selected {
    clip: Option<(usize, animation::Clip)>,
    time: f32,
    budget: crate::memory_budget::MemoryBudget,
}

/// One node at a pose.
#[derive(Clone, Debug)]
pub struct NodeSample {
    /// Its transform relative to its parent.
    pub local: Mat4,
    /// Its transform in the asset's world space.
    pub world: Mat4,
    /// Its morph target weights.
    pub weights: Vec<f32>,
}

/// Evenly spaced times at which an animation's framing bounds are taken.
const FRAMING_SAMPLES: usize = 16;

impl Model {
    /// The animations' names (`animations[K]` for unnamed ones), by index.
    pub fn animations(&self) -> Vec<String> {
        animation::names(&self.document)
    }

    /// The KHR_materials_variants variants' names.
    pub fn variants(&self) -> Vec<String> {
        variants::names(&self.document)
    }

    /// The first and last keyframe times of the animation `which` names.
    pub fn animation_span(&self, which: &AnimationRef) -> Result<(f32, f32), AssetError> {
        let err = |e: String| AssetError::new(&self.file, e);
        let index = animation::resolve(&self.document, which).map_err(err)?;
        let budget = crate::memory_budget::MemoryBudget::new(self.options.max_memory);
        let clip = animation::read(&self.document, index, &self.buffers, &budget).map_err(err)?;
        Ok((clip.start, clip.end))
    }

    /// The asset at `request`'s pose and variant. With an animation, the
    /// asset's [`Asset::framing`] holds the bounds over the animation's whole
    /// span, so a camera framed by it is the same at every time.
    pub fn pose(&self, request: &PoseRequest) -> Result<Asset, AssetError> {
        crate::panic_guard::guard(|| self.pose_unguarded(request), |m| AssetError::new(&self.file, m))
    }

    /// Every node's local and world matrix and morph weights at `request`'s pose, by node index.
    pub fn node_pose(&self, request: &PoseRequest) -> Result<Vec<NodeSample>, AssetError> {
        let Selected { clip, time, .. } = self.clip(request)?;
        let clip = clip.map(|c| c.1);
        let pose = pose::NodePose::new(&self.document, clip.as_ref().map(|c| (c, time)));
        Ok((0..pose.local.len())
            .map(|i| NodeSample { local: pose.local[i], world: pose.world[i], weights: pose.weights[i].clone() })
            .collect())
    }

    /// The request checked: its animation read (if any), its time, and the
    /// budget with the file's buffers and textures charged.
    fn clip(&self, request: &PoseRequest) -> Result<Selected, AssetError> {
        let err = |e: String| AssetError::new(&self.file, e);
        if let Some(t) = request.time
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(err(format!("time {t}: must be a finite number of seconds, >= 0")));
        }
        let selected = match (&request.animation, request.time) {
            (Some(which), _) => Some(animation::resolve(&self.document, which).map_err(err)?),
            (None, Some(t)) if self.document.animations().len() == 0 => {
                return Err(err(format!("time {t}: the file has no animations")));
            }
            (None, Some(_)) => Some(0),
            (None, None) => None,
        };
        let budget = crate::memory_budget::MemoryBudget::new(self.options.max_memory);
        budget.charge("the file's buffers and textures", self.opened).map_err(err)?;
        let clip = selected
            .map(|i| animation::read(&self.document, i, &self.buffers, &budget).map(|c| (i, c)))
            .transpose()
            .map_err(err)?;
        Ok(Selected { clip, time: request.time.unwrap_or(0.0), budget })
    }

    fn pose_unguarded(&self, request: &PoseRequest) -> Result<Asset, AssetError> {
        let err = |e: String| AssetError::new(&self.file, e);
        let variant =
            request.variant.as_deref().map(|v| variants::resolve(&self.document, v)).transpose().map_err(err)?;
        let Selected { clip, time, budget } = self.clip(request)?;
        let mut loader = Loader {
            file: &self.file,
            base: Path::new("."),
            options: &self.options,
            document: &self.document,
            buffers: &self.buffers,
            textures: Default::default(),
            warnings: self.warnings.clone(),
            budget,
            bounds_only: false,
        };
        let pose = pose::NodePose::new(&self.document, clip.as_ref().map(|c| (&c.1, time)));
        let mut asset = loader.asset(&self.document, &self.materials, &pose, variant)?;
        if let Some((index, clip)) = &clip {
            let cached = self.framing.lock().ok().and_then(|f| f.get(index).copied());
            asset.framing = match cached {
                Some(f) => f,
                None => {
                    let f = self.framing_bounds(&mut loader, clip, variant, &asset)?;
                    if let Ok(mut cache) = self.framing.lock() {
                        cache.insert(*index, f);
                    }
                    f
                }
            };
        }
        Ok(asset)
    }

    /// The union of the asset's bounds at evenly spaced times over the
    /// animation's span: the same whatever time is rendered, so every frame
    /// is framed by the same camera.
    fn framing_bounds(
        &self,
        loader: &mut Loader,
        clip: &animation::Clip,
        variant: Option<usize>,
        asset: &Asset,
    ) -> Result<Option<(Vec3, Vec3)>, AssetError> {
        let err = |e: String| AssetError::new(&self.file, e);
        loader.bounds_only = true;
        let kept = self.opened + crate::memory_budget::asset_bytes(asset);
        let mut framing: Option<(Vec3, Vec3)> = None;
        for k in 0..=FRAMING_SAMPLES {
            // Each sample's meshes are dropped before the next: its budget holds the file and the posed asset.
            loader.budget = crate::memory_budget::MemoryBudget::new(self.options.max_memory);
            loader.budget.charge("the file and its posed asset", kept).map_err(err)?;
            let t = clip.start + (clip.end - clip.start) * k as f32 / FRAMING_SAMPLES as f32;
            let pose = pose::NodePose::new(&self.document, Some((clip, t)));
            loader.warnings.clear();
            let posed = loader.asset(&self.document, &self.materials, &pose, variant)?;
            framing = match (framing, posed.bounds()) {
                (Some((a, b)), Some((c, d))) => Some((a.min(c), b.max(d))),
                (f, g) => f.or(g),
            };
            if clip.end <= clip.start {
                break;
            }
        }
        Ok(framing)
    }
}

pub(crate) struct Loader<'a> {
    file: &'a Path,
    base: &'a Path,
    options: &'a LoadOptions,
    document: &'a gltf::Document,
    buffers: &'a [Vec<u8>],
    textures: material::TextureCache,
    warnings: Vec<String>,
    /// What this file's arrays and textures may take, charged before allocation.
    budget: crate::memory_budget::MemoryBudget,
    /// Posing only for bounds: no tangents are made.
    bounds_only: bool,
}

/// Deepest node hierarchy followed.
const MAX_DEPTH: usize = 256;

/// Most triangles one asset may bring, all its node instances together.
const MAX_ASSET_TRIANGLES: u64 = chiaro::primitives::MAX_TRIANGLES;

impl Loader<'_> {
    fn error(&self, message: impl Into<String>) -> AssetError {
        AssetError::new(self.file, message)
    }

    fn asset(
        &mut self,
        doc: &gltf::Document,
        materials: &[Material],
        pose: &pose::NodePose,
        variant: Option<usize>,
    ) -> Result<Asset, AssetError> {
        let mut asset = Asset { materials: materials.to_vec(), ..Asset::default() };
        let default_material = materials.len() - 1;
        let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(scene) => scene.nodes().collect(),
            None => doc.nodes().collect(),
        };
        let mut stack: Vec<(gltf::Node, Mat4, usize)> =
            roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY, 0)).collect();
        // glTF requires the node graph to be disjoint trees (spec 3.5.2): a node
        // reached twice (a shared child, a cycle) would make the walk exponential.
        let mut visited = vec![false; doc.nodes().len()];
        let mut triangles = 0u64;
        while let Some((node, parent, depth)) = stack.pop() {
            if depth > MAX_DEPTH {
                return Err(self.error(format!("node hierarchy deeper than {MAX_DEPTH} (a cycle?)")));
            }
            let seen = visited.get_mut(node.index()).ok_or_else(|| self.error("node index out of range"))?;
            if std::mem::replace(seen, true) {
                return Err(self.error(format!(
                    "nodes[{}] is reached twice (more than one parent, or listed twice in the scene); glTF requires a tree",
                    node.index()
                )));
            }
            let world = parent * pose.local[node.index()];
            if !world.is_finite() {
                return Err(self.error(format!("nodes[{}]: transform is not finite", node.index())));
            }
            if let Some(mesh) = node.mesh() {
                let at = format!("nodes[{}]", node.index());
                // A skinned mesh is placed by its joints; its node's transform is ignored (glTF 2.0 §3.7.3).
                let joints = match node.skin() {
                    Some(skin) => Some(
                        skin::joint_matrices(&skin, &pose.world, self.buffers, &self.budget)
                            .map_err(|e| self.error(format!("{at}: {e}")))?,
                    ),
                    None => None,
                };
                let instances = instancing::matrices(&node, doc, self.buffers, &self.budget)
                    .map_err(|e| self.error(format!("{at}: {e}")))?;
                if instances.is_some() && joints.is_some() {
                    self.warnings.push(format!(
                        "{at}: EXT_mesh_gpu_instancing on a skinned node is ignored (its joints place the mesh)"
                    ));
                }
                let instances = instances.filter(|_| joints.is_none());
                // Instanced: the mesh stays in its node's space, placed once per instance.
                let bake = if instances.is_some() || joints.is_some() { Mat4::IDENTITY } else { world };
                let deform = Deform { weights: &pose.weights[node.index()], joints: joints.as_deref() };
                for (pi, prim) in mesh.primitives().enumerate() {
                    let what = format!("meshes[{}].primitives[{pi}]", mesh.index());
                    let Some(m) =
                        self.primitive(&prim, bake, &deform).map_err(|e| self.error(format!("{what}: {e}")))?
                    else {
                        self.warnings.push(format!("{what}: not triangles, skipped"));
                        continue;
                    };
                    let copies = instances.as_ref().map_or(1, Vec::len) as u64;
                    // Every node and instance drawing a mesh adds its triangles to the render: bound the total.
                    triangles = triangles.saturating_add(m.triangle_count() as u64 * copies);
                    if triangles > MAX_ASSET_TRIANGLES {
                        return Err(self
                            .error(format!("{what}: the asset would have more than {MAX_ASSET_TRIANGLES} triangles")));
                    }
                    let name = mesh.name().or(node.name()).unwrap_or("").to_string();
                    let material = match variant {
                        Some(v) => variants::material(&prim, v, default_material)
                            .map_err(|e| self.error(format!("{what}: {e}")))?,
                        None => None,
                    };
                    let material = material.or(prim.material().index()).unwrap_or(default_material);
                    let mesh = Arc::new(m);
                    match &instances {
                        None => asset.parts.push(Part { name, mesh, material, placement: None }),
                        Some(list) => {
                            for inst in list {
                                let placement = Some(world * *inst);
                                asset.parts.push(Part { name: name.clone(), mesh: mesh.clone(), material, placement });
                            }
                        }
                    }
                }
            }
            if let Some(cam) = node.camera() {
                let c = camera(&cam, world).map_err(|e| self.error(format!("cameras[{}]: {e}", cam.index())))?;
                let name = cam
                    .name()
                    .or(node.name())
                    .map_or_else(|| format!("camera_{}", asset.cameras.len()), str::to_string);
                asset.cameras.push(chiaro::NamedCamera { name, camera: c });
            }
            if let Some(light) = node.light() {
                asset.lights.push(punctual_light(&light, world));
            }
            for child in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((child, world, depth + 1));
            }
        }
        asset.warnings = std::mem::take(&mut self.warnings);
        Ok(asset)
    }

    /// A vertex attribute: from the primitive's Draco stream when it has one
    /// (read as its accessor says), else from the accessor.
    fn attribute<const N: usize>(
        &self,
        draco: Option<&draco::Decoded>,
        accessor: &gltf::Accessor,
        name: &str,
    ) -> Result<Vec<[f32; N]>, String> {
        if let Some(d) = draco
            && let Some(v) = d.read::<N>(name, accessor.normalized())?
        {
            return Ok(v);
        }
        accessor::read_finite::<N>(accessor, self.buffers, name, &self.budget)
    }

    /// One primitive baked into world space (`world` placing it, unless its
    /// node is skinned), morphed and skinned by `deform`; None for points and lines.
    fn primitive(&mut self, prim: &gltf::Primitive, world: Mat4, deform: &Deform) -> Result<Option<Mesh>, String> {
        use gltf::mesh::Mode;
        let mode = prim.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            return Ok(None);
        }
        let positions = prim.get(&gltf::Semantic::Positions).ok_or("has no POSITION attribute")?;
        let position_accessor = positions.index();
        // A Draco primitive's attributes and indices come from its stream; its accessors give their meaning.
        let draco = match draco::extension(prim)? {
            Some((view, attributes)) => {
                if mode != Mode::Triangles {
                    return Err("KHR_draco_mesh_compression is only defined for triangles".into());
                }
                let v = self
                    .document
                    .views()
                    .nth(view)
                    .ok_or(format!("extensions.KHR_draco_mesh_compression: bufferView {view} does not exist"))?;
                Some(draco::decode(&v, attributes, self.buffers, &self.budget)?)
            }
            None => None,
        };
        let mut positions: Vec<Vec3> =
            self.attribute::<3>(draco.as_ref(), &positions, "POSITION")?.into_iter().map(Vec3::from_array).collect();
        let n = positions.len();
        let attr = |s: gltf::Semantic| prim.get(&s).filter(|a| a.count() > 0);
        let check_count = |what: &str, len: usize| {
            if len != n { Err(format!("{what} has {len} elements but POSITION has {n}")) } else { Ok(()) }
        };
        let mut normals = match attr(gltf::Semantic::Normals) {
            Some(a) => {
                let v: Vec<Vec3> =
                    self.attribute::<3>(draco.as_ref(), &a, "NORMAL")?.into_iter().map(Vec3::from_array).collect();
                check_count("NORMAL", v.len())?;
                Some(v)
            }
            None => None,
        };
        let uvs = match attr(gltf::Semantic::TexCoords(0)) {
            Some(a) => {
                let v: Vec<Vec2> = self
                    .attribute::<2>(draco.as_ref(), &a, "TEXCOORD_0")?
                    .into_iter()
                    .map(|[u, v]| Vec2::new(u, 1.0 - v))
                    .collect();
                check_count("TEXCOORD_0", v.len())?;
                v
            }
            None => vec![Vec2::ZERO; n],
        };
        let uvs1 = match attr(gltf::Semantic::TexCoords(1)) {
            Some(a) => {
                let v: Vec<Vec2> = self
                    .attribute::<2>(draco.as_ref(), &a, "TEXCOORD_1")?
                    .into_iter()
                    .map(|[u, v]| Vec2::new(u, 1.0 - v))
                    .collect();
                check_count("TEXCOORD_1", v.len())?;
                v
            }
            None => Vec::new(),
        };
        let mut tangents = match attr(gltf::Semantic::Tangents) {
            Some(a) => {
                let v: Vec<Vec4> =
                    self.attribute::<4>(draco.as_ref(), &a, "TANGENT")?.into_iter().map(Vec4::from_array).collect();
                check_count("TANGENT", v.len())?;
                Some(v)
            }
            None => None,
        };
        let colors = match attr(gltf::Semantic::Colors(0)) {
            Some(a) => {
                let v: Vec<Vec4> = match a.dimensions() {
                    gltf::accessor::Dimensions::Vec3 => self
                        .attribute::<3>(draco.as_ref(), &a, "COLOR_0")?
                        .into_iter()
                        .map(|c| Vec3::from_array(c).extend(1.0))
                        .collect(),
                    _ => {
                        self.attribute::<4>(draco.as_ref(), &a, "COLOR_0")?.into_iter().map(Vec4::from_array).collect()
                    }
                };
                check_count("COLOR_0", v.len())?;
                v
            }
            None => Vec::new(),
        };
        morph::apply(
            prim,
            deform.weights,
            morph::Morphable {
                positions: &mut positions,
                normals: normals.as_deref_mut(),
                tangents: tangents.as_deref_mut(),
            },
            self.buffers,
            &self.budget,
        )?;
        let mirrored = match deform.joints {
            Some(matrices) => {
                let mut sets = Vec::new();
                for set in 0..2 {
                    let (Some(j), Some(w)) = (attr(gltf::Semantic::Joints(set)), attr(gltf::Semantic::Weights(set)))
                    else {
                        continue;
                    };
                    let joints = self.attribute::<4>(draco.as_ref(), &j, &format!("JOINTS_{set}"))?;
                    let weights = self.attribute::<4>(draco.as_ref(), &w, &format!("WEIGHTS_{set}"))?;
                    sets.push((joints, weights));
                }
                if sets.is_empty() {
                    return Err("its node has a skin but it has no JOINTS_0 / WEIGHTS_0".into());
                }
                self.budget.charge(&format!("skin influences of {n} vertices"), n as u64 * 64)?;
                let influences = skin::influences(&sets, n, matrices.len())?;
                Some(skin::apply(
                    &influences,
                    matrices,
                    &mut positions,
                    normals.as_deref_mut(),
                    tangents.as_deref_mut(),
                ))
            }
            None => None,
        };
        let raw: Vec<u32> = match (&draco, prim.indices()) {
            (Some(d), _) => d.indices(),
            (None, Some(a)) => accessor::read_indices(&a, self.buffers, &self.budget)?,
            (None, None) => (0..n as u32).collect(),
        };
        if let Some(bad) = raw.iter().find(|&&i| i as usize >= n) {
            return Err(format!("index {bad} is past the {n} vertices"));
        }
        // Strips and fans become up to three indices per element; flat normals
        // then split every corner into a vertex (position, normal, uvs, colour).
        let corners = if mode == Mode::Triangles { raw.len() } else { raw.len().saturating_sub(2) * 3 };
        self.budget.charge(&format!("{} triangle corners", corners), corners as u64 * (4 + 60))?;
        let mut indices = Vec::with_capacity(raw.len());
        match mode {
            Mode::Triangles => indices.extend_from_slice(&raw[..raw.len() / 3 * 3]),
            Mode::TriangleStrip => {
                for i in 2..raw.len() {
                    let t =
                        if i % 2 == 0 { [raw[i - 2], raw[i - 1], raw[i]] } else { [raw[i - 1], raw[i - 2], raw[i]] };
                    indices.extend_from_slice(&t);
                }
            }
            _ => {
                for i in 2..raw.len() {
                    indices.extend_from_slice(&[raw[0], raw[i - 1], raw[i]]);
                }
            }
        }
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        let flip = Mat3::from_mat4(world).determinant() < 0.0;
        let mut mesh = Mesh {
            positions: positions.iter().map(|&p| world.transform_point3(p)).collect(),
            uvs,
            uvs1,
            indices,
            colors,
            ..Mesh::default()
        };
        if let Some(k) = mesh.positions.iter().position(|p| !p.is_finite()) {
            return Err(format!(
                "POSITION (accessors[{position_accessor}]) element {k} is not finite once placed by its node's transform"
            ));
        }
        for t in mesh.indices.chunks_exact_mut(3) {
            // A mirroring skin matrix reverses winding as a mirroring node does (most of a triangle's corners decide).
            let skin_flip = mirrored.as_ref().is_some_and(|m| t.iter().filter(|&&i| m[i as usize]).count() >= 2);
            if flip != skin_flip {
                t.swap(1, 2);
            }
        }
        let has_normals = normals.is_some();
        match normals {
            Some(ns) => mesh.normals = ns.iter().map(|&v| (normal_matrix * v).normalize_or(Vec3::Y)).collect(),
            None => flat_normals(&mut mesh),
        }
        // The spec ignores TANGENT where NORMAL is missing (flat normals instead).
        if let Some(ts) = tangents.filter(|_| has_normals) {
            mesh.tangents = ts.iter().map(|&t| file_tangent(Mat3::from_mat4(world), t)).collect();
        } else if let Some(normal_map) = prim.material().normal_texture()
            && mesh.has_uvs()
            && !self.bounds_only
        {
            // glTF asks for MikkTSpace where the file has no tangents. Generated
            // here from the v-flipped uvs (the map's green is "up" = +v), so
            // they land in the same convention as the file's own; on the uv set
            // the normal map reads.
            match chiaro::tangent::with_mikktspace_on(&mesh, material::normal_map_set(&normal_map)) {
                Ok(m) => mesh = m,
                Err(e) => self.warnings.push(format!("no MikkTSpace tangents ({e}); the derivative frame is used")),
            }
        }
        Ok(Some(mesh))
    }
}

/// What moves a primitive's vertices before they are placed: its node's
/// morph weights and, for a skinned node, its skin's joint matrices.
struct Deform<'a> {
    weights: &'a [f32],
    joints: Option<&'a [Mat4]>,
}

/// A file TANGENT to Chiaro's convention, baked into world space. glTF's
/// bitangent cross(N, T)·w is the normal map's +Y, "up" in the image, i.e.
/// towards decreasing glTF v; after the v flip at load that is increasing v,
/// which is what Chiaro's B = w·cross(N, T) means, so w keeps its sign there.
/// A mirroring world transform (negative determinant) does negate it, as it
/// reverses cross(N, T) relative to the mapped bitangent.
fn file_tangent(model: Mat3, t: Vec4) -> Vec4 {
    let xyz = (model * t.truncate()).normalize_or_zero();
    let w = if t.w < 0.0 { -1.0 } else { 1.0 };
    xyz.extend(if model.determinant() < 0.0 { -w } else { w })
}

/// Splits vertices per triangle and gives each the face normal (glTF: flat
/// normals when NORMAL is missing).
fn flat_normals(mesh: &mut Mesh) {
    let mut out = Mesh::default();
    let has_colors = !mesh.colors.is_empty();
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        let n =
            (mesh.positions[b] - mesh.positions[a]).cross(mesh.positions[c] - mesh.positions[a]).normalize_or(Vec3::Y);
        for i in [a, b, c] {
            out.indices.push(out.positions.len() as u32);
            out.positions.push(mesh.positions[i]);
            out.normals.push(n);
            out.uvs.push(mesh.uvs[i]);
            if let Some(&uv1) = mesh.uvs1.get(i) {
                out.uvs1.push(uv1);
            }
            if has_colors {
                out.colors.push(mesh.colors[i]);
            }
        }
    }
    *mesh = out;
}

/// A camera placed by its node; parameters that would render nothing (a
/// zero or straight-angle field of view, zero magnification, near >= far)
/// are refused, as scene files refuse them.
fn camera(cam: &gltf::Camera, world: Mat4) -> Result<Camera, String> {
    let position = world.transform_point3(Vec3::ZERO);
    let forward = world.transform_vector3(-Vec3::Z).normalize_or(-Vec3::Z);
    let up = world.transform_vector3(Vec3::Y).normalize_or(Vec3::Y);
    let camera = match cam.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let yfov = p.yfov();
            if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                return Err(format!("perspective.yfov is {yfov}; it must be in (0, pi) radians"));
            }
            if !(p.znear() > 0.0 && p.znear().is_finite()) {
                return Err(format!("perspective.znear is {}; it must be positive", p.znear()));
            }
            if let Some(far) = p.zfar().filter(|&f| !(f > p.znear() && f.is_finite())) {
                return Err(format!("perspective.zfar is {far}; it must be finite and beyond znear {}", p.znear()));
            }
            Camera {
                projection: Projection::Perspective { fov_y: yfov },
                near: p.znear(),
                far: p.zfar().unwrap_or(p.znear() * 1e5),
                position,
                look_at: position + forward,
                up,
            }
        }
        gltf::camera::Projection::Orthographic(o) => {
            for (name, v) in [("xmag", o.xmag()), ("ymag", o.ymag())] {
                if v == 0.0 || !v.is_finite() {
                    return Err(format!("orthographic.{name} is {v}; it must be finite and not zero"));
                }
            }
            if !(o.zfar() > o.znear() && o.znear() >= 0.0 && o.zfar().is_finite()) {
                return Err(format!(
                    "orthographic znear {} / zfar {}: need 0 <= znear < zfar, finite",
                    o.znear(),
                    o.zfar()
                ));
            }
            Camera {
                projection: Projection::Orthographic {
                    left: -o.xmag(),
                    right: o.xmag(),
                    top: o.ymag(),
                    bottom: -o.ymag(),
                },
                near: o.znear(),
                far: o.zfar(),
                position,
                look_at: position + forward,
                up,
            }
        }
    };
    match camera.validate() {
        Err(e) => Err(format!("placed by its node: {e}")),
        Ok(()) => Ok(camera),
    }
}

/// KHR_lights_punctual as three.js's GLTFLoader maps it (decay 2, distance = range).
fn punctual_light(light: &gltf::khr_lights_punctual::Light, world: Mat4) -> Light {
    use gltf::khr_lights_punctual::Kind;
    let position = world.transform_point3(Vec3::ZERO);
    let dir = world.transform_vector3(-Vec3::Z).normalize_or(-Vec3::Z);
    let range = light.range().unwrap_or(0.0);
    let kind = match light.kind() {
        Kind::Directional => LightKind::Directional { target: position + dir },
        Kind::Point => LightKind::Point { distance: range, decay: 2.0 },
        Kind::Spot { inner_cone_angle, outer_cone_angle } => LightKind::Spot {
            target: position + dir,
            angle: outer_cone_angle,
            penumbra: if outer_cone_angle > 0.0 {
                (1.0 - inner_cone_angle / outer_cone_angle).clamp(0.0, 1.0)
            } else {
                0.0
            },
            distance: range,
            decay: 2.0,
        },
    };
    Light::new(kind, Vec3::from_array(light.color()), light.intensity(), position)
}
