/* MuJoCo's API, its private per-thread handler functions, and mjcontrol's
 * guarded C shim: everything the bindings declare. */
#include "csrc/mjcontrol_shim.h"
