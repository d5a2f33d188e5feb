//! Rust Pod structs have exactly the std430 layout glslang gives the GLSL blocks: member offsets are
//! read from the compiled SPIR-V (OpMemberDecorate Offset) and compared with `offset_of!`.

use std::collections::HashMap;
use std::mem::{offset_of, size_of};

use rspirv::dr::Operand;
use rspirv::spirv::{Decoration, Op};
use vkbrdf::eval::DispatchPush;
use vkbrdf::model::{GpuParams, Model};

/// Member offsets of every named struct in a SPIR-V module.
fn struct_offsets(words: &[u32]) -> HashMap<String, Vec<u32>> {
    let module = rspirv::dr::load_words(words).unwrap();
    let mut names = HashMap::new();
    for i in &module.debug_names {
        if i.class.opcode == Op::Name {
            if let (Some(Operand::IdRef(id)), Some(Operand::LiteralString(n))) =
                (i.operands.first(), i.operands.get(1))
            {
                names.insert(*id, n.clone());
            }
        }
    }
    let mut offsets: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for a in &module.annotations {
        if a.class.opcode == Op::MemberDecorate {
            if let [
                Operand::IdRef(id),
                Operand::LiteralBit32(m),
                Operand::Decoration(Decoration::Offset),
                Operand::LiteralBit32(off),
            ] = a.operands.as_slice()
            {
                offsets.entry(*id).or_default().push((*m, *off));
            }
        }
    }
    offsets
        .into_iter()
        .filter_map(|(id, mut v)| {
            v.sort();
            names
                .get(&id)
                .map(|n| (n.clone(), v.into_iter().map(|x| x.1).collect()))
        })
        .collect()
}

#[test]
fn params_and_push_blocks_match_std430() {
    let key = Model::preset("ue4").unwrap().variant_key();
    let spirv = vkbrdf::shader::compile_with(
        "eval.comp",
        &vkbrdf::eval::eval_defines(&key),
        "layout-test",
        false,
    )
    .unwrap();
    let s = struct_offsets(&spirv);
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
        offset_of!(GpuParams, pad0),
    ];
    assert_eq!(params.iter().map(|&o| o as usize).collect::<Vec<_>>(), rust);
    assert_eq!(size_of::<GpuParams>(), 112);
    let push = s.get("Push").expect("Push block in SPIR-V");
    let rust = [
        offset_of!(DispatchPush, dir_offset),
        offset_of!(DispatchPush, dir_count),
        offset_of!(DispatchPush, rough_offset),
        offset_of!(DispatchPush, rough_count),
        offset_of!(DispatchPush, n_ti),
        offset_of!(DispatchPush, n_to),
        offset_of!(DispatchPush, n_phi),
        offset_of!(DispatchPush, row_invocations),
    ];
    assert_eq!(push.iter().map(|&o| o as usize).collect::<Vec<_>>(), rust);
    let rough = s.get("Rough").expect("Rough struct in SPIR-V");
    assert_eq!(rough, &vec![0, 4, 8, 12], "Rough is [f32; 4] on the host");
}
