/*
 * What guard.c shares with the other C file (render.c): running a MuJoCo
 * call under the guard.
 */
#ifndef MJCONTROL_GUARD_H
#define MJCONTROL_GUARD_H

#include "mjcontrol_shim.h"

/* Runs fn(ctx) with the guard's handlers; returns MJCG_OK, or MJCG_ERROR
 * with MuJoCo's message in err (NUL-terminated, truncated to err_len). The
 * thread's handlers and jump target are restored on the way out, whichever
 * way. */
int mjcg_guarded(void (*fn)(void*), void* ctx, char* err, int err_len);

#endif
