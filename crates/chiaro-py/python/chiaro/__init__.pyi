"""Type stubs for chiaro (the Rust extension chiaro._chiaro)."""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

StrPath = Union[str, PathLike[str]]
ArrayLike = npt.ArrayLike
# 0xRRGGBB or "#rrggbb" (sRGB, as three.js), or three linear floats.
ColorLike = Union[int, str, Sequence[float]]
Vec3Like = Union[Sequence[float], npt.NDArray[np.floating[Any]]]
Convention = Literal["opencv", "opengl"]
PassName = Literal[
    "color", "color_linear", "rgba", "depth", "range", "normal", "object_id", "uv", "albedo", "shadow", "light_depth"
]

class ChiaroError(Exception):
    """An error from Chiaro (loading, rendering), with its message (file, line, key where known)."""

class Texture:
    """An image for a material slot; colour slots read it as sRGB, data slots as linear."""

    wrap_s: Literal["repeat", "clamp", "mirror"]
    wrap_t: Literal["repeat", "clamp", "mirror"]
    repeat: Tuple[float, float]
    offset: Tuple[float, float]
    rotation: float
    center: Tuple[float, float]
    anisotropy: int
    @staticmethod
    def load(path: StrPath) -> Texture:
        """Reads a PNG or JPEG file."""
    @staticmethod
    def from_array(pixels: ArrayLike) -> Texture:
        """From uint8 (H, W, 3|4), row 0 at the top."""
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...

class BufferGeometry:
    """Triangle geometry; vertices (N, 3), faces (M, 3) counter-clockwise = front."""

    def __init__(
        self,
        vertices: ArrayLike,
        faces: ArrayLike,
        normals: Optional[ArrayLike] = None,
        uvs: Optional[ArrayLike] = None,
    ) -> None: ...
    @property
    def vertex_count(self) -> int: ...
    @property
    def triangle_count(self) -> int: ...

class BoxGeometry(BufferGeometry):
    def __init__(
        self,
        width: float = 1.0,
        height: float = 1.0,
        depth: float = 1.0,
        width_segments: int = 1,
        height_segments: int = 1,
        depth_segments: int = 1,
    ) -> None: ...

class SphereGeometry(BufferGeometry):
    def __init__(
        self,
        radius: float = 1.0,
        width_segments: int = 32,
        height_segments: int = 16,
        phi_start: float = 0.0,
        phi_length: float = ...,
        theta_start: float = 0.0,
        theta_length: float = ...,
    ) -> None: ...

class PlaneGeometry(BufferGeometry):
    def __init__(self, width: float = 1.0, height: float = 1.0, width_segments: int = 1, height_segments: int = 1) -> None: ...

class CylinderGeometry(BufferGeometry):
    def __init__(
        self,
        radius_top: float = 1.0,
        radius_bottom: float = 1.0,
        height: float = 1.0,
        radial_segments: int = 32,
        height_segments: int = 1,
        open_ended: bool = False,
    ) -> None: ...

class TorusGeometry(BufferGeometry):
    def __init__(self, radius: float = 1.0, tube: float = 0.4, radial_segments: int = 12, tubular_segments: int = 48) -> None: ...

class TorusKnotGeometry(BufferGeometry):
    def __init__(
        self, radius: float = 1.0, tube: float = 0.4, tubular_segments: int = 64, radial_segments: int = 8, p: int = 2, q: int = 3
    ) -> None: ...

class Material:
    @property
    def name(self) -> str: ...

class MeshBasicMaterial(Material):
    """Unlit. Keywords: name, color, map, emissive, emissive_map, opacity, transparent, alpha_test, side."""

    def __init__(self, **kwargs: Any) -> None: ...

class MeshLambertMaterial(Material):
    """Lambert diffuse. Keywords: those of MeshBasicMaterial and normal_map, normal_scale, bump_map, bump_scale."""

    def __init__(self, **kwargs: Any) -> None: ...

class MeshPhongMaterial(Material):
    """Blinn-Phong. Keywords: those of MeshLambertMaterial and specular, shininess."""

    def __init__(self, **kwargs: Any) -> None: ...

class MeshStandardMaterial(Material):
    """Metalness/roughness PBR. Keywords: those of MeshLambertMaterial and metalness, roughness,
    metalness_map, roughness_map, ao_map, ao_map_intensity, emissive_intensity, env_map_intensity."""

    def __init__(self, **kwargs: Any) -> None: ...

class Mesh:
    """A geometry with a material, placed in the world; rotation is Euler XYZ in radians."""

    geometry: BufferGeometry
    material: Material
    name: str
    position: Tuple[float, float, float]
    rotation: Tuple[float, float, float]
    scale: Tuple[float, float, float]
    cast_shadow: bool
    receive_shadow: bool
    visible: bool
    def __init__(
        self,
        geometry: BufferGeometry,
        material: Optional[Material] = None,
        name: str = "",
        position: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        rotation: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        scale: Tuple[float, float, float] = (1.0, 1.0, 1.0),
        cast_shadow: bool = False,
        receive_shadow: bool = False,
        visible: bool = True,
    ) -> None: ...

class Light:
    intensity: float
    position: Tuple[float, float, float]
    cast_shadow: bool
    shadow_map_size: int
    shadow_bias: float
    shadow_radius: float

class AmbientLight(Light):
    def __init__(self, color: Optional[ColorLike] = None, intensity: float = 1.0) -> None: ...

class HemisphereLight(Light):
    def __init__(
        self,
        sky_color: Optional[ColorLike] = None,
        ground_color: Optional[ColorLike] = None,
        intensity: float = 1.0,
        position: Optional[Vec3Like] = None,
    ) -> None: ...

class DirectionalLight(Light):
    def __init__(
        self,
        color: Optional[ColorLike] = None,
        intensity: float = 1.0,
        position: Optional[Vec3Like] = None,
        target: Optional[Vec3Like] = None,
        cast_shadow: bool = False,
    ) -> None: ...

class PointLight(Light):
    def __init__(
        self,
        color: Optional[ColorLike] = None,
        intensity: float = 1.0,
        distance: float = 0.0,
        decay: float = 2.0,
        position: Optional[Vec3Like] = None,
        cast_shadow: bool = False,
    ) -> None: ...

class SpotLight(Light):
    def __init__(
        self,
        color: Optional[ColorLike] = None,
        intensity: float = 1.0,
        distance: float = 0.0,
        angle: float = ...,
        penumbra: float = 0.0,
        decay: float = 2.0,
        position: Optional[Vec3Like] = None,
        target: Optional[Vec3Like] = None,
        cast_shadow: bool = False,
    ) -> None: ...

class Camera:
    """A camera. `convention` is the one its poses are given and returned in.

    OpenCV: x right, y down, z forward; pixel (0, 0) centred on u = v = 0 (as cv2.projectPoints).
    OpenGL / three.js: x right, y up, the camera looks down -z.
    """

    convention: Convention
    near: float
    far: float
    position: Tuple[float, float, float]
    up: Tuple[float, float, float]
    @staticmethod
    def from_intrinsics(
        k: ArrayLike,
        width: int,
        height: int,
        pose: Optional[ArrayLike] = None,
        convention: Convention = "opencv",
        near: float = 0.01,
        far: float = 1000.0,
    ) -> Camera:
        """A pinhole camera from K (3, 3) and a camera-to-world pose (4, 4) in `convention`."""
    def pose(self, convention: Optional[Convention] = None) -> npt.NDArray[np.float64]:
        """Camera-to-world (4, 4) in `convention` (default: the camera's)."""
    def set_pose(self, pose: ArrayLike, convention: Optional[Convention] = None) -> None: ...
    def intrinsics(self, width: Optional[int] = None, height: Optional[int] = None) -> Optional[npt.NDArray[np.float64]]:
        """K (3, 3) for an image of width x height; None for orthographic cameras."""
    def look_at(self, target: Vec3Like) -> None:
        """Turns the camera towards a world point (three.js lookAt)."""

class PerspectiveCamera(Camera):
    """three.js PerspectiveCamera: vertical fov in degrees; the image sets the aspect when rendering."""

    aspect: float
    def __init__(self, fov: float = 50.0, aspect: float = 1.0, near: float = 0.1, far: float = 2000.0) -> None: ...
    @property
    def fov(self) -> float: ...

class Scene:
    """Objects, materials, lights, a camera and image settings (960x540 by default)."""

    camera: Camera
    background: Tuple[float, float, float]
    width: int
    height: int
    def __init__(self) -> None: ...
    @staticmethod
    def load(
        path: StrPath,
        allow_outside_paths: bool = False,
        width: Optional[int] = None,
        height: Optional[int] = None,
        ground: bool = False,
    ) -> Scene:
        """Loads a scene file (.toml, .json), or a bare model (.gltf, .glb, .obj) staged as
        `chiaro render model.glb` stages it (framed for width x height, default 960x540;
        its lights or a default rig; ground=True adds a shadow catcher).
        Raises ChiaroError with file:line: message."""
    @staticmethod
    def from_trimesh(mesh_or_scene: Any, material: Optional[Material] = None) -> Scene:
        """A scene from a trimesh.Trimesh or trimesh.Scene (duck-typed)."""
    def add(self, obj: Union[Mesh, Light]) -> None: ...
    def add_mesh(
        self,
        vertices: ArrayLike,
        faces: ArrayLike,
        normals: Optional[ArrayLike] = None,
        uvs: Optional[ArrayLike] = None,
        material: Optional[Material] = None,
        name: Optional[str] = None,
    ) -> int:
        """Adds a mesh from arrays (validated); returns its object id."""
    @property
    def object_names(self) -> list[str]:
        """Names by object id (the values of the object_id pass)."""
    def __len__(self) -> int: ...

class ShadowMap:
    """renderer.shadow_map: None leaves the scene's setting."""

    enabled: Optional[bool]
    type: Optional[Literal["basic", "pcf", "pcf-soft", "vsm", "pcss"]]

class Renderer:
    """Renders scenes into numpy arrays; settings left None come from the scene."""

    width: Optional[int]
    height: Optional[int]
    samples: Optional[int]
    threads: int
    tone_mapping: Optional[Literal["none", "aces", "agx", "neutral", "reinhard"]]
    exposure: Optional[float]
    transmission_resolution_scale: Optional[float]
    @property
    def shadow_map(self) -> ShadowMap: ...
    def __init__(
        self, width: Optional[int] = None, height: Optional[int] = None, samples: Optional[int] = None, threads: int = 0
    ) -> None: ...
    def render(
        self,
        scene: Scene,
        camera: Optional[Camera] = None,
        poses: Optional[ArrayLike] = None,
        passes: Optional[Union[PassName, Sequence[PassName]]] = None,
    ) -> dict[str, Any]:
        """One array per pass (leading N axis with poses (N, 4, 4)) and "metadata".

        color uint8 (H, W, 3) sRGB; color_linear float32; rgba uint8 (alpha 0 where empty);
        depth float32 z-depth (inf where empty); range float32 distance to the camera centre;
        normal float32 world space (NaN where empty); object_id uint32 (0xFFFFFFFF where empty);
        uv float32 (H, W, 2); albedo float32; shadow float32 (H, W, lights), 1 lit;
        light_depth: a list per shadow-casting light of float32 maps (0..1), None where shadows are off.
        metadata: K, world_from_camera_opencv / _opengl, projection_matrix, near, far, width, height,
        samples, convention, object_names.
        """

class JobRunner:
    """Runs lines of a ``chiaro batch`` jobs file with the CLI's engine (same bytes),
    keeping the last loaded asset for the next job on it."""

    def __init__(self, threads: int = 0) -> None: ...
    def files(self, line: str, jobs_dir: str) -> List[str]:
        """The files job ``line`` writes, relative to the output folder."""
        ...
    def run(self, line: str, jobs_dir: str, out_dir: str) -> Dict[str, Any]:
        """Renders job ``line``; returns {"views", "files", "render_ms", "warnings"}."""
        ...
    @property
    def loads(self) -> int:
        """Scenes loaded so far."""
        ...
