//! GLSL sources embedded in the binary and compiled at run time with shaderc: `#include`s resolve
//! against the embedded tree (relative to the including file), and each variant gets its `#define`
//! preamble generated from the Rust enums.

use crate::error::{Error, Result};

/// Every shader source, by path relative to `shaders/`.
pub const SOURCES: &[(&str, &str)] = &[
    (
        "brdf/common.glsl",
        include_str!("../../shaders/brdf/common.glsl"),
    ),
    (
        "brdf/geometry.glsl",
        include_str!("../../shaders/brdf/geometry.glsl"),
    ),
    ("brdf/ndf.glsl", include_str!("../../shaders/brdf/ndf.glsl")),
    (
        "brdf/visibility.glsl",
        include_str!("../../shaders/brdf/visibility.glsl"),
    ),
    (
        "brdf/fresnel.glsl",
        include_str!("../../shaders/brdf/fresnel.glsl"),
    ),
    (
        "brdf/diffuse.glsl",
        include_str!("../../shaders/brdf/diffuse.glsl"),
    ),
    (
        "brdf/phong.glsl",
        include_str!("../../shaders/brdf/phong.glsl"),
    ),
    ("brdf/lut.glsl", include_str!("../../shaders/brdf/lut.glsl")),
    (
        "brdf/multiscatter.glsl",
        include_str!("../../shaders/brdf/multiscatter.glsl"),
    ),
    (
        "brdf/brdf.glsl",
        include_str!("../../shaders/brdf/brdf.glsl"),
    ),
    ("store.glsl", include_str!("../../shaders/store.glsl")),
    ("eval.comp", include_str!("../../shaders/eval.comp")),
    ("probe.comp", include_str!("../../shaders/probe.comp")),
    ("albedo.comp", include_str!("../../shaders/albedo.comp")),
    ("eval64.comp", include_str!("../../shaders/eval64.comp")),
    (
        "roofline_fma.comp",
        include_str!("../../shaders/roofline_fma.comp"),
    ),
    (
        "roofline_write.comp",
        include_str!("../../shaders/roofline_write.comp"),
    ),
    (
        "bench_lambert.comp",
        include_str!("../../shaders/bench_lambert.comp"),
    ),
];

fn source(path: &str) -> Option<&'static str> {
    SOURCES.iter().find(|(p, _)| *p == path).map(|(_, s)| *s)
}

/// Joins an include name to the directory of the including file, resolving `..`.
fn resolve(requester: &str, name: &str) -> String {
    let mut parts: Vec<&str> = requester.split('/').collect();
    parts.pop();
    for seg in name.split('/') {
        match seg {
            ".." => {
                parts.pop();
            }
            "." | "" => {}
            s => parts.push(s),
        }
    }
    parts.join("/")
}

/// Compiles `entry` (a path in [`SOURCES`]) with `defines` inserted after `#version`.
/// Targets Vulkan 1.2 (1.3 would emit LocalSizeId, which needs maintenance4).
pub fn compile(entry: &str, defines: &str, variant: &str) -> Result<Vec<u32>> {
    compile_with(entry, defines, variant, true)
}

/// [`compile`] with the optimizer on or off (off keeps OpName debug names, which tests read).
pub fn compile_with(entry: &str, defines: &str, variant: &str, optimize: bool) -> Result<Vec<u32>> {
    let err = |log: String| Error::Shader {
        name: entry.to_string(),
        variant: variant.to_string(),
        log: log.replace('\n', " | "),
    };
    let src = source(entry).ok_or_else(|| err("no such embedded shader".into()))?;
    let (version, body) = src
        .split_once('\n')
        .ok_or_else(|| err("empty shader".into()))?;
    let full = format!("{version}\n{defines}#line 2\n{body}");
    // The whole embedded source tree is part of the key, so an edited include invalidates it.
    let tree: String = SOURCES.iter().map(|(p, s)| format!("{p}\n{s}")).collect();
    let cache_key = format!("{entry}|{optimize}|{tree}");
    if let Some(words) = crate::cache::load_spirv(&cache_key, &full) {
        return Ok(words);
    }
    let compiler = shaderc::Compiler::new().map_err(|e| err(e.to_string()))?;
    let mut opts = shaderc::CompileOptions::new().map_err(|e| err(e.to_string()))?;
    opts.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_2 as u32,
    );
    opts.set_optimization_level(if optimize {
        shaderc::OptimizationLevel::Performance
    } else {
        shaderc::OptimizationLevel::Zero
    });
    opts.set_include_callback(|name, _ty, requester, _depth| {
        let path = resolve(requester, name);
        source(&path)
            .map(|content| shaderc::ResolvedInclude {
                resolved_name: path.clone(),
                content: content.to_string(),
            })
            .ok_or_else(|| format!("cannot resolve #include \"{name}\" from {requester}"))
    });
    let art = compiler
        .compile_into_spirv(
            &full,
            shaderc::ShaderKind::Compute,
            entry,
            "main",
            Some(&opts),
        )
        .map_err(|e| err(e.to_string()))?;
    let words = art.as_binary().to_vec();
    crate::cache::store_spirv(&cache_key, &full, &words);
    Ok(words)
}

/// Names of the functions defined in a SPIR-V module (from its OpName debug names, so compile with
/// `compile_with(…, false)`): what a variant's code actually contains.
pub fn function_names(spirv: &[u32]) -> Result<Vec<String>> {
    use rspirv::dr::Operand;
    use rspirv::spirv::Op;
    let module = rspirv::dr::load_words(spirv).map_err(|e| Error::Shader {
        name: "spirv".into(),
        variant: String::new(),
        log: e.to_string(),
    })?;
    let funcs: std::collections::HashSet<u32> = module
        .functions
        .iter()
        .filter_map(|f| f.def.as_ref()?.result_id)
        .collect();
    let mut names: Vec<String> = module
        .debug_names
        .iter()
        .filter(|i| i.class.opcode == Op::Name)
        .filter_map(|i| match (i.operands.first(), i.operands.get(1)) {
            (Some(Operand::IdRef(id)), Some(Operand::LiteralString(n))) if funcs.contains(id) => {
                // glslang mangles as name(args: keep the name.
                Some(n.split('(').next().unwrap_or(n).to_string())
            }
            _ => None,
        })
        .collect();
    names.sort();
    names.dedup();
    Ok(names)
}

#[cfg(test)]
mod tests {
    #[test]
    fn include_paths_resolve_relative_to_the_includer() {
        assert_eq!(
            super::resolve("eval.comp", "brdf/brdf.glsl"),
            "brdf/brdf.glsl"
        );
        assert_eq!(
            super::resolve("brdf/brdf.glsl", "common.glsl"),
            "brdf/common.glsl"
        );
        assert_eq!(super::resolve("brdf/x.glsl", "../eval.comp"), "eval.comp");
    }
}
