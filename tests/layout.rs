//! Rust Pod structs have exactly the std430 layout glslang gives the GLSL blocks: member offsets are
//! read from the compiled SPIR-V (OpMemberDecorate Offset) and compared with `offset_of!`, for the
//! parameter block and for every kernel's push block; every kernel's reflected interface fits its
//! `KernelSpec`.

use std::mem::{offset_of, size_of};

use vkbrdf::engine::tuning::variant_preamble;
use vkbrdf::kernels::{
    self, AlbedoPush, AlbedoQuadPush, Chi2Push, DfgPush, EvalPush, FmaPush, KernelSpec, ProbePush,
    WritePush,
};
use vkbrdf::model::{GpuParams, Model};
use vkbrdf::shader::{Preamble, compile, interface, struct_offsets};
use vkbrdf::vk::Binding;

/// A kernel compiled for the tests: unoptimised (names kept) for the offsets, optimised for the
/// interface the pipeline layout is built from.
fn compiled(spec: &KernelSpec, optimize: bool) -> Vec<u32> {
    let key = Model::preset("ue4").unwrap().variant_key();
    let preamble = match spec.entry {
        "probe.comp" | "roofline_fma.comp" | "chi2.comp" | "math64.comp" => Preamble::new(),
        "catalogue64.comp" => Preamble::for_variant(&key).flag("VKB_F64_TERMS", true),
        // A user file's kernel, with a small file's translated source.
        "user.comp" => {
            let m = vkbrdf::io::brdf::from_text(
                "layout.brdf",
                "analytic\n::begin parameters\nfloat k 0 1 0.5\n::end parameters\n::begin shader\n\
                 vec3 BRDF(vec3 L, vec3 V, vec3 N, vec3 X, vec3 Y) { return vec3(k * dot(N, L)); }\n\
                 ::end shader\n",
            )
            .unwrap();
            vkbrdf::Material::new(&m)
                .unwrap()
                .preamble(vkbrdf::shader::user::Precision::F32)
                .with(&variant_preamble(&key))
        }
        "roofline_write.comp" => {
            vkbrdf::engine::tuning::store_preamble(vkbrdf::engine::OutputStores::Vec4)
        }
        _ => variant_preamble(&key),
    };
    compile(spec.entry, &preamble, "layout-test", optimize, None).unwrap()
}

/// The push block's member offsets in `spec`'s SPIR-V.
fn push_offsets(spec: &KernelSpec) -> Vec<usize> {
    let s = struct_offsets(&compiled(spec, false)).unwrap();
    s.get("Push")
        .unwrap_or_else(|| panic!("{}: no Push block", spec.entry))
        .iter()
        .map(|&o| o as usize)
        .collect()
}

#[test]
fn params_and_rough_blocks_match_std430() {
    let s = struct_offsets(&compiled(&kernels::EVAL, false)).unwrap();
    let params = s.get("Params").expect("Params struct in SPIR-V");
    let rust = [
        offset_of!(GpuParams, albedo),
        offset_of!(GpuParams, f0),
        offset_of!(GpuParams, specular),
        offset_of!(GpuParams, eta),
        offset_of!(GpuParams, k),
        offset_of!(GpuParams, f90),
        offset_of!(GpuParams, metallic),
        offset_of!(GpuParams, ior),
        offset_of!(GpuParams, exponent),
        offset_of!(GpuParams, gamma),
        offset_of!(GpuParams, oren_nayar_l2),
        offset_of!(GpuParams, blinn_norm),
        offset_of!(GpuParams, sampler_id),
        offset_of!(GpuParams, aniso),
        offset_of!(GpuParams, alpha_xy),
    ];
    assert_eq!(params.iter().map(|&o| o as usize).collect::<Vec<_>>(), rust);
    assert_eq!(size_of::<GpuParams>(), 144);
    let rough = s.get("Rough").expect("Rough struct in SPIR-V");
    assert_eq!(rough, &vec![0, 4, 8, 12], "Rough is [f32; 4] on the host");
}

#[test]
fn every_push_block_matches_its_pod() {
    let eval = vec![
        offset_of!(EvalPush, dir_offset),
        offset_of!(EvalPush, dir_count),
        offset_of!(EvalPush, rough_offset),
        offset_of!(EvalPush, rough_count),
        offset_of!(EvalPush, n_ti),
        offset_of!(EvalPush, n_to),
        offset_of!(EvalPush, n_phi),
        offset_of!(EvalPush, row_invocations),
    ];
    for spec in [
        kernels::EVAL,
        kernels::BENCH_LAMBERT,
        kernels::CATALOGUE64,
        kernels::USER,
    ] {
        assert_eq!(push_offsets(&spec), eval, "{}", spec.entry);
    }
    let albedo = vec![
        offset_of!(AlbedoPush, n_mu),
        offset_of!(AlbedoPush, n_rough),
        offset_of!(AlbedoPush, replicas),
        offset_of!(AlbedoPush, samples),
        offset_of!(AlbedoPush, row_invocations),
        offset_of!(AlbedoPush, seed),
        offset_of!(AlbedoPush, parts),
        offset_of!(AlbedoPush, id_offset),
        offset_of!(AlbedoPush, count),
    ];
    assert_eq!(push_offsets(&kernels::ALBEDO), albedo);
    let probe = vec![
        offset_of!(ProbePush, count),
        offset_of!(ProbePush, row_invocations),
        offset_of!(ProbePush, term),
    ];
    assert_eq!(push_offsets(&kernels::PROBE), probe);
    let fma = vec![
        offset_of!(FmaPush, count),
        offset_of!(FmaPush, row_invocations),
        offset_of!(FmaPush, iters),
    ];
    assert_eq!(push_offsets(&kernels::ROOFLINE_FMA), fma);
    let write = vec![
        offset_of!(WritePush, count),
        offset_of!(WritePush, row_invocations),
        offset_of!(WritePush, per),
    ];
    assert_eq!(push_offsets(&kernels::ROOFLINE_WRITE), write);
    let chi2 = vec![
        offset_of!(Chi2Push, v_alpha),
        offset_of!(Chi2Push, count),
        offset_of!(Chi2Push, row_invocations),
        offset_of!(Chi2Push, per),
        offset_of!(Chi2Push, first),
        offset_of!(Chi2Push, seed),
        offset_of!(Chi2Push, which),
        offset_of!(Chi2Push, res_cos),
        offset_of!(Chi2Push, res_phi),
        offset_of!(Chi2Push, second),
        offset_of!(Chi2Push, third),
    ];
    assert_eq!(push_offsets(&kernels::CHI2), chi2);
    let dfg = vec![
        offset_of!(DfgPush, n_mu),
        offset_of!(DfgPush, n_r),
        offset_of!(DfgPush, panels),
        offset_of!(DfgPush, count),
        offset_of!(DfgPush, row_invocations),
        offset_of!(DfgPush, first),
    ];
    assert_eq!(push_offsets(&kernels::DFG), dfg);
    let quad = vec![
        offset_of!(AlbedoQuadPush, n_mu),
        offset_of!(AlbedoQuadPush, n_rough),
        offset_of!(AlbedoQuadPush, panels),
        offset_of!(AlbedoQuadPush, count),
        offset_of!(AlbedoQuadPush, row_invocations),
        offset_of!(AlbedoQuadPush, first),
    ];
    assert_eq!(push_offsets(&kernels::ALBEDO_QUAD), quad);
}

#[test]
fn every_kernel_interface_fits_its_spec() {
    for spec in kernels::ALL.into_iter().chain([kernels::USER]) {
        let words = compiled(&spec, true);
        let iface = interface(&words).unwrap();
        assert_eq!(iface.push_size, spec.push_size, "{}", spec.entry);
        assert!(
            iface.bindings.iter().all(|&(b, _)| b < spec.bindings),
            "{}: {:?}",
            spec.entry,
            iface.bindings
        );
        let layout = spec.layout(&words, spec.bindings).unwrap();
        assert_eq!(layout.len(), spec.bindings as usize);
    }
    // eval.comp's params are a uniform block; its output a storage buffer.
    let layout = kernels::EVAL
        .layout(&compiled(&kernels::EVAL, true), 5)
        .unwrap();
    assert_eq!(layout[0], Binding::Uniform);
    assert_eq!(layout[3], Binding::Storage);
    // A spec whose Rust push block is smaller than the shader's is refused, as is a host that
    // binds fewer buffers than the module uses.
    let small = KernelSpec {
        push_size: 4,
        ..kernels::EVAL
    };
    assert!(small.layout(&compiled(&kernels::EVAL, true), 5).is_err());
    let few = KernelSpec {
        bindings: 2,
        ..kernels::EVAL
    };
    assert!(few.layout(&compiled(&kernels::EVAL, true), 2).is_err());
}
