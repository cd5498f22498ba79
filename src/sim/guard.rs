//! The Rust side of the C guard (`mujoco-sys/csrc/guard.c`, declared by
//! the generated bindings): the helper that turns a failed guarded call
//! into an error.

use std::ffi::{c_char, c_int, CStr};
use std::mem::MaybeUninit;

use mujoco_sys as sys;

use crate::error::{Error, Result};

/// Size of the buffers the guard writes MuJoCo's messages into.
pub(crate) const MSG_LEN: usize = sys::MJCG_MSG_LEN as usize;

// The shim's functions, declared by the bindings generated from
// `csrc/mjcontrol_shim.h` (mujoco-sys), so that Rust and C cannot disagree.
pub(crate) use sys::{
    mjcg_copy_model, mjcg_forward, mjcg_full_m, mjcg_kinematics, mjcg_load_model, mjcg_load_xml,
    mjcg_make_data, mjcg_open_loop, mjcg_reset_data, mjcg_reset_data_keyframe, mjcg_save_model,
    mjcg_step, mjcg_step1, mjcg_step2, mjcg_step2_step1, mjcg_take_warnings,
};

/// What a guarded call returns (`MJCG_OK`, `MJCG_ERROR`, `MJCG_WARNINGS`
/// of the shim's header).
const MJCG_OK: c_int = sys::MJCG_OK as c_int;
const MJCG_ERROR: c_int = sys::MJCG_ERROR as c_int;
const MJCG_WARNINGS: c_int = sys::MJCG_WARNINGS as c_int;

/// How a guarded call that did not fail went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Nothing to report.
    Clean,
    /// MuJoCo warned (simulation calls only): collect the warnings.
    Warnings,
}

/// Runs one guarded call. `call` receives the message buffer and its length
/// and returns the guard's status; a MuJoCo error becomes [`Error::Mujoco`]
/// naming `name`.
///
/// The buffer is left uninitialised: the guard writes it only on failure,
/// so the per-step path pays nothing for it.
pub(crate) fn run(
    name: &'static str,
    call: impl FnOnce(*mut c_char, c_int) -> c_int,
) -> Result<Outcome> {
    let mut buf = MaybeUninit::<[c_char; MSG_LEN]>::uninit();
    match call(buf.as_mut_ptr().cast(), MSG_LEN as c_int) {
        MJCG_OK => Ok(Outcome::Clean),
        MJCG_WARNINGS => Ok(Outcome::Warnings),
        status => {
            debug_assert_eq!(status, MJCG_ERROR);
            // SAFETY: a guarded call that returns MJCG_ERROR has written a
            // NUL-terminated message of at most MSG_LEN bytes into `buf`.
            let message = unsafe { CStr::from_ptr(buf.as_ptr().cast()) };
            Err(Error::Mujoco {
                call: name,
                message: one_line(&message.to_string_lossy()),
            })
        }
    }
}

/// The MuJoCo warnings printed (through `mju_warning`) on this thread since
/// the last call: how many, and the text of the last one.
pub(crate) fn take_printed_warnings() -> Option<(usize, String)> {
    let mut buf = MaybeUninit::<[c_char; MSG_LEN]>::uninit();
    // SAFETY: the guard writes at most MSG_LEN bytes, NUL-terminated, and
    // only when it returns a positive count.
    let n = unsafe { mjcg_take_warnings(buf.as_mut_ptr().cast(), MSG_LEN as c_int) };
    if n <= 0 {
        return None;
    }
    // SAFETY: n > 0, so the buffer holds a NUL-terminated string (above).
    let text = unsafe { CStr::from_ptr(buf.as_ptr().cast()) };
    Some((n as usize, one_line(&text.to_string_lossy())))
}

/// Turns a C string buffer (NUL-terminated or full) into a one-line String.
pub(crate) fn buffer_text(buf: &[c_char]) -> String {
    let bytes: Vec<u8> = buf
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    one_line(&String::from_utf8_lossy(&bytes))
}

/// MuJoCo's messages span lines ("XML Error: ..." then "Element 'joint',
/// line 3"); this crate's errors are one line: the lines joined with "; ".
fn one_line(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if !out.is_empty() {
            out.push_str(if out.ends_with(':') { " " } else { "; " });
        }
        out.push_str(line);
    }
    out
}

#[cfg(test)]
mod tests {
    use std::ffi::c_char;
    use std::sync::atomic::{AtomicUsize, Ordering};

    use mujoco_sys as sys;

    use crate::{Error, MjSim};

    /// Fails in mj_step once the two boxes touch: too small a stack.
    const OVERFLOWS: &str = r#"<mujoco><size nstack="200"/>
      <worldbody><geom type="plane" size="5 5 0.1"/>
        <body pos="0 0 0.5"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
        <body pos="0.05 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
      </worldbody></mujoco>"#;

    static USER_ERRORS: AtomicUsize = AtomicUsize::new(0);
    static THREAD_ERRORS: AtomicUsize = AtomicUsize::new(0);

    unsafe extern "C" fn user_error(_: *const c_char) {
        USER_ERRORS.fetch_add(1, Ordering::SeqCst);
    }

    unsafe extern "C" fn thread_error(_: *const c_char) {
        THREAD_ERRORS.fetch_add(1, Ordering::SeqCst);
    }

    fn thread_handler() -> Option<unsafe extern "C" fn(*const c_char)> {
        // SAFETY: reads this thread's handler pointer; no other effect.
        unsafe { sys::_mjPRIVATE__get_tls_error_fn() }
    }

    /// Raises a MuJoCo error outside any guarded call.
    fn raise_outside_a_guard() {
        // SAFETY: a NUL-terminated message without format directives; with
        // a handler installed (this test's), mju_error returns.
        unsafe { sys::mju_error(c"raised by the test".as_ptr()) }
    }

    /// Steps until the stack overflows inside a guarded call.
    fn fail_inside_a_guard() {
        let mut sim = MjSim::from_xml_str(OVERFLOWS).unwrap();
        let err = (0..2000).find_map(|_| sim.step().err());
        assert!(matches!(err, Some(Error::Mujoco { .. })), "{err:?}");
    }

    #[test]
    fn outside_a_guarded_call_mujocos_error_handling_is_as_before() {
        std::thread::spawn(|| {
            // A fresh thread: MuJoCo's default (no thread handler), and so
            // it stays through the crate's calls, failed ones included.
            assert!(thread_handler().is_none());
            fail_inside_a_guard();
            assert!(thread_handler().is_none());

            // A user's own thread handler: left in place, not called for
            // errors inside guarded calls, called for errors outside.
            // SAFETY: installs a handler that only counts and returns.
            unsafe { sys::_mjPRIVATE__set_tls_error_fn(Some(thread_error)) };
            fail_inside_a_guard();
            assert!(thread_handler().is_some());
            assert_eq!(THREAD_ERRORS.load(Ordering::SeqCst), 0);
            raise_outside_a_guard();
            assert_eq!(THREAD_ERRORS.load(Ordering::SeqCst), 1);
            // SAFETY: back to MuJoCo's default for this thread.
            unsafe { sys::_mjPRIVATE__set_tls_error_fn(None) };

            // A user's global mju_user_error: the same.
            // SAFETY: a handler that only counts and returns; no other test
            // raises MuJoCo errors outside a guard, where it would be called.
            unsafe { sys::mju_user_error = Some(user_error) };
            fail_inside_a_guard();
            assert_eq!(USER_ERRORS.load(Ordering::SeqCst), 0);
            raise_outside_a_guard();
            assert_eq!(USER_ERRORS.load(Ordering::SeqCst), 1);
            // SAFETY: as above.
            unsafe { sys::mju_user_error = None };
        })
        .join()
        .unwrap();
    }
}
