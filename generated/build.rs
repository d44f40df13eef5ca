//! Generates `$OUT_DIR/kernels.rs` for the robot named by `PUSHREC_ROBOT`
//! (default: `robots/starleth18/robot.toml` of the workspace).

use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-env-changed=PUSHREC_ROBOT");
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let toml_path = match std::env::var_os("PUSHREC_ROBOT") {
        Some(p) => PathBuf::from(p),
        None => workspace.join("robots/starleth18/robot.toml"),
    };
    let sources = match pushrec_codegen::load::Sources::read(&toml_path) {
        Ok(s) => s,
        Err(e) => fail(&e.to_string()),
    };
    println!("cargo:rerun-if-changed={}", sources.toml_path.display());
    println!("cargo:rerun-if-changed={}", sources.urdf_path.display());
    let robot = match sources.robot() {
        Ok(r) => r,
        Err(e) => fail(&e.to_string()),
    };
    let generated = pushrec_codegen::emit::generate(&robot, &sources.toml_text, &sources.urdf_text);
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR")).join("kernels.rs");
    if let Err(e) = std::fs::write(&out, &generated.source) {
        fail(&format!("cannot write {}: {e}", out.display()));
    }
}

fn fail(message: &str) -> ! {
    eprintln!("error: pushrec-generated: {message}");
    std::process::exit(1);
}
