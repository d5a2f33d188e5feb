// Links shaderc's static dependencies in one group (Debian ships them as separate archives).
fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let dir =
        std::env::var("SHADERC_LIB_DIR").unwrap_or_else(|_| "/usr/lib/x86_64-linux-gnu".into());
    println!("cargo:rustc-link-search=native={dir}");
    let libs = [
        "SPIRV",
        "MachineIndependent",
        "OSDependent",
        "GenericCodeGen",
        "OGLCompiler",
        "SPIRV-Tools-opt",
        "SPIRV-Tools",
    ];
    let mut args = vec!["-Wl,--start-group".to_string()];
    for l in libs {
        args.push(format!("{dir}/lib{l}.a"));
    }
    args.push("-Wl,--end-group".into());
    args.push("-lstdc++".into());
    for a in args {
        println!("cargo:rustc-link-arg={a}");
    }
}
