//! Generates the raw bindings from the MuJoCo headers installed on this
//! machine and mjcontrol's C shim (`csrc/`), compiles the shim, and links
//! the system `libmujoco`.
//!
//! Search paths: `MUJOCO_INCLUDE_DIR` (the directory that holds `mujoco/`)
//! and `MUJOCO_LIB_DIR`, else the system directories where Debian's
//! `libmujoco-dev` installs them.

use std::env;
use std::path::{Path, PathBuf};
use std::process::exit;

const HINT: &str = "install MuJoCo 2.2.2 with `scripts/setup.sh` (Debian package libmujoco-dev), \
                    or point MUJOCO_INCLUDE_DIR / MUJOCO_LIB_DIR at another installation";

fn fail(what: &str) -> ! {
    // One readable line instead of a bindgen or linker backtrace: cargo
    // prints `cargo::error` and fails the build; the exit status stays 0 so
    // that it does not add a dump of this script's output.
    println!("cargo::error=mujoco-sys: {what}; {HINT}");
    exit(0);
}

fn system_lib_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Ok(arch) = env::var("CARGO_CFG_TARGET_ARCH") {
        let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
        let env_abi = env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
        dirs.push(PathBuf::from(format!("/usr/lib/{arch}-{os}-{env_abi}")));
    }
    dirs.extend(["/usr/lib", "/usr/local/lib", "/usr/lib64"].map(PathBuf::from));
    dirs
}

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-changed=wrapper.h");

    let include_dir = match env::var_os("MUJOCO_INCLUDE_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => ["/usr/include", "/usr/local/include"]
            .iter()
            .map(PathBuf::from)
            .find(|d| d.join("mujoco/mujoco.h").is_file())
            .unwrap_or_else(|| fail("MuJoCo headers (mujoco/mujoco.h) not found")),
    };
    let header = include_dir.join("mujoco/mujoco.h");
    if !header.is_file() {
        fail(&format!("{} not found", header.display()));
    }

    let lib_dir = match env::var_os("MUJOCO_LIB_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => system_lib_dirs()
            .into_iter()
            .find(|d| has_lib(d))
            .unwrap_or_else(|| fail("the MuJoCo library (libmujoco.so) not found")),
    };
    if !has_lib(&lib_dir) {
        fail(&format!("libmujoco.so not found in {}", lib_dir.display()));
    }
    // The C shim first: it needs libmujoco after it on the link line.
    for file in SHIM {
        println!("cargo:rerun-if-changed={file}");
    }
    let mut shim = cc::Build::new();
    shim.files(SHIM.iter().copied().filter(|f| f.ends_with(".c")))
        .include(&include_dir)
        .std("c11")
        .warnings(true)
        .extra_warnings(true);
    shim.try_compile("mjcontrol_shim")
        .unwrap_or_else(|e| fail(&format!("the C shim (csrc/) did not compile: {e}")));
    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=mujoco");
    println!("cargo:include={}", include_dir.display());
    println!("cargo:rerun-if-changed={}", header.display());

    let bindings = bindgen::Builder::default()
        .header("wrapper.h")
        .clang_arg(format!("-I{}", include_dir.display()))
        .allowlist_function("mj.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .allowlist_function("_mjPRIVATE__.*")
        .allowlist_function("mjcg_.*")
        .allowlist_type("mjcg_.*")
        .allowlist_var("MJCG_.*")
        .default_enum_style(bindgen::EnumVariation::Consts)
        .prepend_enum_name(false)
        .derive_default(false)
        .layout_tests(false)
        .generate_comments(true)
        .generate()
        .unwrap_or_else(|e| fail(&format!("bindgen could not read {}: {e}", header.display())));

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("bindings.rs"))
        .unwrap_or_else(|e| fail(&format!("could not write the bindings: {e}")));
}

/// The guarded C shim, compiled here and declared to Rust by the bindings.
const SHIM: [&str; 4] = [
    "csrc/mjcontrol_shim.h",
    "csrc/guard.h",
    "csrc/guard.c",
    "csrc/render.c",
];

fn has_lib(dir: &Path) -> bool {
    dir.join("libmujoco.so").exists()
}
