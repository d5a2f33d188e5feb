//! A user's own BRDF: BRDF Explorer's "analytic" file format (wdas/brdf, `src/brdfs/*.brdf`), or
//! a plain `.glsl` file with the same parameter block in a comment. This module holds the parsed
//! data only (parameters and the shader text with its first line in the file); the GLSL
//! translation lives in `shader::user`, the file reading in `io::brdf`.
//!
//! ```text
//! analytic
//! ::begin parameters
//! float  NAME MIN MAX DEFAULT
//! color  NAME R G B
//! bool   NAME DEFAULT
//! ::end parameters
//! ::begin shader
//! vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { ... }
//! ::end shader
//! ```

use serde::Serialize;

use crate::error::{Error, Result};

/// Most parameters a file declares.
pub const MAX_USER_PARAMS: usize = 256;

/// What a parameter holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase", tag = "type")]
pub enum UserKind {
    /// A float in `[min, max]`.
    Float {
        /// Lowest value `--set` accepts.
        min: f64,
        /// Highest value `--set` accepts.
        max: f64,
    },
    /// An RGB `vec3`, each channel in `[0, 1]`.
    Color,
    /// 0 or 1, a GLSL `bool`.
    Bool,
}

/// One declared parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UserParam {
    /// Its GLSL name.
    pub name: String,
    /// Its type and range.
    pub kind: UserKind,
    /// The file's default (3 values for a colour, else 1).
    pub default: Vec<f64>,
}

impl UserParam {
    /// Values it takes: 3 for a colour, else 1.
    pub fn channels(&self) -> usize {
        if self.kind == UserKind::Color { 3 } else { 1 }
    }

    /// Checks `values` (1 or 3 for a colour, 1 otherwise) and returns them as the parameter holds
    /// them; `what` names the setting in the error.
    pub fn check(&self, values: &[f64], what: &str) -> Result<Vec<f64>> {
        let vals = match (self.channels(), values.len()) {
            (1, 1) | (3, 3) => values.to_vec(),
            (3, 1) => vec![values[0]; 3],
            (c, n) => {
                return Err(Error::invalid(format!(
                    "{what}: parameter `{}` takes {} value(s), got {n}",
                    self.name,
                    if c == 3 { "1 or 3" } else { "1" }
                )));
            }
        };
        for &v in &vals {
            let (lo, hi) = match self.kind {
                UserKind::Float { min, max } => (min, max),
                UserKind::Color => (0.0, 1.0),
                UserKind::Bool => (0.0, 1.0),
            };
            if !v.is_finite() || v < lo || v > hi {
                return Err(Error::invalid(format!(
                    "{what}: parameter `{}` = {v} is outside its range [{lo}, {hi}]",
                    self.name
                )));
            }
            if self.kind == UserKind::Bool && v != 0.0 && v != 1.0 {
                return Err(Error::invalid(format!(
                    "{what}: parameter `{}` is a bool: give 0 or 1, not {v}",
                    self.name
                )));
            }
        }
        Ok(vals)
    }
}

/// A parsed user BRDF file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UserBrdf {
    /// The path as given (names the model and its compile errors).
    pub path: String,
    /// Declared parameters, in file order.
    pub params: Vec<UserParam>,
    /// The shader text as written.
    #[serde(skip)]
    pub shader: String,
    /// The file line (1-based) of the shader text's first line.
    pub first_line: usize,
}

/// Whether `s` is a GLSL identifier.
pub fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// Names a parameter cannot take, so a name that compiles in one build (f32, f64, grid, point
/// list) compiles in all of them: GLSL's keywords and reserved words (GLSL 4.50, §3.6), here; its
/// built-in functions ([`BUILTIN_FUNCTIONS`]); the names the generated kernel declares at global
/// scope ([`GENERATED`]; `tests/hostile.rs` checks the list against the kernel's sources); and
/// names starting with `vkb_`, `VKB_`, `gl_` or `u_` (the renamed helpers).
pub const KEYWORDS: &[&str] = &[
    "attribute",
    "const",
    "uniform",
    "varying",
    "buffer",
    "shared",
    "coherent",
    "volatile",
    "restrict",
    "readonly",
    "writeonly",
    "atomic_uint",
    "layout",
    "centroid",
    "flat",
    "smooth",
    "noperspective",
    "patch",
    "sample",
    "break",
    "continue",
    "do",
    "for",
    "while",
    "switch",
    "case",
    "default",
    "if",
    "else",
    "subroutine",
    "in",
    "out",
    "inout",
    "float",
    "double",
    "int",
    "void",
    "bool",
    "true",
    "false",
    "invariant",
    "precise",
    "discard",
    "return",
    "mat2",
    "mat3",
    "mat4",
    "dmat2",
    "dmat3",
    "dmat4",
    "mat2x2",
    "mat2x3",
    "mat2x4",
    "mat3x2",
    "mat3x3",
    "mat3x4",
    "mat4x2",
    "mat4x3",
    "mat4x4",
    "dmat2x2",
    "dmat2x3",
    "dmat2x4",
    "dmat3x2",
    "dmat3x3",
    "dmat3x4",
    "dmat4x2",
    "dmat4x3",
    "dmat4x4",
    "vec2",
    "vec3",
    "vec4",
    "ivec2",
    "ivec3",
    "ivec4",
    "bvec2",
    "bvec3",
    "bvec4",
    "dvec2",
    "dvec3",
    "dvec4",
    "uint",
    "uvec2",
    "uvec3",
    "uvec4",
    "lowp",
    "mediump",
    "highp",
    "precision",
    "sampler1D",
    "sampler2D",
    "sampler3D",
    "samplerCube",
    "image1D",
    "image2D",
    "image3D",
    "struct",
    "common",
    "partition",
    "active",
    "asm",
    "class",
    "union",
    "enum",
    "typedef",
    "template",
    "this",
    "resource",
    "goto",
    "inline",
    "noinline",
    "public",
    "static",
    "extern",
    "external",
    "interface",
    "long",
    "short",
    "half",
    "fixed",
    "unsigned",
    "superp",
    "input",
    "output",
    "hvec2",
    "hvec3",
    "hvec4",
    "fvec2",
    "fvec3",
    "fvec4",
    "filter",
    "sizeof",
    "cast",
    "namespace",
    "using",
    "main",
    "BRDF",
];

/// GLSL 4.50's built-in functions a compute shader sees (a helper of the same name is renamed
/// `u_NAME` by the translation; a parameter of the same name is refused).
pub const BUILTIN_FUNCTIONS: &[&str] = &[
    "radians",
    "degrees",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "sinh",
    "cosh",
    "tanh",
    "asinh",
    "acosh",
    "atanh",
    "pow",
    "exp",
    "log",
    "exp2",
    "log2",
    "sqrt",
    "inversesqrt",
    "abs",
    "sign",
    "floor",
    "trunc",
    "round",
    "roundEven",
    "ceil",
    "fract",
    "mod",
    "modf",
    "min",
    "max",
    "clamp",
    "mix",
    "step",
    "smoothstep",
    "isnan",
    "isinf",
    "fma",
    "frexp",
    "ldexp",
    "length",
    "distance",
    "dot",
    "cross",
    "normalize",
    "faceforward",
    "reflect",
    "refract",
    "matrixCompMult",
    "outerProduct",
    "transpose",
    "determinant",
    "inverse",
    "lessThan",
    "lessThanEqual",
    "greaterThan",
    "greaterThanEqual",
    "equal",
    "notEqual",
    "any",
    "all",
    "not",
    "floatBitsToInt",
    "floatBitsToUint",
    "intBitsToFloat",
    "uintBitsToFloat",
    "packHalf2x16",
    "unpackHalf2x16",
    "packDouble2x32",
    "unpackDouble2x32",
    "barrier",
    "memoryBarrier",
    "groupMemoryBarrier",
    "bitCount",
    "findLSB",
    "findMSB",
    "uaddCarry",
    "usubBorrow",
    "umulExtended",
    "imulExtended",
    "bitfieldExtract",
    "bitfieldInsert",
    "bitfieldReverse",
    "noise1",
    "noise2",
    "noise3",
    "noise4",
];

/// The names the generated kernel declares at global scope (`user.comp`, `store.glsl`).
pub const GENERATED: &[&str] = &[
    "pc",
    "tables",
    "tables4",
    "rows",
    "uparams",
    "outv",
    "out4",
    "ParamsBuf",
    "TablesBuf",
    "RoughBuf",
    "OutBuf",
    "Push",
    "Pair",
    "PAIR_WORDS",
    "plane_words",
    "store_pairs",
    "store_vec4x2",
    "TABLE",
    "T",
    "REAL",
    "VEC3",
    "VKB_P",
    "EVAL_DIRS",
    "EVAL_LOCAL_SIZE",
    "OUT_BINDING",
    "OUT_DECL",
    "STORE_GLSL",
    "STORE_PAIRS_DECL",
    "UBO_VEC4S",
    "POINT_LIST",
    "USER_F64",
    "USER_TABLES64",
    "TABLES_SSBO",
    "ROUGH_SSBO",
    "OUT_PARTS",
    "outq",
    "OutBuf_0",
    "OutBuf_1",
    "OutBuf_2",
    "OutBuf_3",
    "outv_0",
    "outv_1",
    "outv_2",
    "outv_3",
    "outq_0",
    "outq_1",
    "outq_2",
    "outq_3",
    "store_vec4x2_0",
    "store_vec4x2_1",
    "store_vec4x2_2",
    "store_vec4x2_3",
    "store_pairs_0",
    "store_pairs_1",
    "store_pairs_2",
    "store_pairs_3",
];

/// Whether `name` is reserved: one of [`KEYWORDS`], [`BUILTIN_FUNCTIONS`] or [`GENERATED`], or
/// starting with one of [`RESERVED_PREFIXES`].
///
/// ```
/// use vkbrdf::model::user::is_reserved;
/// assert!(is_reserved("exp") && is_reserved("pc") && is_reserved("vkb_k") && is_reserved("float"));
/// assert!(!is_reserved("roughness"));
/// ```
pub fn is_reserved(name: &str) -> bool {
    [KEYWORDS, BUILTIN_FUNCTIONS, GENERATED]
        .iter()
        .any(|l| l.contains(&name))
        || RESERVED_PREFIXES.iter().any(|p| name.starts_with(p))
}

/// Prefixes a parameter name may not start with ([`is_reserved`]).
pub const RESERVED_PREFIXES: &[&str] = &["vkb_", "VKB_", "gl_", "u_"];

impl UserBrdf {
    /// Parses a BRDF Explorer file (`path` only names it). A `.glsl` path is a plain GLSL file
    /// whose parameter block sits in comments (`// ::begin parameters` … `// ::end parameters`, or
    /// inside `/* */`); anything else must open with `analytic` (BRDF Explorer's `measured` and
    /// image files are not models).
    ///
    /// ```
    /// use vkbrdf::model::user::{UserBrdf, UserKind};
    /// let text = "analytic\n::begin parameters\nfloat n 1 1000 100\ncolor c .5 .5 .5\nbool on 1\n\
    ///             ::end parameters\n::begin shader\nvec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) \
    ///             { return c * n; }\n::end shader\n";
    /// let b = UserBrdf::parse("mine.brdf", text).unwrap();
    /// assert_eq!(b.params[0].kind, UserKind::Float { min: 1.0, max: 1000.0 });
    /// assert_eq!(b.params[1].default, [0.5, 0.5, 0.5]);
    /// assert_eq!(b.first_line, 8);
    /// assert!(UserBrdf::parse("m.brdf", "measured\n").is_err());
    /// ```
    pub fn parse(path: &str, text: &str) -> Result<UserBrdf> {
        // A byte-order mark (Windows editors write one) is not part of the first line.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if let Some(at) = text.find('\0') {
            let line = text[..at].matches('\n').count() + 1;
            return Err(Error::invalid(format!(
                "{path}:{line}: a NUL byte: the file is binary or corrupt (a BRDF file is text)"
            )));
        }
        if path.ends_with(".glsl") {
            return UserBrdf::parse_glsl(path, text);
        }
        let bad = |line: usize, what: String| Error::invalid(format!("{path}:{line}: {what}"));
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        // The header: the first line that is not blank or a comment.
        let header = lines
            .by_ref()
            .map(|(n, l)| (n, strip_hash(l).trim()))
            .find(|(_, l)| !l.is_empty());
        match header {
            Some((_, "analytic")) => {}
            Some((n, "measured")) | Some((n, "image")) => {
                return Err(bad(
                    n,
                    "a BRDF Explorer measured/image file is not a model: only `analytic` files are (a MERL .binary goes to `compare`)".into(),
                ));
            }
            Some((n, other)) => {
                return Err(bad(
                    n,
                    format!("expected `analytic` as the file's first line, found `{other}`"),
                ));
            }
            None => return Err(Error::invalid(format!("{path}: the file is empty"))),
        }
        let mut params = Vec::new();
        let mut shader: Option<(usize, String)> = None;
        let mut section = None;
        for (n, raw) in lines {
            let l = raw.trim();
            match (section, l) {
                (None, "::begin parameters") => section = Some("parameters"),
                (None, "::begin shader") => {
                    if shader.is_some() {
                        return Err(bad(n, "a second `::begin shader`".into()));
                    }
                    section = Some("shader");
                    shader = Some((n + 1, String::new()));
                }
                (Some("parameters"), "::end parameters") | (Some("shader"), "::end shader") => {
                    section = None
                }
                (Some("parameters"), _) => {
                    if let Some(p) = parse_param(strip_hash(l)).map_err(|e| bad(n, e))? {
                        push_param(&mut params, p).map_err(|e| bad(n, e))?;
                    }
                }
                (Some("shader"), _) => {
                    if let Some((_, s)) = shader.as_mut() {
                        s.push_str(raw);
                        s.push('\n');
                    }
                }
                (None, l) if l.is_empty() || l.starts_with('#') => {}
                (None, l) if l.starts_with("::begin") => {
                    return Err(bad(n, format!("unknown section `{l}`")));
                }
                (None, l) => {
                    return Err(bad(
                        n,
                        format!("`{l}` outside the parameters and shader sections"),
                    ));
                }
                (Some(s), _) => return Err(bad(n, format!("unexpected line in the {s} section"))),
            }
        }
        if let Some(s) = section {
            return Err(Error::invalid(format!(
                "{path}: the {s} section has no `::end {s}`"
            )));
        }
        let (first_line, shader) =
            shader.ok_or_else(|| Error::invalid(format!("{path}: no `::begin shader` section")))?;
        Ok(UserBrdf {
            path: path.to_string(),
            params,
            shader,
            first_line,
        })
    }

    /// A `.glsl` file: the whole file is the shader; parameter lines sit between comment lines
    /// `::begin parameters` and `::end parameters` (each optionally behind `//`).
    fn parse_glsl(path: &str, text: &str) -> Result<UserBrdf> {
        let bad = |line: usize, what: String| Error::invalid(format!("{path}:{line}: {what}"));
        let mut params = Vec::new();
        let mut inside = false;
        for (i, raw) in text.lines().enumerate() {
            let l = raw
                .trim()
                .trim_start_matches("//")
                .trim_start_matches("/*")
                .trim_start_matches('*')
                .trim_end_matches("*/")
                .trim();
            match (inside, l) {
                (false, "::begin parameters") => inside = true,
                (true, "::end parameters") => inside = false,
                (true, l) => {
                    if let Some(p) = parse_param(strip_hash(l)).map_err(|e| bad(i + 1, e))? {
                        push_param(&mut params, p).map_err(|e| bad(i + 1, e))?;
                    }
                }
                _ => {}
            }
        }
        if inside {
            return Err(Error::invalid(format!(
                "{path}: `::begin parameters` has no `::end parameters`"
            )));
        }
        Ok(UserBrdf {
            path: path.to_string(),
            params,
            shader: text.to_string(),
            first_line: 1,
        })
    }

    /// The documented f32-vs-f64 tolerance of the file's own source: 1e-5 when its shader uses
    /// only +, −, ×, ÷ and sqrt, 1e-4 when it calls GLSL's approximate transcendental functions
    /// (exp, log, pow, trigonometry: a few ulp each, times the condition of what follows).
    pub fn tolerance(&self) -> f64 {
        const APPROX: &[&str] = &[
            "exp", "exp2", "log", "log2", "pow", "sin", "cos", "tan", "asin", "acos", "atan",
            "sinh", "cosh", "tanh",
        ];
        let words = self
            .shader
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'));
        if words.into_iter().any(|w| APPROX.contains(&w)) {
            1e-4
        } else {
            1e-5
        }
    }

    /// The parameter called `name`, with a hint at the nearest name when there is none.
    pub fn param(&self, name: &str) -> Result<(usize, &UserParam)> {
        self.params
            .iter()
            .enumerate()
            .find(|(_, p)| p.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.params.iter().map(|p| p.name.as_str()).collect();
                let hint = super::terms::nearest(name, names.iter().copied())
                    .map(|n| format!(" (did you mean `{n}`?)"))
                    .unwrap_or_default();
                Error::invalid(format!(
                    "{} has no parameter `{name}`{hint}; its parameters: {}",
                    self.path,
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ))
            })
    }
}

/// A line with its `#` comment removed.
fn strip_hash(l: &str) -> &str {
    l.split_once('#').map_or(l, |(a, _)| a)
}

fn push_param(params: &mut Vec<UserParam>, p: UserParam) -> std::result::Result<(), String> {
    if params.iter().any(|q| q.name == p.name) {
        return Err(format!("parameter `{}` is declared twice", p.name));
    }
    if params.len() >= MAX_USER_PARAMS {
        return Err(format!("more than {MAX_USER_PARAMS} parameters"));
    }
    params.push(p);
    Ok(())
}

/// One parameter line (`None` for a blank one).
fn parse_param(l: &str) -> std::result::Result<Option<UserParam>, String> {
    let w: Vec<&str> = l.split_whitespace().collect();
    if w.is_empty() {
        return Ok(None);
    }
    let num = |s: &str| -> std::result::Result<f64, String> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{s}` is not a number"))
    };
    let name = |s: &str| -> std::result::Result<String, String> {
        if !is_identifier(s) {
            return Err(format!("`{s}` is not a GLSL identifier"));
        }
        if KEYWORDS.contains(&s) || BUILTIN_FUNCTIONS.contains(&s) || GENERATED.contains(&s) {
            return Err(format!(
                "`{s}` cannot name a parameter: GLSL or the generated kernel reserves it"
            ));
        }
        if let Some(p) = RESERVED_PREFIXES.iter().find(|p| s.starts_with(**p)) {
            return Err(format!(
                "`{s}` cannot name a parameter: names starting with `{p}` are reserved"
            ));
        }
        Ok(s.to_string())
    };
    let p = match (w[0], w.len()) {
        ("float", 5) => {
            let (min, max, def) = (num(w[2])?, num(w[3])?, num(w[4])?);
            if min > max {
                return Err(format!("float {}: MIN {min} is above MAX {max}", w[1]));
            }
            if !(min..=max).contains(&def) {
                return Err(format!(
                    "float {}: DEFAULT {def} is outside its range [{min}, {max}]",
                    w[1]
                ));
            }
            UserParam {
                name: name(w[1])?,
                kind: UserKind::Float { min, max },
                default: vec![def],
            }
        }
        ("color", 5) => {
            let d = vec![num(w[2])?, num(w[3])?, num(w[4])?];
            if d.iter().any(|c| !(0.0..=1.0).contains(c)) {
                return Err(format!(
                    "color {}: DEFAULT {} {} {} is outside [0, 1]",
                    w[1], d[0], d[1], d[2]
                ));
            }
            UserParam {
                name: name(w[1])?,
                kind: UserKind::Color,
                default: d,
            }
        }
        ("bool", 3) => {
            let d = num(w[2])?;
            if d != 0.0 && d != 1.0 {
                return Err(format!("bool {}: DEFAULT must be 0 or 1, not {d}", w[1]));
            }
            UserParam {
                name: name(w[1])?,
                kind: UserKind::Bool,
                default: vec![d],
            }
        }
        ("float", _) => return Err("expected `float NAME MIN MAX DEFAULT`".into()),
        ("color", _) => return Err("expected `color NAME R G B`".into()),
        ("bool", _) => return Err("expected `bool NAME DEFAULT` (0 or 1)".into()),
        (t, _) => {
            return Err(format!(
                "unknown parameter type `{t}` (float, color or bool)"
            ));
        }
    };
    Ok(Some(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "analytic\n# c\n::begin parameters\nfloat a 0 1 .5 # trailing\n\
        bool b 0\n::end parameters\n\n::begin shader\nfloat f() { return 1; }\n::end shader\n";

    #[test]
    fn parses_sections_and_lines() {
        let b = UserBrdf::parse("x.brdf", FILE).unwrap();
        assert_eq!(b.params.len(), 2);
        assert_eq!(b.first_line, 9);
        assert_eq!(b.shader, "float f() { return 1; }\n");
        assert!(b.param("a").is_ok());
        assert!(
            b.param("aa")
                .unwrap_err()
                .to_string()
                .contains("did you mean `a`")
        );
    }

    #[test]
    fn bad_files_say_where() {
        for (text, want) in [
            ("", "empty"),
            ("bsdf\n", "expected `analytic`"),
            (
                "analytic\n::begin parameters\nfloat a 1 0 0\n::end parameters\n",
                "above MAX",
            ),
            (
                "analytic\n::begin parameters\nint a 1\n::end parameters\n",
                "unknown parameter type",
            ),
            (
                "analytic\n::begin parameters\nbool a 2\n::end parameters\n",
                "0 or 1",
            ),
            (
                "analytic\n::begin parameters\nfloat a 0 1 0\nfloat a 0 1 0\n::end parameters\n",
                "twice",
            ),
            (
                "analytic\n::begin parameters\nfloat 1a 0 1 0\n::end parameters\n",
                "identifier",
            ),
            ("analytic\n::begin shader\nx\n", "no `::end shader`"),
            ("analytic\n", "no `::begin shader`"),
        ] {
            let e = UserBrdf::parse("x.brdf", text).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn glsl_files_carry_params_in_comments() {
        let t = "// ::begin parameters\n// float k 0 2 1\n// ::end parameters\nvec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return vec3(k); }\n";
        let b = UserBrdf::parse("x.glsl", t).unwrap();
        assert_eq!(b.params[0].name, "k");
        assert_eq!(b.first_line, 1);
    }

    #[test]
    fn values_are_range_checked() {
        let b = UserBrdf::parse("x.brdf", FILE).unwrap();
        assert!(b.params[0].check(&[2.0], "--set").is_err());
        assert!(b.params[1].check(&[0.5], "--set").is_err());
        assert_eq!(b.params[0].check(&[0.25], "--set").unwrap(), [0.25]);
    }
}
