//! Compiles the C guard (`csrc/guard.c`) against the MuJoCo headers that
//! `mujoco-sys` found.

fn main() {
    println!("cargo:rerun-if-changed=csrc/guard.c");
    let mut build = cc::Build::new();
    build
        .file("csrc/guard.c")
        .std("c11")
        .warnings(true)
        .extra_warnings(true);
    // Exported by mujoco-sys's build script (`links = "mujoco"`).
    if let Ok(include) = std::env::var("DEP_MUJOCO_INCLUDE") {
        build.include(include);
    }
    build.compile("mjcontrol_guard");
}
