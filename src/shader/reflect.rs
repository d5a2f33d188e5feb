//! What a compiled module declares, read back from its SPIR-V: the set-0 buffer bindings with their
//! kind, the push-constant block's size, and the functions it defines. The pipeline layout is built
//! from this, so the host never restates a shader's interface by hand.

use std::collections::HashMap;

use rspirv::dr::{Module, Operand};
use rspirv::spirv::{Decoration, Op, StorageClass};

use crate::error::{Error, Result};
use crate::vk::Binding;

/// A module's resource interface.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Interface {
    /// `(binding, kind)` of every set-0 buffer the module uses, sorted by binding.
    pub bindings: Vec<(u32, Binding)>,
    /// Bytes of the push-constant block (0 without one).
    pub push_size: u32,
}

fn load(spirv: &[u32]) -> Result<Module> {
    rspirv::dr::load_words(spirv).map_err(|e| Error::Shader {
        name: "spirv".into(),
        variant: String::new(),
        log: e.to_string(),
    })
}

fn bad(what: String) -> Error {
    Error::Shader {
        name: "spirv".into(),
        variant: String::new(),
        log: what,
    }
}

/// Sizes of the scalar, vector, array and struct types a std430/std140 block uses, by id.
fn type_size(module: &Module, offsets: &HashMap<u32, Vec<(u32, u32)>>, id: u32) -> Option<u32> {
    let ty = module
        .types_global_values
        .iter()
        .find(|i| i.result_id == Some(id))?;
    let lit = |k: usize| match ty.operands.get(k) {
        Some(Operand::LiteralBit32(v)) => Some(*v),
        _ => None,
    };
    let idref = |k: usize| match ty.operands.get(k) {
        Some(Operand::IdRef(v)) => Some(*v),
        _ => None,
    };
    match ty.class.opcode {
        Op::TypeInt | Op::TypeFloat => Some(lit(0)? / 8),
        Op::TypeBool => Some(4),
        Op::TypeVector | Op::TypeMatrix => Some(type_size(module, offsets, idref(0)?)? * lit(1)?),
        Op::TypeArray => {
            let len_id = idref(1)?;
            let len = module
                .types_global_values
                .iter()
                .find(|i| i.result_id == Some(len_id))
                .and_then(|c| match c.operands.first() {
                    Some(Operand::LiteralBit32(v)) => Some(*v),
                    _ => None,
                })?;
            let stride = module
                .annotations
                .iter()
                .find_map(|a| match a.operands.as_slice() {
                    [
                        Operand::IdRef(t),
                        Operand::Decoration(Decoration::ArrayStride),
                        Operand::LiteralBit32(s),
                    ] if *t == id => Some(*s),
                    _ => None,
                })
                .or_else(|| type_size(module, offsets, idref(0)?))?;
            Some(stride * len)
        }
        Op::TypeStruct => {
            let members: Vec<u32> = ty
                .operands
                .iter()
                .filter_map(|o| match o {
                    Operand::IdRef(m) => Some(*m),
                    _ => None,
                })
                .collect();
            let offs = offsets.get(&id)?;
            members
                .iter()
                .enumerate()
                .map(|(k, &m)| {
                    let off = offs.iter().find(|(mi, _)| *mi == k as u32)?.1;
                    Some(off + type_size(module, offsets, m)?)
                })
                .try_fold(0u32, |acc, end| end.map(|e| acc.max(e)))
        }
        _ => None,
    }
}

/// The module's debug names by id (empty where the optimiser stripped them).
fn debug_names(module: &Module) -> HashMap<u32, String> {
    module
        .debug_names
        .iter()
        .filter(|i| i.class.opcode == Op::Name)
        .filter_map(|i| match i.operands.as_slice() {
            [Operand::IdRef(id), Operand::LiteralString(n)] => Some((*id, n.clone())),
            _ => None,
        })
        .collect()
}

/// The module's global variables as (id, storage class, pointee type id).
fn global_variables(module: &Module) -> Vec<(u32, StorageClass, u32)> {
    // Pointer type id → (storage class, pointee).
    let pointers: HashMap<u32, (StorageClass, u32)> = module
        .types_global_values
        .iter()
        .filter(|i| i.class.opcode == Op::TypePointer)
        .filter_map(|i| match (i.result_id, i.operands.as_slice()) {
            (Some(id), [Operand::StorageClass(sc), Operand::IdRef(t)]) => Some((id, (*sc, *t))),
            _ => None,
        })
        .collect();
    module
        .types_global_values
        .iter()
        .filter(|i| i.class.opcode == Op::Variable)
        .filter_map(|v| {
            let &(sc, pointee) = pointers.get(&v.result_type?)?;
            Some((v.result_id?, sc, pointee))
        })
        .collect()
}

/// The resources a module declares beyond the blocks named in `allowed` (their struct types'
/// names; `NAME*` allows every name that starts with NAME): every sampler, image, shared array
/// and other buffer or push block, as `(name, what)`. Read from a module compiled without the
/// optimiser, whose debug names say what each is, so a declaration counts whether or not the code
/// uses it.
pub fn foreign_declarations(
    spirv: &[u32],
    allowed: &[&str],
) -> Result<Vec<(String, &'static str)>> {
    let module = load(spirv)?;
    let names = debug_names(&module);
    let mut out = Vec::new();
    for (id, sc, pointee) in global_variables(&module) {
        let name = || {
            names
                .get(&id)
                .filter(|n| !n.is_empty())
                .or_else(|| names.get(&pointee))
                .cloned()
                .unwrap_or_else(|| format!("%{id}"))
        };
        let what = match sc {
            StorageClass::UniformConstant | StorageClass::Image => "a sampler or image",
            StorageClass::Workgroup => "shared memory",
            StorageClass::Uniform | StorageClass::StorageBuffer | StorageClass::PushConstant => {
                let block = names.get(&pointee).map_or("", String::as_str);
                let ok = |a: &&str| match a.strip_suffix('*') {
                    Some(prefix) => block.starts_with(prefix),
                    None => *a == block,
                };
                if allowed.iter().any(ok) {
                    continue;
                }
                if sc == StorageClass::PushConstant {
                    "a push-constant block"
                } else {
                    "a buffer"
                }
            }
            _ => continue,
        };
        out.push((name(), what));
    }
    Ok(out)
}

/// How [`interface`] begins the message of a module that declares what the host does not bind.
pub const FOREIGN: &str = "declares a resource the host does not bind";

/// The set-0 bindings and push-constant size of a compute module. Only what the module uses is
/// there: the optimiser removes a buffer no code reads.
pub fn interface(spirv: &[u32]) -> Result<Interface> {
    let module = load(spirv)?;
    let mut binding: HashMap<u32, u32> = HashMap::new();
    let mut set: HashMap<u32, u32> = HashMap::new();
    let mut block: HashMap<u32, Decoration> = HashMap::new();
    let mut offsets: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for a in &module.annotations {
        match (a.class.opcode, a.operands.as_slice()) {
            (
                Op::Decorate,
                [
                    Operand::IdRef(id),
                    Operand::Decoration(Decoration::Binding),
                    Operand::LiteralBit32(b),
                ],
            ) => {
                binding.insert(*id, *b);
            }
            (
                Op::Decorate,
                [
                    Operand::IdRef(id),
                    Operand::Decoration(Decoration::DescriptorSet),
                    Operand::LiteralBit32(s),
                ],
            ) => {
                set.insert(*id, *s);
            }
            (
                Op::Decorate,
                [
                    Operand::IdRef(id),
                    Operand::Decoration(d @ (Decoration::Block | Decoration::BufferBlock)),
                ],
            ) => {
                block.insert(*id, *d);
            }
            (
                Op::MemberDecorate,
                [
                    Operand::IdRef(id),
                    Operand::LiteralBit32(m),
                    Operand::Decoration(Decoration::Offset),
                    Operand::LiteralBit32(off),
                ],
            ) => offsets.entry(*id).or_default().push((*m, *off)),
            _ => {}
        }
    }
    // Debug names, where the module kept them: what an error names a variable by.
    let names = debug_names(&module);
    let name_of = |id: u32| {
        names
            .get(&id)
            .filter(|n| !n.is_empty())
            .map_or_else(|| format!("%{id}"), |n| format!("`{n}`"))
    };
    let mut out = Interface::default();
    for (id, sc, pointee) in global_variables(&module) {
        match sc {
            // What the host never binds: a driver would read through a descriptor that is not
            // there (lavapipe crashes), so such a module is refused before it reaches the driver.
            StorageClass::UniformConstant | StorageClass::Image | StorageClass::Workgroup => {
                return Err(bad(format!(
                    "{FOREIGN}: {} ({})",
                    name_of(id),
                    match sc {
                        StorageClass::Workgroup => "shared memory",
                        _ => "a sampler, image or other opaque uniform",
                    }
                )));
            }
            StorageClass::PushConstant => {
                if out.push_size > 0 {
                    return Err(bad(format!(
                        "{FOREIGN}: {} (a second push-constant block)",
                        name_of(id)
                    )));
                }
                out.push_size = type_size(&module, &offsets, pointee)
                    .ok_or_else(|| bad("push-constant block of unknown size".into()))?;
            }
            StorageClass::StorageBuffer | StorageClass::Uniform => {
                if set.get(&id).copied().unwrap_or(0) != 0 {
                    return Err(bad(format!("variable {id} is outside descriptor set 0")));
                }
                let b = *binding
                    .get(&id)
                    .ok_or_else(|| bad(format!("buffer variable {id} has no binding")))?;
                if out.bindings.iter().any(|(x, _)| *x == b) {
                    return Err(bad(format!(
                        "{FOREIGN}: {} declares binding {b} a second time",
                        name_of(id)
                    )));
                }
                let kind = match (sc, block.get(&pointee)) {
                    (StorageClass::Uniform, Some(Decoration::Block)) => Binding::Uniform,
                    _ => Binding::Storage,
                };
                out.bindings.push((b, kind));
            }
            _ => {}
        }
    }
    out.bindings.sort_by_key(|b| b.0);
    Ok(out)
}

/// Names of the functions defined in a SPIR-V module (from its OpName debug names, so compile
/// without the optimiser): what a variant's code actually contains.
pub fn function_names(spirv: &[u32]) -> Result<Vec<String>> {
    let module = load(spirv)?;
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

/// Member offsets of every named struct in a SPIR-V module (OpMemberDecorate Offset), by name: what
/// the layout tests compare with `offset_of!` on the Rust twins.
pub fn struct_offsets(spirv: &[u32]) -> Result<HashMap<String, Vec<u32>>> {
    let module = load(spirv)?;
    let mut names = HashMap::new();
    for i in &module.debug_names {
        if let (Op::Name, Some(Operand::IdRef(id)), Some(Operand::LiteralString(n))) =
            (i.class.opcode, i.operands.first(), i.operands.get(1))
        {
            names.insert(*id, n.clone());
        }
    }
    let mut offsets: HashMap<u32, Vec<(u32, u32)>> = HashMap::new();
    for a in &module.annotations {
        if let (
            Op::MemberDecorate,
            [
                Operand::IdRef(id),
                Operand::LiteralBit32(m),
                Operand::Decoration(Decoration::Offset),
                Operand::LiteralBit32(off),
            ],
        ) = (a.class.opcode, a.operands.as_slice())
        {
            offsets.entry(*id).or_default().push((*m, *off));
        }
    }
    Ok(offsets
        .into_iter()
        .filter_map(|(id, mut v)| {
            v.sort();
            names
                .get(&id)
                .map(|n| (n.clone(), v.into_iter().map(|x| x.1).collect()))
        })
        .collect())
}
