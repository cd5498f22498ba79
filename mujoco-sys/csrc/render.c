/*
 * MuJoCo's renderer (mjv_* and mjr_*) under the guard. The Rust side
 * (src/render/) makes an OpenGL context current on the calling thread
 * before each of these calls; MuJoCo then loads OpenGL's functions itself.
 *
 * A renderer is one heap block holding the scene (mjvScene), the GPU-side
 * context (mjrContext) and the visual options (mjvOption): all three are
 * large structs that Rust never looks inside.
 */
#include <stdio.h>
#include <stdlib.h>

#include <mujoco/mujoco.h>

#include "guard.h"

struct mjcg_renderer {
  mjvScene scene;
  mjrContext context;
  mjvOption option;
};

/* Room for this many geoms in the scene: MuJoCo's own samples use 2000;
 * mjv_updateScene warns (it does not fail) when a model needs more. */
#define MJCG_MAX_GEOM 10000

/* Ceilings on the model's <visual><quality> settings, applied to the copy
 * mjr_makeContext is given: finer tessellation than this adds nothing a
 * frame of at most MAX_SIDE pixels can show, and MuJoCo allocates what is
 * asked without a limit (numslices = numstacks = 100000 grows the process
 * by gigabytes inside the GL driver). */
#define MJCG_MAX_TESSELLATION 512
#define MJCG_MAX_OFFSAMPLES 16
#define MJCG_MAX_SHADOWSIZE 8192

static int at_most(int value, int ceiling) { return value > ceiling ? ceiling : value; }

typedef struct {
  const mjModel* m;
  int width, height;
  mjcg_renderer* r;
} make_call;

static void do_make(void* p) {
  make_call* c = p;
  mjcg_renderer* r = c->r;
  mjv_defaultOption(&r->option);
  mjv_makeScene(c->m, &r->scene, MJCG_MAX_GEOM);
  /* mjr_makeContext sizes the offscreen buffer from vis.global.offwidth and
   * offheight. The model is shared and never written, so it is given a
   * copy of the model's top-level struct with the requested size (and its
   * quality settings kept within the ceilings above): the copy
   * points at the same arrays, which mjr_makeContext only reads, and keeps
   * no pointer to it. */
  mjModel sized = *c->m;
  sized.vis.global.offwidth = c->width;
  sized.vis.global.offheight = c->height;
  sized.vis.quality.numslices = at_most(sized.vis.quality.numslices, MJCG_MAX_TESSELLATION);
  sized.vis.quality.numstacks = at_most(sized.vis.quality.numstacks, MJCG_MAX_TESSELLATION);
  sized.vis.quality.numquads = at_most(sized.vis.quality.numquads, MJCG_MAX_TESSELLATION);
  sized.vis.quality.offsamples = at_most(sized.vis.quality.offsamples, MJCG_MAX_OFFSAMPLES);
  sized.vis.quality.shadowsize = at_most(sized.vis.quality.shadowsize, MJCG_MAX_SHADOWSIZE);
  mjr_makeContext(&sized, &r->context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &r->context);
  if (r->context.currentBuffer != mjFB_OFFSCREEN) {
    mju_error("the OpenGL context has no offscreen framebuffer");
  }
}

/* Makes a renderer for model m with an offscreen buffer of width x height
 * (the context must be current). On success *out owns it (free it with
 * mjcg_renderer_free, with the same context current); on failure *out is
 * NULL and nothing is left allocated. *got_width and *got_height are the
 * buffer's real size, which OpenGL may have made smaller. */
int mjcg_renderer_new(const mjModel* m, int width, int height, mjcg_renderer** out,
                      int* got_width, int* got_height, char* err, int err_len) {
  *out = NULL;
  mjcg_renderer* r = malloc(sizeof *r);
  if (!r) {
    snprintf(err, (size_t)err_len, "out of memory for the renderer");
    return MJCG_ERROR;
  }
  mjv_defaultScene(&r->scene);
  mjr_defaultContext(&r->context);
  make_call c = {m, width, height, r};
  int failed = mjcg_guarded(do_make, &c, err, err_len);
  if (failed) {
    /* Both free functions accept what their default or a partial make
     * left behind. */
    mjr_freeContext(&r->context);
    mjv_freeScene(&r->scene);
    free(r);
    return failed;
  }
  *got_width = r->context.offWidth;
  *got_height = r->context.offHeight;
  *out = r;
  return MJCG_OK;
}

void mjcg_renderer_free(mjcg_renderer* r) {
  if (!r) {
    return;
  }
  mjr_freeContext(&r->context);
  mjv_freeScene(&r->scene);
  free(r);
}

typedef struct {
  const mjModel* m;
  mjData* d;
  mjvCamera* camera;
  mjcg_renderer* r;
  unsigned char* rgb;
} render_call;

static void do_render(void* p) {
  render_call* c = p;
  mjcg_renderer* r = c->r;
  mjrRect viewport = {0, 0, r->context.offWidth, r->context.offHeight};
  mjv_updateScene(c->m, c->d, &r->option, NULL, c->camera, mjCAT_ALL, &r->scene);
  mjr_setBuffer(mjFB_OFFSCREEN, &r->context);
  mjr_render(viewport, &r->scene, &r->context);
  mjr_readPixels(c->rgb, NULL, viewport, &r->context);
}

/* Renders d's current state from `camera` into rgb (3 * width * height
 * bytes of the renderer's buffer size, rows bottom-up as OpenGL reads
 * them). The context must be current. */
int mjcg_render(mjcg_renderer* r, const mjModel* m, mjData* d, mjvCamera* camera,
                unsigned char* rgb, char* err, int err_len) {
  render_call c = {m, d, camera, r, rgb};
  return mjcg_guarded(do_render, &c, err, err_len);
}

/* Bit g of a mask: group g of mjNGROUP. */
static void set_groups(mjtByte groups[mjNGROUP], int mask) {
  for (int g = 0; g < mjNGROUP; g++) {
    groups[g] = (mjtByte)((mask >> g) & 1);
  }
}

/* Which geom and site groups the next renders draw: bit g of geom_groups
 * (site_groups) set draws the geoms (sites) of group g, as mjvOption's
 * geomgroup[g] (sitegroup[g]); higher bits are ignored. No MuJoCo call:
 * nothing to guard. */
void mjcg_renderer_set_groups(mjcg_renderer* r, int geom_groups, int site_groups) {
  set_groups(r->option.geomgroup, geom_groups);
  set_groups(r->option.sitegroup, site_groups);
}
