//! GLSL sources embedded in the binary and compiled at run time with shaderc: `#include`s resolve
//! against the embedded tree (relative to the including file), and each variant gets its `#define`
//! preamble built by [`Preamble`], the one place `#define`s come from.

pub mod cache;
pub mod preamble;
pub mod reflect;
pub mod user;

pub use cache::SpirvCache;
pub use preamble::Preamble;
pub use reflect::{Interface, function_names, interface, struct_offsets};

use crate::error::{Error, Result};

/// Every shader source, by path relative to `shaders/`.
pub(crate) const SOURCES: &[(&str, &str)] = &[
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
    (
        "brdf/ward.glsl",
        include_str!("../../shaders/brdf/ward.glsl"),
    ),
    ("brdf/lut.glsl", include_str!("../../shaders/brdf/lut.glsl")),
    ("brdf/dfg.glsl", include_str!("../../shaders/brdf/dfg.glsl")),
    (
        "brdf/sample.glsl",
        include_str!("../../shaders/brdf/sample.glsl"),
    ),
    (
        "brdf/multiscatter.glsl",
        include_str!("../../shaders/brdf/multiscatter.glsl"),
    ),
    (
        "brdf/brdf.glsl",
        include_str!("../../shaders/brdf/brdf.glsl"),
    ),
    ("store.glsl", include_str!("../../shaders/store.glsl")),
    ("cell.glsl", include_str!("../../shaders/cell.glsl")),
    ("eval.comp", include_str!("../../shaders/eval.comp")),
    ("probe.comp", include_str!("../../shaders/probe.comp")),
    ("albedo.comp", include_str!("../../shaders/albedo.comp")),
    ("chi2.comp", include_str!("../../shaders/chi2.comp")),
    ("dfg.comp", include_str!("../../shaders/dfg.comp")),
    (
        "albedo_quad.comp",
        include_str!("../../shaders/albedo_quad.comp"),
    ),
    ("user.comp", include_str!("../../shaders/user.comp")),
    (
        "measured/common.glsl",
        include_str!("../../shaders/measured/common.glsl"),
    ),
    (
        "measured/rgl.glsl",
        include_str!("../../shaders/measured/rgl.glsl"),
    ),
    (
        "measured/merl.glsl",
        include_str!("../../shaders/measured/merl.glsl"),
    ),
    (
        "catalogue64.comp",
        include_str!("../../shaders/catalogue64.comp"),
    ),
    ("math64.glsl", include_str!("../../shaders/math64.glsl")),
    ("math64.comp", include_str!("../../shaders/math64.comp")),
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

/// The key of `entry` compiled with `preamble` (optimised or not) in the SPIR-V cache: a hash of
/// the crate version, the whole embedded source tree (an edited include invalidates it), the entry
/// and the full preamble.
pub(crate) fn module_key(entry: &str, preamble: &Preamble, optimize: bool) -> u64 {
    let tree: String = SOURCES.iter().map(|(p, s)| format!("{p}\n{s}")).collect();
    cache::key_hash(&[
        entry.as_bytes(),
        &[u8::from(optimize)],
        tree.as_bytes(),
        preamble.identity().as_bytes(),
        // What a user variant is checked against before it is cached: a module cached under an
        // older check is not trusted.
        USER_KERNEL_BLOCKS.join(",").as_bytes(),
    ])
}

/// Compiles `entry` (a path of the embedded `shaders/` tree) with `preamble` inserted after `#version`, through
/// `cache` when given; `label` names the variant in a compile error. Targets Vulkan 1.2 (1.3 would
/// emit LocalSizeId, which needs maintenance4). The optimiser off keeps OpName debug names, which
/// [`function_names`] reads.
pub fn compile(
    entry: &str,
    preamble: &Preamble,
    label: &str,
    optimize: bool,
    cache: Option<&SpirvCache>,
) -> Result<Vec<u32>> {
    let err = |log: String| Error::Shader {
        name: entry.to_string(),
        variant: label.to_string(),
        log: log.replace('\n', " | "),
    };
    let src = source(entry).ok_or_else(|| err("no such embedded shader".into()))?;
    let (version, body) = src
        .split_once('\n')
        .ok_or_else(|| err("empty shader".into()))?;
    let key = module_key(entry, preamble, optimize);
    if let Some(words) = cache.and_then(|c| c.load(key)) {
        return Ok(words);
    }
    let full = format!("{version}\n{}#line 2\n{body}", preamble.text());
    let words = if preamble.source_text(user::USER_INCLUDE).is_some() {
        // A user file: compiled in a child process whose memory and time are bounded, so no
        // input grows this process without end or overflows its stack. The child is forked
        // while no other thread is inside the compiler: a lock glslang held at the fork would
        // stay held in the child, whose compile would then wait on it until killed.
        let _alone = compiler_turn();
        let bytes = crate::vk::child::isolated(USER_COMPILE_LIMITS, || {
            match user_compile(entry, &full, preamble, optimize) {
                Ok(w) => std::iter::once(0u8)
                    .chain(w.iter().flat_map(|x| x.to_le_bytes()))
                    .collect(),
                Err(log) => std::iter::once(1u8).chain(log.into_bytes()).collect(),
            }
        })
        .map_err(|f| {
            err(format!(
                "the compiler {f} (at most {} MiB and {} s per compile)",
                USER_COMPILE_LIMITS.memory_bytes >> 20,
                USER_COMPILE_LIMITS.seconds
            ))
        })?;
        match bytes.split_first() {
            Some((0, w)) if w.len() % 4 == 0 => w
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
            Some((1, log)) => return Err(err(String::from_utf8_lossy(log).into_owned())),
            _ => {
                return Err(err(
                    "the compiler's child process gave a malformed result".into()
                ));
            }
        }
    } else {
        let _turn = compiler_turn();
        shaderc_compile(entry, &full, preamble, optimize).map_err(err)?
    };
    if let Some(c) = cache {
        c.store(key, &words);
    }
    Ok(words)
}

/// Held by every compile in this process and across a user compile's child: no child is forked
/// while another thread holds one of glslang's locks.
fn compiler_turn() -> std::sync::MutexGuard<'static, ()> {
    static COMPILER: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // A compile that panicked leaves nothing to repair: the lock guards no data.
    COMPILER.lock().unwrap_or_else(|e| e.into_inner())
}

/// What compiling one user file may use: 2 GiB beyond what the process holds, 30 s of processor
/// time, and a 512 MiB stack (glslang walks an expression's tree recursively: a sum of 10⁵ terms).
pub const USER_COMPILE_LIMITS: crate::vk::child::Limits = crate::vk::child::Limits {
    memory_bytes: 2 << 30,
    seconds: 30,
    stack_bytes: 512 << 20,
};

/// The blocks the user kernel itself declares (`user.comp`, `store.glsl`): a user file declares
/// none of its own.
const USER_KERNEL_BLOCKS: &[&str] = &["ParamsBuf", "TablesBuf", "RoughBuf", "OutBuf*", "Push"];

/// A user variant: compiled first without the optimiser, whose debug names show every resource
/// the file declares (refused: the host binds none of them, and a driver reading through a
/// descriptor that is not there crashes), then as asked.
fn user_compile(
    entry: &str,
    full: &str,
    preamble: &Preamble,
    optimize: bool,
) -> std::result::Result<Vec<u32>, String> {
    let plain = shaderc_compile(entry, full, preamble, false)?;
    let foreign =
        reflect::foreign_declarations(&plain, USER_KERNEL_BLOCKS).map_err(|e| e.to_string())?;
    if let Some((name, what)) = foreign.first() {
        return Err(format!("{}: `{name}` ({what})", reflect::FOREIGN));
    }
    if optimize {
        shaderc_compile(entry, full, preamble, true)
    } else {
        Ok(plain)
    }
}

/// shaderc on the full source (`#version`, preamble, body); the compiler's log on failure.
fn shaderc_compile(
    entry: &str,
    full: &str,
    preamble: &Preamble,
    optimize: bool,
) -> std::result::Result<Vec<u32>, String> {
    let compiler = shaderc::Compiler::new().map_err(|e| e.to_string())?;
    let mut opts = shaderc::CompileOptions::new().map_err(|e| e.to_string())?;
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
        if requester.starts_with("user/") {
            // A user file is compiled on its own: what it includes would be the kernel's sources
            // (or itself, without end).
            return Err(format!(
                "#include \"{name}\": a user file cannot include other files (it is compiled on its own; put helpers in the file)"
            ));
        }
        if let Some(text) = preamble.source_text(name) {
            return Ok(shaderc::ResolvedInclude {
                resolved_name: name.to_string(),
                content: text.to_string(),
            });
        }
        let path = resolve(requester, name);
        // The catalogue's f64 build: its terms promoted as a user file's are.
        let f64_terms = preamble.defines("VKB_F64_TERMS") && path.starts_with("brdf/");
        source(&path)
            .map(|content| shaderc::ResolvedInclude {
                resolved_name: path.clone(),
                content: if f64_terms {
                    user::promote_f64(content)
                } else {
                    content.to_string()
                },
            })
            .ok_or_else(|| format!("cannot resolve #include \"{name}\" from {requester}"))
    });
    let art = compiler
        .compile_into_spirv(
            full,
            shaderc::ShaderKind::Compute,
            entry,
            "main",
            Some(&opts),
        )
        .map_err(|e| e.to_string())?;
    Ok(art.as_binary().to_vec())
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
