"""The scene format's types: one dataclass per JSON object.

These dataclasses are the single source of truth for the format: the loader
(loader.py) validates JSON against them, the writer (writer.py) serialises
them, the JSON Schema (schema.py) and the reference page
(docs/scene-format.md) are generated from them.  Every field declares its
default, unit and constraint next to it.

Conventions: world units are metres; right-handed, Z up (as in Blender);
colours are linear RGB; angles in the format are degrees.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, is_dataclass
from typing import Any, Literal, Optional, Union

import numpy as np

FORMAT_NAME = "tracer-scene"
FORMAT_VERSION = 1

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]
Color = tuple[float, float, float]
Matrix4 = tuple[float, ...]  # 16 floats, row-major, object -> world

IDENTITY: Matrix4 = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def param(default: Any, doc: str, *, unit: str | None = None, ge: float | None = None,
          gt: float | None = None, le: float | None = None, lt: float | None = None,
          nonzero: bool = False, kind: str | None = None) -> Any:
    """A documented field: default, unit and bounds live beside the declaration."""
    meta = {"doc": doc, "unit": unit, "ge": ge, "gt": gt, "le": le, "lt": lt,
            "nonzero": nonzero, "kind": kind}
    if isinstance(default, (list, dict)) or is_dataclass(default):
        return field(default_factory=lambda d=default: copy.deepcopy(d), metadata=meta)
    return field(default=default, metadata=meta)


def required(doc: str, **kw: Any) -> Any:
    meta = {"doc": doc, "unit": kw.get("unit"), "ge": kw.get("ge"), "gt": kw.get("gt"),
            "le": kw.get("le"), "lt": kw.get("lt"), "nonzero": kw.get("nonzero", False),
            "kind": kw.get("kind"), "required": True}
    # default None keeps dataclass field order free; the loader and validate_scene insist
    return field(default=None, metadata=meta)


# --------------------------------------------------------------------------- cameras

@dataclass
class PerspectiveCamera:
    """Pinhole or thin-lens perspective camera (the lecture's eye ray).

    The eye ray through image point (x, y) in [-1, 1]^2 is
    r = normalize(x tan(fov_x/2) u + y tan(fov_y/2) v + w), with u right, v up and
    w = normalize(look_at - position).  `fov` spans the axis named by `fov_axis`;
    the other angle follows from the image's aspect ratio.  With aperture_radius > 0
    the camera is a thin lens focused on the plane at focus_distance along w.
    """
    type: Literal["perspective"] = param("perspective", "camera kind")
    position: Vec3 = param((0.0, -5.0, 1.0), "eye position e", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point the camera looks at", unit="m")
    up: Vec3 = param((0.0, 0.0, 1.0), "up hint; must not be parallel to the view direction")
    fov: float = param(40.0, "field of view along fov_axis", unit="deg", gt=0.0, lt=180.0)
    fov_axis: Literal["x", "y", "larger", "smaller"] = param(
        "x", "image axis that fov spans (larger/smaller: the longer/shorter side, as Blender's sensor fit)")
    aperture_radius: float = param(0.0, "lens radius (disk) or half side (square); 0 = pinhole", unit="m", ge=0.0)
    focus_distance: float = param(1.0, "distance of the plane of focus along the view direction", unit="m", gt=0.0)
    aperture_shape: Literal["disk", "square"] = param("disk", "shape of the aperture (the business card uses a square)")
    near_clip: float = param(0.0, "eye rays start at this distance along the view axis", unit="m", ge=0.0)
    shift: Vec2 = param((0.0, 0.0), "lens shift (off-axis view): the view moves right and up by these fractions "
                                     "of its full extent along fov_axis (Blender's shift_x, shift_y)")


@dataclass
class OrthographicCamera:
    """Orthographic camera (the lecture's o = e + x size u + y size v, P(t) = o + t w).

    `size` is the half extent of the view along fov_axis; the other half extent follows
    from the aspect ratio.
    """
    type: Literal["orthographic"] = param("orthographic", "camera kind")
    position: Vec3 = param((0.0, -5.0, 1.0), "centre of the view rectangle e", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point the camera looks at", unit="m")
    up: Vec3 = param((0.0, 0.0, 1.0), "up hint; must not be parallel to the view direction")
    size: float = param(1.0, "half extent of the view along fov_axis", unit="m", gt=0.0)
    fov_axis: Literal["x", "y", "larger", "smaller"] = param("x", "image axis that size spans")
    near_clip: float = param(0.0, "rays start this far along the view direction", unit="m", ge=0.0)
    shift: Vec2 = param((0.0, 0.0), "lens shift: the view moves right and up by these fractions of its full "
                                     "extent along fov_axis (Blender's shift_x, shift_y)")


Camera = Union[PerspectiveCamera, OrthographicCamera]


# --------------------------------------------------------------------------- textures

@dataclass
class CheckerTexture:
    """Two-colour checkerboard in texture space: color1 where floor(u') + floor(v') is odd.

    (u', v') = (u, v) * scale + offset.  Planes use their in-plane coordinates in metres
    as (u, v), spheres longitude/latitude in [0, 1], meshes their PLY texture coordinates.
    """
    type: Literal["checker"] = param("checker", "texture kind")
    color0: Color = param((0.8, 0.8, 0.8), "colour of the even squares", kind="color")
    color1: Color = param((0.2, 0.2, 0.2), "colour of the odd squares", kind="color")
    scale: Vec2 = param((1.0, 1.0), "texture-coordinate scale (squares per unit)")
    offset: Vec2 = param((0.0, 0.0), "texture-coordinate offset")


@dataclass
class ImageTexture:
    """An image file read through OpenImageIO.

    (u', v') = (u, v) * scale + offset; v' = 1 is the image's top row.  8-bit and
    sRGB-tagged files are decoded with the exact sRGB transfer function; float files
    (EXR, HDR) are taken as linear.  In the Python API `pixels` may hold an (H, W, 3) float
    array instead of a file.
    """
    type: Literal["image"] = param("image", "texture kind")
    file: str = param("", "image path, relative to the scene file")
    colorspace: Literal["auto", "srgb", "linear"] = param("auto", "how to decode the file's values")
    scale: Vec2 = param((1.0, 1.0), "texture-coordinate scale")
    offset: Vec2 = param((0.0, 0.0), "texture-coordinate offset")
    filter: Literal["bilinear", "nearest"] = param("bilinear", "bilinear between texel centres, or the nearest texel")
    wrap: Literal["repeat", "mirror", "clamp"] = param(
        "repeat", "outside [0, 1): repeat the image, mirror it about its edges, or clamp to the edge texels")
    pixels: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory linear RGB pixels", "api_only": True})


@dataclass
class AttributeTexture:
    """A mesh attribute as a colour (Mitsuba's `mesh_attribute`): `vertex_<name>` values
    interpolated over each triangle, or `face_<name>` constant per triangle; one channel is
    grey.  Black on shapes that are not meshes or meshes without the attribute."""
    type: Literal["attribute"] = param("attribute", "texture kind")
    name: str = param("vertex_color", "attribute name: vertex_... or face_... (PLY properties name_0, name_1, ...)")


Texture = Union[CheckerTexture, ImageTexture, AttributeTexture]


# --------------------------------------------------------------------------- materials

@dataclass
class PhongMaterial:
    """The classic material of Whitted ray tracing (ambient + diffuse + specular).

        ambient  = ka * color * La                      (La: the scene's `ambient`)
        diffuse  = kd * color * E * max(0, n.l)         (E: light intensity at the point)
        specular = ks * E * max(0, r.v)^shininess       (phong; r = reflect(-l, n))
                 = ks * E * max(0, n.h)^shininess       (blinn_phong; h = half vector)
        color   += kr * trace(reflected) + kt * trace(refracted)

    An empirical model (no 1/pi, not energy conserving).  With fresnel "schlick" or
    "exact", kt is split by the Fresnel reflectance F into kt F (added to reflection) and
    kt (1 - F); total internal reflection sends all of kt to the reflected ray.
    """
    type: Literal["phong", "blinn_phong"] = param("phong", "specular lobe: phong (r.v) or blinn_phong (n.h)")
    color: Union[Color, Texture] = param((0.8, 0.8, 0.8), "base colour (RGB or a texture)", kind="color")
    ambient: float = param(0.0, "ka, weight of the base colour under ambient light", ge=0.0)
    diffuse: float = param(1.0, "kd, weight of the base colour under direct light", ge=0.0)
    specular: Color = param((0.0, 0.0, 0.0), "ks, specular colour", kind="color")
    shininess: float = param(32.0, "specular exponent", ge=0.0)
    reflectivity: Color = param((0.0, 0.0, 0.0), "kr, weight of the mirror-reflected ray", kind="color")
    transmissivity: Color = param((0.0, 0.0, 0.0), "kt, weight of the refracted ray", kind="color")
    ior: float = param(1.5, "index of refraction inside the surface (outside is 1)", ge=1.0)
    fresnel: Literal["none", "schlick", "exact"] = param("none", "Fresnel weighting of kt")
    emission: Color = param((0.0, 0.0, 0.0), "self-emitted colour, added unshadowed", kind="color")


@dataclass
class DiffuseMaterial:
    """Physically based Lambertian reflector (Mitsuba's `diffuse`): f = reflectance / pi."""
    type: Literal["diffuse"] = param("diffuse", "material kind")
    reflectance: Union[Color, Texture] = param((0.5, 0.5, 0.5), "albedo rho (RGB or a texture)", kind="color")
    two_sided: bool = param(True, "reflect on both sides (Mitsuba's twosided); false: black from behind")


@dataclass
class ConductorMaterial:
    """Smooth conductor (Mitsuba's `conductor`): a perfect mirror weighted by the conductor
    Fresnel term of the complex index eta + i k; eta = 0, k = 1 is Mitsuba's "none", a 100 %
    mirror, then tinted by specular_reflectance."""
    type: Literal["conductor"] = param("conductor", "material kind")
    specular_reflectance: Color = param((1.0, 1.0, 1.0), "specular reflectance factor", kind="color")
    eta: Color = param((0.0, 0.0, 0.0), "real part of the complex index (per channel)", kind="color")
    k: Color = param((1.0, 1.0, 1.0), "imaginary part (absorption), per channel", kind="color")
    two_sided: bool = param(True, "reflect on both sides")


Distribution = Literal["ggx", "beckmann"]


@dataclass
class RoughConductorMaterial:
    """Rough conductor with microfacets and Smith shadowing (Mitsuba's `roughconductor`:
    GGX or Beckmann, alpha as Mitsuba defines it, its rational Smith G1 for Beckmann)."""
    type: Literal["roughconductor"] = param("roughconductor", "material kind")
    alpha: float = param(0.1, "roughness alpha (alpha_u, along the texture tangent dp/du, when alpha_v is set)",
                         gt=0.0, le=1.0)
    distribution: Distribution = param("ggx", "microfacet distribution")
    alpha_v: Optional[float] = param(None, "anisotropic: the roughness along n x dp/du (none: isotropic)",
                                     gt=0.0, le=1.0)
    alpha_texture: Optional[Texture] = param(None, "textured roughness: alpha (alpha_u) at a hit is this "
                                             "texture's luminance (clamped to [1e-4, 1])")
    alpha_v_texture: Optional[Texture] = param(None, "textured anisotropic roughness along n x dp/du")
    specular_reflectance: Color = param((1.0, 1.0, 1.0), "specular reflectance factor", kind="color")
    eta: Color = param((0.0, 0.0, 0.0), "real part of the complex index", kind="color")
    k: Color = param((1.0, 1.0, 1.0), "imaginary part (absorption)", kind="color")
    two_sided: bool = param(True, "reflect on both sides")


@dataclass
class DielectricMaterial:
    """Smooth dielectric (Mitsuba's `dielectric`): exact Fresnel, reflection chosen with
    probability F and refraction otherwise, transmitted radiance scaled by 1 / eta^2."""
    type: Literal["dielectric"] = param("dielectric", "material kind")
    int_ior: float = param(1.5, "index of refraction inside", gt=0.0, le=10.0)
    ext_ior: float = param(1.0, "index of refraction outside", gt=0.0, le=10.0)
    specular_reflectance: Color = param((1.0, 1.0, 1.0), "reflection factor", kind="color")
    specular_transmittance: Color = param((1.0, 1.0, 1.0), "transmission factor", kind="color")


@dataclass
class RoughDielectricMaterial:
    """Rough dielectric interface (Mitsuba's `roughdielectric`, Walter et al. 2007):
    microfacet reflection and refraction with the exact Fresnel term, transmitted radiance
    scaled by 1 / eta^2."""
    type: Literal["roughdielectric"] = param("roughdielectric", "material kind")
    alpha: float = param(0.1, "roughness alpha (alpha_u when alpha_v is set)", gt=0.0, le=1.0)
    distribution: Distribution = param("ggx", "microfacet distribution")
    alpha_v: Optional[float] = param(None, "anisotropic: the roughness along n x dp/du (none: isotropic)",
                                     gt=0.0, le=1.0)
    alpha_texture: Optional[Texture] = param(None, "textured roughness: alpha (alpha_u) at a hit is this "
                                             "texture's luminance (clamped to [1e-4, 1])")
    alpha_v_texture: Optional[Texture] = param(None, "textured anisotropic roughness along n x dp/du")
    int_ior: float = param(1.5, "index of refraction inside", gt=0.0, le=10.0)
    ext_ior: float = param(1.0, "index of refraction outside", gt=0.0, le=10.0)
    specular_reflectance: Color = param((1.0, 1.0, 1.0), "reflection factor", kind="color")
    specular_transmittance: Color = param((1.0, 1.0, 1.0), "transmission factor", kind="color")


@dataclass
class PlasticMaterial:
    """Smooth plastic (Mitsuba's `plastic`): a diffuse base under a smooth dielectric coat;
    specular reflection with the Fresnel term F, the base seen through (1 - F_i)(1 - F_o) / eta^2
    with internal scattering 1 / (1 - F_dr rho) (nonlinear) or 1 / (1 - F_dr) (linear)."""
    type: Literal["plastic"] = param("plastic", "material kind")
    diffuse_reflectance: Union[Color, Texture] = param((0.5, 0.5, 0.5), "base albedo (RGB or a texture)",
                                                       kind="color")
    specular_reflectance: Color = param((1.0, 1.0, 1.0), "coat reflection factor", kind="color")
    int_ior: float = param(1.49, "index of refraction of the coat", gt=0.0, le=10.0)
    ext_ior: float = param(1.000277, "index of refraction outside", gt=0.0, le=10.0)
    nonlinear: bool = param(False, "account for colour shifts of internal scattering (Mitsuba's nonlinear)")
    two_sided: bool = param(False, "reflect on both sides")


@dataclass
class RoughPlasticMaterial:
    """Rough plastic (Mitsuba's `roughplastic`): a microfacet coat over a diffuse base; the
    base is seen through the coat's directional transmittance and internal reflectance,
    integrated numerically from the microfacet model when the scene is built."""
    type: Literal["roughplastic"] = param("roughplastic", "material kind")
    alpha: float = param(0.1, "roughness alpha", gt=0.0, le=1.0)
    distribution: Distribution = param("ggx", "microfacet distribution")
    diffuse_reflectance: Union[Color, Texture] = param((0.5, 0.5, 0.5), "base albedo (RGB or a texture)",
                                                       kind="color")
    specular_reflectance: Color = param((1.0, 1.0, 1.0), "coat reflection factor", kind="color")
    int_ior: float = param(1.49, "index of refraction of the coat", gt=0.0, le=10.0)
    ext_ior: float = param(1.000277, "index of refraction outside", gt=0.0, le=10.0)
    nonlinear: bool = param(False, "account for colour shifts of internal scattering (Mitsuba's nonlinear)")
    two_sided: bool = param(False, "reflect on both sides")


Scalar = Union[float, Texture]


@dataclass
class PrincipledMaterial:
    """Mitsuba's `principled` BSDF (Burley's Disney BRDF extended to a BSDF, 2012 and 2015),
    with Mitsuba 3's exact lobes: a diffuse lobe with retro-reflection (and Hanrahan-Krueger
    flattening), sheen, an anisotropic GGX specular lobe whose Fresnel blends the exact
    dielectric term with Schlick's for the metallic and tinted parts, GGX transmission
    weighted by spec_trans (radiance scaled by 1 / eta^2), and a GTR1 clearcoat.  One
    interface: the side the viewer is on decides (no two-sided flag); from inside only the
    dielectric reflection and the transmission remain.  Every weight is a value or a
    texture's luminance; anisotropy follows the texture tangent dp/du.  The sampling is ours
    (GGX's visible normals as Mitsuba draws them; lobes chosen by their estimated albedo, not
    Mitsuba's odds), the expected image Mitsuba's.  materials/principled.c has the formulas."""
    type: Literal["principled"] = param("principled", "material kind")
    base_color: Union[Color, Texture] = param((0.5, 0.5, 0.5), "base colour (RGB or a texture)", kind="color")
    roughness: Scalar = param(0.5, "roughness r of the specular lobes (alpha = r^2)", ge=0.0, le=1.0)
    anisotropic: Scalar = param(0.0, "anisotropy: alpha_u = r^2 / a, alpha_v = r^2 a, a = sqrt(1 - 0.9 anisotropic)",
                                ge=0.0, le=1.0)
    metallic: Scalar = param(0.0, "metallic weight", ge=0.0, le=1.0)
    spec_trans: Scalar = param(0.0, "share of the dielectric part that transmits", ge=0.0, le=1.0)
    eta: Optional[float] = param(None, "interior / exterior index of refraction (none: from specular)", gt=0.0,
                                 le=10.0)
    specular: float = param(0.5, "Fresnel reflectance at normal incidence x 12.5 (sets eta = 2 / (1 - "
                                 "sqrt(0.08 specular)) - 1 when eta is none)", ge=0.0, le=1.0)
    spec_tint: Scalar = param(0.0, "share of the dielectric reflection tinted towards the base colour", ge=0.0, le=1.0)
    sheen: Scalar = param(0.0, "sheen weight", ge=0.0, le=1.0)
    sheen_tint: Scalar = param(0.0, "share of the sheen tinted towards the base colour", ge=0.0, le=1.0)
    flatness: Scalar = param(0.0, "blend of the diffuse lobe towards the Hanrahan-Krueger flat look", ge=0.0, le=1.0)
    clearcoat: Scalar = param(0.0, "clearcoat weight", ge=0.0, le=1.0)
    clearcoat_gloss: Scalar = param(0.0, "clearcoat glossiness (GTR1 alpha from 0.1 to 0.001)", ge=0.0, le=1.0)


@dataclass
class PrincipledThinMaterial:
    """Mitsuba's `principledthin` BSDF: the principled model for a thin sheet (leaves, paper,
    cloth), the same on both sides and without refraction: Mitsuba 3's diffuse, retro,
    flattening and sheen lobes weighted by (1 - spec_trans)(1 - diff_trans / 2), Lambertian
    transmission (1 - spec_trans) diff_trans / 2, and, weighted by spec_trans, a GGX
    reflection (Fresnel blended towards a tinted Schlick term) and a straight-through GGX
    transmission of roughness (0.65 eta - 0.35) r (Burley 2015) tinted by the base colour.
    materials/principled.c has the formulas."""
    type: Literal["principledthin"] = param("principledthin", "material kind")
    base_color: Union[Color, Texture] = param((0.5, 0.5, 0.5), "base colour (RGB or a texture)", kind="color")
    roughness: Scalar = param(0.5, "roughness r (alpha = r^2)", ge=0.0, le=1.0)
    anisotropic: Scalar = param(0.0, "anisotropy (as principled)", ge=0.0, le=1.0)
    spec_trans: Scalar = param(0.0, "weight of the specular lobes against the diffuse ones", ge=0.0, le=1.0)
    diff_trans: Scalar = param(0.0, "diffuse transmission, 0 to 2 (1: as much transmitted as reflected)",
                               ge=0.0, le=2.0)
    eta: Scalar = param(1.5, "index of refraction of the sheet", gt=0.0, le=10.0)
    spec_tint: Scalar = param(0.0, "share of the specular reflection tinted towards the base colour", ge=0.0, le=1.0)
    sheen: Scalar = param(0.0, "sheen weight", ge=0.0, le=1.0)
    sheen_tint: Scalar = param(0.0, "share of the sheen tinted towards the base colour", ge=0.0, le=1.0)
    flatness: Scalar = param(0.0, "blend of the diffuse lobe towards the Hanrahan-Krueger flat look", ge=0.0, le=1.0)


@dataclass
class BlenderPrincipledMaterial:
    """Blender's Principled BSDF as Cycles renders it (Principled v2, Blender 4 and 5), what the
    Blender exporter writes for a Principled BSDF node: from the top, a GGX coat (coat, its
    roughness, IOR and tint), a metallic layer (GGX with the F82-tint Fresnel of the base colour
    and specular tint), GGX glass (transmission; refraction tinted sqrt(base colour)), a
    dielectric GGX specular layer (ior, specular IOR level, specular tint) and a Lambertian base,
    each layer scaling the ones below by what it reflects, every GGX lobe but the coat with Cycles'
    multiple-scattering energy compensation.  Seen from behind, the glass sees 1 / ior (a closed
    glass object) and the rest is two-sided, as in Cycles.  Sheen, subsurface and thin film are not
    modelled.  materials/blender_principled.c has the formulas."""
    type: Literal["blender_principled"] = param("blender_principled", "material kind")
    base_color: Union[Color, Texture] = param((0.8, 0.8, 0.8), "Base Color (RGB or a texture)", kind="color")
    metallic: Scalar = param(0.0, "Metallic", ge=0.0, le=1.0)
    roughness: Scalar = param(0.5, "Roughness r (GGX alpha = r^2)", ge=0.0, le=1.0)
    ior: float = param(1.5, "IOR", gt=0.0, le=10.0)
    specular_ior_level: Scalar = param(0.5, "Specular IOR Level (0.5: the IOR's own reflectance)", ge=0.0, le=10.0)
    specular_tint: Union[Color, Texture] = param((1.0, 1.0, 1.0), "Specular Tint", kind="color")
    transmission: Scalar = param(0.0, "Transmission Weight", ge=0.0, le=1.0)
    coat: Scalar = param(0.0, "Coat Weight", ge=0.0, le=10.0)
    coat_roughness: Scalar = param(0.03, "Coat Roughness", ge=0.0, le=1.0)
    coat_ior: Scalar = param(1.5, "Coat IOR", ge=1.0, le=10.0)
    coat_tint: Union[Color, Texture] = param((1.0, 1.0, 1.0), "Coat Tint", kind="color")
    anisotropic: Scalar = param(0.0, "Anisotropic: the specular and metallic lobes stretched along the texture "
                                "tangent dp/du (alpha / a along it, alpha a across, a = sqrt(1 - 0.9 anisotropic))",
                                ge=0.0, le=1.0)
    anisotropic_rotation: Scalar = param(0.0, "Anisotropic Rotation: the tangent's turn about the normal, in turns",
                                         ge=-1e6, le=1e6)
    multiscatter: bool = param(True, "Distribution Multiscatter GGX (Cycles' energy compensation); false: GGX")
    metal_fresnel: Literal["f82", "constant"] = param(
        "f82", "the metallic lobe's Fresnel: the Principled's F82 tint, or the base colour at every angle (the "
        "Glossy BSDF node's, exported as metallic 1)")
    glass_tint: Literal["principled", "color"] = param(
        "principled", "the glass lobe's tints: the Principled's (reflection untinted, transmission sqrt(base "
        "colour)), or the base colour on both (the Glass BSDF node's, exported as transmission 1)")


SurfaceMaterial = Union[DiffuseMaterial, ConductorMaterial, RoughConductorMaterial, DielectricMaterial,
                        RoughDielectricMaterial, PlasticMaterial, RoughPlasticMaterial, PrincipledMaterial,
                        PrincipledThinMaterial, BlenderPrincipledMaterial]


@dataclass
class BlendMaterial:
    """A linear blend of two physically based materials (Mitsuba's `blendbsdf`, like a Mix
    Shader): f = (1 - weight) f_a + weight f_b, the weight a value or a texture's luminance."""
    type: Literal["blend"] = param("blend", "material kind")
    weight: Union[float, Texture] = param(0.5, "the second material's share (or a texture)", ge=0.0, le=1.0)
    a: SurfaceMaterial = required("the first material")
    b: SurfaceMaterial = required("the second material")


@dataclass
class NormalMapMaterial:
    """A tangent-space normal map over a physically based material (Mitsuba's `normalmap`):
    the map's RGB c gives the shading normal normalize(s x + t y + n z), (x, y, z) = 2 c - 1,
    in the frame of the surface normal n and its texture tangent s (dp/du made orthogonal to
    n, t = n x s; a mesh with a vertex_tangent attribute gives s, and t = sign n x s, as
    Blender's MikkTSpace tangents are used by Cycles); light must lie on the same side of the true and the mapped normal and is
    attenuated by Estevez et al.'s bump-terminator shadowing; a mapped normal facing away from
    the viewer is mirrored about n.  All as Mitsuba 3.9's normalmap (measured against its
    evaluation).  Read the map as raw (linear) data."""
    type: Literal["normalmap"] = param("normalmap", "material kind")
    normal_map: Texture = required("the tangent-space normal map (an image texture, colorspace linear)")
    material: SurfaceMaterial = required("the material shaded with the mapped normal")


@dataclass
class BumpMapMaterial:
    """A bump map over a physically based material (Mitsuba's `bumpmap`): the shading normal
    of the surface displaced by scale h(u, v) along its normal, h a texture's luminance (its
    exact bilinear derivative), with the normal map's light tests and shadowing."""
    type: Literal["bumpmap"] = param("bumpmap", "material kind")
    height: Texture = required("the height texture (an image texture, colorspace linear)")
    scale: float = param(1.0, "height scale", unit="m")
    material: SurfaceMaterial = required("the material shaded with the bumped normal")


@dataclass
class MaskMaterial:
    """Cut-out opacity over a physically based material (Mitsuba's `mask`): the surface is
    there with probability opacity (a value or a texture's luminance) and otherwise the path
    passes straight through, as a delta vertex of its own (Mitsuba 3 counts it against
    max_depth); shadow rays are blocked by the surface whatever its opacity, as in Mitsuba's
    path integrator (both checked against Mitsuba 3.9 renders)."""
    type: Literal["mask"] = param("mask", "material kind")
    opacity: Union[float, Texture] = param(0.5, "probability that the surface is there (or a texture)",
                                           ge=0.0, le=1.0)
    material: Union[SurfaceMaterial, NormalMapMaterial, BumpMapMaterial] = required(
        "the material where the surface is there (a normal- or bump-mapped one too)")


PBR_MATERIALS = (DiffuseMaterial, ConductorMaterial, RoughConductorMaterial, DielectricMaterial,
                 RoughDielectricMaterial, PlasticMaterial, RoughPlasticMaterial, PrincipledMaterial,
                 PrincipledThinMaterial, BlenderPrincipledMaterial, BlendMaterial, NormalMapMaterial,
                 BumpMapMaterial, MaskMaterial)
Material = Union[PhongMaterial, DiffuseMaterial, ConductorMaterial, RoughConductorMaterial, DielectricMaterial,
                 RoughDielectricMaterial, PlasticMaterial, RoughPlasticMaterial, PrincipledMaterial,
                 PrincipledThinMaterial, BlenderPrincipledMaterial, BlendMaterial, NormalMapMaterial,
                 BumpMapMaterial, MaskMaterial]


# --------------------------------------------------------------------------- shapes

@dataclass
class Sphere:
    """Sphere |P - center| = radius (the lecture's ray-sphere intersection)."""
    type: Literal["sphere"] = param("sphere", "shape kind")
    center: Vec3 = param((0.0, 0.0, 0.0), "centre", unit="m")
    radius: float = param(1.0, "radius", unit="m", gt=0.0)


@dataclass
class Plane:
    """Infinite plane n.P + D = 0 through `point` (the lecture's ray-plane intersection).

    Texture coordinates are in-plane distances in metres from `point` along two fixed
    axes (for normal +Z: u = x, v = y).
    """
    type: Literal["plane"] = param("plane", "shape kind")
    point: Vec3 = param((0.0, 0.0, 0.0), "a point of the plane", unit="m")
    normal: Vec3 = param((0.0, 0.0, 1.0), "plane normal n (normalised on load)", nonzero=True)


@dataclass
class TriangleMesh:
    """In-memory triangle mesh (Python API): what a PLY file holds."""
    positions: np.ndarray  # (N, 3) float32
    faces: np.ndarray      # (M, 3) uint32
    normals: Optional[np.ndarray] = None  # (N, 3) float32
    uvs: Optional[np.ndarray] = None      # (N, 2) float32
    source: str = ""                      # the PLY file it came from, if any
    # extra per-vertex ("vertex_<name>", (N, k)) and per-triangle ("face_<name>", (M, k))
    # values, such as PLY colour properties (Mitsuba's names: vertex_color, face_weight, ...).
    # "vertex_tangent" (N, 4), PLY properties tangent_0..3: a tangent (xyz, object space) and
    # the bitangent sign, as Blender's MikkTSpace gives them; tangent-space normal maps then use
    # the frame (T, sign N x T, N), as Cycles does, instead of the triangle's dp/du (Mitsuba's).
    attributes: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float32).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=np.uint32).reshape(-1, 3)
        if self.normals is not None:
            self.normals = np.ascontiguousarray(self.normals, dtype=np.float32).reshape(-1, 3)
        if self.uvs is not None:
            self.uvs = np.ascontiguousarray(self.uvs, dtype=np.float32).reshape(-1, 2)
        for k, a in list(self.attributes.items()):
            a = np.asarray(a, dtype=np.float32)
            self.attributes[k] = np.ascontiguousarray(a.reshape(len(a), -1))


@dataclass
class Mesh:
    """A triangle mesh from a binary or ASCII PLY file, behind a BVH.

    Objects that name the same file share one loaded mesh (instancing).  Polygons are
    fan-triangulated.  smooth: interpolate the file's vertex normals (flat when absent).
    """
    type: Literal["mesh"] = param("mesh", "shape kind")
    file: str = param("", "PLY path, relative to the scene file")
    smooth: bool = param(True, "interpolate vertex normals (when the file has them)")
    intersection: Literal["watertight", "moller_trumbore"] = param(
        "watertight", "ray-triangle test: watertight (Woop et al. 2013, no leaks through shared edges "
        "and vertices) or the lecture's Möller–Trumbore (for comparison)")
    data: Optional[TriangleMesh] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory mesh", "api_only": True})


# --------------------------------------------------------------------------- implicit surfaces

@dataclass
class SdSphere:
    """SDF primitive: sphere at the origin (exact): length(p) - radius."""
    type: Literal["sphere"] = param("sphere", "node kind")
    radius: float = param(0.5, "radius", unit="m", gt=0.0)


@dataclass
class SdBox:
    """SDF primitive: axis-aligned box centred at the origin (exact)."""
    type: Literal["box"] = param("box", "node kind")
    half_size: Vec3 = param((0.5, 0.5, 0.5), "half extents", unit="m")


@dataclass
class SdRoundBox:
    """SDF primitive: box with rounded edges, the box's distance minus `radius` (exact;
    signed, it equals the lecture's unsigned udRoundBox outside)."""
    type: Literal["round_box"] = param("round_box", "node kind")
    half_size: Vec3 = param((0.4, 0.4, 0.4), "half extents before rounding", unit="m")
    radius: float = param(0.1, "rounding radius", unit="m", ge=0.0)


@dataclass
class SdTorus:
    """SDF primitive: torus around the z axis (exact)."""
    type: Literal["torus"] = param("torus", "node kind")
    major_radius: float = param(0.5, "radius of the ring", unit="m", gt=0.0)
    minor_radius: float = param(0.15, "radius of the tube", unit="m", gt=0.0)


@dataclass
class SdCone:
    """SDF primitive: the lecture's infinite cone, apex at the origin, opening along +z,
    dot(c, (|p.xy|, p.z)) with c = (cos angle, -sin angle) (a bound; unbounded)."""
    type: Literal["cone"] = param("cone", "node kind")
    angle: float = param(30.0, "half angle of the opening", unit="deg", gt=0.0, lt=90.0)


@dataclass
class SdPlane:
    """SDF primitive: the lecture's plane dot(p, n) + offset (exact; unbounded)."""
    type: Literal["plane"] = param("plane", "node kind")
    normal: Vec3 = param((0.0, 0.0, 1.0), "normal (normalised on load)", nonzero=True)
    offset: float = param(0.0, "signed offset h of dot(p, n) + h", unit="m")


@dataclass
class SdCapsule:
    """SDF primitive: segment a-b swept by a sphere (exact)."""
    type: Literal["capsule"] = param("capsule", "node kind")
    a: Vec3 = param((0.0, 0.0, -0.4), "first end", unit="m")
    b: Vec3 = param((0.0, 0.0, 0.4), "second end", unit="m")
    radius: float = param(0.2, "radius", unit="m", gt=0.0)


@dataclass
class SdCylinder:
    """SDF primitive: capped cylinder around the z axis (exact)."""
    type: Literal["cylinder"] = param("cylinder", "node kind")
    radius: float = param(0.4, "radius", unit="m", gt=0.0)
    half_height: float = param(0.5, "half height", unit="m", gt=0.0)


@dataclass
class SdCappedCone:
    """SDF primitive: cone frustum around the z axis (exact)."""
    type: Literal["capped_cone"] = param("capped_cone", "node kind")
    half_height: float = param(0.5, "half height", unit="m", gt=0.0)
    radius_bottom: float = param(0.5, "radius at z = -half_height", unit="m", ge=0.0)
    radius_top: float = param(0.1, "radius at z = +half_height", unit="m", ge=0.0)


@dataclass
class SdEllipsoid:
    """SDF primitive: ellipsoid, (|p / radii| - 1) min(radii) (a bound, exact for a sphere)."""
    type: Literal["ellipsoid"] = param("ellipsoid", "node kind")
    radii: Vec3 = param((0.6, 0.4, 0.3), "semi-axes", unit="m")


@dataclass
class SdOctahedron:
    """SDF primitive: regular octahedron, (|x| + |y| + |z| - size) / sqrt(3) (a bound)."""
    type: Literal["octahedron"] = param("octahedron", "node kind")
    size: float = param(0.5, "distance from the centre to a vertex", unit="m", gt=0.0)


@dataclass
class SdHexPrism:
    """SDF primitive: hexagonal prism along the z axis (exact)."""
    type: Literal["hex_prism"] = param("hex_prism", "node kind")
    radius: float = param(0.4, "distance from the axis to a side (apothem)", unit="m", gt=0.0)
    half_length: float = param(0.5, "half length along z", unit="m", gt=0.0)


@dataclass
class SdUnion:
    """Distance operation: union, min over the children (the lecture's opU)."""
    type: Literal["union"] = param("union", "node kind")
    children: list[SdfNode] = param([], "at least one node")


@dataclass
class SdIntersection:
    """Distance operation: intersection, max over the children (the lecture's opI; a bound)."""
    type: Literal["intersection"] = param("intersection", "node kind")
    children: list[SdfNode] = param([], "at least one node")


@dataclass
class SdSubtraction:
    """Distance operation: the first child minus the others, max(d0, -d1, ...) (the
    lecture's opS; a bound)."""
    type: Literal["subtraction"] = param("subtraction", "node kind")
    children: list[SdfNode] = param([], "the base, then what is cut away")


@dataclass
class SdSmoothUnion:
    """Distance operation: the lecture's blend, union with the polynomial smooth min
    smin(a, b, k) = mix(b, a, h) - k h (1 - h), h = clamp(0.5 + 0.5 (b - a) / k, 0, 1)."""
    type: Literal["smooth_union"] = param("smooth_union", "node kind")
    children: list[SdfNode] = param([], "at least one node")
    k: float = param(0.1, "blend radius", unit="m", ge=0.0)


@dataclass
class SdSmoothIntersection:
    """Distance operation: intersection with the smooth max -smin(-a, -b, k)."""
    type: Literal["smooth_intersection"] = param("smooth_intersection", "node kind")
    children: list[SdfNode] = param([], "at least one node")
    k: float = param(0.1, "blend radius", unit="m", ge=0.0)


@dataclass
class SdSmoothSubtraction:
    """Distance operation: smooth subtraction, smax(d0, -d1, k)."""
    type: Literal["smooth_subtraction"] = param("smooth_subtraction", "node kind")
    children: list[SdfNode] = param([], "the base, then what is cut away")
    k: float = param(0.1, "blend radius", unit="m", ge=0.0)


@dataclass
class SdTransform:
    """Domain operation: place the child by a 4x4 matrix (the lecture's opTx:
    primitive(invert(m) p)); distances are scaled by the matrix's smallest singular
    value, exact for rotations, translations and uniform scales."""
    type: Literal["transform"] = param("transform", "node kind")
    matrix: Matrix4 = param(IDENTITY, "child -> parent, 16 numbers row-major", kind="matrix")
    child: Optional[SdfNode] = required("the node placed")


@dataclass
class SdScale:
    """Domain operation: the lecture's opScale, primitive(p / s) * s (exact)."""
    type: Literal["scale"] = param("scale", "node kind")
    factor: float = param(1.0, "uniform scale", gt=0.0)
    child: Optional[SdfNode] = required("the node scaled")


@dataclass
class SdRepeat:
    """Domain operation: repetition with period c, p - c round(p / c) per axis (the
    lecture's opRep up to a shift of c/2, so the child stays at the origin).  With
    `count`, only copies -n..n exist along each axis (finite repetition).  Exact only when
    the child fits inside one cell."""
    type: Literal["repeat"] = param("repeat", "node kind")
    period: Vec3 = param((1.0, 1.0, 0.0), "period per axis (0: no repetition on that axis)", unit="m")
    count: Optional[Vec3] = param(None, "copies on each side per axis (null: infinite)")
    child: Optional[SdfNode] = required("the node repeated")


@dataclass
class SdTwist:
    """Domain deformation: the lecture's opTwist about our up axis z, rotating (x, y) by
    rate * z.  Divided by the local Lipschitz bound (a + sqrt(a^2 + 4)) / 2, a = rate rho."""
    type: Literal["twist"] = param("twist", "node kind")
    rate: float = param(2.0, "twist rate", unit="rad/m")
    child: Optional[SdfNode] = required("the node twisted")


@dataclass
class SdBend:
    """Domain deformation: cheap bend, rotating (x, z) by rate * x.  Divided by the local
    Lipschitz bound 1 + rate rho."""
    type: Literal["bend"] = param("bend", "node kind")
    rate: float = param(0.5, "bend rate (curvature)", unit="rad/m")
    child: Optional[SdfNode] = required("the node bent")


@dataclass
class SdDisplace:
    """Distance deformation: the lecture's opDisplace, d + amplitude f(p) with f the
    product of sines sin(wx) sin(wy) sin(wz) or fBm value noise; divided by the Lipschitz
    bound 1 + amplitude |grad f|max."""
    type: Literal["displace"] = param("displace", "node kind")
    function: Literal["sines", "noise"] = param("sines", "displacement function")
    amplitude: float = param(0.05, "amplitude", unit="m")
    frequency: float = param(10.0, "frequency w", unit="rad/m", gt=0.0)
    octaves: int = param(4, "noise: octaves", ge=1, le=16)
    gain: float = param(0.5, "noise: amplitude ratio between octaves", gt=0.0, le=1.0)
    lacunarity: float = param(2.0, "noise: frequency ratio between octaves", ge=1.0)
    seed: int = param(0, "noise: seed", ge=0, le=2**31 - 1)
    child: Optional[SdfNode] = required("the node displaced")


SdfNode = Union[SdSphere, SdBox, SdRoundBox, SdTorus, SdCone, SdPlane, SdCapsule, SdCylinder, SdCappedCone,
                SdEllipsoid, SdOctahedron, SdHexPrism, SdUnion, SdIntersection, SdSubtraction, SdSmoothUnion,
                SdSmoothIntersection, SdSmoothSubtraction, SdTransform, SdScale, SdRepeat, SdTwist, SdBend,
                SdDisplace]


@dataclass
class Sdf:
    """An implicit surface: a signed distance function tree, compiled once to a flat
    program the C core runs, intersected by sphere tracing (t += f until f < eps, the
    lecture's second algorithm) or the lecture's fixed-step ray marching."""
    type: Literal["sdf"] = param("sdf", "shape kind")
    root: Optional[SdfNode] = required("the distance function")
    method: Literal["sphere_tracing", "fixed_step"] = param("sphere_tracing", "marching algorithm")
    epsilon: float = param(1e-4, "hit when |f| < epsilon_abs + epsilon * t (relative: grows with t)", ge=0.0)
    epsilon_abs: float = param(1e-6, "absolute part of the hit threshold", unit="m", ge=0.0)
    step: float = param(0.01, "fixed_step: the step delta t", unit="m", gt=0.0)
    interpolate: bool = param(True, "fixed_step: interpolate the crossing linearly")
    max_steps: int = param(1024, "step cap per ray", ge=1, le=10_000_000)
    max_distance: float = param(100.0, "distance cap along a ray", unit="m", gt=0.0)
    over_relaxation: float = param(1.0, "sphere tracing step factor omega in [1, 2) (Keinert et al. "
                                   "2014, with their fallback); 1 = plain", ge=1.0, lt=2.0)
    normal: Literal["central", "tetrahedral"] = param("central", "normal by the lecture's 6-tap central "
                                                      "differences or the 4-tap tetrahedral form")
    normal_epsilon: float = param(1e-4, "normal difference step relative to the hit distance", ge=0.0)
    normal_epsilon_abs: float = param(1e-5, "absolute part of the normal difference step", unit="m", gt=0.0)
    lipschitz_correction: bool = param(True, "divide deformations by their Lipschitz bounds (off only to "
                                       "show the holes it prevents)")


@dataclass
class Heightfield:
    """A height field z = h(x, y) over [-size/2, size/2]^2 in the object's frame (the
    lecture's y = f(x, z), Z up), from a grayscale image (`file`), a numpy array (API:
    `data`), or a procedural function, intersected by the lecture's ray marching."""
    type: Literal["heightfield"] = param("heightfield", "shape kind")
    size: Vec2 = param((10.0, 10.0), "extent in x and y", unit="m")
    file: str = param("", "grayscale image of heights in [0, 1] (row 0 = +y); empty: procedural")
    function: Literal["fbm", "sines", "flat"] = param("fbm", "procedural height when there is no file "
                                                      "or data")
    height: float = param(1.0, "image: metres per unit value; procedural: amplitude", unit="m")
    offset: float = param(0.0, "added to every height", unit="m")
    frequency: float = param(0.5, "procedural: base frequency", unit="1/m", gt=0.0)
    octaves: int = param(5, "fbm: octaves", ge=1, le=16)
    gain: float = param(0.5, "fbm: amplitude ratio between octaves", gt=0.0, le=1.0)
    lacunarity: float = param(2.0, "fbm: frequency ratio between octaves", ge=1.0)
    seed: int = param(0, "fbm: seed", ge=0, le=2**31 - 1)
    method: Literal["fixed", "adaptive", "safe"] = param(
        "adaptive", "fixed: the lecture's constant delt; adaptive: delt grows with t; "
        "safe: Lipschitz-bounded steps that cannot miss features")
    delt: float = param(0.01, "step (fixed), minimum step (adaptive)", unit="m", gt=0.0)
    mint: float = param(0.001, "first distance marched", unit="m", ge=0.0)
    maxt: Optional[float] = param(None, "last distance marched (null: the bounding box decides)", unit="m", gt=0.0)
    adaptive: float = param(0.01, "adaptive: step = max(delt, adaptive * t)", ge=0.0)
    interpolate: bool = param(True, "interpolate between the last two positions")
    epsilon: float = param(1e-4, "safe: stop when the gap < epsilon_abs + epsilon * t", ge=0.0)
    epsilon_abs: float = param(1e-6, "safe: absolute part of the threshold", unit="m", ge=0.0)
    max_steps: int = param(100_000, "step cap per ray", ge=1, le=10_000_000)
    normal_epsilon: float = param(0.005, "central-difference step for normals", unit="m", gt=0.0)
    normal_epsilon_rel: float = param(1e-4, "added to normal_epsilon per metre of hit distance", ge=0.0)
    skip_empty: bool = param(True, "skip the stretches of a ray that pass above or below every height near "
                             "them (a min-max pyramid of the field, built once): fixed and adaptive hits are "
                             "unchanged bit for bit, safe hits stop within epsilon as before; off only to "
                             "measure it")
    over_relaxation: float = param(4.0, "safe: the most a step may be stretched beyond the Lipschitz-safe "
                                   "one while the gap grows (a ray leaving the surface), aimed by the gap's "
                                   "slope over the last step; every stretched step is checked (Keinert et al. "
                                   "2014) and taken plainly when it may have passed the surface; 1: plain "
                                   "steps", ge=1.0, le=16.0)
    data: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                       metadata={"doc": "API only: (ny, nx) heights in [0, 1]", "api_only": True})


@dataclass
class Disk:
    """A flat disk (Mitsuba's `disk`): radius r about the origin of the object's frame, in its
    z = 0 plane, normal +z; uv = (distance from the centre / r, angle / 2 pi) as Mitsuba's
    (our v is 1 - that).  Placed by the object's transform (an ellipse under a non-uniform
    scale).  Can be an area emitter."""
    type: Literal["disk"] = param("disk", "shape kind")
    radius: float = param(1.0, "radius", unit="m", gt=0.0)


@dataclass
class Cylinder:
    """An open tube (Mitsuba's `cylinder`, no caps) of radius r about the object's z axis
    from z = 0 to z = height, normals outward; uv = (angle / 2 pi, z / height) as Mitsuba's
    (our v is 1 - that).  Placed by the object's transform."""
    type: Literal["cylinder"] = param("cylinder", "shape kind")
    radius: float = param(1.0, "radius", unit="m", gt=0.0)
    height: float = param(1.0, "length along z", unit="m", gt=0.0)


Shape = Union[Sphere, Plane, Mesh, Sdf, Heightfield, Disk, Cylinder]


@dataclass
class AreaEmitter:
    """Makes a sphere or mesh an area light (Mitsuba's `area`): it emits `radiance`
    (W/m^2/sr) from its front side (along the shape's normal) only."""
    radiance: Color = param((1.0, 1.0, 1.0), "emitted radiance", unit="W/m^2/sr", kind="color")
    texture: Optional[Texture] = param(None, "textured radiance: radiance times this texture at the point "
                                       "(meshes: their texture coordinates)")
    transparent: bool = param(False, "a light rather than a surface (Blender's lights): rays pass through it "
                              "after collecting its emission, and it casts no shadow")


@dataclass
class Object:
    """A shape with a material, placed in the world by `transform`."""
    shape: Shape = required("the geometry")
    material: Union[str, Material] = param("default", "a name from `materials`, or an inline material")
    emitter: Optional[AreaEmitter] = param(None, "makes this object an area light (physically based "
                                           "integrators; spheres and meshes only)")
    transform: Matrix4 = param(IDENTITY, "object -> world, 16 numbers, row-major 4x4; "
                               "spheres accept only similarity transforms", kind="matrix")
    camera_visible: bool = param(True, "seen by camera rays; when false, camera rays pass through it while it "
                                 "still casts shadows, emits and shows in reflections (Blender's Ray Visibility > "
                                 "Camera, off for lights)")
    name: str = param("", "label shown by `tracer info` and in error messages")


# --------------------------------------------------------------------------- lights

Falloff = Literal["inverse_square", "none"]


@dataclass
class PointLight:
    """Point light: intensity E = color * intensity / r^2 (or without the 1/r^2)."""
    type: Literal["point"] = param("point", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity (W/sr with inverse_square falloff)", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")


@dataclass
class SpotLight:
    """Spot light with Mitsuba's conventions: cutoff_angle is the cone's half angle; full
    intensity inside beam_width, falling linearly in angle to zero at cutoff_angle.  With
    edge = "cycles", Blender's instead: smoothstep((cos theta - cos cutoff) / ((1 - cos cutoff)
    blend)), from zero at the cutoff to full intensity (beam_width unused)."""
    type: Literal["spot"] = param("spot", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point on the cone's axis", unit="m")
    cutoff_angle: float = param(20.0, "half angle of the cone", unit="deg", gt=0.0, le=90.0)
    beam_width: Optional[float] = param(None, "half angle of full intensity (default 3/4 cutoff_angle)",
                                        unit="deg", ge=0.0)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "on-axis intensity (W/sr with inverse_square falloff)", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")
    texture: Optional[Texture] = param(None, "modulates the beam: the value at u = 1/2 + x / (2 z tan cutoff), "
                                       "v likewise in y (v = 0 the image's top row; Mitsuba's spot texture)")
    up: Vec3 = param((0.0, 0.0, 1.0), "up direction of the texture (with a texture)")
    edge: Literal["mitsuba", "cycles"] = param("mitsuba", "the cone's edge: Mitsuba's linear ramp in angle "
                                               "over [beam_width, cutoff_angle], or Cycles' smoothstep in cosine")
    blend: float = param(0.15, "edge = cycles: Blender's Spot Blend, the ramp's share of 1 - cos cutoff",
                         ge=0.0, le=1.0)


@dataclass
class DirectionalLight:
    """Distant light; `direction` is the direction the light travels (Mitsuba)."""
    type: Literal["directional"] = param("directional", "light kind")
    direction: Vec3 = param((0.0, 0.0, -1.0), "direction of travel (normalised on load)", nonzero=True)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    irradiance: float = param(1.0, "irradiance on a surface facing the light (W/m^2)", ge=0.0, le=1e30)
    angle: float = param(0.0, "angular diameter of the disk the light comes from (Blender's sun Angle): soft "
                         "shadows, the same irradiance; 0: a delta light", unit="deg", ge=0.0, le=90.0)


@dataclass
class RectLight:
    """Parallelogram area light corner + a edge_u + b edge_v, sampled uniformly for soft
    shadows (the business card's jittered light); each sample acts as a point light."""
    type: Literal["rect"] = param("rect", "light kind")
    corner: Vec3 = param((-0.5, -0.5, 5.0), "one corner", unit="m")
    edge_u: Vec3 = param((1.0, 0.0, 0.0), "first edge", unit="m")
    edge_v: Vec3 = param((0.0, 1.0, 0.0), "second edge", unit="m")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity of each sample point", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")
    samples: int = param(1, "shadow rays per shading point", ge=1, le=4096)


@dataclass
class SphereLight:
    """Spherical area light, sampled on the disk it presents to the shading point."""
    type: Literal["sphere"] = param("sphere", "light kind")
    center: Vec3 = param((0.0, 0.0, 5.0), "centre", unit="m")
    radius: float = param(0.5, "radius", unit="m", ge=0.0)
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "intensity of each sample point", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")
    samples: int = param(1, "shadow rays per shading point", ge=1, le=4096)


@dataclass
class ProjectorLight:
    """A projector (Mitsuba's `projector`, a reversed perspective camera): from `position`
    looking at `look_at` with `up`, an image of horizontal field of view `fov` (its height by
    `aspect`) is projected; the intensity toward image point (u, v) is
    pi * irradiance(u, v) * color * intensity / cos^3(theta), so a facing plane one unit away
    receives pi * irradiance (Mitsuba's scale, measured)."""
    type: Literal["projector"] = param("projector", "light kind")
    position: Vec3 = param((0.0, 0.0, 5.0), "position", unit="m")
    look_at: Vec3 = param((0.0, 0.0, 0.0), "point the projector aims at", unit="m")
    up: Vec3 = param((0.0, 1.0, 0.0), "up direction of the image")
    fov: float = param(90.0, "horizontal field of view", unit="deg", gt=0.0, lt=180.0)
    aspect: float = param(1.0, "image width / height", gt=0.0)
    irradiance: Union[Color, Texture] = param((1.0, 1.0, 1.0), "the projected image (RGB or a texture)", kind="color")
    color: Color = param((1.0, 1.0, 1.0), "colour", kind="color")
    intensity: float = param(1.0, "scale", ge=0.0, le=1e30)
    falloff: Falloff = param("inverse_square", "distance falloff")


Light = Union[PointLight, SpotLight, DirectionalLight, RectLight, SphereLight, ProjectorLight]


# --------------------------------------------------------------------------- backgrounds

@dataclass
class ConstantBackground:
    """What rays that leave the scene see: one colour."""
    type: Literal["constant"] = param("constant", "background kind")
    color: Color = param((0.0, 0.0, 0.0), "colour", kind="color")


@dataclass
class SkyBackground:
    """The business card's sky: color * (1 - d.z)^exponent for the unit ray direction d."""
    type: Literal["sky"] = param("sky", "background kind")
    color: Color = param((0.7, 0.6, 1.0), "colour", kind="color")
    exponent: float = param(4.0, "falloff exponent", ge=0.0)


@dataclass
class EnvmapBackground:
    """Equirectangular (latitude-longitude) environment image, importance-sampled by the
    path tracer.  The direction d is looked up in the map's frame l = R^T d, where
    R = to_world (its rotation part) times the rotation about +Z, in one of two layouts:
    `blender`, Z up as Blender's world texture (u = 0.5 - atan2(l.y, l.x)/2pi,
    v = 0.5 + asin(l.z)/pi, top row = zenith, bilinear between texel centres), or
    `mitsuba`, Y up as Mitsuba 3's envmap (u = atan2(l.x, -l.z)/2pi, v = acos(l.y)/pi,
    top row = zenith, texel centres along u but rows at v = j/(H-1), as Mitsuba
    interpolates)."""
    type: Literal["envmap"] = param("envmap", "background kind")
    file: str = param("", "image path, relative to the scene file")
    strength: float = param(1.0, "multiplier", ge=0.0)
    rotation: float = param(0.0, "rotation about +Z", unit="deg")
    layout: Literal["blender", "mitsuba"] = param("blender", "the map's axes and interpolation (see above)")
    to_world: Matrix4 = param(IDENTITY, "map -> world rotation, 16 numbers row-major (translation ignored)",
                              kind="matrix")
    pixels: Optional[np.ndarray] = field(default=None, repr=False, compare=False,
                                         metadata={"doc": "API only: in-memory linear RGB pixels", "api_only": True})


Background = Union[ConstantBackground, SkyBackground, EnvmapBackground]


# --------------------------------------------------------------------------- render settings

@dataclass
class RenderSettings:
    """How to render; every field can be overridden on the command line."""
    width: int = param(640, "image width", unit="px", ge=1, le=65536)
    height: int = param(480, "image height", unit="px", ge=1, le=65536)
    spp: int = param(16, "samples per pixel", ge=1, le=1 << 24)
    integrator: Literal["raycast", "whitted", "path"] = param(
        "whitted", "rendering algorithm; path needs physically based materials and lights")
    max_depth: int = param(8, "whitted: maximum recursive bounces after the eye ray; path: Mitsuba's "
                           "max_depth (1: emitters only, 2: direct light, ...)", ge=0, le=1024)
    rr_depth: int = param(5, "path: Russian roulette from this depth on (Mitsuba's rr_depth; set above "
                          "max_depth to turn it off)", ge=1, le=1 << 20)
    min_contribution: float = param(1e-3, "stop a ray branch once its weight is at most this", ge=0.0)
    diffuse_bounces: int = param(-1, "path: at most this many diffuse bounces (Cycles' Light Paths > Max Bounces > "
                                 "Diffuse; -1: no limit but max_depth)", ge=-1, le=1 << 20)
    glossy_bounces: int = param(-1, "path: at most this many glossy (reflection) bounces (-1: no limit)", ge=-1,
                                le=1 << 20)
    transmission_bounces: int = param(-1, "path: at most this many refractions (-1: no limit)", ge=-1, le=1 << 20)
    transparent_bounces: int = param(-1, "path: at most this many passes through a mask (-1: no limit)", ge=-1,
                                     le=1 << 20)
    clamp_direct: float = param(0.0, "path: clamp each contribution of light reaching the camera directly or "
                                "after one bounce to this sum of its channels (Cycles' Clamping > Direct Light; "
                                "0: off; biased)", ge=0.0)
    clamp_indirect: float = param(0.0, "path: the same clamp for light after more bounces (Cycles' Clamping > "
                                  "Indirect Light; 0: off)", ge=0.0)
    transparent_shadows: bool = param(False, "path: shadow rays pass masks, their light scaled by 1 - opacity "
                                      "(Cycles' transparent shadows; the Blender exporter's choice); false: a mask "
                                      "blocks them, as in Mitsuba")
    seed: int = param(0, "random seed; the image is a function of it", ge=0, le=2**63 - 1)
    sampler: Literal["stratified", "independent", "sobol"] = param(
        "stratified", "stratified: correlated multi-jittered samples (one per cell and per 1/N strip of each "
        "axis) for the pixel, lens and light, and the light and BSDF samples of the first eight bounces (path) "
        "or of direct light on physically based surfaces (whitted); sobol: the same dimensions as Owen-scrambled "
        "Sobol' (0, 2) pairs, shuffled per pixel and pair (Burley 2020; Mitsuba's ldsampler is a (0, 2)-sequence "
        "too); independent: i.i.d. uniform samples (for statistical tests against references)")
    pixel_filter: Literal["box", "tent", "gaussian", "mitchell", "catmullrom", "lanczos", "blackman_harris"] = param(
        "box", "the pixel reconstruction filter, separable: box, each pixel averages its own area; tent (radius "
        "filter_radius), gaussian (Mitsuba's, stddev filter_stddev, cut off at 4 stddev and shifted to reach 0 "
        "there), mitchell (Mitchell-Netravali, B filter_b, C filter_c, radius 2), catmullrom (radius 2), lanczos "
        "(filter_lobes lobes, radius the same), as Mitsuba 3's rfilters; blackman_harris, Cycles' window over "
        "[-filter_radius, filter_radius] (Blender's Pixel Filter width)")
    filter_stddev: float = param(0.5, "gaussian: standard deviation", unit="px", gt=0.0, le=4.0)
    filter_radius: float = param(1.0, "tent and blackman_harris: the filter's radius", unit="px", gt=0.0, le=16.0)
    filter_lobes: int = param(3, "lanczos: the number of lobes (its radius in pixels)", ge=1, le=16)
    filter_b: float = param(1.0 / 3.0, "mitchell: the B parameter", ge=-10.0, le=10.0)
    filter_c: float = param(1.0 / 3.0, "mitchell: the C parameter", ge=-10.0, le=10.0)
    film: Literal["splat", "importance"] = param(
        "splat", "how a sample reaches the pixels, for filters other than the box: splat, taken uniformly over "
        "its pixel and added with its filter weight to every pixel within the radius, each pixel dividing by "
        "its summed weights (Mitsuba's film); importance, its place drawn from the filter around its own "
        "pixel's centre, counting there only (Cycles' and pbrt-v4's; pixels independent: adaptive sampling "
        "uses it).  The same image in expectation; splat's is less noisy per sample")
    denoise: bool = param(False, "denoise the final image with Intel Open Image Denoise, guided by the first hit's "
                          "albedo and normal (tracer.denoise; the CLI and the Blender engine apply it; biased, so "
                          "off for validation)")
    film_transparent: bool = param(False, "camera rays that escape see no background: black there, and the "
                                   "`alpha` AOV (the fraction of a pixel's camera rays that meet a surface) is 0 "
                                   "(Blender's Film > Transparent); the background still lights the scene")


@dataclass
class Scene:
    """A whole scene: what `tracer render` reads and `tracer.render` takes."""
    format: Literal["tracer-scene"] = param(FORMAT_NAME, "format name")
    version: int = param(FORMAT_VERSION, "format version", ge=1, le=FORMAT_VERSION)
    camera: Camera = param(PerspectiveCamera(), "the camera")
    render: RenderSettings = param(RenderSettings(), "render settings")
    background: Background = param(ConstantBackground(), "what escaping rays see")
    ambient: Color = param((0.0, 0.0, 0.0), "ambient light La (times each material's ambient)", kind="color")
    materials: dict[str, Material] = param({}, "named materials that objects refer to")
    objects: list[Object] = param([], "the geometry")
    lights: list[Light] = param([], "the lights")
    name: str = param("", "scene name (defaults to the file name)")


def camera_basis(position: Vec3, look_at: Vec3, up: Vec3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u right, v up, w forward), orthonormal, right-handed: u = w x up."""
    w = np.asarray(look_at, float) - np.asarray(position, float)
    wl = np.linalg.norm(w)
    if not wl > 0:
        raise ValueError("camera.look_at equals camera.position")
    w /= wl
    u = np.cross(w, np.asarray(up, float))
    ul = np.linalg.norm(u)
    if not ul > 1e-12 * max(1.0, float(np.linalg.norm(up))):
        raise ValueError("camera.up is parallel to the view direction")
    u /= ul
    v = np.cross(u, w)
    return u, v, w


def fitted_axis(fov_axis: str, width: int, height: int) -> str:
    """The image axis (x or y) that fov_axis names for a width x height image."""
    if fov_axis == "larger":
        return "x" if width >= height else "y"
    if fov_axis == "smaller":
        return "x" if width <= height else "y"
    return fov_axis


def half_extents(fov_axis: str, width: int, height: int, extent: float) -> tuple[float, float]:
    """Half extents (x, y) of the view for `extent` spanning `fov_axis`."""
    aspect = height / width
    if fitted_axis(fov_axis, width, height) == "x":
        return extent, extent * aspect
    return extent / aspect, extent


def tan_half(fov_deg: float) -> float:
    return math.tan(math.radians(fov_deg) / 2.0)
