//! The Rust side of the C guard (`csrc/guard.c`): declarations of its
//! functions and the helper that turns a failed guarded call into an error.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::mem::MaybeUninit;

use mujoco_sys::{mjData, mjModel, mjVFS, mjtNum};

use crate::error::{Error, Result};

/// The callback of `mjcg_substeps`: runs between `mj_step1` and `mj_step2`
/// of substep `substep`; non-zero stops the loop.
pub(crate) type SubstepFn = unsafe extern "C" fn(ctx: *mut c_void, substep: c_int) -> c_int;

/// Size of the buffers the guard writes MuJoCo's messages into.
pub(crate) const MSG_LEN: usize = 1024;

extern "C" {
    pub(crate) fn mjcg_step(
        m: *const mjModel,
        d: *mut mjData,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_step1(
        m: *const mjModel,
        d: *mut mjData,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_step2(
        m: *const mjModel,
        d: *mut mjData,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_forward(
        m: *const mjModel,
        d: *mut mjData,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_reset_data(
        m: *const mjModel,
        d: *mut mjData,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_reset_data_keyframe(
        m: *const mjModel,
        d: *mut mjData,
        key: c_int,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_make_data(
        m: *const mjModel,
        out: *mut *mut mjData,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_load_xml(
        filename: *const c_char,
        vfs: *const mjVFS,
        error: *mut c_char,
        error_sz: c_int,
        out: *mut *mut mjModel,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_full_m(
        m: *const mjModel,
        dst: *mut mjtNum,
        src: *const mjtNum,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_open_loop(
        m: *const mjModel,
        d: *mut mjData,
        ctrl: *const mjtNum,
        steps: c_int,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_substeps(
        m: *const mjModel,
        d: *mut mjData,
        first: c_int,
        count: c_int,
        each: SubstepFn,
        ctx: *mut c_void,
        done: *mut c_int,
        err: *mut c_char,
        len: c_int,
    ) -> c_int;
    pub(crate) fn mjcg_take_warnings(last: *mut c_char, len: c_int) -> c_int;
}

/// Runs one guarded call. `call` receives the message buffer and its length
/// and returns the guard's status: 0 = fine, 1 = MuJoCo raised an error,
/// 2 = fine, with warnings to collect (simulation calls only). Returns
/// whether there are warnings to collect.
pub(crate) fn run(
    name: &'static str,
    call: impl FnOnce(*mut c_char, c_int) -> c_int,
) -> Result<bool> {
    run_status(name, call).map(|status| status == 2)
}

/// [`run`], for calls with statuses of their own: 1 becomes the error,
/// any other status is returned.
///
/// The buffer is left uninitialised: the guard writes it only on failure,
/// so the per-step path pays nothing for it.
pub(crate) fn run_status(
    name: &'static str,
    call: impl FnOnce(*mut c_char, c_int) -> c_int,
) -> Result<c_int> {
    let mut buf = MaybeUninit::<[c_char; MSG_LEN]>::uninit();
    let status = call(buf.as_mut_ptr().cast(), MSG_LEN as c_int);
    if status != 1 {
        return Ok(status);
    }
    // SAFETY: a guarded call that returns 1 has written a NUL-terminated
    // message of at most MSG_LEN bytes into `buf`.
    let message = unsafe { CStr::from_ptr(buf.as_ptr().cast()) };
    Err(Error::Mujoco {
        call: name,
        message: one_line(&message.to_string_lossy()),
    })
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
