/*
 * mjcontrol's C shim: MuJoCo calls run under a guard (guard.c) so that a
 * MuJoCo error returns instead of exiting the process, and MuJoCo's
 * renderer behind the same guard (render.c). The Rust declarations of
 * everything here are generated from this header by bindgen (mujoco-sys's
 * build script), so that they cannot drift from the C.
 *
 * Every guarded call takes a message buffer (err, err_len) and returns
 * MJCG_OK, MJCG_ERROR (MuJoCo's message written into err, NUL-terminated,
 * truncated to err_len) or, for simulation calls, MJCG_WARNINGS (MuJoCo
 * warned: the caller collects the warnings).
 */
#ifndef MJCONTROL_SHIM_H
#define MJCONTROL_SHIM_H

#include <mujoco/mujoco.h>

/* Exported by libmujoco 2.2.2 but not declared in its public headers: the
 * per-thread error and warning handlers (MuJoCo's Python bindings use
 * them), which the guard installs around each call. */
typedef void (*mjcg_handler)(const char*);
void _mjPRIVATE__set_tls_error_fn(mjcg_handler h);
mjcg_handler _mjPRIVATE__get_tls_error_fn(void);
void _mjPRIVATE__set_tls_warning_fn(mjcg_handler h);
mjcg_handler _mjPRIVATE__get_tls_warning_fn(void);

/* What a guarded call returns. */
#define MJCG_OK 0
#define MJCG_ERROR 1
#define MJCG_WARNINGS 2

/* The size of the guard's message buffers (errors and warnings). */
#define MJCG_MSG_LEN 1024

/* Simulation calls: mj_step, mj_step1, mj_step2, mj_step2 then mj_step1,
 * mj_forward, the kinematics (mj_kinematics, mj_comPos, mj_comVel),
 * mj_resetData. */
int mjcg_step(const mjModel* m, mjData* d, char* err, int err_len);
int mjcg_step1(const mjModel* m, mjData* d, char* err, int err_len);
int mjcg_step2(const mjModel* m, mjData* d, char* err, int err_len);
int mjcg_step2_step1(const mjModel* m, mjData* d, char* err, int err_len);
int mjcg_forward(const mjModel* m, mjData* d, char* err, int err_len);
int mjcg_kinematics(const mjModel* m, mjData* d, char* err, int err_len);
int mjcg_reset_data(const mjModel* m, mjData* d, char* err, int err_len);

/* mj_resetDataKeyframe with keyframe index key. */
int mjcg_reset_data_keyframe(const mjModel* m, mjData* d, int key, char* err, int err_len);

/* mj_makeData into *out (NULL on failure). */
int mjcg_make_data(const mjModel* m, mjData** out, char* err, int err_len);

/* mj_loadXML into *out (NULL on failure; MuJoCo's own compile error in
 * error, error_sz). */
int mjcg_load_xml(const char* filename, const mjVFS* vfs, char* error, int error_sz,
                  mjModel** out, char* err, int err_len);

/* mj_saveModel into buffer (MuJoCo's binary model, MJB), of buffer_sz
 * bytes (mj_sizeModel). */
int mjcg_save_model(const mjModel* m, void* buffer, int buffer_sz, char* err, int err_len);

/* mj_loadModel of the MJB file filename (in vfs, when not NULL) into *out
 * (NULL when MuJoCo cannot read it, or on failure). */
int mjcg_load_model(const char* filename, const mjVFS* vfs, mjModel** out, char* err,
                    int err_len);

/* mj_copyModel of m into a new model *out (NULL on failure). */
int mjcg_copy_model(const mjModel* m, mjModel** out, char* err, int err_len);

/* mj_fullM of M into dst. */
int mjcg_full_m(const mjModel* m, mjtNum* dst, const mjtNum* M, char* err, int err_len);

/* steps pairs of mj_step1, the controls ctrl copied into data.ctrl, and
 * mj_step2: the bare-physics reference of the benchmarks. */
int mjcg_open_loop(const mjModel* m, mjData* d, const mjtNum* ctrl, int steps, char* err,
                   int err_len);

/* The warnings MuJoCo printed on this thread since the last call: their
 * number, and the last one's text in last (NUL-terminated). */
int mjcg_take_warnings(char* last, int last_len);

/* An offscreen renderer: MuJoCo's scene, GPU context and visual options
 * (opaque to Rust). */
typedef struct mjcg_renderer mjcg_renderer;

/* Makes a renderer for model m with an offscreen buffer of width x height
 * (the context must be current). On success *out owns it (free it with
 * mjcg_renderer_free, with the same context current); on failure *out is
 * NULL and nothing is left allocated. *got_width and *got_height are the
 * buffer's real size, which OpenGL may have made smaller. */
int mjcg_renderer_new(const mjModel* m, int width, int height, mjcg_renderer** out,
                      int* got_width, int* got_height, char* err, int err_len);

/* Frees a renderer (its context current). */
void mjcg_renderer_free(mjcg_renderer* r);

/* Renders d's current state from camera into rgb (3 * width * height bytes
 * of the renderer's buffer size, rows bottom-up as OpenGL reads them). The
 * context must be current. */
int mjcg_render(mjcg_renderer* r, const mjModel* m, mjData* d, mjvCamera* camera,
                unsigned char* rgb, char* err, int err_len);

/* Which geom and site groups the renderer's next renders draw: bit g of
 * geom_groups (site_groups) set draws the geoms (sites) of group g
 * (mjvOption's geomgroup[g] and sitegroup[g], g < mjNGROUP); higher bits
 * are ignored. A new renderer draws mjv_defaultOption's groups, 0 to 2. */
void mjcg_renderer_set_groups(mjcg_renderer* r, int geom_groups, int site_groups);

#endif
