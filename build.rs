//! Compiles the C guard (`csrc/guard.c`) and the renderer's guarded calls
//! (`csrc/render.c`) against the MuJoCo headers that
//! `mujoco-sys` found.

fn main() {
    for file in ["csrc/guard.c", "csrc/guard.h", "csrc/render.c"] {
        println!("cargo:rerun-if-changed={file}");
    }
    let mut build = cc::Build::new();
    build
        .file("csrc/guard.c")
        .file("csrc/render.c")
        .std("c11")
        .warnings(true)
        .extra_warnings(true);
    // Exported by mujoco-sys's build script (`links = "mujoco"`).
    if let Ok(include) = std::env::var("DEP_MUJOCO_INCLUDE") {
        build.include(include);
    }
    build.compile("mjcontrol_guard");
}
