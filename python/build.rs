// The library's link flags for shaderc's static archives: a cdylib links them itself.
include!("../build.rs");
