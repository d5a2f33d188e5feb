//! Reading a user's BRDF file (`.brdf`, BRDF Explorer's analytic format, or `.glsl`) into a model:
//! the size is bounded and the text checked as UTF-8 before parsing, and the shader is translated
//! once for both precisions, so a file that cannot become a model fails here with its own line
//! numbers rather than on the device.

use std::path::Path;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::model::user::UserBrdf;
use crate::shader::user::{Precision, translate};

/// Largest user file read (BRDF Explorer's shipped files are under 8 KB).
pub const MAX_BRDF_BYTES: u64 = 1 << 20;

/// Whether a `--model` value names a file rather than a preset or a term list.
///
/// ```
/// assert!(vkbrdf::io::brdf::is_file_spec("my/ggx.brdf"));
/// assert!(vkbrdf::io::brdf::is_file_spec("lobe.glsl"));
/// assert!(!vkbrdf::io::brdf::is_file_spec("d=ggx,f=schlick"));
/// ```
pub fn is_file_spec(spec: &str) -> bool {
    !spec.contains('=') && (spec.ends_with(".brdf") || spec.ends_with(".glsl"))
}

/// Reads and checks a user BRDF file.
pub fn read(path: &Path) -> Result<Model> {
    let name = path.display().to_string();
    let meta =
        std::fs::metadata(path).map_err(|e| Error::invalid(format!("cannot read {name}: {e}")))?;
    if !meta.is_file() {
        return Err(Error::invalid(format!("{name} is not a file")));
    }
    if meta.len() > MAX_BRDF_BYTES {
        return Err(Error::invalid(format!(
            "{name} is {} bytes; a BRDF file is at most {MAX_BRDF_BYTES}",
            meta.len()
        )));
    }
    let bytes =
        std::fs::read(path).map_err(|e| Error::invalid(format!("cannot read {name}: {e}")))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| Error::invalid(format!("{name} is not UTF-8 text: {e}")))?;
    from_text(&name, &text)
}

/// A model from a file's text (`name` names it and says its format by extension).
pub fn from_text(name: &str, text: &str) -> Result<Model> {
    let brdf = UserBrdf::parse(name, text)?;
    translate(&brdf, None, Precision::F32)?;
    translate(&brdf, None, Precision::F64)?;
    Ok(Model::from_user(brdf))
}
