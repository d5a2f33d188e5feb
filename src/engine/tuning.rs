//! Driver-specific tuning of the evaluation kernels, in one place: the output store form, the
//! workgroup size, which inputs go in uniform blocks, and how many output parts an in-place
//! dispatch binds. [`EvalOptions`](super::EvalOptions) can override the measured defaults; the
//! result is a `Tuning`, whose preamble joins the variant's.

use serde::Serialize;

use super::plan::DIRS_PER_INVOCATION;
use crate::error::{Error, Result};
use crate::model::VariantKey;
use crate::shader::Preamble;
use crate::vk::DeviceInfo;

/// Capacity in vec4s of `eval.comp`'s uniform blocks on this device (64 KiB at most).
pub fn ubo_vec4s(info: &DeviceInfo) -> usize {
    (info.max_uniform_buffer_range.min(65536) / 16) as usize
}

/// How `eval.comp` and the write probe store their output, 32 bytes at a time
/// (`shaders/store.glsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputStores {
    /// Two vec4 stores: the coalesced store on GPUs, and the faster form on Mesa 22's llvmpipe.
    Vec4,
    /// One store of four 64-bit words, bits unchanged: Mesa 25's llvmpipe compiles each stored
    /// component into a bounds-checked scalar store per lane and each store into a per-lane mask
    /// test, so few, wide components are cheapest (`ue4` about 1.2× faster with two 64-bit words
    /// per 16 bytes, about 1.06× more with four per 32; benches/NOTES.md attempts 24 and 32).
    /// Mesa 26 turns each component into an AVX-512 scatter instead, and there too it beats
    /// [`OutputStores::Vec4`] (attempt 42). Needs shaderInt64.
    Pairs64,
}

impl OutputStores {
    /// The form measured faster on `info`'s device: [`OutputStores::Pairs64`] on llvmpipe from
    /// Mesa 25 on (where int64 is supported), [`OutputStores::Vec4`] elsewhere.
    pub fn for_device(info: &DeviceInfo) -> OutputStores {
        let llvmpipe = info.name.starts_with("llvmpipe");
        match OutputStores::mesa_major(&info.driver) {
            Some(m) if llvmpipe && m >= 25 && info.int64 => OutputStores::Pairs64,
            _ => OutputStores::Vec4,
        }
    }

    /// The Mesa major version in a driver string ("… Mesa 25.0.7 …"), if it names one.
    ///
    /// ```
    /// use vkbrdf::engine::OutputStores;
    /// let lvp = "llvmpipe Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)";
    /// assert_eq!(OutputStores::mesa_major(lvp), Some(25));
    /// assert_eq!(OutputStores::mesa_major("NVIDIA 550.54"), None);
    /// ```
    pub fn mesa_major(driver: &str) -> Option<u32> {
        let rest = &driver[driver.find("Mesa ")? + 5..];
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        digits.parse().ok()
    }

    /// Parses `vec4` or `pairs64`.
    pub fn parse(s: &str) -> Result<OutputStores> {
        match s {
            "vec4" => Ok(OutputStores::Vec4),
            "pairs64" => Ok(OutputStores::Pairs64),
            _ => Err(Error::Invalid(format!(
                "unknown output store form {s:?} (expected vec4 or pairs64)"
            ))),
        }
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            OutputStores::Vec4 => "vec4",
            OutputStores::Pairs64 => "pairs64",
        }
    }

    /// The shader defines that select this form.
    pub fn preamble(self) -> Preamble {
        Preamble::new().flag("STORE_PAIRS64", self == OutputStores::Pairs64)
    }
}

/// Workgroup sizes the evaluation kernels accept.
pub(crate) const LOCAL_SIZES: [usize; 8] = [8, 16, 32, 64, 128, 256, 512, 1024];

/// How one evaluation dispatch is specialised beyond the model's terms: what goes into its
/// preamble besides the variant, and the kind of each input binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Tuning {
    /// The output store form.
    pub stores: OutputStores,
    /// Workgroup size.
    pub local_size: usize,
    /// Capacity of the uniform blocks in vec4s ([`ubo_vec4s`]).
    pub ubo_vec4s: usize,
    /// The direction tables fit a uniform block.
    pub tables_ubo: bool,
    /// The roughness table fits a uniform block.
    pub rough_ubo: bool,
    /// A list of direction pairs instead of separable axes.
    pub points: bool,
    /// Output bindings of an in-place dispatch over several parts (eval.comp's `OUT_PARTS`).
    pub out_parts: Option<usize>,
}

impl Tuning {
    /// Small read-only inputs go in uniform blocks when they fit (`tables` floats, `roughs`
    /// entries): llvmpipe loads those without its per-lane storage-buffer loop.
    pub fn new(
        info: &DeviceInfo,
        stores: OutputStores,
        local_size: usize,
        tables: usize,
        roughs: usize,
        points: bool,
    ) -> Tuning {
        let ubo_vec4s = ubo_vec4s(info);
        Tuning {
            stores,
            local_size,
            ubo_vec4s,
            tables_ubo: !points && tables <= ubo_vec4s * 4,
            rough_ubo: roughs <= ubo_vec4s,
            points,
            out_parts: None,
        }
    }

    /// The defines of this tuning (everything but the variant's terms).
    pub fn preamble(&self) -> Preamble {
        let p = eval_dirs()
            .flag("POINT_LIST", self.points)
            .define("UBO_VEC4S", self.ubo_vec4s)
            .define("EVAL_LOCAL_SIZE", self.local_size)
            .with(&self.stores.preamble())
            .flag("TABLES_SSBO", !self.tables_ubo)
            .flag("ROUGH_SSBO", !self.rough_ubo);
        match self.out_parts {
            Some(n) => p.define("OUT_PARTS", n),
            None => p,
        }
    }
}

/// A variant's preamble with the evaluation kernel's constants but no device tuning: what the
/// counted cost, `run --explain` and the layout tests compile.
pub fn variant_preamble(key: &VariantKey) -> Preamble {
    Preamble::for_variant(key).with(&eval_dirs())
}

/// The evaluation kernel's pairs per invocation, [`DIRS_PER_INVOCATION`], as `EVAL_DIRS`.
fn eval_dirs() -> Preamble {
    Preamble::new().define("EVAL_DIRS", format!("{DIRS_PER_INVOCATION}u"))
}

/// The `#define`s the write probe takes from the evaluation kernel's constants and store form.
pub fn store_preamble(stores: OutputStores) -> Preamble {
    eval_dirs().with(&stores.preamble())
}

/// Checks a workgroup size.
pub(crate) fn check_local_size(l: usize) -> Result<usize> {
    if LOCAL_SIZES.contains(&l) {
        Ok(l)
    } else {
        Err(Error::invalid(format!(
            "workgroup size {l} is not one of {LOCAL_SIZES:?}"
        )))
    }
}
