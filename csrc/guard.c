/*
 * The C guard: runs MuJoCo calls that can raise a MuJoCo error under setjmp,
 * with a thread-local error handler that longjmps back here. MuJoCo's default
 * handler prints "Press Enter to exit" and calls exit(1); with the guard the
 * call returns 1 and the message is copied into the caller's buffer.
 *
 * Rules that keep this sound:
 * - No Rust frame is ever jumped over. Only C runs under a guard (MuJoCo's
 *   own C code, and the trampolines below), but for the callback of the
 *   control loop's substeps (mjcg_substeps): while it runs, guard_jmp is
 *   cleared, so a MuJoCo error raised in it cannot jump out of it (a
 *   guarded call inside it nests as usual; none of mjcontrol's unguarded
 *   calls raise errors).
 * - guard_jmp points at a live frame only during a guarded call; a MuJoCo
 *   error raised outside one (none of mjcontrol's unguarded calls raise any)
 *   aborts with MuJoCo's message instead of jumping into a dead frame.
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

/* Exported by libmujoco 2.2.2, not declared in its public headers. */
typedef void (*mjcg_handler)(const char*);
void _mjPRIVATE__set_tls_error_fn(mjcg_handler h);
mjcg_handler _mjPRIVATE__get_tls_error_fn(void);
void _mjPRIVATE__set_tls_warning_fn(mjcg_handler h);
mjcg_handler _mjPRIVATE__get_tls_warning_fn(void);

#define MJCG_MSG_LEN 1024

static _Thread_local jmp_buf* guard_jmp = NULL;
static _Thread_local int guard_installed = 0;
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
  /* Outside a guarded call (no MuJoCo call of mjcontrol's raises errors
   * there): do what MuJoCo would have done, without waiting for Enter. */
  fprintf(stderr, "MuJoCo error outside a guarded call: %s\n", guard_error);
  abort();
}

static void on_warning(const char* msg) {
  snprintf(guard_warning, sizeof guard_warning, "%s", msg ? msg : "(no message)");
  guard_nwarning++;
}

/* Runs fn(ctx) with the guard's handlers; returns 0, or 1 with MuJoCo's
 * message in err (NUL-terminated, truncated to err_len).
 *
 * The handlers are installed on a thread's first guarded call and then stay
 * (setting and restoring MuJoCo's thread-local handlers on every call cost
 * ~20 ns of a ~1 us physics step; the flag costs nothing). MuJoCo's model
 * compiler swaps in its own handlers while it runs and puts ours back.
 * Between guarded calls guard_jmp is NULL, so a stray MuJoCo error aborts
 * with its message instead of jumping into a dead frame. */
static int guarded(void (*fn)(void*), void* ctx, char* err, int err_len) {
  jmp_buf here;
  jmp_buf* saved_jmp = guard_jmp;
  volatile int failed = 0;

  if (!guard_installed) {
    _mjPRIVATE__set_tls_error_fn(on_error);
    _mjPRIVATE__set_tls_warning_fn(on_warning);
    guard_installed = 1;
  }
  guard_jmp = &here;
  if (setjmp(here) == 0) {
    fn(ctx);
  } else {
    failed = 1;
  }
  guard_jmp = saved_jmp;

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
static void do_forward(void* p) { sim_call* c = p; mj_forward(c->m, c->d); }
static void do_reset(void* p) { sim_call* c = p; mj_resetData(c->m, c->d); }
static void do_reset_key(void* p) { sim_call* c = p; mj_resetDataKeyframe(c->m, c->d, c->key); }

/* After a simulation call: 2 when it left warnings to collect (counts in
 * mjData.warning, or printed ones), else 0; so the caller looks at them
 * only when there is something to see. */
static int warnings_pending(const mjData* d) {
  int any = guard_nwarning;
  for (int i = 0; i < mjNWARNING; i++) {
    any |= d->warning[i].number;
  }
  return any ? 2 : 0;
}

#define SIM_GUARD(name, fn, keyval)                                         \
  int name(const mjModel* m, mjData* d, char* err, int err_len) {           \
    sim_call c = {m, d, keyval};                                            \
    int failed = guarded(fn, &c, err, err_len);                             \
    return failed ? failed : warnings_pending(d);                           \
  }

SIM_GUARD(mjcg_step, do_step, 0)
SIM_GUARD(mjcg_step1, do_step1, 0)
SIM_GUARD(mjcg_step2, do_step2, 0)
SIM_GUARD(mjcg_forward, do_forward, 0)
SIM_GUARD(mjcg_reset_data, do_reset, 0)

int mjcg_reset_data_keyframe(const mjModel* m, mjData* d, int key, char* err, int err_len) {
  sim_call c = {m, d, key};
  return guarded(do_reset_key, &c, err, err_len);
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
  int failed = guarded(do_make_data, &c, err, err_len);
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
  int failed = guarded(do_load, &c, err, err_len);
  *out = failed ? NULL : c.out;
  return failed;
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
  return guarded(do_full_m, &c, err, err_len);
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
  int failed = guarded(do_open_loop, &c, err, err_len);
  return failed ? failed : warnings_pending(d);
}

/* ---- the control loop's substeps ---- */

/* Called between mj_step1 and mj_step2 of each substep: the controllers
 * (Rust). Returns 0 to go on; anything else stops the loop, without
 * mj_step2. It never raises a MuJoCo error itself, and never unwinds. */
typedef int (*mjcg_substep_fn)(void* ctx, int substep);

typedef struct {
  const mjModel* m;
  mjData* d;
  int first;
  int count;
  mjcg_substep_fn each;
  void* ctx;
  int done;
  int status;
} substeps_call;

static void do_substeps(void* p) {
  substeps_call* c = p;
  if (c->first == 0) {
    mj_step1(c->m, c->d);
  }
  for (int i = c->first; i < c->count; i++) {
    /* Rust runs here: no jump target while it does (see the rules). */
    jmp_buf* target = guard_jmp;
    guard_jmp = NULL;
    int stop = c->each(c->ctx, i);
    guard_jmp = target;
    if (stop != 0) {
      c->status = 3;
      return;
    }
    mj_step2(c->m, c->d);
    if (i + 1 < c->count) {
      mj_step1(c->m, c->d);
    }
    c->done = i + 1;
    if (warnings_pending(c->d)) {
      c->status = 2;
      return;
    }
  }
}

/* Substeps first..count-1 of a policy step under one guard: on substep 0
 * mj_step1 first; then per substep each(ctx, i), mj_step2 and (but for the
 * last) the next substep's mj_step1, as the control loop orders them.
 * Returns 0 when all ran; 1 on a MuJoCo error (message in err); 2 when the
 * substep just finished left warnings to collect; 3 when `each` stopped
 * the loop. *done is the number of substeps completed (step2 run). To go
 * on after a 2, call again with first = *done. */
int mjcg_substeps(const mjModel* m, mjData* d, int first, int count, mjcg_substep_fn each,
                  void* ctx, int* done, char* err, int err_len) {
  substeps_call c = {m, d, first, count, each, ctx, first, 0};
  int failed = guarded(do_substeps, &c, err, err_len);
  *done = c.done;
  return failed ? failed : c.status;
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
