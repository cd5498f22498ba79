//! A headless OpenGL context: EGL on Mesa's surfaceless platform (no
//! display, no window; software llvmpipe when there is no GPU), or EGL's
//! default display where that platform is missing.
//!
//! libEGL is opened at run time (khronos-egl's `dynamic` loading), so a
//! machine without it gets an [`Error::RenderUnavailable`] naming the
//! package, not a binary that cannot start. MuJoCo finds the loaded libEGL
//! itself and takes OpenGL's functions from it in `mjr_makeContext`.

use khronos_egl as egl;

use crate::error::{Error, Result};

/// `EGL_PLATFORM_SURFACELESS_MESA` (extension `EGL_MESA_platform_surfaceless`).
const PLATFORM_SURFACELESS_MESA: egl::Enum = 0x31DD;

/// The library names tried, in order.
const EGL_LIBRARIES: [&str; 2] = ["libEGL.so.1", "libEGL.so"];

fn unavailable(reason: impl Into<String>) -> Error {
    Error::RenderUnavailable {
        reason: reason.into(),
    }
}

/// An OpenGL context that MuJoCo can render into, on no surface (MuJoCo
/// draws into its own offscreen framebuffer).
pub(crate) struct GlContext {
    egl: egl::DynamicInstance<egl::EGL1_5>,
    display: egl::Display,
    context: egl::Context,
}

impl GlContext {
    /// Opens libEGL, initialises a display and makes an OpenGL context,
    /// current on this thread.
    pub(crate) fn new() -> Result<GlContext> {
        let egl = open_egl(&EGL_LIBRARIES)?;
        let display = headless_display(&egl)?;
        egl.initialize(display).map_err(|e| {
            unavailable(format!(
                "EGL could not initialise a display ({e}); Mesa's EGL and OpenGL drivers are \
                 Debian's libegl-mesa0 and libgl1-mesa-dri, installed by scripts/setup.sh"
            ))
        })?;
        // No window: EGL's default surface type (a window) would rule out
        // every configuration of a surfaceless display.
        let attributes = [
            egl::SURFACE_TYPE,
            egl::PBUFFER_BIT,
            egl::RENDERABLE_TYPE,
            egl::OPENGL_BIT,
            egl::RED_SIZE,
            8,
            egl::GREEN_SIZE,
            8,
            egl::BLUE_SIZE,
            8,
            egl::DEPTH_SIZE,
            24,
            egl::NONE,
        ];
        let no_driver = |what: &str| {
            unavailable(format!(
                "EGL has {what}; Mesa's OpenGL drivers are Debian's libgl1-mesa-dri, \
                 installed by scripts/setup.sh"
            ))
        };
        let config = egl
            .choose_first_config(display, &attributes)
            .ok()
            .flatten()
            .ok_or_else(|| {
                no_driver("no OpenGL configuration with 8-bit colour and a depth buffer")
            })?;
        egl.bind_api(egl::OPENGL_API)
            .map_err(|e| no_driver(&format!("no desktop OpenGL ({e})")))?;
        let context = egl
            .create_context(display, config, None, &[egl::NONE])
            .map_err(|e| no_driver(&format!("refused an OpenGL context ({e})")))?;
        let gl = GlContext {
            egl,
            display,
            context,
        };
        gl.make_current()?;
        Ok(gl)
    }

    /// Makes this context the calling thread's current one (MuJoCo's
    /// renderer draws with whatever context is current).
    pub(crate) fn make_current(&self) -> Result<()> {
        self.egl
            .make_current(self.display, None, None, Some(self.context))
            .map_err(|e| {
                unavailable(format!(
                    "EGL could not make the OpenGL context current without a surface ({e}); \
                     Mesa's EGL (libegl-mesa0) supports that"
                ))
            })
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        // Release the context from this thread, then destroy it. The
        // display is left initialised: EGL gives every context of the
        // process the same display, and terminating it would end the
        // other renderers' contexts too.
        let _ = self.egl.make_current(self.display, None, None, None);
        let _ = self.egl.destroy_context(self.display, self.context);
    }
}

/// Loads the first of `names` that opens as an EGL 1.5 library.
fn open_egl(names: &[&str]) -> Result<egl::DynamicInstance<egl::EGL1_5>> {
    let mut last = String::from("no library names given");
    for name in names {
        // SAFETY: the libraries named are the system's EGL (libglvnd's
        // libEGL), which implements the EGL API that khronos-egl declares;
        // khronos-egl checks that every EGL 1.5 entry point is present.
        match unsafe { egl::DynamicInstance::<egl::EGL1_5>::load_required_from_filename(name) } {
            Ok(instance) => return Ok(instance),
            Err(e) => last = format!("{name}: {e}"),
        }
    }
    Err(unavailable(format!(
        "the EGL library could not be loaded ({last}); it is Debian's libegl1 \
         (with libegl-mesa0 and libgl1-mesa-dri), installed by scripts/setup.sh"
    )))
}

/// Mesa's surfaceless display where the library has it, else EGL's default
/// display.
fn headless_display(egl: &egl::DynamicInstance<egl::EGL1_5>) -> Result<egl::Display> {
    let extensions = egl
        .query_string(None, egl::EXTENSIONS)
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    if extensions.contains("EGL_MESA_platform_surfaceless") {
        // SAFETY: the surfaceless platform takes no native display
        // (EGL_DEFAULT_DISPLAY) and the attribute list is terminated.
        let display = unsafe {
            egl.get_platform_display(
                PLATFORM_SURFACELESS_MESA,
                egl::DEFAULT_DISPLAY,
                &[egl::ATTRIB_NONE],
            )
        };
        if let Ok(display) = display {
            return Ok(display);
        }
    }
    // SAFETY: EGL_DEFAULT_DISPLAY is always a valid native display id.
    unsafe { egl.get_display(egl::DEFAULT_DISPLAY) }.ok_or_else(|| {
        unavailable(
            "EGL has no display: neither Mesa's surfaceless platform nor a default display; \
             Mesa's EGL driver is Debian's libegl-mesa0, installed by scripts/setup.sh",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_egl_library_is_an_error_naming_the_package() {
        let Err(err) = open_egl(&["libEGL-that-does-not-exist.so.1"]) else {
            panic!("a library that does not exist was loaded");
        };
        let text = err.to_string();
        assert!(matches!(err, Error::RenderUnavailable { .. }), "{err:?}");
        assert!(text.contains("libegl1"), "{text}");
        assert!(text.contains("scripts/setup.sh"), "{text}");
        assert!(text.contains("libEGL-that-does-not-exist.so.1"), "{text}");
    }
}
