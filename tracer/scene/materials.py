"""Materials of the scene format: Phong (the lecture's), the physically based ones
(Mitsuba's plugins and Blender's Principled BSDF), and the ones that combine others."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Optional, Union

from .fields import Color, param, required
from .textures import Texture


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
class ThinDielectricMaterial:
    """A thin sheet of dielectric, a window pane (Mitsuba's `thindielectric`): the exact Fresnel r at
    each face and the light between them summed, R = 2 r / (1 + r); reflected with probability R,
    otherwise passed straight through (no bending), each weighted by its colour."""
    type: Literal["thindielectric"] = param("thindielectric", "material kind")
    int_ior: float = param(1.5, "index of refraction of the sheet", gt=0.0, le=10.0)
    ext_ior: float = param(1.0, "index of refraction around it", gt=0.0, le=10.0)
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
                        ThinDielectricMaterial, RoughDielectricMaterial, PlasticMaterial, RoughPlasticMaterial, PrincipledMaterial,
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
                 ThinDielectricMaterial, RoughDielectricMaterial, PlasticMaterial, RoughPlasticMaterial, PrincipledMaterial,
                 PrincipledThinMaterial, BlenderPrincipledMaterial, BlendMaterial, NormalMapMaterial,
                 BumpMapMaterial, MaskMaterial)
Material = Union[PhongMaterial, DiffuseMaterial, ConductorMaterial, RoughConductorMaterial, DielectricMaterial,
                 ThinDielectricMaterial, RoughDielectricMaterial, PlasticMaterial, RoughPlasticMaterial, PrincipledMaterial,
                 PrincipledThinMaterial, BlenderPrincipledMaterial, BlendMaterial, NormalMapMaterial,
                 BumpMapMaterial, MaskMaterial]
