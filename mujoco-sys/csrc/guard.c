/*
 * The C guard: runs MuJoCo calls that can raise a MuJoCo error under setjmp,
 * with a thread-local error handler that longjmps back here. MuJoCo's default
 * handler prints "Press Enter to exit" and calls exit(1); with the guard the
 * call returns 1 and the message is copied into the caller's buffer.
 *
 * Rules that keep this sound:
 * - No Rust frame is ever jumped over: only C runs under a guard (MuJoCo's
 *   own code and the trampolines below). The control loop runs its
 *   controllers in Rust between guarded calls.
 * - The guard's handlers are installed for the duration of a guarded call
 *   only, and the thread's previous ones (a user's own, or none: MuJoCo's
 *   default and mju_user_error) are put back before it returns, so code
 *   outside a guarded call sees MuJoCo's error handling exactly as before.
 * - MuJoCo's model compiler installs its own (C++ exception) handlers while it
 *   runs and restores ours when done; this nests.
 * - After a longjmp out of a simulation call the mjData is left inconsistent
 *   (its stack pointer, partial results): the Rust side marks it poisoned
 *   until mj_resetData.
 */
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "guard.h"

static _Thread_local jmp_buf* guard_jmp = NULL;
static _Thread_local char guard_error[MJCG_MSG_LEN];
/* Warnings MuJoCo prints (mju_warning) during a guarded call. Physics
 * warnings are also counted in mjData.warning, which the Rust side reads;
 * this keeps the text of the last one and stops MuJoCo writing MUJOCO_LOG.TXT
 * and the console. */
static _Thread_local char guard_warning[MJCG_MSG_LEN];
static _Thread_local int guard_nwarning = 0;

static void on_error(const char* msg) {
  snprintf(guard_error, sizeof guard_error, "%s", msg ? msg : "(no message)");
  if (guard_jmp) {
    longjmp(*guard_jmp, 1);
  }
  /* Unreachable: the handler is installed only while guard_jmp is set.
   * Should it ever run without a target, do what MuJoCo would have done,
   * without waiting for Enter. */
  fprintf(stderr, "MuJoCo error outside a guarded call: %s\n", guard_error);
  abort();
}

static void on_warning(const char* msg) {
  snprintf(guard_warning, sizeof guard_warning, "%s", msg ? msg : "(no message)");
  guard_nwarning++;
}

/* Declared in guard.h. */
int mjcg_guarded(void (*fn)(void*), void* ctx, char* err, int err_len) {
  jmp_buf here;
  jmp_buf* saved_jmp = guard_jmp;
  mjcg_handler saved_error = _mjPRIVATE__get_tls_error_fn();
  mjcg_handler saved_warning = _mjPRIVATE__get_tls_warning_fn();
  volatile int failed = MJCG_OK;

  _mjPRIVATE__set_tls_error_fn(on_error);
  _mjPRIVATE__set_tls_warning_fn(on_warning);
  guard_jmp = &here;
  if (setjmp(here) == 0) {
    fn(ctx);
  } else {
    failed = MJCG_ERROR;
  }
  guard_jmp = saved_jmp;
  _mjPRIVATE__set_tls_error_fn(saved_error);
  _mjPRIVATE__set_tls_warning_fn(saved_warning);

  if (failed && err && err_len > 0) {
    snprintf(err, (size_t)err_len, "%s", guard_error);
  }
  return failed;
}

/* ---- trampolines: one per guarded MuJoCo call ---- */

typedef struct {
  const mjModel* m;
  mjData* d;
  int key;
} sim_call;

static void do_step(void* p) { sim_call* c = p; mj_step(c->m, c->d); }
static void do_step1(void* p) { sim_call* c = p; mj_step1(c->m, c->d); }
static void do_step2(void* p) { sim_call* c = p; mj_step2(c->m, c->d); }
/* The control loop between two substeps: this one's second half, the
 * next one's first, in one guarded call. */
static void do_step2_step1(void* p) {
  sim_call* c = p;
  mj_step2(c->m, c->d);
  mj_step1(c->m, c->d);
}
static void do_forward(void* p) { sim_call* c = p; mj_forward(c->m, c->d); }
/* What mj_forward computes first, for poses, Jacobians and body
 * velocities: positions (mj_kinematics, mj_comPos), then velocities
 * (mj_comVel). */
static void do_kinematics(void* p) {
  sim_call* c = p;
  mj_kinematics(c->m, c->d);
  mj_comPos(c->m, c->d);
  mj_comVel(c->m, c->d);
}
static void do_reset(void* p) { sim_call* c = p; mj_resetData(c->m, c->d); }
static void do_reset_key(void* p) { sim_call* c = p; mj_resetDataKeyframe(c->m, c->d, c->key); }

/* After a simulation call: MJCG_WARNINGS when it left warnings to collect
 * (counts in mjData.warning, or printed ones), else MJCG_OK; so the caller
 * looks at them only when there is something to see. */
static int warnings_pending(const mjData* d) {
  int any = guard_nwarning;
  for (int i = 0; i < mjNWARNING; i++) {
    any |= d->warning[i].number;
  }
  return any ? MJCG_WARNINGS : MJCG_OK;
}

#define SIM_GUARD(name, fn, keyval)                                         \
  int name(const mjModel* m, mjData* d, char* err, int err_len) {           \
    sim_call c = {m, d, keyval};                                            \
    int failed = mjcg_guarded(fn, &c, err, err_len);                        \
    return failed ? failed : warnings_pending(d);                           \
  }

SIM_GUARD(mjcg_step, do_step, 0)
SIM_GUARD(mjcg_step1, do_step1, 0)
SIM_GUARD(mjcg_step2, do_step2, 0)
SIM_GUARD(mjcg_step2_step1, do_step2_step1, 0)
SIM_GUARD(mjcg_forward, do_forward, 0)
SIM_GUARD(mjcg_kinematics, do_kinematics, 0)
SIM_GUARD(mjcg_reset_data, do_reset, 0)

int mjcg_reset_data_keyframe(const mjModel* m, mjData* d, int key, char* err, int err_len) {
  sim_call c = {m, d, key};
  return mjcg_guarded(do_reset_key, &c, err, err_len);
}

typedef struct {
  const mjModel* m;
  mjData* out;
} make_data_call;

static void do_make_data(void* p) {
  make_data_call* c = p;
  c->out = mj_makeData(c->m);
}

int mjcg_make_data(const mjModel* m, mjData** out, char* err, int err_len) {
  make_data_call c = {m, NULL};
  int failed = mjcg_guarded(do_make_data, &c, err, err_len);
  *out = failed ? NULL : c.out;
  return failed;
}

typedef struct {
  const char* filename;
  const mjVFS* vfs;
  char* error;
  int error_sz;
  mjModel* out;
} load_call;

static void do_load(void* p) {
  load_call* c = p;
  c->out = mj_loadXML(c->filename, c->vfs, c->error, c->error_sz);
}

/* mj_loadXML reports parse and compile errors in `error` and returns NULL;
 * the guard catches what it raises through mju_error instead. */
int mjcg_load_xml(const char* filename, const mjVFS* vfs, char* error, int error_sz,
                  mjModel** out, char* err, int err_len) {
  load_call c = {filename, vfs, error, error_sz, NULL};
  int failed = mjcg_guarded(do_load, &c, err, err_len);
  *out = failed ? NULL : c.out;
  return failed;
}

typedef struct {
  const mjModel* m;
  void* buffer;
  int buffer_sz;
} save_model_call;

static void do_save_model(void* p) {
  save_model_call* c = p;
  mj_saveModel(c->m, NULL, c->buffer, c->buffer_sz);
}

int mjcg_save_model(const mjModel* m, void* buffer, int buffer_sz, char* err, int err_len) {
  save_model_call c = {m, buffer, buffer_sz};
  return mjcg_guarded(do_save_model, &c, err, err_len);
}

typedef struct {
  const mjModel* m;
  mjtNum* dst;
  const mjtNum* M;
} full_m_call;

static void do_full_m(void* p) {
  full_m_call* c = p;
  mj_fullM(c->m, c->dst, c->M);
}

int mjcg_full_m(const mjModel* m, mjtNum* dst, const mjtNum* M, char* err, int err_len) {
  full_m_call c = {m, dst, M};
  return mjcg_guarded(do_full_m, &c, err, err_len);
}

typedef struct {
  const mjModel* m;
  mjData* d;
  const mjtNum* ctrl;
  int steps;
} open_loop_call;

static void do_open_loop(void* p) {
  open_loop_call* c = p;
  int nu = c->m->nu;
  for (int i = 0; i < c->steps; i++) {
    mj_step1(c->m, c->d);
    memcpy(c->d->ctrl, c->ctrl + (size_t)i * (size_t)nu, (size_t)nu * sizeof(mjtNum));
    mj_step2(c->m, c->d);
  }
}

/* `steps` physics steps, each mj_step1, ctrl = the next nu values of
 * `ctrl`, mj_step2: the physics alone, under one guard for all steps. */
int mjcg_open_loop(const mjModel* m, mjData* d, const mjtNum* ctrl, int steps, char* err,
                   int err_len) {
  open_loop_call c = {m, d, ctrl, steps};
  int failed = mjcg_guarded(do_open_loop, &c, err, err_len);
  return failed ? failed : warnings_pending(d);
}

/* The number of MuJoCo warnings printed through mju_warning on this thread
 * since the last call, and the text of the last one. */
int mjcg_take_warnings(char* last, int last_len) {
  int n = guard_nwarning;
  if (n > 0 && last && last_len > 0) {
    snprintf(last, (size_t)last_len, "%s", guard_warning);
  }
  guard_nwarning = 0;
  return n;
}

typedef struct {
  const char* filename;
  const mjVFS* vfs;
  mjModel* out;
} load_model_call;

static void do_load_model(void* p) {
  load_model_call* c = p;
  c->out = mj_loadModel(c->filename, c->vfs);
}

/* mj_loadModel returns NULL (after a warning) for a file it cannot open or
 * read as a model of this MuJoCo; the guard catches what it raises through
 * mju_error. */
int mjcg_load_model(const char* filename, const mjVFS* vfs, mjModel** out, char* err,
                    int err_len) {
  load_model_call c = {filename, vfs, NULL};
  int failed = mjcg_guarded(do_load_model, &c, err, err_len);
  *out = failed ? NULL : c.out;
  return failed;
}

typedef struct {
  const mjModel* m;
  mjModel* out;
} copy_model_call;

static void do_copy_model(void* p) {
  copy_model_call* c = p;
  c->out = mj_copyModel(NULL, c->m);
}

int mjcg_copy_model(const mjModel* m, mjModel** out, char* err, int err_len) {
  copy_model_call c = {m, NULL};
  int failed = mjcg_guarded(do_copy_model, &c, err, err_len);
  *out = failed ? NULL : c.out;
  return failed;
}
