//! The model as data: which term fills each role (enums), the numbers (Params), presets, validation,
//! and the variant key that decides the compiled code.

pub mod measured;
pub mod terms;
pub mod user;

use serde::Serialize;

use crate::error::{Error, Result};
pub use terms::{
    Diffuse, Fresnel, Geometry, MultiScatter, Ndf, Output, Specular, TermEnum, Weighting,
};

/// Numeric parameters (f64 as given; rounded to f32 once for both backends).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Params {
    /// Base colour ρ.
    pub albedo: [f64; 3],
    /// Metalness for the metallic workflow.
    pub metallic: f64,
    /// Normal-incidence reflectance; `None` derives mix(0.04, albedo, metallic) (seed sample d).
    pub f0: Option<[f64; 3]>,
    /// Grazing reflectance of Schlick's Fresnel.
    pub f90: f64,
    /// Dielectric IOR (relative).
    pub ior: f64,
    /// Conductor IOR, real part, per channel.
    pub eta: [f64; 3],
    /// Conductor IOR, imaginary part (extinction), per channel.
    pub k: [f64; 3],
    /// Phong-family exponent; `None` maps it from α.
    pub exponent: Option<f64>,
    /// GTR's γ.
    pub gamma: f64,
    /// Oren-Nayar's inter-reflection term on (1) or off (0).
    pub oren_nayar_l2: f64,
    /// Phong-family specular colour.
    pub specular: [f64; 3],
    /// Blinn-Phong normalisation: 0 exact, 1 (n+8)/(8π), 2 the seed's.
    pub blinn_norm: f64,
    /// The sampler whose density `--term pdf` outputs (`analysis::chi2::Sampler` ids).
    pub sampler: f64,
    /// Anisotropy A in [-1, 1] of GGX or Beckmann (`aniso_map` turns it and the grid's α into
    /// α_x, α_y).
    pub anisotropy: f64,
    /// How A maps to (α_x, α_y): 0 Kulla & Conty / Filament, 1 Burley (Disney), 2 OpenPBR.
    pub aniso_map: f64,
    /// The tangent's rotation from the surface X axis, degrees.
    pub tangent_rotation: f64,
    /// α along the tangent, given directly (with `alpha_y`: overrides the roughness axis' α).
    pub alpha_x: Option<f64>,
    /// α along the bitangent, given directly.
    pub alpha_y: Option<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            albedo: [0.8, 0.6, 0.4],
            metallic: 0.0,
            f0: None,
            f90: 1.0,
            ior: 1.5,
            // Gold at ~(650, 550, 450) nm (Johnson & Christy 1972).
            eta: [0.183, 0.421, 1.373],
            k: [3.424, 2.346, 1.770],
            exponent: None,
            gamma: 2.0,
            oren_nayar_l2: 0.0,
            specular: [1.0, 1.0, 1.0],
            blinn_norm: 0.0,
            sampler: 2.0,
            anisotropy: 0.0,
            aniso_map: 0.0,
            tangent_rotation: 0.0,
            alpha_x: None,
            alpha_y: None,
        }
    }
}

/// What `aniso_map` names (docs/anisotropy.md).
pub const ANISO_MAPS: [&str; 3] = ["kulla", "burley", "openpbr"];

/// One parameter's name, shape, range and meaning, for `vkbrdf models` and validation.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ParamSpec {
    /// `--set` name.
    pub name: &'static str,
    /// 1 (scalar) or 3 (RGB; one value sets all three).
    pub channels: usize,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Whether `min` itself is excluded.
    pub min_exclusive: bool,
    /// A choice among the whole numbers `min..=max` (a fraction is an error, not rounded).
    pub choice: bool,
    /// What it means and its default.
    pub help: &'static str,
}

/// Smallest relative IOR (dielectric `ior`, conductor `eta`): below it the interface is no
/// physical one, and in f32 η² would approach the normal range's end, where the exact Fresnel
/// terms' quotients lose their last digits.
pub const IOR_MIN: f64 = 1e-6;

/// Every parameter.
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "albedo",
        channels: 3,
        min: 0.0,
        max: 1.0,
        min_exclusive: false,
        choice: false,
        help: "base colour rho (default 0.8,0.6,0.4)",
    },
    ParamSpec {
        name: "metallic",
        channels: 1,
        min: 0.0,
        max: 1.0,
        min_exclusive: false,
        choice: false,
        help: "metalness (default 0)",
    },
    ParamSpec {
        name: "f0",
        channels: 3,
        min: 0.0,
        max: 1.0,
        min_exclusive: false,
        choice: false,
        help: "Schlick F0 (default mix(0.04, albedo, metallic))",
    },
    ParamSpec {
        name: "f90",
        channels: 1,
        min: 0.0,
        max: 1.0,
        min_exclusive: false,
        choice: false,
        help: "Schlick F90 (default 1)",
    },
    ParamSpec {
        name: "ior",
        channels: 1,
        min: IOR_MIN,
        max: 100.0,
        min_exclusive: false,
        choice: false,
        help: "dielectric relative IOR (default 1.5)",
    },
    ParamSpec {
        name: "eta",
        channels: 3,
        min: IOR_MIN,
        max: 100.0,
        min_exclusive: false,
        choice: false,
        help: "conductor IOR real part (default gold 0.183,0.421,1.373)",
    },
    ParamSpec {
        name: "k",
        channels: 3,
        min: 0.0,
        max: 100.0,
        min_exclusive: false,
        choice: false,
        help: "conductor extinction (default gold 3.424,2.346,1.770)",
    },
    ParamSpec {
        name: "exponent",
        channels: 1,
        min: 0.0,
        max: 1e7,
        min_exclusive: false,
        choice: false,
        help: "Phong-family exponent n (default: Blinn n = 2/alpha^2 - 2, Phong n/4)",
    },
    ParamSpec {
        name: "gamma",
        channels: 1,
        min: 0.0,
        max: 50.0,
        min_exclusive: true,
        choice: false,
        help: "GTR exponent gamma (default 2 = GGX)",
    },
    ParamSpec {
        name: "oren_nayar_l2",
        channels: 1,
        min: 0.0,
        max: 1.0,
        min_exclusive: false,
        choice: true,
        help: "Oren-Nayar inter-reflection term: 0 off, 1 on (default 0)",
    },
    ParamSpec {
        name: "specular",
        channels: 3,
        min: 0.0,
        max: 100.0,
        min_exclusive: false,
        choice: false,
        help: "Phong-family specular colour (default 1,1,1)",
    },
    ParamSpec {
        name: "blinn_norm",
        channels: 1,
        min: 0.0,
        max: 2.0,
        min_exclusive: false,
        choice: true,
        help: "Blinn-Phong normalisation: 0 exact, 1 (n+8)/(8 pi), 2 seed (default 0)",
    },
    ParamSpec {
        name: "sampler",
        channels: 1,
        min: 0.0,
        max: 14.0,
        min_exclusive: false,
        choice: true,
        help: "sampler of --term pdf, by number or by its chi2 name (--set sampler=ggx-vndf): 0 cosine, 1 ggx-ndf, 2 ggx-vndf (default), 3 beckmann-ndf, 4 ggx-caps, 5 ggx-bounded, 6 beckmann-vndf, 9 phong, 10 blinn-phong, 11 berry, 12 gtr (with gamma), 14 gaussian, 7 ggx-vndf-aniso and 8 beckmann-ndf-aniso (at the model's alpha_x/alpha_y or anisotropy, in its tangent frame); 13, the mixture, is tested by chi2",
    },
    ParamSpec {
        name: "anisotropy",
        channels: 1,
        min: -1.0,
        max: 1.0,
        min_exclusive: false,
        choice: false,
        help: "anisotropy A of GGX, Beckmann, Ward or Ashikhmin-Shirley (default 0); -A swaps alpha_x and alpha_y",
    },
    ParamSpec {
        name: "aniso_map",
        channels: 1,
        min: 0.0,
        max: 2.0,
        min_exclusive: false,
        choice: true,
        help: "A -> (alpha_x, alpha_y): 0 kulla (alpha(1+A), alpha(1-A)), 1 burley (aspect sqrt(1-0.9A)), 2 openpbr",
    },
    ParamSpec {
        name: "tangent_rotation",
        channels: 1,
        min: -360.0,
        max: 360.0,
        min_exclusive: false,
        choice: false,
        help: "tangent rotation from the surface X axis, degrees (default 0)",
    },
    ParamSpec {
        name: "alpha_x",
        channels: 1,
        min: 0.0,
        max: 1.0,
        min_exclusive: true,
        choice: false,
        help: "GGX alpha along the tangent, given directly (with alpha_y; overrides the roughness axis)",
    },
    ParamSpec {
        name: "alpha_y",
        channels: 1,
        min: 0.0,
        max: 1.0,
        min_exclusive: true,
        choice: false,
        help: "GGX alpha along the bitangent, given directly (with alpha_x)",
    },
];

/// A complete BRDF: one term per role plus its numbers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Model {
    /// Preset name or the term spec it was parsed from.
    pub name: String,
    /// Diffuse lobe.
    pub diffuse: Diffuse,
    /// Specular lobe.
    pub specular: Specular,
    /// Microfacet D.
    pub ndf: Ndf,
    /// Microfacet G (as V).
    pub geometry: Geometry,
    /// Fresnel.
    pub fresnel: Fresnel,
    /// Diffuse/specular composition.
    pub weighting: Weighting,
    /// Multiple-scattering compensation.
    pub ms: MultiScatter,
    /// Numbers.
    pub params: Params,
    /// A user's BRDF file, with its parameter values: the model is that file's GLSL, and the
    /// term fields above are unused.
    pub user: Option<UserModel>,
    /// A measured file (MERL, RGL-EPFL): its table is the model, and the term fields are unused.
    pub measured: Option<measured::MeasuredModel>,
}

/// A user BRDF file as a model: the parsed file and its parameter values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UserModel {
    /// The parsed file.
    #[serde(skip)]
    pub brdf: std::sync::Arc<user::UserBrdf>,
    /// The file's path.
    pub path: String,
    /// Each parameter's values, in file order (3 for a colour).
    pub values: Vec<Vec<f64>>,
    /// The float parameter the roughness axis drives (`--sweep`), by index.
    pub sweep: Option<usize>,
}

impl UserModel {
    /// Each parameter's name and values.
    pub fn settings(&self) -> Vec<(&str, &[f64])> {
        self.brdf
            .params
            .iter()
            .zip(&self.values)
            .map(|(p, v)| (p.name.as_str(), v.as_slice()))
            .collect()
    }

    /// The parameter block both precisions read: every value in file order as f32.
    pub fn param_block(&self) -> Vec<f32> {
        let mut v: Vec<f32> = self.values.iter().flatten().map(|&x| x as f32).collect();
        if v.is_empty() {
            v.push(0.0);
        }
        v
    }

    /// The name of the swept parameter.
    pub fn sweep_name(&self) -> Option<&str> {
        self.sweep.map(|i| self.brdf.params[i].name.as_str())
    }
}

/// A preset: a seed sample with its typos corrected.
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    /// `--model` name.
    pub name: &'static str,
    /// The seed sample it reproduces.
    pub what: &'static str,
    /// Its term spec.
    pub spec: &'static str,
    /// Parameters it sets.
    pub sets: &'static [(&'static str, &'static [f64])],
}

/// The four sample shaders of the seed.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "classic",
        what: "seed sample a: Lambert + unnormalised Blinn-Phong, exponent 32 (ambient term left out: it is lighting)",
        spec: "diffuse=lambert,specular=blinn-phong,weight=sum",
        sets: &[("exponent", &[32.0])],
    },
    Preset {
        name: "oren-nayar-blinn",
        what: "seed sample b: qualitative Oren-Nayar + normalised Blinn-Phong (seed's constant), specular weighted by (1 - Fd)",
        spec: "diffuse=oren-nayar-fast,specular=blinn-phong-normalized,weight=one-minus-fd",
        sets: &[("exponent", &[32.0]), ("blinn_norm", &[2.0])],
    },
    Preset {
        name: "frostbite",
        what: "seed sample c: Frostbite normalised Disney diffuse + GGX + height-correlated Smith + Schlick (Lagarde & de Rousiers 2014)",
        spec: "diffuse=frostbite,d=ggx,g=smith-correlated,f=schlick,weight=sum",
        sets: &[],
    },
    Preset {
        name: "ue4",
        what: "seed sample d: Lambert + GGX + Schlick-GGX k=(r+1)^2/8 + Schlick, kD = (1-F)(1-metallic) (Karis 2013)",
        spec: "diffuse=lambert,d=ggx,g=schlick-ue4,f=schlick,weight=ue4",
        sets: &[],
    },
];

/// The compile-time identity of a model: two models with the same key share a pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct VariantKey {
    /// Diffuse lobe.
    pub diffuse: Diffuse,
    /// Specular lobe.
    pub specular: Specular,
    /// D (fixed to GGX when there is no microfacet lobe).
    pub ndf: Ndf,
    /// G (fixed when unused).
    pub geometry: Geometry,
    /// F (none when unused).
    pub fresnel: Fresnel,
    /// Composition.
    pub weighting: Weighting,
    /// Multiple-scattering compensation (none when unused).
    pub ms: MultiScatter,
    /// Full BRDF or one term.
    pub output: Output,
    /// An anisotropic lobe (GGX, Beckmann, Ward or Ashikhmin-Shirley with α_x ≠ α_y somewhere, or
    /// a tangent frame that matters).
    pub aniso: bool,
}

impl std::fmt::Display for VariantKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "diffuse={},specular={}", self.diffuse, self.specular)?;
        if self.specular == Specular::Microfacet {
            write!(f, ",d={},g={},f={}", self.ndf, self.geometry, self.fresnel)?;
        }
        write!(f, ",weight={}", self.weighting)?;
        if self.ms != MultiScatter::None {
            write!(f, ",ms={}", self.ms)?;
        }
        if self.output != Output::Brdf {
            write!(f, ",term={}", self.output)?;
        }
        if self.aniso {
            f.write_str(",aniso")?;
        }
        Ok(())
    }
}

impl VariantKey {
    /// The defines, as (name, value), that select this variant's terms (the data the shader's one
    /// preamble builder writes out).
    pub fn defines(&self) -> Vec<(&'static str, String)> {
        let mut d = terms::defines(self.diffuse);
        d.extend(terms::defines(self.specular));
        d.extend(terms::defines(self.ndf));
        d.extend(terms::defines(self.geometry));
        d.extend(terms::defines(self.fresnel));
        d.extend(terms::defines(self.weighting));
        d.extend(terms::defines(self.ms));
        d.extend(terms::defines(self.output));
        d.push(("ANISO", u8::from(self.aniso).to_string()));
        d
    }

    /// The same variant returning one term alone; an error when the model has no such term.
    pub fn with_output(mut self, output: Output) -> crate::Result<VariantKey> {
        let micro = self.specular == Specular::Microfacet;
        let ok = match output {
            Output::Brdf => true,
            Output::D | Output::G => micro,
            Output::F => micro && self.fresnel != Fresnel::None,
            Output::Diffuse => self.diffuse != Diffuse::None,
            Output::Specular => self.specular != Specular::None,
            // The cosine sampler needs no lobe; the others sample a microfacet D.
            Output::Pdf => true,
        };
        if !ok {
            return Err(Error::invalid(format!(
                "model {self} has no `{output}` term to output"
            )));
        }
        self.output = output;
        Ok(self)
    }
}

/// Parameters as the shaders see them: std430, twin of GLSL `Params` in shaders/brdf/brdf.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuParams {
    /// rgb + pad.
    pub albedo: [f32; 4],
    /// rgb + pad.
    pub f0: [f32; 4],
    /// rgb + pad.
    pub specular: [f32; 4],
    /// rgb + pad.
    pub eta: [f32; 4],
    /// rgb + pad.
    pub k: [f32; 4],
    /// Schlick F90.
    pub f90: f32,
    /// Metalness.
    pub metallic: f32,
    /// Dielectric IOR.
    pub ior: f32,
    /// Phong exponent, < 0 for "from alpha".
    pub exponent: f32,
    /// GTR γ.
    pub gamma: f32,
    /// 0/1.
    pub oren_nayar_l2: f32,
    /// 0/1/2.
    pub blinn_norm: f32,
    /// The sampler of `--term pdf` (0..=6).
    pub sampler_id: f32,
    /// Anisotropy: (A, the map id, cos, sin of the tangent rotation).
    pub aniso: [f32; 4],
    /// (α_x, α_y, 1 when given directly else 0, pad).
    pub alpha_xy: [f32; 4],
}

fn rgb4(v: [f64; 3]) -> [f32; 4] {
    [v[0] as f32, v[1] as f32, v[2] as f32, 0.0]
}

impl Model {
    /// A preset by name (`ue4`, `frostbite`, `classic`, `oren-nayar-blinn`).
    ///
    /// ```
    /// let m = vkbrdf::Model::preset("ue4").unwrap();
    /// assert_eq!(m.ndf, vkbrdf::model::Ndf::Ggx);
    /// ```
    pub fn preset(name: &str) -> Result<Model> {
        let p = PRESETS.iter().find(|p| p.name == name).ok_or_else(|| {
            let hint = terms::nearest(name, PRESETS.iter().map(|p| p.name))
                .map(|n| format!(" (did you mean `{n}`?)"))
                .unwrap_or_default();
            Error::invalid(format!(
                "unknown preset `{name}`{hint}; presets: {}",
                PRESETS
                    .iter()
                    .map(|p| p.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        let mut m = Model::parse_terms(p.spec)?;
        for (k, v) in p.sets {
            m.set(k, v)?;
        }
        m.name = p.name.to_string();
        Ok(m)
    }

    /// A user BRDF file as a model, every parameter at its default.
    ///
    /// ```
    /// use vkbrdf::model::{Model, user::UserBrdf};
    /// let text = "analytic\n::begin parameters\nfloat k 0 2 1\n::end parameters\n::begin shader\n\
    ///             vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return vec3(k); }\n::end shader\n";
    /// let mut m = Model::from_user(UserBrdf::parse("k.brdf", text).unwrap());
    /// m.set("k", &[1.5]).unwrap();
    /// assert!(m.set("k", &[3.0]).is_err());
    /// assert!(m.is_user());
    /// ```
    pub fn from_user(brdf: user::UserBrdf) -> Model {
        let values = brdf.params.iter().map(|p| p.default.clone()).collect();
        let mut m = Model::termless(&brdf.path);
        m.user = Some(UserModel {
            path: brdf.path.clone(),
            brdf: std::sync::Arc::new(brdf),
            values,
            sweep: None,
        });
        m
    }

    /// A model whose terms are unused (a file is the model): no lobes, default parameters.
    fn termless(name: &str) -> Model {
        Model {
            name: name.to_string(),
            diffuse: Diffuse::None,
            specular: Specular::None,
            ndf: Ndf::Ggx,
            geometry: Geometry::SmithCorrelated,
            fresnel: Fresnel::None,
            weighting: Weighting::Sum,
            ms: MultiScatter::None,
            params: Params::default(),
            user: None,
            measured: None,
        }
    }

    /// A measured file as a model: no terms, no parameters, no roughness axis.
    pub fn from_measured(path: &str, table: std::sync::Arc<dyn measured::Tabulated>) -> Model {
        let mut m = Model::termless(path);
        m.measured = Some(measured::MeasuredModel {
            path: path.to_string(),
            table,
        });
        m
    }

    /// Whether the model is a measured file.
    pub fn is_measured(&self) -> bool {
        self.measured.is_some()
    }

    /// Whether the model is a user's file (no Rust twin: its reference is the f64 build of the
    /// same source).
    pub fn is_user(&self) -> bool {
        self.user.is_some()
    }

    /// Binds the roughness axis of a file model to its float parameter `name` (`--sweep`).
    pub fn sweep(&mut self, name: &str) -> Result<()> {
        let u = self.user.as_mut().ok_or_else(|| {
            Error::invalid(
                "--sweep binds a user file's parameter to the roughness axis; a catalogue model sweeps roughness with --roughness or --alpha",
            )
        })?;
        let (i, p) = u.brdf.param(name)?;
        if !matches!(p.kind, user::UserKind::Float { .. }) {
            return Err(Error::invalid(format!(
                "--sweep {name}: only a float parameter can be swept"
            )));
        }
        u.sweep = Some(i);
        Ok(())
    }

    /// A preset name or a term spec such as `diffuse=lambert,d=ggx,g=smith-correlated,f=schlick`.
    ///
    /// ```
    /// let m = vkbrdf::Model::parse("diffuse=burley,d=beckmann,g=smith-separable,f=dielectric").unwrap();
    /// assert_eq!(m.specular, vkbrdf::model::Specular::Microfacet);
    /// assert!(vkbrdf::Model::parse("d=gxx").unwrap_err().to_string().contains("did you mean `ggx`"));
    /// ```
    pub fn parse(spec: &str) -> Result<Model> {
        if spec.contains('=') {
            Model::parse_terms(spec)
        } else {
            Model::preset(spec)
        }
    }

    fn parse_terms(spec: &str) -> Result<Model> {
        let mut diffuse = None;
        let mut specular = None;
        let mut ndf = None;
        let mut geometry = None;
        let mut fresnel = None;
        let mut weighting = None;
        let mut ms = None;
        for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| Error::invalid(format!("model term `{part}` is not KEY=VALUE")))?;
            let dup = |set: bool| {
                if set {
                    Err(Error::invalid(format!("model term `{k}` given twice")))
                } else {
                    Ok(())
                }
            };
            match k.trim() {
                "diffuse" => {
                    dup(diffuse.is_some())?;
                    diffuse = Some(terms::parse_term::<Diffuse>(v.trim())?)
                }
                "specular" => {
                    dup(specular.is_some())?;
                    specular = Some(terms::parse_term::<Specular>(v.trim())?)
                }
                "d" => {
                    dup(ndf.is_some())?;
                    ndf = Some(terms::parse_term::<Ndf>(v.trim())?)
                }
                "g" => {
                    dup(geometry.is_some())?;
                    geometry = Some(terms::parse_term::<Geometry>(v.trim())?)
                }
                "f" => {
                    dup(fresnel.is_some())?;
                    fresnel = Some(terms::parse_term::<Fresnel>(v.trim())?)
                }
                "weight" => {
                    dup(weighting.is_some())?;
                    weighting = Some(terms::parse_term::<Weighting>(v.trim())?)
                }
                "ms" => {
                    dup(ms.is_some())?;
                    ms = Some(terms::parse_term::<MultiScatter>(v.trim())?)
                }
                other => {
                    let keys = ["diffuse", "specular", "d", "g", "f", "weight", "ms"];
                    let hint = terms::nearest(other, keys)
                        .map(|n| format!(" (did you mean `{n}`?)"))
                        .unwrap_or_default();
                    return Err(Error::invalid(format!(
                        "unknown model role `{other}`{hint}; roles: {}",
                        keys.join(", ")
                    )));
                }
            }
        }
        let micro_given = ndf.is_some() || geometry.is_some() || fresnel.is_some() || ms.is_some();
        let specular = specular.unwrap_or(if micro_given {
            Specular::Microfacet
        } else {
            Specular::None
        });
        if specular != Specular::Microfacet && micro_given {
            return Err(Error::invalid(format!(
                "d=, g=, f= and ms= apply to specular=microfacet only (got specular={specular})"
            )));
        }
        let m = Model {
            name: spec.to_string(),
            diffuse: diffuse.unwrap_or(Diffuse::None),
            specular,
            ndf: ndf.unwrap_or(Ndf::Ggx),
            geometry: geometry.unwrap_or(Geometry::SmithCorrelated),
            fresnel: fresnel.unwrap_or(if specular == Specular::Microfacet {
                Fresnel::Schlick
            } else {
                Fresnel::None
            }),
            weighting: weighting.unwrap_or(Weighting::Sum),
            ms: ms.unwrap_or(MultiScatter::None),
            params: Params::default(),
            user: None,
            measured: None,
        };
        if m.diffuse == Diffuse::None && m.specular == Specular::None {
            return Err(Error::invalid(
                "model has neither a diffuse nor a specular lobe (give diffuse= or specular=/d=/g=/f=)",
            ));
        }
        if m.weighting == Weighting::OneMinusFd && m.diffuse != Diffuse::OrenNayarFast {
            return Err(Error::invalid(
                "weight=one-minus-fd is sample b's weighting by its Oren-Nayar value and needs diffuse=oren-nayar-fast",
            ));
        }
        if m.weighting == Weighting::Ue4 && m.specular != Specular::Microfacet {
            return Err(Error::invalid(
                "weight=ue4 weights the diffuse by (1 - F) and needs specular=microfacet",
            ));
        }
        Ok(m)
    }

    /// Sets a parameter from `--set NAME=V[,V,V]` values; RGB parameters take one or three values.
    ///
    /// ```
    /// let mut m = vkbrdf::Model::preset("ue4").unwrap();
    /// m.set("albedo", &[0.9, 0.5, 0.1]).unwrap();
    /// assert!(m.set("metallic", &[f64::NAN]).is_err());
    /// assert!(m.set("roughnes", &[0.5]).unwrap_err().to_string().contains("roughness"));
    /// ```
    pub fn set(&mut self, name: &str, values: &[f64]) -> Result<()> {
        if self.measured.is_some() {
            return Err(Error::invalid(format!(
                "{}: a measured file has no parameters to set (`{name}`)",
                self.name
            )));
        }
        if let Some(u) = self.user.as_mut() {
            let (i, p) = u.brdf.param(name)?;
            u.values[i] = p.check(values, "--set")?;
            return Ok(());
        }
        let spec = PARAMS.iter().find(|p| p.name == name).ok_or_else(|| {
            let hint = if name == "roughness" || name == "roughnes" || name == "alpha" {
                " (roughness is a grid axis: use --roughness or --alpha)".to_string()
            } else {
                terms::nearest(name, PARAMS.iter().map(|p| p.name))
                    .map(|n| format!(" (did you mean `{n}`?)"))
                    .unwrap_or_default()
            };
            Error::invalid(format!(
                "unknown parameter `{name}`{hint}; parameters: {}",
                PARAMS.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
            ))
        })?;
        let vals: Vec<f64> = match (spec.channels, values.len()) {
            (1, 1) => values.to_vec(),
            (3, 1) => vec![values[0]; 3],
            (3, 3) => values.to_vec(),
            (c, n) => {
                return Err(Error::invalid(format!(
                    "parameter `{name}` takes {} value(s), got {n}",
                    if c == 3 { "1 or 3" } else { "1" }
                )));
            }
        };
        for &v in &vals {
            let low_bad = if spec.min_exclusive {
                v <= spec.min
            } else {
                v < spec.min
            };
            if v != 0.0 && v.abs() < f64::from(f32::MIN_POSITIVE) {
                return Err(Error::invalid(format!(
                    "parameter `{name}` = {v:e} is below f32's smallest normal number (1.2e-38): give 0 or a larger value"
                )));
            }
            if spec.choice && v.fract() != 0.0 {
                return Err(Error::invalid(format!(
                    "parameter `{name}` = {v} is a choice: give one of the whole numbers {}..={}",
                    spec.min, spec.max
                )));
            }
            if !v.is_finite() || low_bad || v > spec.max {
                let lo = if spec.min_exclusive { "(" } else { "[" };
                return Err(Error::invalid(format!(
                    "parameter `{name}` = {v} is outside its range {lo}{}, {}]",
                    spec.min, spec.max
                )));
            }
        }
        if name == "sampler" && vals[0] == 13.0 {
            return Err(Error::invalid(
                "--term pdf takes one sampler (0-12, 14); the mixture (13) is tested by `vkbrdf chi2 --sampler mix` and `chi2 --model`",
            ));
        }
        let rgb = || [vals[0], vals[vals.len().min(2) - 1], vals[vals.len() - 1]];
        let p = &mut self.params;
        match name {
            "albedo" => p.albedo = rgb(),
            "metallic" => p.metallic = vals[0],
            "f0" => p.f0 = Some(rgb()),
            "f90" => p.f90 = vals[0],
            "ior" => p.ior = vals[0],
            "eta" => p.eta = rgb(),
            "k" => p.k = rgb(),
            "exponent" => p.exponent = Some(vals[0]),
            "gamma" => p.gamma = vals[0],
            "oren_nayar_l2" => p.oren_nayar_l2 = vals[0],
            "specular" => p.specular = rgb(),
            "blinn_norm" => p.blinn_norm = vals[0],
            "sampler" => p.sampler = vals[0],
            "anisotropy" => p.anisotropy = vals[0],
            "aniso_map" => p.aniso_map = vals[0],
            "tangent_rotation" => p.tangent_rotation = vals[0],
            "alpha_x" => p.alpha_x = Some(vals[0]),
            "alpha_y" => p.alpha_y = Some(vals[0]),
            _ => unreachable!("every PARAMS entry is matched"),
        }
        Ok(())
    }

    /// Parses `NAME=V[,V,V]` and sets it.
    pub fn set_str(&mut self, s: &str) -> Result<()> {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| Error::invalid(format!("--set `{s}` is not NAME=V[,V,V]")))?;
        let vals = v
            .split(',')
            .map(|x| {
                x.trim().parse::<f64>().map_err(|_| {
                    Error::invalid(format!("--set {k}: `{}` is not a number", x.trim()))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        self.set(k.trim(), &vals)
    }

    /// The compile-time identity.
    pub fn variant_key(&self) -> VariantKey {
        let micro = self.specular == Specular::Microfacet;
        VariantKey {
            diffuse: self.diffuse,
            specular: self.specular,
            ndf: if micro { self.ndf } else { Ndf::Ggx },
            geometry: if micro {
                self.geometry
            } else {
                Geometry::SmithCorrelated
            },
            fresnel: if micro { self.fresnel } else { Fresnel::None },
            weighting: self.weighting,
            ms: if micro { self.ms } else { MultiScatter::None },
            output: Output::Brdf,
            // Compiled in only where it changes a value: A = 0 without α_x, α_y is the isotropic
            // code, bit for bit.
            aniso: (micro && matches!(self.ndf, Ndf::Ggx | Ndf::Beckmann)
                || matches!(
                    self.specular,
                    Specular::Ward | Specular::WardBounded | Specular::AshikhminShirley
                ))
                && (self.params.anisotropy != 0.0
                    || (self.params.alpha_x.is_some() && self.params.alpha_y.is_some())),
        }
    }

    /// Whether the roughness axis changes `output` of this model. With `alpha_x`/`alpha_y` given
    /// the anisotropic lobe takes its roughness from them; the axis still matters where another
    /// term reads the row's α (a rough diffuse lobe, multiple scattering's tables, the density of
    /// an isotropic sampler).
    ///
    /// ```
    /// let mut m = vkbrdf::Model::parse("d=ggx,g=smith-correlated,f=schlick").unwrap();
    /// assert!(m.reads_roughness(vkbrdf::model::terms::Output::Brdf));
    /// m.set("alpha_x", &[0.1]).unwrap();
    /// m.set("alpha_y", &[0.4]).unwrap();
    /// assert!(!m.reads_roughness(vkbrdf::model::terms::Output::Brdf));
    /// ```
    pub fn reads_roughness(&self, output: Output) -> bool {
        let key = self.variant_key();
        if self.user.is_some() || !key.aniso || self.params.alpha_x.is_none() {
            return true;
        }
        match output {
            Output::Diffuse => !matches!(key.diffuse, Diffuse::Lambert | Diffuse::None),
            Output::D | Output::G | Output::F => false,
            Output::Specular => key.ms != MultiScatter::None,
            Output::Brdf => {
                key.ms != MultiScatter::None
                    || !matches!(key.diffuse, Diffuse::Lambert | Diffuse::None)
            }
            // Samplers 7 and 8 read α_x, α_y; the cosine sampler reads nothing.
            Output::Pdf => !matches!(self.params.sampler as i64, 0 | 7 | 8),
        }
    }

    /// F0 actually used: given, or mix(0.04, albedo, metallic).
    pub fn f0(&self) -> [f64; 3] {
        let p = &self.params;
        p.f0.unwrap_or_else(|| p.albedo.map(|a| 0.04 + (a - 0.04) * p.metallic))
    }

    /// The std430 block both backends read.
    pub fn gpu_params(&self) -> GpuParams {
        let p = &self.params;
        GpuParams {
            albedo: rgb4(p.albedo),
            f0: rgb4(self.f0()),
            specular: rgb4(p.specular),
            eta: rgb4(p.eta),
            k: rgb4(p.k),
            f90: p.f90 as f32,
            metallic: p.metallic as f32,
            ior: p.ior as f32,
            exponent: p.exponent.map_or(-1.0, |e| e as f32),
            gamma: p.gamma as f32,
            oren_nayar_l2: p.oren_nayar_l2 as f32,
            blinn_norm: p.blinn_norm as f32,
            sampler_id: p.sampler as f32,
            aniso: {
                let (s, c) = p.tangent_rotation.to_radians().sin_cos();
                [p.anisotropy as f32, p.aniso_map as f32, c as f32, s as f32]
            },
            alpha_xy: match (p.alpha_x, p.alpha_y) {
                (Some(x), Some(y)) => [x as f32, y as f32, 1.0, 0.0],
                _ => [0.0; 4],
            },
        }
    }

    /// Names of the terms in use, role by role.
    pub fn terms_used(&self) -> Vec<(&'static str, &'static str, &'static str)> {
        let k = self.variant_key();
        let mut v = vec![
            ("diffuse", k.diffuse.name(), k.diffuse.citation()),
            ("specular", k.specular.name(), k.specular.citation()),
        ];
        if k.specular == Specular::Microfacet {
            v.push(("d", k.ndf.name(), k.ndf.citation()));
            v.push(("g", k.geometry.name(), k.geometry.citation()));
            v.push(("f", k.fresnel.name(), k.fresnel.citation()));
            v.push(("ms", k.ms.name(), k.ms.citation()));
        }
        v.push(("weight", k.weighting.name(), k.weighting.citation()));
        v
    }

    /// Whether f(l, v) = f(v, l) by construction.
    pub fn reciprocal(&self) -> bool {
        // A measurement's asymmetry is a property of the data, measured, not promised.
        self.measured.is_none()
            && self.weighting != Weighting::OneMinusFd
            && self.variant_key().ms != MultiScatter::Turquin
    }

    /// Values below this fraction of a slice's peak are judged absolutely (against the fraction
    /// times the peak): 1e-6, and 1e-4 for a measured file, whose reconstruction beside a peak
    /// 10⁶ times higher turns one f32 ulp of the warped position into 3e-4 of the value.
    pub fn rel_floor(&self) -> f64 {
        if self.measured.is_some() { 1e-4 } else { 1e-6 }
    }

    /// The documented GPU-f32-vs-CPU-f64 tolerance on the relative error (see README, Parity).
    /// Terms that go through GLSL's approximate transcendental functions (atan, exp, pow) carry
    /// a larger budget than the ones built from +, ×, ÷ and sqrt.
    pub fn tolerance(&self) -> f64 {
        if let Some(u) = &self.user {
            return u.brdf.tolerance();
        }
        let k = self.variant_key();
        let mut t: f64 = 1e-5;
        if k.specular == Specular::Microfacet {
            t = t.max(match k.ndf {
                Ndf::Gaussian => 3e-5,
                Ndf::Beckmann => 3e-5,
                Ndf::Gtr => 3e-5,
                _ => 1e-5,
            });
            if k.ms != MultiScatter::None {
                // sqrt in the table coordinate and the bilinear weights.
                t = t.max(2e-5);
            }
        }
        if !matches!(k.specular, Specular::None | Specular::Microfacet) {
            t = t.max(3e-5);
        }
        if k.diffuse == Diffuse::OrenNayar {
            // The L1 sum cancels near its zero crossing (σ ≳ 0.7 rad, forward grazing): a few ulp of
            // C1 there reach 3e-5 against the 1e-6 floor.
            t = t.max(1e-4);
        }
        t
    }
}
